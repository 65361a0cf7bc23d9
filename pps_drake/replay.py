"""`pps-drake replay`: a saved trial, run again in Drake's Meshcat and saved as a standalone HTML page.

A trial is deterministic given its placement, plan and aperture, so replaying it is running it again
with a MeshcatVisualizer recording the scene; the replay checks that the outcome is the one saved.
Meshcat's static HTML carries its own JavaScript and the recorded animation: a browser opens it offline.
The PPS graph's nodes can be drawn as a point cloud of their true palm points (ground truth, for the
viewer only).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.perception import BaseField, Fields, PointCloud

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import load_run_config
from pps_drake.errors import PpsError
from pps_drake.experiments.sets import REACH_SETS, evaluation_placement_key
from pps_drake.fileio import write_atomic


def find_trial(run_dir: Path, trial: str) -> tuple[dict, str, dict]:
    """The record of trial 'SET/INDEX' (e.g. exp12/7, exp8_exp7/3, exp7/0, exp13/4) in a reproduce folder (or
    a grasp, reach or exp13 folder), and which stage ran it. For Exp 13 it is the placement's last attempt,
    and the results carry all of its attempts under "attempts"."""
    name, _, index = trial.partition("/")
    if not index.isdigit():
        raise PpsError(f"a trial is SET/INDEX, e.g. exp12/7, not {trial!r}")
    stage = "reach" if name in REACH_SETS else "exp13" if name.startswith("exp13") else "grasp"
    file = f"{stage}.json"
    for folder in (run_dir / stage, run_dir):
        if (folder / file).is_file():
            results = json.loads((folder / file).read_text())
            break
    else:
        raise PpsError(f"no {file} under {run_dir}: is it a `pps-drake reproduce` (or {stage}) output folder?")
    if stage == "exp13":  # a placement's attempts, one after the other; the last is the record
        sets = {"exp13": results["exp13"]["placements"]}
        if name != "exp13":
            raise PpsError(f"only exp13's own placements can be replayed (not the ablation's {name!r})")
        placements = sets["exp13"]
        if int(index) >= len(placements):
            raise PpsError(f"exp13 has {len(placements)} placements; no placement {index}")
        return placements[int(index)]["attempts"][-1], stage, {**results, "attempts": placements[int(index)]["attempts"]}
    if name not in results:
        raise PpsError(f"no trial set {name!r} in {file} (sets: {', '.join(k for k in results if k.startswith('exp'))})")
    records = results[name].get("records", results[name].get("trials", []))
    if int(index) >= len(records):
        raise PpsError(f"{name} has {len(records)} trials; no trial {index}")
    return records[int(index)], stage, results


def node_cloud(graph: PPSGraph, truth) -> PointCloud:
    points = np.array([truth.palm_point(q) for q in graph.q]).T
    cloud = PointCloud(points.shape[1], Fields(BaseField.kXYZs))
    cloud.mutable_xyzs()[:] = points
    return cloud


def replay(run_dir: str | Path, trial: str, html: str | Path, show_nodes: bool = False,
           meshcat: Meshcat | None = None, allow_world_mismatch: bool = False) -> dict:
    """Run the trial again with Meshcat recording; write the HTML; return what the replay saw."""
    from pps_drake.agent.policies import replay_plan
    from pps_drake.experiments.graph_world import require_graph_world
    from pps_drake.experiments.grasp_experiments import score
    from pps_drake.experiments.trial_world import TrialWorld, block_poses_of
    run_dir = Path(run_dir)
    record, stage, results = find_trial(run_dir, trial)
    config_file = next((p for p in (run_dir / stage / "config.yaml", run_dir / "config.yaml") if p.is_file()), None)
    graph_file = next((p for p in (run_dir / "graph.npz", run_dir.parent / "graph.npz") if p.is_file()), None)
    if config_file is None or graph_file is None:
        raise PpsError(f"{run_dir} lacks its config.yaml or graph.npz: replay needs a `pps-drake reproduce` folder")
    config = load_run_config(config_file)
    graph = PPSGraph.load(graph_file)
    require_graph_world(graph, config, allow_world_mismatch, name=str(graph_file))
    meshcat = meshcat or Meshcat()
    color = config.reach.target_block
    world = TrialWorld(config, graph, [color], reflex=stage in ("grasp", "exp13"), meshcat=meshcat)
    index = int(record.get("placement_index", trial.partition("/")[2]))
    poses = world.place_blocks_by_key(evaluation_placement_key(config.seed, index))
    first = results.get("attempts", [record])[0]
    if not np.allclose(poses[color].translation(), first["placement"][color], atol=1e-9):
        raise PpsError(f"trial {trial}'s placement does not regenerate from seed {config.seed}")
    if show_nodes:
        meshcat.SetObject("pps_graph/nodes", node_cloud(graph, world.truth), point_size=0.006,
                          rgba=Rgba(0.1, 0.4, 1.0, 0.6))
    visualizer = world.world.meshcat_visualizer
    visualizer.StartRecording()
    for k, attempt in enumerate(results.get("attempts", [record])):  # Exp 13: from where the last left the block
        if k > 0:
            from pps_drake.experiments.exp13 import REST_S
            poses = world.rest(poses, REST_S)
        plan = replay_plan(attempt)
        again = world.trial(poses, lambda objects, plan=plan: plan, attempt.get("commanded_aperture", 100.0)).to_dict()
        poses = block_poses_of(again["block_poses_after"])
    visualizer.StopRecording()
    visualizer.PublishRecording()
    write_atomic(Path(html), meshcat.StaticHtml())
    seen = {"trial": trial, "stage": stage, "sim_time_s": again["sim_time"], "ious": again["ious"]}
    boundary = results["exp13"]["learned"]["boundary"] if stage == "exp13" else results.get("learned_boundary")
    if stage in ("grasp", "exp13") and boundary is not None:
        result = score(again, boundary, config.grasp.reflex_drop_percent, color, graph)
        seen.update(outcome=result["agent"], saved_outcome=record["grasp"]["agent"])
    return seen
