"""What limits Exp 13, by Drake's ground truth: how well the agent knows its gripper's axis, and how its
first attempts moved against it.

    python tools/exp13_evidence.py RUN_DIR [--nodes 600]

1. Over a sample of graph nodes: the angle between the agent's gripper vector g (hand centre through palm
   centre, scaled (u, v, d)) and the gripper's true axis, projected into the same space, binned by the
   length of g.
2. For each placement's first Exp 13 attempt: the angle between the palm's true motion in the final
   motion and the gripper's true axis, the gripper's angle from pointing down, how far the finger line
   tilts out of the horizontal, and its angle to the nearest face normal of the block.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from pps_drake.agent.approach import gripper_directions
from pps_drake.agent.graph import PPSGraph
from pps_drake.config import load_run_config
from pps_drake.experiments.trial_world import agent_depth_scale
from pps_drake.sim.ground_truth import GroundTruth


def true_axis(truth: GroundTruth, q: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The gripper's rotation (world) at q, and its axis as a unit vector in the agent's scaled (u, v, d)."""
    palm = truth.palm_point(q)
    rotation = truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()
    ends = truth.project(np.array([palm, palm + 0.01 * rotation[:, 2]])) * [1, 1, scale]
    axis = ends[1] - ends[0]
    return rotation, axis / np.linalg.norm(axis)


def degrees(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--nodes", type=int, default=600)
    args = parser.parse_args()
    config = load_run_config(args.run / "config.yaml")
    graph = PPSGraph.load(args.run / "graph.npz")
    truth = GroundTruth(config.world)
    scale = agent_depth_scale(config, graph)
    g = gripper_directions(graph, scale)
    lengths = np.linalg.norm((graph.palm_center - graph.hand_center) * [1, 1, scale], axis=1)
    sample = np.random.default_rng(0).choice(graph.n_nodes, min(args.nodes, graph.n_nodes), replace=False)
    sample = [n for n in sample if np.isfinite(g[n]).all()]
    errors = np.array([degrees(true_axis(truth, graph.q[n], scale)[1], g[n]) for n in sample])
    print(f"agent's gripper vector against the true axis, {len(sample)} nodes: median {np.median(errors):.0f} deg")
    print("| length of g (scaled px) | nodes | median error (deg) | quartiles |")
    print("| --- | --- | --- | --- |")
    for low, high in ((0, 4), (4, 8), (8, 12), (12, 20), (20, np.inf)):
        inside = (lengths[sample] >= low) & (lengths[sample] < high)
        if inside.any():
            q1, q2, q3 = np.percentile(errors[inside], [25, 50, 75])
            print(f"| {low} to {high} | {inside.sum()} | {q2:.0f} | {q1:.0f}, {q3:.0f} |")
    exp13 = json.loads((args.run / "exp13" / "exp13.json").read_text())["exp13"]
    print()
    print("| placement | first attempt | motion against the axis (deg) | axis from down (deg) | finger line "
          "tilt (deg) | finger line to a face normal (deg) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for p in exp13["placements"]:
        a = p["attempts"][0]
        if "pre_grasp" not in a["info"]:
            continue
        configurations = [np.asarray(q, float) for q in a["extra"]]
        pre = a["info"]["pre_grasp"]["waypoint"] - len(a["path"])
        rotation, _ = true_axis(truth, configurations[pre], scale)
        motion = truth.palm_point(configurations[-1]) - truth.palm_point(configurations[pre])
        motion /= np.linalg.norm(motion)
        fingers = rotation[:, 1]
        yaw = a["placement_yaw"][a["target"]]
        face = np.degrees(np.arctan2(fingers[1], fingers[0]) - yaw) % 90
        print(f"| {p['placement_index']} | {a['grasp']['agent']} | {degrees(motion, rotation[:, 2]):.0f} | "
              f"{degrees(rotation[:, 2], np.array([0.0, 0.0, -1.0])):.0f} | "
              f"{np.degrees(np.arcsin(abs(fingers[2]))):.0f} | {min(face, 90 - face):.0f} |")


if __name__ == "__main__":
    main()
