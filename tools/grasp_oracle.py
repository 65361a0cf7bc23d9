"""What a grasp that knows the truth achieves on a run's placements: a bound for Exp 13, not the agent.

    python tools/grasp_oracle.py RUN_DIR [--placements 0-39]

For each single-block placement of a `reproduce` folder (the rng keys of Exps 3-12), Drake's inverse
kinematics plans an approach from the block's true pose, and the trial runs in the dynamic world with the
reflex on, scored as Exps 8-12 are (the agent's outcome and the ground truth's):
- top-down: the open gripper pointing down over the block, the pads parallel to two of its faces, then
  a straight descent (IK every 2.5 cm) until the pads straddle it;
- where no top-down configuration exists: tilted, along the block's face normal nearest the direction
  from the shoulder, 23° to 46° below the horizontal, then straight in along the gripper's axis.
It also prints how far (joint space, rad) the nearest graph node lies from the grasp configuration and
from the one 10 cm before it: the agent could only get there by nodes it does not have.
"""
import argparse
import collections
import json
from pathlib import Path

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import Plan
from pps_drake.config import load_run_config
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.scene_ik import palm_inverse_kinematics
from pps_drake.sweep import parse_seeds

TOP_DOWN_HEIGHTS = (0.075, 0.1, 0.125, 0.15, 0.175, 0.25)  # palm above the table top, m: the pads straddle at the first
TILTS = (0.6, 0.4, 0.8)  # rad below the horizontal
TILTED_BACK_OFFS = (0.0, 0.025, 0.05, 0.075, 0.1)  # m back along the approach from the block's centre
SHOULDER = "left_upper_shoulder"
TILTED_CLEARANCE = 0.005  # m: the tilted fingertips pass nearer the table than the top-down ones


def _chain(truth: GroundTruth, points: list, q_seed: np.ndarray, first_attempts: int = 30,
           **constraints) -> list | None:
    """IK along the points (each seeded by the one before, so the arm moves continuously), or None."""
    chain, q = [], q_seed
    for k, point in enumerate(points):
        q = palm_inverse_kinematics(truth, point, q, attempts=first_attempts if k == 0 else 3, **constraints)
        if q is None:
            return None
        chain.append(q)
    return chain


def approach_chain(truth: GroundTruth, block, q_seed: np.ndarray) -> tuple[str, list] | None:
    """(kind, configurations from far to the grasp) for a block (its RigidTransform), or None."""
    x, y, _ = block.translation()
    top = truth.config.scene.table_top_z
    rotation = block.rotation().matrix()
    normals = [rotation[:, 0], rotation[:, 1], -rotation[:, 0], -rotation[:, 1]]
    for axis in normals:
        chain = _chain(truth, [[x, y, top + h] for h in TOP_DOWN_HEIGHTS], q_seed, finger_axis=axis)
        if chain is not None:
            return "top-down", chain[::-1]
    toward = np.array([x, y, 0.0]) - truth.frame_point(q_seed, SHOULDER) * [1, 1, 0]
    normal = max(normals, key=lambda n: float(n @ toward))
    fingers = np.cross([0.0, 0.0, 1.0], normal)
    centre = np.array([x, y, top + truth.config.scene.block_size[2] * 0.6])
    for tilt in TILTS:
        approach = np.cos(tilt) * normal + np.sin(tilt) * np.array([0.0, 0.0, -1.0])
        chain = _chain(truth, [centre - back * approach for back in TILTED_BACK_OFFS], q_seed,
                       first_attempts=80, approach=approach, finger_axis=fingers, min_distance=TILTED_CLEARANCE)
        if chain is not None:
            return f"tilted {np.degrees(tilt):.0f}°", chain[::-1]
    return None


def before(truth: GroundTruth, chain: list, distance: float = 0.1) -> np.ndarray:
    """The configuration of the chain whose palm lies nearest `distance` (m) before the grasp's."""
    palms = np.array([truth.palm_point(q) for q in chain])
    return chain[int(np.argmin(np.abs(np.linalg.norm(palms - palms[-1], axis=1) - distance)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--placements", default=None, help="e.g. 0-39 or 3,5 (default: all of the run's)")
    args = parser.parse_args()
    config = load_run_config(args.run / "config.yaml")
    graph = PPSGraph.load(args.run / "graph.npz")
    results = json.loads((args.run / "results.json").read_text())
    boundary = results["exp2"]["learned_boundary"]
    placements = parse_seeds(args.placements) if args.placements else range(config.reach.trials)
    world = TrialWorld(config, graph, [config.reach.target_block], reflex=True)
    neighbour = int(graph.neighbors(graph.home)[0])
    color = config.reach.target_block
    counts = collections.Counter()
    print("| placement | block x, y (m) | approach | agent | truth | nearest node to grasp, to 10 cm before (rad) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for i in placements:
        poses = world.place_blocks(np.random.default_rng(list(evaluation_placement_key(config.seed, i))))
        xy = poses[color].translation()[:2]
        found = approach_chain(world.truth, poses[color], graph.q[graph.home])
        if found is None:
            counts["no approach", "-"] += 1
            print(f"| {i} | {xy[0]:.3f}, {xy[1]:.3f} | none found | | | |")
            continue
        kind, chain = found
        plan = Plan(path=[graph.home, neighbour], n_f=neighbour, extra=chain, q_f_star=chain[-1],
                    info={"policy": f"grasp oracle: {kind}"}, target_color=color)
        record = world.trial(poses, lambda objects, plan=plan: plan).to_dict()
        outcome = score(record, boundary, config.grasp.reflex_drop_percent, color, graph)
        near = [float(np.linalg.norm(graph.q - q, axis=1).min()) for q in (chain[-1], before(world.truth, chain))]
        counts[kind.split()[0], outcome["truth"]] += 1
        print(f"| {i} | {xy[0]:.3f}, {xy[1]:.3f} | {kind} | {outcome['agent']} | {outcome['truth']} | "
              f"{near[0]:.2f}, {near[1]:.2f} |")
    print()
    for (kind, truth), n in sorted(counts.items()):
        print(f"{kind}: {truth} {n}")


if __name__ == "__main__":
    main()
