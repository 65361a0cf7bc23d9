"""Faults and hostile input: kills at random moments, two writers, damaged files, wrong worlds, bad paths.

Each case either recovers (a rerun gives byte for byte what an uninterrupted run gives) or stops at once
with one line on stderr and exit code 2. No case leaves a process behind.
"""
import dataclasses
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pps_drake.config import RunConfig, dump_config, load_run_config
from pps_drake.experiments.babble import babble, checkpoint_path
from pps_drake.experiments.checkpoint import TrialCheckpoint
from pps_drake.experiments.graph_world import require_graph_world
from pps_drake.runlock import RunLock

TINY = """seed: 3
babble:
  nodes: 80
  checkpoint_every: 20
reach:
  trials: 1
  exp2_min_bumps: 1
  exp2_max_trajectories: 1
grasp:
  exp9_apertures: []
  w2_max_steps: 1
  exp12_max_rounds: 1
exp13:
  ablation_placements: 0  # its 12 rows would be three quarters of the run; test_exp13 runs them
analysis:
  perception_nodes: 5
  probe_nodes: 0
"""


def command(*args: str) -> list[str]:
    """The installed console script (beside this interpreter when its venv is not on PATH, as in CI;
    `python -m` from the checkout would import the source tree, where analysis/ is not inside)."""
    beside = Path(sys.executable).with_name("pps-drake")
    return [shutil.which("pps-drake") or str(beside), *args]


def run(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(command(*args), capture_output=True, text=True, timeout=600, **kwargs)


def one_line_error(result: subprocess.CompletedProcess, words: str) -> None:
    assert result.returncode == 2, result.stderr
    assert words in result.stderr, result.stderr
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr


def children(pid: int) -> set[int]:
    """Every live descendant of pid (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rpartition(")")[2].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny")
    (folder / "tiny.yaml").write_text(TINY)
    return folder


def test_kills_at_random_moments_resume_to_the_same_results(tiny):
    """One uninterrupted run, then a run SIGKILLed at three seeded random moments and resumed
    each time: the same results.json, byte for byte."""
    config = str(tiny / "tiny.yaml")
    start = time.monotonic()
    whole = run("-q", "reproduce", "--config", config, "--workers", "1", "--out", str(tiny / "whole"))
    assert whole.returncode == 0, whole.stderr
    length = time.monotonic() - start
    rng = np.random.default_rng(20261214)
    killed_out = str(tiny / "killed")
    kills = 0
    # Each kill comes a fifth to nearly half of the uninterrupted run's own time after its (re)start, so
    # that the kills land mid-run on a fast machine and on a loaded one alike.
    for delay in rng.uniform(0.2, 0.45, size=3) * length:
        process = subprocess.Popen(command("-q", "reproduce", "--config", config, "--workers", "1",
                                           "--out", killed_out), stderr=subprocess.DEVNULL)
        try:
            process.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGKILL)
            process.wait()
            kills += 1
    final = run("-q", "reproduce", "--config", config, "--workers", "1", "--out", killed_out)
    assert final.returncode == 0, final.stderr
    assert kills >= 2  # the kills did land mid-run
    assert (tiny / "killed" / "results.json").read_bytes() == (tiny / "whole" / "results.json").read_bytes()


def test_workers_die_with_a_killed_parent(tiny):
    process = subprocess.Popen(command("-q", "reproduce", "--config", str(tiny / "tiny.yaml"), "--workers", "2",
                                       "--out", str(tiny / "orphans")), stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    workers = set()
    while time.monotonic() < deadline and len(workers) < 2 and process.poll() is None:
        time.sleep(0.5)
        workers = children(process.pid)
    assert len(workers) >= 2, "the run never started its workers"
    process.send_signal(signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(alive(p) for p in workers):
        time.sleep(0.2)
    assert not [p for p in workers if alive(p)]


def test_a_second_run_on_the_same_target_refuses_at_once(tmp_path):
    out = tmp_path / "g.npz"
    first = subprocess.Popen(command("-q", "babble", "--nodes", "600", "--seed", "1", "--out", str(out),
                                     "--no-figures"), stderr=subprocess.PIPE, text=True)
    lock = tmp_path / "g.npz.lock"
    deadline = time.monotonic() + 60
    while not lock.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = run("-q", "babble", "--nodes", "600", "--seed", "2", "--out", str(out), "--no-figures")
    one_line_error(second, f"in use by another pps-drake run (pid {first.pid})")
    assert first.wait(timeout=300) == 0, first.stderr.read()
    assert json.loads(run("graph-info", str(out), "--json").stdout)["nodes"] == 600
    assert not lock.exists()  # released at the end


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / ".pps-drake.lock").write_text(dead.stdout)
    with RunLock(tmp_path):
        assert (tmp_path / ".pps-drake.lock").read_text().strip() == str(os.getpid())
        with RunLock(tmp_path):  # the same process again: nested, not refused
            pass
        holder = subprocess.run([sys.executable, "-c", f"from pps_drake.runlock import RunLock\n"
                                 f"RunLock({str(tmp_path)!r}).__enter__()"], capture_output=True, text=True)
        assert "TargetBusy" in holder.stderr and f"pid {os.getpid()}" in holder.stderr
    assert not (tmp_path / ".pps-drake.lock").exists()
    (tmp_path / "file").write_text("x")
    with pytest.raises(Exception, match="a file, not a folder"):
        RunLock(tmp_path / "file").__enter__()


def test_a_graph_from_another_world_is_refused_naming_the_fields(small_graph, tmp_path):
    graph, graph_path, config = small_graph
    moved = dataclasses.replace(config, world=dataclasses.replace(
        config.world, camera=dataclasses.replace(config.world.camera, position=[0.3, 0.05, 2.0], width=320,
                                                 height=240)))
    (tmp_path / "moved.yaml").write_text(dump_config(moved))
    result = run("reach", "--graph", str(graph_path), "--config", str(tmp_path / "moved.yaml"),
                 "--out", str(tmp_path / "r"))
    one_line_error(result, "world.camera.height, world.camera.position, world.camera.width differ")
    assert "--allow-world-mismatch" in result.stderr
    home = dataclasses.replace(config, world=dataclasses.replace(config.world, home_q=[0.0] * 7),
                               reach=dataclasses.replace(config.reach, trials=3))  # a later stage's change is fine
    assert require_graph_world(graph, home, allow_mismatch=True) == ["world.home_q"]
    assert require_graph_world(graph, dataclasses.replace(config, reach=home.reach)) == []


def damaged_graph(graph_path: Path, out: Path, **changes) -> Path:
    with np.load(graph_path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    for key, change in changes.items():
        arrays[key] = change(arrays[key])
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    out.write_bytes(buffer.getvalue())
    return out


@pytest.mark.parametrize("changes, words", [
    ({"home": lambda a: np.array(1000)}, "'home' is 1000, not a node index"),
    ({"q": lambda a: np.where(np.arange(a.size).reshape(a.shape) == 9, np.nan, a)}, "not finite"),
    ({"q": lambda a: a + np.where(np.arange(a.size).reshape(a.shape) == 3, 9.0, 0.0)}, "outside the stored joint limits"),
    ({"edges": lambda a: np.vstack([a, [[0, 5000]]])}, "'edges' must be (E, 2) indices"),
    ({"palm_masks": lambda a: a[:, :-1]}, "'palm_masks' has shape"),
    ({"palm_center": lambda a: np.where(np.isfinite(a), a, np.inf)}, "infinite value"),
])
def test_a_graph_with_bad_values_is_one_line(small_graph, tmp_path, changes, words):
    _, graph_path, _ = small_graph
    bad = damaged_graph(graph_path, tmp_path / "bad.npz", **changes)
    one_line_error(run("graph-info", str(bad)), words)


def test_filesystem_trouble_is_one_line(tmp_path):
    (tmp_path / "file").write_text("x")
    one_line_error(run("scene", "--out", str(tmp_path / "file" / "sub")), "is a file")
    one_line_error(run("scene", "--out", str(tmp_path / "file")), "is a file, not a folder")
    (tmp_path / "folder").mkdir()
    one_line_error(run("babble", "--nodes", "20", "--out", str(tmp_path / "folder")), "is a folder")


def test_a_damaged_babble_checkpoint_is_set_aside_and_the_previous_one_used(tmp_path, caplog):
    config = load_run_config(None, seed=5)
    config = dataclasses.replace(config, babble=dataclasses.replace(config.babble, nodes=90, checkpoint_every=30))
    whole = babble(config, tmp_path / "whole.npz")
    out = tmp_path / "g.npz"
    assert babble(config, out, stop_after=60) is None  # checkpoints at 40 (the self-model's 40 frames) and 70
    checkpoint = checkpoint_path(out)
    assert checkpoint.with_name(checkpoint.name + ".prev").exists()
    checkpoint.write_bytes(checkpoint.read_bytes()[:500])  # truncated on disk
    resumed = babble(config, out)
    assert any(".damaged-" in p.name for p in tmp_path.iterdir())  # kept, not deleted
    assert "is damaged" in caplog.text and "previous checkpoint" in caplog.text
    assert np.array_equal(resumed.q, whole.q) and np.array_equal(resumed.edges, whole.edges)


def test_a_torn_trial_journal_loses_only_its_last_trial_and_is_kept(tmp_path, caplog):
    path = tmp_path / "reach.checkpoint.jsonl"
    record = {"placement": {}, "path": [0], "n_f": 0, "ious": [], "objects": [], "ground_truth": {}}
    first = TrialCheckpoint(path, "reach", "fp")
    first.add("exp3/0", record)
    first.add("exp3/1", record)
    whole = path.read_bytes()
    path.write_bytes(whole[:-20])  # a crash in mid-write: the last line is torn
    assert TrialCheckpoint(path, "reach", "fp").records == {"exp3/0": record}
    assert [p.read_bytes() for p in tmp_path.glob("*.damaged-*")] == [whole[:-20]]  # set aside, never deleted
    assert "resuming from the 1 whole trials" in caplog.text
    again = TrialCheckpoint(path, "reach", "fp")  # the journal was written back whole: it grows again
    again.add("exp3/1", record)
    assert set(TrialCheckpoint(path, "reach", "fp").records) == {"exp3/0", "exp3/1"}
    path.write_text('{"schema": "pps_drake.trial-che')  # the header itself is damaged: start over
    assert TrialCheckpoint(path, "reach", "fp").records == {}
    assert "this stage starts over" in caplog.text
    with pytest.raises(Exception, match="belongs to another run"):  # another run's is refused, never set aside
        TrialCheckpoint(path, "reach", "another fingerprint")


def test_a_legacy_trial_checkpoint_is_read_into_the_journal(tmp_path):
    record = {"placement": {}, "path": [0], "n_f": 0, "ious": [0.9], "objects": [], "ground_truth": {}}
    legacy = tmp_path / "reach.checkpoint.json"
    legacy.write_text(json.dumps({"schema": "pps_drake.trial-checkpoint/3", "stage": "reach", "fingerprint": "fp",
                                  "records": {"exp2/0": record}}))
    assert TrialCheckpoint(tmp_path / "reach.checkpoint.jsonl", "reach", "fp").records == {"exp2/0": record}
    assert TrialCheckpoint(tmp_path / "reach.checkpoint.jsonl", "reach", "fp").records == {"exp2/0": record}
    assert legacy.exists()  # left as it was


def test_no_figure_is_claimed_when_none_is_drawn_and_config_defaults_are_not_stated(tmp_path):
    result = run("babble", "--nodes", "20", "--out", str(tmp_path / "g.npz"), "--no-figures")
    assert result.returncode == 0 and "fig3" not in result.stderr
    assert RunConfig().babble.nodes == 3000 and "3000" not in run("babble", "--help").stdout
