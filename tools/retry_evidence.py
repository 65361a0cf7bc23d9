"""Exp 13's retries by Drake's ground truth: how the block lay, what the agent saw of it, how it came at it.

    python tools/retry_evidence.py RUN_DIR

For each retry of an Exp 13 run in RUN_DIR (a `reproduce` folder), the block is put where the attempt
before left it and let rest as the experiment lets it (`exp13.REST_S`), the home image is rendered again and
the target perceived as the agent perceives it. Printed beside each other: whether Drake has the block
lying (its long axis more than 45° from the vertical), the agent's |cos| between the target's major axis o
and the line of sight (`ObjectPercept.major_axis_3d`; a standing block's runs along it), the cosine of the
recorded approach direction away from the camera, the gripper's true angle from pointing down at the last
goal, the palm at the last goal against the block (across its long axis, and above its centre), and the
agent's outcome beside Drake's. Then, by JSON, the retries' grasps binned by how far their approach pointed
away from the camera, on lying blocks. Drake only scores here.
"""
import argparse
import json
from pathlib import Path

import numpy as np
from exp13_folder import block_axes, degrees, load_exp13_run

from pps_drake.experiments.exp13 import REST_S
from pps_drake.experiments.runner import TrialRunner
from pps_drake.experiments.trial_world import agent_depth_scale, block_poses_of

AWAY_BINS = (-1.0, 0.65, 0.85, 1.01)  # the approach's cosine away from the camera


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    args = parser.parse_args()
    config, graph, exp13 = load_exp13_run(args.run)
    color, scale = config.reach.target_block, agent_depth_scale(config, graph)
    world = TrialRunner(config, graph).world((color,), True)
    truth = world.truth
    rows = []
    for placement in exp13["placements"]:
        for before, attempt in zip(placement["attempts"], placement["attempts"][1:]):
            info = attempt["info"]
            if "pre_grasp" not in info:
                continue  # it stayed home
            poses = world.rest(block_poses_of(before["block_poses_after"]), REST_S)
            objects = world.start_at_home(poses)[1]
            target = objects[0].body if objects and objects[0].body is not None else (objects or [None])[0]
            seen_axis = target.major_axis_3d(scale) if target is not None else np.full(3, np.nan)
            block = poses[color]
            length, across = block_axes(block)
            palm = truth.palm_point(np.asarray(attempt["q_f_star"], float)) - block.translation()
            gripper = truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()[:, 2]
            row = {"placement": placement["placement_index"], "attempt": attempt["attempt"],
                   "lying": degrees(abs(length[2])) > 45.0,
                   "axis_along_sight": float(abs(seen_axis[2])),
                   "away_from_camera": float(np.asarray(info["pre_grasp"]["direction"], float)[2]),
                   "from_down_deg": degrees(-gripper[2]),
                   "palm_across_m": float(palm @ across), "palm_above_m": float(palm[2]),
                   "agent": attempt["grasp"]["agent"], "truth": attempt["grasp"]["truth"]}
            rows.append(row)
            print(f"{row['placement']:3d}/{row['attempt']} {'lying' if row['lying'] else 'standing':8} "
                  f"|cos(o, sight)| {row['axis_along_sight']:.2f}  away {row['away_from_camera']:+.2f}  "
                  f"from down {row['from_down_deg']:5.1f} deg  palm across {row['palm_across_m']:+.3f} m, "
                  f"above {row['palm_above_m']:+.3f} m  {row['agent']:>12} (Drake {row['truth']})", flush=True)
    lying = [r for r in rows if r["lying"]]
    standing = [r for r in rows if not r["lying"]]
    bins = {}
    for low, high in zip(AWAY_BINS, AWAY_BINS[1:]):
        inside = [r for r in lying if low <= r["away_from_camera"] < high]
        bins[f"{low:g} to {min(high, 1.0):g}"] = {"retries": len(inside),
                                                  "grasps": sum(r["truth"] == "grasp" for r in inside)}
    print(json.dumps({"retries": len(rows), "lying": len(lying),
                      "lying_grasps": sum(r["truth"] == "grasp" for r in lying),
                      "standing_grasps": sum(r["truth"] == "grasp" for r in standing),
                      "axis_along_sight_lying_max": max((r["axis_along_sight"] for r in lying), default=None),
                      "axis_along_sight_standing_min": min((r["axis_along_sight"] for r in standing), default=None),
                      "lying_by_approach_away_from_camera": bins}, indent=2))


if __name__ == "__main__":
    main()
