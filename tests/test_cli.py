"""The command line: subcommands with --help, the scene job's files, and one-line errors."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import handpicked
from pydrake.common.yaml import yaml_dump_typed

from pps_drake.cli import main, make_parser
from pps_drake.config import dump_config


def run(*args, **kwargs):
    exe = shutil.which("pps-drake") or str(Path(sys.executable).with_name("pps-drake"))  # the installed script
    command = [exe, *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=300, **kwargs)


def test_help_lists_every_subcommand_and_each_has_help():
    result = run("--help")
    assert result.returncode == 0
    subcommands = list(make_parser()._subparsers._group_actions[0].choices)
    assert subcommands and all(name in result.stdout for name in subcommands)
    for name in subcommands:
        assert run(name, "--help").returncode == 0


def test_scene_writes_images_and_facts(tmp_path):
    out = tmp_path / "scene"
    world = tmp_path / "handpicked.yaml"  # a camera that sees the hand at home (the defaults' does not)
    world.write_text(yaml_dump_typed(handpicked()))
    assert main(["scene", "--out", str(out), "--seed", "1", "--config", str(world)]) == 0
    for name in ("rgb.png", "depth.png", "label.png", "scene.json", "config.yaml"):
        assert (out / name).stat().st_size > 0
    scene = json.loads((out / "scene.json").read_text())
    assert set(scene) >= {"camera", "joints", "home_q", "palm_uv_depth"}
    assert set(scene["camera"]) >= {"width", "height", "fx", "fy", "cx", "cy", "pose"}
    assert scene["joints"]["names"] == ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]
    assert len(scene["joints"]["lower"]) == len(scene["joints"]["upper"]) == 7
    u, v, depth = scene["palm_uv_depth"]
    assert 0 <= u < 160 and 0 <= v < 120 and depth > 0
    assert not list(out.glob(".*.tmp"))  # written atomically, no leftovers


def test_same_seed_gives_the_same_scene(tmp_path):
    for name in ("a", "b"):
        assert main(["scene", "--out", str(tmp_path / name), "--seed", "4"]) == 0
    assert (tmp_path / "a" / "scene.json").read_text() == (tmp_path / "b" / "scene.json").read_text()
    assert (tmp_path / "a" / "rgb.png").read_bytes() == (tmp_path / "b" / "rgb.png").read_bytes()


@pytest.mark.parametrize("args, words", [
    (["scene", "--out", "x", "--config", "/no/such/config.yaml"], "config file not found"),
    (["scene", "--out", "x", "--seed", "-3"], "seed"),
])
def test_bad_input_is_one_line_and_a_nonzero_exit(args, words, tmp_path):
    result = run(*args, cwd=tmp_path)
    assert result.returncode != 0
    assert words in result.stderr
    assert "Traceback" not in result.stderr
    assert len([line for line in result.stderr.splitlines() if line.strip()]) <= 2  # usage line + error


def test_out_of_range_config_value_is_one_line(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text("camera:\n  fov_y_degrees: 400\n")
    result = run("scene", "--out", str(tmp_path / "o"), "--config", str(config))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert "fov_y_degrees" in result.stderr and "Traceback" not in result.stderr


def test_babble_writes_the_graph_summary_config_and_figures(tmp_path):
    out = tmp_path / "graph.npz"
    assert main(["babble", "--nodes", "60", "--seed", "2", "--out", str(out)]) == 0
    summary = json.loads((tmp_path / "graph.summary.json").read_text())
    assert set(summary) >= {"nodes", "chain_edges", "chain_edges_shorter_than_mean", "heuristic_edges_added",
                            "total_edges", "mean_chain_edge_length", "complete_graph_fraction", "rejections",
                            "wall_seconds"}
    assert summary["nodes"] == 60 and summary["chain_edges"] == 59
    assert set(summary["rejections"]) == {"joint_limit", "out_of_view", "configuration_collides", "motion_collides"}
    assert "seed: 2" in (tmp_path / "graph.config.yaml").read_text()
    assert (tmp_path / "graph.fig3a.png").stat().st_size > 0 and (tmp_path / "graph.fig3b.png").stat().st_size > 0
    info = run("graph-info", str(out))
    assert info.returncode == 0 and "heuristic_edges_added" in info.stdout and "108,718" in info.stdout


def test_graph_info_on_a_bad_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    for path, words in ((tmp_path / "missing.npz", "not found"), (bad, "truncated or corrupt")):
        result = run("graph-info", str(path))
        assert result.returncode == 2 and words in result.stderr
        assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr


def test_reach_on_a_missing_graph_is_one_line(tmp_path):
    result = run("reach", "--graph", str(tmp_path / "none.npz"), "--out", str(tmp_path / "r"))
    assert result.returncode == 2 and "graph file not found" in result.stderr
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr


@pytest.mark.parametrize("make, words", [
    (lambda d: None, "no reach.json"),
    (lambda d: (d / "reach.json").write_text("{not json"), "is not valid JSON"),
    (lambda d: (d / "reach.json").write_text('{"exp2": {}}'), "the reach results lack"),
])
def test_grasp_on_missing_or_bad_reach_results_is_one_line(small_graph, tmp_path, make, words):
    _, graph_path, config = small_graph
    reach = tmp_path / "reach"
    reach.mkdir()
    make(reach)
    (reach / "config.yaml").write_text(dump_config(config))
    result = run("grasp", "--graph", str(graph_path), "--reach", str(reach), "--out", str(tmp_path / "g"))
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr


def test_replay_of_a_folder_without_results_is_one_line(tmp_path):
    result = run("replay", str(tmp_path), "--trial", "exp12/0", "--html", str(tmp_path / "x.html"))
    assert result.returncode == 2 and "no grasp.json" in result.stderr
    result = run("replay", str(tmp_path), "--trial", "exp12", "--html", str(tmp_path / "x.html"))
    assert result.returncode == 2 and "SET/INDEX" in result.stderr


def test_version_quiet_json_and_paths_on_stderr(tmp_path):
    from pps_drake import __version__
    version = run("--version")
    assert version.returncode == 0 and version.stdout.strip() == f"pps-drake {__version__}"
    out = tmp_path / "g.npz"
    result = run("babble", "--nodes", "30", "--seed", "1", "--out", str(out), "--no-figures", "--json")
    assert result.returncode == 0
    summary = json.loads(result.stdout)  # stdout holds the results alone
    assert summary["nodes"] == 30
    assert "wrote" in result.stderr and "fig3b" not in result.stderr  # paths on stderr; no figure claimed
    assert "\r" not in result.stderr  # not a terminal: plain progress lines
    quiet = run("-q", "graph-info", str(out), "--json")
    assert quiet.returncode == 0 and quiet.stderr == "" and json.loads(quiet.stdout)["nodes"] == 30


def test_progress_is_plain_lines_off_a_terminal(capsys):
    from pps_drake.logs import Progress
    progress = Progress(plain_interval=3600)
    for done in range(1, 6):
        progress("exp2", done, 5)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("exp2: 1/5") and lines[-1].startswith("exp2: 5/5") and len(lines) == 2


def test_a_later_batch_of_the_same_name_counts_its_own_time(capsys, monkeypatch):
    import time

    from pps_drake.logs import Progress
    clock = iter([0.0, 100.0, 100.0, 101.0, 103.0])
    monkeypatch.setattr(time, "monotonic", lambda: next(clock))
    progress = Progress(plain_interval=3600)
    progress("exp12 w2 search", 0, 1)
    progress("exp12 w2 search", 1, 1)  # the first batch ends after 100 s
    progress("exp12 w2 search", 0, 2)  # a second batch of that name starts
    progress("exp12 w2 search", 1, 2)
    progress("exp12 w2 search", 2, 2)
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["exp12 w2 search: 0/1, 0 s", "exp12 w2 search: 1/1, 100 s", "exp12 w2 search: 0/2, 0 s",
                     "exp12 w2 search: 2/2, 3 s"]
