"""reproduce and sweep: stages skipped when their inputs are unchanged, same seed same results, the spread."""
import dataclasses
import json
import logging
from pathlib import Path

import numpy as np
import pytest

from pps_drake.cli import main
from pps_drake.config import BabbleSettings, RunConfig, dump_config, load_run_config
from pps_drake.pipeline import Pipeline, code_digest, load_profile, models_digest, profile_path
from pps_drake.sweep import metrics, parse_seeds, spread, sweep


def test_the_paper_profile_is_the_default_config_and_the_quick_one_is_small():
    assert dump_config(load_run_config(profile_path("paper"))) == dump_config(RunConfig())
    quick = load_profile("quick")
    assert quick.reach.trials < 40 and quick.reach.exp2_max_trajectories < 100
    with pytest.raises(Exception, match="unknown profile"):
        profile_path("huge")


def test_the_defaults_are_the_hand_picked_set_up_with_the_camera_the_study_found_closest():
    from pps_drake.experiments.identify_study import HANDPICKED, ONE_AT_A_TIME, changes_from, study_base, with_changes
    handpicked = load_profile("handpicked")
    assert changes_from(handpicked, RunConfig()) == HANDPICKED
    assert dump_config(handpicked) == dump_config(study_base())
    identified = dict(next(c for name, c in ONE_AT_A_TIME["camera"] if name == "camera lower, 50 deg"))
    assert dump_config(with_changes(handpicked, identified)) == dump_config(RunConfig())


def test_same_seed_same_results_and_unchanged_stages_are_skipped(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="pps_drake")
    quick = load_profile("quick")  # its first stage, on a smaller graph to keep the suite fast
    config = dataclasses.replace(quick, babble=dataclasses.replace(quick.babble, nodes=300))
    first = Pipeline(config, tmp_path / "a").run(until="babble")
    Pipeline(config, tmp_path / "b").run(until="babble")
    assert (tmp_path / "a" / "results.json").read_bytes() == (tmp_path / "b" / "results.json").read_bytes()
    assert first["exp1"]["nodes"] == config.babble.nodes
    graph_bytes = (tmp_path / "a" / "graph.npz").read_bytes()
    Pipeline(config, tmp_path / "a").run(until="babble")
    assert caplog.messages[-1].startswith("babble: inputs unchanged, skipped")
    assert (tmp_path / "a" / "graph.npz").read_bytes() == graph_bytes
    report = (tmp_path / "a" / "report.md").read_text()
    assert "## Experiment 1" in report and "drake 1.51.1" in report
    # A changed input runs the stage again; another seed gives another graph.
    other = Pipeline(dataclasses.replace(config, seed=1), tmp_path / "a").run(until="babble")
    assert caplog.messages[-1].startswith("babble: done")
    assert other["exp1"] != first["exp1"]


def test_a_changed_model_file_changes_the_stages_fingerprint(tmp_path, monkeypatch):
    """The world's physics is in its model files: a run made with other models must not be skipped."""
    import shutil

    from pps_drake import pipeline
    from pps_drake.sim.models import models_dir
    models = tmp_path / "models"
    shutil.copytree(models_dir(), models)
    assert models_digest(models) == models_digest()
    monkeypatch.setattr(pipeline, "models_dir", lambda: models)
    run = Pipeline(RunConfig(), tmp_path / "run")
    before = run._fingerprint("babble")
    table = models / "table.sdf"
    table.write_text(table.read_text().replace("1e7", "1e8"))
    assert run._fingerprint("babble") != before


def test_a_changed_source_file_changes_the_code_digest(tmp_path):
    import shutil

    import pps_drake
    code = tmp_path / "pps_drake"
    shutil.copytree(Path(pps_drake.__file__).parent, code)
    assert code_digest(code) == code_digest()
    agent = code / "agent" / "reach.py"
    agent.write_text(agent.read_text() + "\n# changed\n")
    assert code_digest(code) != code_digest()


def test_a_stage_that_other_code_made_is_named_and_one_it_left_unfinished_starts_over(tmp_path, caplog, monkeypatch):
    """A stage's records all come from one code: a finished stage is kept, with a warning naming the code
    that made it; an unfinished one is not resumed by other code."""
    from pps_drake import pipeline
    caplog.set_level(logging.INFO, logger="pps_drake")
    quick = load_profile("quick")
    config = dataclasses.replace(quick, babble=dataclasses.replace(quick.babble, nodes=300))
    out = tmp_path / "run"
    Pipeline(config, out).run(until="babble")
    stamp = json.loads((out / "babble.stage.json").read_text())
    assert stamp["code"] == code_digest() and stamp["complete"]
    monkeypatch.setattr(pipeline, "code_digest", lambda root=None: "0" * 64)
    Pipeline(config, out).run(until="babble")
    assert caplog.messages[-1].startswith("babble: inputs unchanged, skipped")
    assert f"made by other code (pps_drake code {code_digest()[:12]}, this is {'0' * 12})" in caplog.messages[-1]
    assert json.loads((out / "stages.json").read_text())["stages"]["babble"]["code"] == code_digest()
    assert f"skipped (inputs unchanged; made by pps_drake code {code_digest()[:12]})" in (out / "report.md").read_text()
    (out / "babble.stage.json").write_text(json.dumps({**stamp, "complete": False}))  # as if interrupted
    Pipeline(config, out).run(until="babble")
    assert any("begun by other code" in m and "starts over" in m for m in caplog.messages)
    assert caplog.messages[-1].startswith("babble: done")
    assert json.loads((out / "babble.stage.json").read_text())["code"] == "0" * 64


def test_reproduce_from_the_command_line_writes_the_report(tmp_path, capsys):
    config = dataclasses.replace(RunConfig(), babble=BabbleSettings(nodes=40))
    path = tmp_path / "tiny.yaml"
    path.write_text(dump_config(config))
    assert main(["reproduce", "--config", str(path), "--until", "babble", "--out", str(tmp_path / "run")]) == 0
    assert "Experiment 1" in capsys.readouterr().out
    results = json.loads((tmp_path / "run" / "results.json").read_text())
    assert results["exp1"]["nodes"] == 40 and results["seed"] == 0
    assert main(["reproduce", "--config", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x")]) == 2
    assert "config file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a profile and a config file: one or the other, never one ignored
        main(["reproduce", "--profile", "quick", "--config", str(path), "--out", str(tmp_path / "x")])
    assert "not allowed with argument" in capsys.readouterr().err


def test_seed_lists_and_the_spread_over_seeds():
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7]
    with pytest.raises(Exception, match="seeds must look like"):
        parse_seeds("3-1")
    per_seed = {0: {"a": 1.0, "b": 2.0}, 1: {"a": 3.0, "b": 2.0}, 2: {"a": 2.0}}
    s = spread(per_seed)
    assert s["a"]["mean"] == 2.0
    half = 4.302652729911275 * 1.0 / np.sqrt(3)  # t(0.975, 2) * sd / sqrt(n)
    assert np.allclose(s["a"]["ci95"], [2.0 - half, 2.0 + half])
    assert s["b"]["ci95"] == [2.0, 2.0] and set(s["b"]["per_seed"]) == {"0", "1"}
    assert metrics({"exp1": {"nodes": 5, "total_edges": 9}})["exp1.total_edges"] == 9.0


def test_a_sweep_runs_two_seeds_through_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    config = dataclasses.replace(RunConfig(), babble=BabbleSettings(nodes=30))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        summary = sweep(config, [0, 1], tmp_path, scheduler=cluster.scheduler_address, until="babble")
    assert set(summary["exp1.total_edges"]["per_seed"]) == {"0", "1"}
    for seed in (0, 1):
        results = json.loads((tmp_path / f"seed-{seed}" / "results.json").read_text())
        assert results["seed"] == seed
        assert summary["exp1.total_edges"]["per_seed"][str(seed)] == results["exp1"]["total_edges"]
    assert "mean" in (tmp_path / "sweep.md").read_text()


def test_a_sweep_on_local_worker_processes_matches_the_single_runs(tmp_path):
    config = dataclasses.replace(RunConfig(), babble=BabbleSettings(nodes=30))
    summary = sweep(config, [0, 1], tmp_path / "sweep", workers=2, until="babble")
    single = Pipeline(dataclasses.replace(config, seed=1), tmp_path / "single").run(until="babble")
    assert summary["exp1.total_edges"]["per_seed"]["1"] == single["exp1"]["total_edges"]
    assert (tmp_path / "sweep" / "seed-1" / "results.json").read_bytes() == \
        (tmp_path / "single" / "results.json").read_bytes()
