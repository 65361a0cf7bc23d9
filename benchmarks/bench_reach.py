"""Cost of a reach trial: the agent's trial against a bare Drake simulation of the same commanded motion.

    python benchmarks/bench_reach.py --graph runs/graph.npz [--trials 5] [--seed 0]

For each trial (Exp. 3 style: a random final node, one block), the agent's run is timed, and its commanded
configuration is logged. The bare run is the same world (plant, camera, beam, reflex, contact monitor)
replaying that command through a TrajectorySource, with no agent in it. Target: the agent adds under
30 %.
"""
import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.trajectories import PiecewisePolynomial

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.sim.world import build_world


def bare_seconds(config, poses, times, commands) -> float:
    """Wall seconds of the same world replaying the logged commands, with no agent in it."""
    world = build_world(config, replay=PiecewisePolynomial.FirstOrderHold(times, commands))
    context = world.create_context(commands[:7, 0], commands[7, 0], poses)
    simulator = Simulator(world.diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(times[-1])
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = RunConfig(seed=args.seed)
    graph = PPSGraph.load(args.graph)
    runner = TrialWorld(config, graph, ["red"], log_commands=True)
    rows = []
    for i in range(args.trials):
        rng = np.random.default_rng([args.seed, 99, i])
        poses = runner.place_blocks(rng)
        n_f = int(rng.integers(graph.n_nodes))
        start = time.perf_counter()
        record = runner.trial(poses, lambda objects, n_f=n_f: (n_f, None, {})).to_dict()
        agent_wall = time.perf_counter() - start
        times, commands = runner.world.command_log(runner.context)
        keep = np.concatenate([[True], np.diff(times) > 0])
        bare = bare_seconds(runner.config, poses, times[keep], commands[:, keep])
        rows.append({"sim_seconds": round(record["sim_time"], 1), "agent_wall_s": round(agent_wall, 2),
                     "bare_wall_s": round(bare, 2), "agent_adds": round(agent_wall / bare - 1, 3)})
        print(json.dumps(rows[-1]), flush=True)
    adds = [r["agent_adds"] for r in rows]
    print(json.dumps({"trials": len(rows), "median_agent_adds_fraction": float(np.median(adds)),
                      "mean_wall_s_per_trial": float(np.mean([r["agent_wall_s"] for r in rows]))}, indent=2))


if __name__ == "__main__":
    main()
