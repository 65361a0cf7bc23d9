"""Does Exp 4's property tell the first attempts whose move into the pre-grasp point knocks the block?

    python tools/entry_move_evidence.py RUN_DIR

For each placement's first Exp 13 attempt in RUN_DIR (a `reproduce` folder, by any code that recorded the
start and the pre-grasp configuration), the home image is rendered again and the target perceived as the
agent perceives it; the move from the recorded start into the recorded pre-grasp point is judged as the
planner judges it (`approach.move_bumps`: the hand stored at a graph node, or seen at a grown node, and
the hand seen at the pre-grasp point, in the agent's own world of small moves). Beside it, what happened:
the agent's outcome and Drake's, whether the agent saw a change by the pre-grasp point, and the robot
bodies that Drake saw touch the block. Drake only scores here.
"""
import argparse
import json
from pathlib import Path

import numpy as np
from exp13_folder import load_exp13_run

from pps_drake.agent.approach import move_bumps
from pps_drake.experiments.runner import TrialRunner
from pps_drake.experiments.sets import evaluation_placement_key


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    args = parser.parse_args()
    config, graph, exp13 = load_exp13_run(args.run)
    prop, color = exp13["learned"]["exp4_property"], config.reach.target_block
    runner = TrialRunner(config, graph)
    world, hands = runner.world((color,), True), runner.jacobians()
    rows = []
    for placement in exp13["placements"]:
        i, first = placement["placement_index"], placement["attempts"][0]
        info = first["info"]
        if "pre_grasp" not in info:
            continue  # it stayed home
        poses = world.place_blocks_by_key(evaluation_placement_key(config.seed, i))
        objects = world.start_at_home(poses)[1]
        target = objects[0].body if objects[0].body is not None else objects[0]
        if info["start"] == "graph node":
            start = (graph.hand_mask(info["start_node"]), graph.hand_depth_range[info["start_node"]])
        else:  # a grown node: its own configuration is the plan's first waypoint off the graph
            seen = hands.hand(np.asarray(first["extra"][0], float))
            start = (seen.hand_mask, seen.hand_depth_range)
        end = hands.hand(np.asarray(info["pre_grasp"]["q"], float))
        flagged = move_bumps(start, (end.hand_mask, end.hand_depth_range), target.mask, target.depth_range, prop)
        seen_by_pre = first["change_seen_at"] is not None and first["change_seen_at"] <= info["pre_grasp"]["waypoint"]
        rows.append((i, first["grasp"]["agent"], first["grasp"]["truth"], seen_by_pre, flagged,
                     first["ground_truth"][color]["touched_by"]))
        print(f"{i:3d} {first['grasp']['agent']:>12} (Drake {first['grasp']['truth']:>12}) "
              f"{'change seen by the pre-grasp point' if seen_by_pre else '':>34}  flagged {flagged}  "
              f"touched by {', '.join(rows[-1][5]) or 'nothing'}", flush=True)
    failed = [r for r in rows if r[1] != "grasp"]
    print(json.dumps({"first_attempts": len(rows), "flagged": sum(r[4] for r in rows),
                      "failed": len(failed), "failed_and_flagged": sum(r[4] for r in failed),
                      "knocked_by_the_pre_grasp_point": sum(r[3] for r in failed),
                      "knocked_by_the_pre_grasp_point_and_flagged": sum(r[3] and r[4] for r in failed),
                      "grasped_and_flagged": sum(r[4] for r in rows if r[1] == "grasp")}, indent=2))


if __name__ == "__main__":
    main()
