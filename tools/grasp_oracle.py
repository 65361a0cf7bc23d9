"""What a grasp that knows the truth achieves on a run's placements: a bound for Exp 13, not the agent.

    python tools/grasp_oracle.py RUN_DIR [--placements 0-39] [--lying [--lying-height 0.025] [--lying-tilt DEG --tilt-about length|across]]
    python tools/grasp_oracle.py RUN_DIR --reach-only [--placements 0-39]

For each single-block placement of a `reproduce` folder (the rng keys of Exps 3-12), Drake's inverse
kinematics plans an approach from the block's true pose, and the trial runs in the dynamic world with the
reflex on, scored as Exps 8-12 are (the agent's outcome and the ground truth's):
- top-down: the open gripper pointing down over the block, the pads parallel to two of its faces, then
  a straight descent (IK every 2.5 cm) until the pads straddle it;
- where no top-down configuration exists: tilted, along the block's face normal nearest the direction
  from the shoulder, 23° to 46° below the horizontal, then straight in along the gripper's axis.
With `--lying`, each block is first laid on its side where it was placed (turned a quarter about its own
x axis, then left 0.5 s to settle), as a knocked block lies before most of Exp 13's retries, and approached
top-down only, the pads across its long axis, the palm descending to `--lying-height` above the table
(IK every 2.5 cm for 7.5 cm, from 20 cm; the fingers kept 3 mm off the table): the bound for a retry.
With `--lying-tilt`, the gripper's axis is tilted that many degrees from pointing down, turned about the
block's long axis or about the level line across it (`--tilt-about`), and the palm comes in along that
axis to the same point, as the agent's approaches from above come in 9° to 37° off the vertical.
It also prints how far (joint space, rad) the nearest graph node lies from the grasp configuration and
from the one 10 cm before it: the agent could only get there by nodes it does not have.
With `--reach-only`, no trial runs: for each placement, whether any collision-free configuration puts the
palm (the point between the pads) at the block's centre, in any orientation (Drake's IK, 30 restarts):
where none does, no approach can grasp the block as it stands, so the share of placements where one does
is an upper bound on any method's grasps.
"""
import argparse
import collections
import json
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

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
LYING_HEIGHT = 0.025  # palm above the table top at the grasp, m: about level with the lying block's centre
LYING_CLEARANCE = 0.003  # m: the fingertips pass within a centimetre of the table
LYING_REST_S = 0.5
REACH_CLEARANCE = 0.003  # m: with --reach-only, every robot geometry this far from the table and the body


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


def palm_reaches(truth: GroundTruth, block, q_seed: np.ndarray) -> bool:
    """Whether some collision-free configuration puts the palm at the block's centre, in any orientation."""
    return palm_inverse_kinematics(truth, block.translation(), q_seed, gripper_down=False,
                                   tolerance=0.005, min_distance=REACH_CLEARANCE) is not None


def laid_on_side(world: TrialWorld, poses: dict, color: str) -> dict:
    """The placement with the block `color` turned onto its side where it stood, and left to settle."""
    block = poses[color]
    x, y, _ = block.translation()
    half_width = world.truth.config.scene.block_size[0] / 2.0
    lying = RigidTransform(block.rotation().multiply(RotationMatrix.MakeXRotation(np.pi / 2)),
                           [x, y, world.truth.config.scene.table_top_z + half_width])
    return world.rest({**poses, color: lying}, LYING_REST_S)


def lying_heights(grasp_height: float) -> tuple:
    """The palm's heights above the table top on the way down onto a lying block, the grasp's first."""
    return (*(grasp_height + 0.025 * k for k in range(4)), 0.2)


def lying_chain(truth: GroundTruth, block, q_seed: np.ndarray, grasp_height: float = LYING_HEIGHT,
                tilt_deg: float = 0.0, about: str = "length") -> tuple[str, list] | None:
    """(kind, configurations from far to the grasp) top-down onto a lying block, the pads across its
    length, the palm `grasp_height` (m) above the table at the grasp, or None. With `tilt_deg`, the gripper's
    axis is turned that far from pointing down about the block's long axis or the level line across it
    (`about`), and the palm comes in along it."""
    x, y, _ = block.translation()
    top = truth.config.scene.table_top_z
    length = block.rotation().matrix()[:, 2]
    across = np.cross([0.0, 0.0, 1.0], length)
    across /= np.linalg.norm(across)
    if tilt_deg == 0.0:  # straight down: IK's own gripper-down constraint
        kind, turn, constraints = "top-down (lying)", np.eye(3), {}
        points = [[x, y, top + h] for h in lying_heights(grasp_height)]
    else:
        kind = f"tilted {tilt_deg:g}° about its {about} (lying)"
        turn = RotationMatrix(AngleAxis(np.radians(tilt_deg), length if about == "length" else across)).matrix()
        constraints = {"approach": turn @ np.array([0.0, 0.0, -1.0])}
        grasp = np.array([x, y, top + grasp_height])
        points = [grasp - (h - grasp_height) * constraints["approach"] for h in lying_heights(grasp_height)]
    for axis in (across, -across):
        chain = _chain(truth, points, q_seed, finger_axis=turn @ axis, min_distance=LYING_CLEARANCE, **constraints)
        if chain is not None:
            return kind, chain[::-1]
    return None


def before(truth: GroundTruth, chain: list, distance: float = 0.1) -> np.ndarray:
    """The configuration of the chain whose palm lies nearest `distance` (m) before the grasp's."""
    palms = np.array([truth.palm_point(q) for q in chain])
    return chain[int(np.argmin(np.abs(np.linalg.norm(palms - palms[-1], axis=1) - distance)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--placements", default=None, help="e.g. 0-39 or 3,5 (default: all of the run's)")
    parser.add_argument("--lying", action="store_true", help="each block laid on its side first, taken top-down")
    parser.add_argument("--lying-height", type=float, default=LYING_HEIGHT,
                        help="with --lying: the palm's height above the table at the grasp (m)")
    parser.add_argument("--lying-tilt", type=float, default=0.0, help="with --lying: the gripper's tilt from down (deg)")
    parser.add_argument("--tilt-about", choices=("length", "across"), default="length",
                        help="with --lying-tilt: turned about the block's long axis or the level line across it")
    parser.add_argument("--reach-only", action="store_true",
                        help="no trials: whether the palm reaches each block's centre at all (a bound on any method)")
    args = parser.parse_args()
    if not 0.0 < args.lying_height < 0.2:
        parser.error(f"--lying-height must be within (0, 0.2) m, not {args.lying_height}")
    if not 0.0 <= args.lying_tilt < 60.0:
        parser.error(f"--lying-tilt must be within [0, 60) degrees, not {args.lying_tilt}")
    config = load_run_config(args.run / "config.yaml")
    graph = PPSGraph.load(args.run / "graph.npz")
    results = json.loads((args.run / "results.json").read_text())
    boundary = results["exp2"]["learned_boundary"]
    placements = parse_seeds(args.placements) if args.placements else range(config.reach.trials)
    world = TrialWorld(config, graph, [config.reach.target_block], reflex=True)
    neighbour = int(graph.neighbors(graph.home)[0])
    color = config.reach.target_block
    counts = collections.Counter()
    if args.reach_only:
        return print_reach(world, placements, config, color, graph.q[graph.home])
    print("| placement | block x, y (m) | approach | agent | truth | nearest node to grasp, to 10 cm before (rad) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for i in placements:
        poses = world.place_blocks_by_key(evaluation_placement_key(config.seed, i))
        if args.lying:
            poses = laid_on_side(world, poses, color)
        xy = poses[color].translation()[:2]
        if args.lying:
            found = lying_chain(world.truth, poses[color], graph.q[graph.home], args.lying_height, args.lying_tilt,
                                args.tilt_about)
        else:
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


def print_reach(world: TrialWorld, placements, config, color: str, q_home: np.ndarray) -> None:
    """`--reach-only`: per placement, whether the palm reaches the block's centre; then how many do."""
    print("| placement | block x, y (m) | palm reaches its centre |")
    print("| --- | --- | --- |")
    reached = []
    for i in placements:
        block = world.place_blocks_by_key(evaluation_placement_key(config.seed, i))[color]
        reached.append(palm_reaches(world.truth, block, q_home))
        x, y = block.translation()[:2]
        print(f"| {i} | {x:.3f}, {y:.3f} | {'yes' if reached[-1] else 'no'} |")
    print(f"\nthe palm reaches {sum(reached)} of {len(reached)} blocks' centres")


if __name__ == "__main__":
    main()
