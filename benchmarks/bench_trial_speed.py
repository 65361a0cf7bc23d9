"""A trial's wall time with every move simulated (the old way) against free moves made kinematically.

    python benchmarks/bench_trial_speed.py --graph runs/quick/graph.npz [--trials 12] [--reflex]

The same seeded placements and plans (Exp 3-like random final nodes, and Exp 7-like moves to a node near
the block, so that some trials bump it) run in two worlds that differ only in `control.free_motion`, in
one process, alternating, so that the machine's load falls on both alike. Prints each trial's wall time
both ways, whether the ground truth (contact, moved) and the agent's IOUs agree, and the ratio of the
total wall times.
"""
import argparse
import dataclasses
import json
import time

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.logs import quiet_drake


def world_for(config: RunConfig, graph: PPSGraph, free_motion: str, reflex: bool) -> TrialWorld:
    control = dataclasses.replace(config.world.control, free_motion=free_motion)
    world_config = dataclasses.replace(config.world, control=control)
    return TrialWorld(dataclasses.replace(config, world=world_config), graph, ["red"], reflex=reflex)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reflex", action="store_true")
    args = parser.parse_args()
    quiet_drake()
    config = RunConfig(seed=args.seed)
    graph = PPSGraph.load(args.graph)
    worlds = {mode: world_for(config, graph, mode, args.reflex) for mode in ("dynamic", "kinematic")}
    rows, totals = [], {"dynamic": 0.0, "kinematic": 0.0}
    for i in range(args.trials):
        rng = np.random.default_rng([args.seed, 97, i])
        poses = worlds["dynamic"].place_blocks(rng)
        if i % 2:  # a node whose stored hand percept lies near the block's place in the image: often a bump
            target = worlds["dynamic"].truth.project(poses["red"].translation()[None])[0][:2]
            seen = np.isfinite(graph.hand_center).all(axis=1)
            n_f = int(np.flatnonzero(seen)[np.argmin(np.linalg.norm(graph.hand_center[seen, :2] - target, axis=1))])
        else:
            n_f = int(rng.integers(graph.n_nodes))
        records = {}
        for mode, world in worlds.items():
            start = time.perf_counter()
            records[mode] = world.trial(poses, lambda objects, n_f=n_f: (n_f, None, {}))
            totals[mode] += (wall := time.perf_counter() - start)
            records[mode].wall = wall
        old, new = records["dynamic"], records["kinematic"]
        truth = {m: (r.ground_truth["red"]["robot_contact"], r.ground_truth["red"]["moved"]) for m, r in records.items()}
        rows.append({"trial": i, "n_f": n_f, "dynamic_s": round(old.wall, 2), "kinematic_s": round(new.wall, 2),
                     "truth_agrees": truth["dynamic"] == truth["kinematic"], "contact_moved": truth["dynamic"],
                     "iou_difference": round(float(np.max(np.abs(np.subtract(old.ious, new.ious)), initial=0.0)), 4)})
        print(json.dumps(rows[-1]), flush=True)
    print(json.dumps({"trials": len(rows), "wall_s": {k: round(v, 1) for k, v in totals.items()},
                      "speed_up": round(totals["dynamic"] / totals["kinematic"], 2),
                      "kinematic_moves": worlds["kinematic"].kinematic_moves,
                      "truth_agrees": sum(r["truth_agrees"] for r in rows)}, indent=2))


if __name__ == "__main__":
    main()
