"""Exp 13 attempts replayed waypoint by waypoint, with Drake's palm against the block after each move.

    python tools/waypoint_evidence.py RUN_DIR PLACEMENT/ATTEMPT [PLACEMENT/ATTEMPT ...]

Each attempt named (attempts count from 0, the first) is run again from where the attempt before left the
block (rested as the experiment rests it, `exp13.REST_S`) or from its placement, following its recorded
plan (`replay_plan`). After every move it prints the aperture the agent senses, then by Drake: the palm
point against the block's centre (across the block's long axis, level, which a standing block leaves
undefined; along it; its whole distance from that axis; and up), the block's height
above the table and its long axis's tilt from the vertical, the gripper's axis from pointing down, the
finger line against the block's long axis, and the robot bodies touching the block. Drake only scores.
"""
import argparse
from pathlib import Path

import numpy as np
from exp13_folder import block_axes, degrees, load_exp13_run

from pps_drake.agent.policies import replay_plan
from pps_drake.experiments.exp13 import REST_S
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.experiments.trial_world import TrialWorld, block_poses_of


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("attempts", nargs="+", help="PLACEMENT/ATTEMPT, e.g. 37/1")
    args = parser.parse_args()
    try:
        wanted = [tuple(int(x) for x in name.split("/")) for name in args.attempts]
    except ValueError:
        parser.error(f"attempts are named PLACEMENT/ATTEMPT (e.g. 37/1), not {' '.join(args.attempts)}")
    config, graph, exp13 = load_exp13_run(args.run)
    placements = {p["placement_index"]: p for p in exp13["placements"]}
    color, top = config.reach.target_block, config.world.scene.table_top_z
    world = TrialWorld(config, graph, [color], reflex=True)
    plant, monitor = world.world.plant, world.world.contact_monitor
    palm_frame = plant.GetFrameByName(world.truth.palm_frame.name())  # the dynamic world's own frames
    gripper_frame = plant.GetFrameByName(world.truth.gripper_base_frame.name())
    lines: list[str] = []
    go = world._go

    def watched_go(q, aperture=100.0, may_be_kinematic=True, closed_drop=None, **move):
        percept = go(q, aperture, may_be_kinematic, closed_drop, **move)
        plant_context = plant.GetMyContextFromRoot(world.context)
        block = world.world.block_poses(world.context)[color]
        palm = palm_frame.CalcPoseInWorld(plant_context).translation() - block.translation()
        gripper = gripper_frame.CalcPoseInWorld(plant_context).rotation().matrix()
        length, across = block_axes(block)
        touching = monitor.touching(monitor.GetMyContextFromRoot(world.context)).get(color, set())
        off_axis = np.linalg.norm(palm - (palm @ length) * length)
        lines.append(f"aperture {percept.q[7]:5.1f} % | palm across {palm @ across:+.3f} along {palm @ length:+.3f} "
                     f"off axis {off_axis:.3f} "
                     f"up {palm[2]:+.3f} m | block {block.translation()[2] - top:.3f} m up, tilt {degrees(abs(length[2])):3.0f} | "
                     f"gripper from down {degrees(-gripper[2, 2]):3.0f}, fingers to length {degrees(abs(gripper[:, 1] @ length)):3.0f} | "
                     f"touching {', '.join(sorted(touching)) or 'nothing'}")
        return percept

    world._go = watched_go  # the same moves, watched
    for i, k in wanted:
        if i not in placements or not 0 <= k < len(placements[i]["attempts"]):
            parser.error(f"no attempt {i}/{k} in {args.run}")
        attempts = placements[i]["attempts"]
        if k == 0:
            poses = world.place_blocks_by_key(evaluation_placement_key(config.seed, i))
        else:
            poses = world.rest(block_poses_of(attempts[k - 1]["block_poses_after"]), REST_S)
        plan = replay_plan(attempts[k])
        lines.clear()
        world.trial(poses, lambda objects, plan=plan: plan)
        print(f"{i}/{k}: the agent {attempts[k]['grasp']['agent']}, Drake {attempts[k]['grasp']['truth']}; the "
              f"pre-grasp point at waypoint {attempts[k]['info'].get('pre_grasp', {}).get('waypoint')}, "
              f"{len(plan.path) - 1 + len(plan.extra)} waypoints out, then the way home")
        for n, line in enumerate(lines, 1):
            print(f"{n:3d} {line}")


if __name__ == "__main__":
    main()
