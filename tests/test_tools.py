"""tools/: the sweep tables of seed folders run in parts; the grasp oracle's approaches."""
import dataclasses
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pps_drake.config import BabbleSettings, RunConfig, dump_config
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.sim.models import block_pose_on_table

TOOLS = Path(__file__).resolve().parents[1] / "tools"


def seed_folder(root: Path, seed: int, l_rate: float, config: RunConfig | None = None) -> Path:
    folder = root / f"seed-{seed}"
    folder.mkdir()
    (folder / "config.yaml").write_text(dump_config(dataclasses.replace(config or RunConfig(), seed=seed)))
    (folder / "results.json").write_text(json.dumps({"exp1": {"nodes": 3000},
                                                     "reach_reliability": {"exp7": {"l": l_rate}},
                                                     "reach_trials": {"exp7": 40}}))
    return folder


def report(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOLS / "sweep_report.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_seed_folders_run_apart_make_one_sweep_table(tmp_path):
    folders = [seed_folder(tmp_path, 0, 0.5), seed_folder(tmp_path, 1, 0.25)]
    result = report(*folders, "--out", tmp_path / "sweep")
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert summary["seeds"] == [0, 1] and summary["folders"]["1"] == str(folders[1])
    pooled = summary["figures"]["reach.exp7.l"]["pooled"]
    assert (pooled["successes"], pooled["trials"]) == (30, 80)
    assert "| reach.exp7.l | 0.375 |" in (tmp_path / "sweep" / "sweep.md").read_text()


def test_seed_folders_of_other_configs_are_refused(tmp_path):
    other = RunConfig(babble=BabbleSettings(nodes=300))
    folders = [seed_folder(tmp_path, 0, 0.5), seed_folder(tmp_path, 1, 0.25, other)]
    result = report(*folders, "--out", tmp_path / "sweep")
    assert result.returncode != 0 and "seeds [1] differ" in result.stderr
    assert not (tmp_path / "sweep").exists()
    unfinished = tmp_path / "seed-2"
    unfinished.mkdir()
    result = report(folders[0], unfinished, "--out", tmp_path / "sweep")
    assert result.returncode != 0 and "no results.json" in result.stderr


def test_exp13_counts_reads_first_attempts_retries_and_failures(tmp_path):
    def attempt(agent, truth):
        return {"grasp": {"agent": agent, "truth": truth}}
    placements = [{"placement_index": 0, "attempts": [attempt("grasp", "grasp")]},
                  {"placement_index": 1, "attempts": [attempt("bump", "bump"), attempt("grasp", "weak_grasp")]},
                  {"placement_index": 2, "attempts": [attempt("miss", "bump"), attempt("grasp", "grasp")]}]
    (tmp_path / "run" / "exp13").mkdir(parents=True)
    (tmp_path / "run" / "exp13" / "exp13.json").write_text(json.dumps({"exp13": {"placements": placements}}))
    result = subprocess.run([sys.executable, str(TOOLS / "exp13_counts.py"), str(tmp_path / "run")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert ("agent 3, Drake 2 of 3; first attempts 1; retries 1 of 2; 1.67 attempts a placement; "
            "failing by Drake [1]; verdicts disagreeing [1]") in result.stdout
    assert "by Drake: first attempts bump 2, grasp 1; retries grasp 1, weak_grasp 1" in result.stdout
    missing = subprocess.run([sys.executable, str(TOOLS / "exp13_counts.py"), str(tmp_path)],
                             capture_output=True, text=True, timeout=60)
    assert missing.returncode != 0 and "no exp13/exp13.json" in missing.stderr


def test_self_collision_evidence_names_the_attempts_that_ask_the_arm_into_the_robot(tmp_path):
    home, folded = RunConfig().world.home_q, [0.16, 0.98, -1.05, 1.58, 2.89, -0.08, -0.44]  # forearm in the pedestal
    def attempt(k, extra, truth):
        return {"attempt": k, "extra": extra, "carry": [home], "grasp": {"agent": truth, "truth": truth}}
    placements = [{"placement_index": 0, "attempts": [attempt(0, [home, folded], "miss"), attempt(1, [home], "grasp")]},
                  {"placement_index": 1, "attempts": [attempt(0, [home], "bump")]}]
    run = tmp_path / "run"
    (run / "exp13").mkdir(parents=True)
    (run / "config.yaml").write_text(dump_config(RunConfig()))
    (run / "exp13" / "exp13.json").write_text(json.dumps({"exp13": {"placements": placements}}))
    result = subprocess.run([sys.executable, str(TOOLS / "self_collision_evidence.py"), str(run)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "1 of 3 attempts ask the arm into the robot's body, 0 of them grasp (Drake); the other 2, 1" in result.stdout
    assert result.stdout.splitlines()[1].split() == ["0/0"]


def test_the_grasp_oracle_descends_onto_a_near_block_and_tilts_toward_a_far_one(small_graph):
    spec = importlib.util.spec_from_file_location("grasp_oracle", TOOLS / "grasp_oracle.py")
    oracle = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(oracle)
    graph, _, config = small_graph
    truth = TrialWorld(config, graph, ["red"], reflex=True).truth
    top, home = config.world.scene.table_top_z, graph.q[graph.home]

    kind, chain = oracle.approach_chain(truth, block_pose_on_table(config.world.scene, 0.72, 0.12, 0.3), home)
    palms = np.array([truth.palm_point(q) for q in chain])
    assert kind == "top-down"
    assert np.allclose(palms[:, :2], [0.72, 0.12], atol=0.005)  # straight down over the block
    assert np.allclose(palms[::-1, 2], top + np.array(oracle.TOP_DOWN_HEIGHTS), atol=0.005)

    kind, chain = oracle.approach_chain(truth, block_pose_on_table(config.world.scene, 0.95, 0.0), home)
    palms = np.array([truth.palm_point(q) for q in chain])
    assert kind.startswith("tilted")  # no top-down configuration reaches this far
    steps = np.diff(palms, axis=0)
    assert np.allclose(np.linalg.norm(steps, axis=1), 0.025, atol=0.006)
    assert np.all(steps[:, 2] < 0) and np.all(steps[:, 0] > 0)  # in and down, toward the block
    assert np.allclose(palms[-1], [0.95, 0.0, top + 0.6 * config.world.scene.block_size[2]], atol=0.005)
    assert np.linalg.norm(truth.palm_point(oracle.before(truth, chain)) - palms[-1]) == pytest.approx(0.1, abs=0.005)


def test_the_grasp_oracle_lays_a_block_on_its_side_and_descends_onto_it_with_the_pads_across_it(small_graph):
    spec = importlib.util.spec_from_file_location("grasp_oracle", TOOLS / "grasp_oracle.py")
    oracle = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(oracle)
    graph, _, config = small_graph
    world = TrialWorld(config, graph, ["red"], reflex=True)
    truth, top = world.truth, config.world.scene.table_top_z

    poses = oracle.laid_on_side(world, {"red": block_pose_on_table(config.world.scene, 0.64, 0.05, 0.4)}, "red")
    block = poses["red"]
    length = block.rotation().matrix()[:, 2]
    assert abs(length[2]) < 0.05  # its long axis level: lying
    assert np.allclose(block.translation(), [0.64, 0.05, top + config.world.scene.block_size[0] / 2], atol=0.005)

    kind, chain = oracle.lying_chain(truth, block, graph.q[graph.home])
    palms = np.array([truth.palm_point(q) for q in chain])
    assert kind == "top-down (lying)"
    assert np.allclose(palms[:, :2], block.translation()[:2], atol=0.005)
    assert np.allclose(palms[::-1, 2], top + np.array(oracle.lying_heights(oracle.LYING_HEIGHT)), atol=0.005)
    fingers = truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()[:, 1]  # at the grasp
    assert abs(fingers @ length) < 0.1  # the pads close across its length

    # tilted 25 degrees about the level line across the block: one pad lower than the other
    kind, chain = oracle.lying_chain(truth, block, graph.q[graph.home], 0.035, 25.0, "across")
    palms = np.array([truth.palm_point(q) for q in chain])
    axis = truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()[:, 2]  # at the grasp
    assert kind.startswith("tilted 25°")
    assert np.degrees(np.arccos(-axis[2])) == pytest.approx(25.0, abs=6.0)  # IK holds the axis within 0.1 rad
    across = np.cross([0.0, 0.0, 1.0], length)
    assert abs(axis @ across) < 0.1  # turned about the line across it: the axis stays square to that line
    assert np.allclose(palms[-1], [*block.translation()[:2], top + 0.035], atol=0.005)
    steps = np.diff(palms, axis=0)
    # in along the axis, within IK's tolerances (2 mm a point over 2.5 cm steps, 0.1 rad on the axis)
    assert np.all(steps @ axis / np.linalg.norm(steps, axis=1) > np.cos(np.radians(20.0)))


def test_the_reach_bound_finds_the_palm_at_a_near_blocks_centre_and_none_beyond_the_arm(small_graph):
    spec = importlib.util.spec_from_file_location("grasp_oracle", TOOLS / "grasp_oracle.py")
    oracle = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(oracle)
    graph, _, config = small_graph
    truth, home = TrialWorld(config, graph, ["red"], reflex=True).truth, graph.q[graph.home]
    assert oracle.palm_reaches(truth, block_pose_on_table(config.world.scene, 0.72, 0.12, 0.3), home)
    assert not oracle.palm_reaches(truth, block_pose_on_table(config.world.scene, 1.6, 0.0), home)  # 1.6 m out
