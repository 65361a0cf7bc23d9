"""Exp 13 with the wrist's roll chosen by Drake instead of by the agent's finger-line percept: what a
perfect roll percept would add. A diagnostic, not the agent.

    python tools/roll_oracle.py RUN_DIR OUT_DIR [--placements 16] [--roll oracle|agent|none]

Runs Exp 13 (no ablation) on the first placements of a `reproduce` folder, in one process, with every
ingredient on. `--roll oracle` replaces the agent's `level_roll` by the w2 (of 721 over the joint's range,
the nearest to the start's own among the best) at which Drake's finger line is most nearly level; `agent`
is the agent's own method; `none` keeps the start node's w2, held through the servo as the others are.
Prints the grasps, Drake's, and each placement's outcomes.
"""
import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from pps_drake.agent import approach
from pps_drake.agent.graph import PPSGraph
from pps_drake.config import load_run_config
from pps_drake.experiments.exp13 import Exp13Experiment
from pps_drake.sim.ground_truth import GroundTruth


def drake_level_roll(truth: GroundTruth, steps: int = 721):
    """A `level_roll` that asks Drake: the w2 that makes the finger line (the gripper frame's y axis) level."""
    lower, upper = truth.joint_limits()
    grid = np.linspace(lower[approach.ROLL], upper[approach.ROLL], steps)

    def level_roll(q, object_axis, lines, candidates, tolerance):
        tilt = []
        for w in grid:
            truth._set(np.r_[q[:approach.ROLL], w, q[approach.ROLL + 1:]])
            tilt.append(abs(truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()[2, 1]))
        tilt = np.array(tilt)
        best = grid[tilt < tilt.min() + 0.02]
        choice = float(best[np.argmin(np.abs(best - q[approach.ROLL]))])
        return choice, float(np.min(tilt))
    return level_roll


def keep_roll(q, object_axis, lines, candidates, tolerance):
    return float(q[approach.ROLL]), float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--placements", type=int, default=16)
    parser.add_argument("--roll", choices=("oracle", "agent", "none"), default="oracle")
    args = parser.parse_args()
    config = load_run_config(args.run / "config.yaml")
    config = dataclasses.replace(config, exp13=dataclasses.replace(config.exp13, ablation_placements=0))
    graph = PPSGraph.load(args.run / "graph.npz")
    reach = json.loads((args.run / "reach" / "reach.json").read_text())
    if args.roll == "oracle":
        approach.level_roll = drake_level_roll(GroundTruth(config.world))
    elif args.roll == "none":
        approach.level_roll = keep_roll
    experiment = Exp13Experiment(config, graph, reach, args.out, workers=1)  # in this process: the patch holds
    experiment.trials = min(args.placements, experiment.trials)
    e = experiment.run()["exp13"]
    n = e["trials"]
    print(f"roll by {args.roll}, {n} placements: grasps {round(e['outcomes']['grasp'] * n)} "
          f"(Drake: {round(e['ground_truth_grasp_rate'] * n)}), first attempts grasped "
          f"{sum(p['attempts'][0]['grasp']['agent'] == 'grasp' for p in e['placements'])}, "
          f"attempts per placement {e['attempts_per_trial']:.2f}")
    print(" ".join(f"{p['placement_index']}:{'/'.join(a['grasp']['agent'] for a in p['attempts'])}"
                   for p in e["placements"]))


if __name__ == "__main__":
    main()
