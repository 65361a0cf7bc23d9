"""Where a paper-profile trial's time goes: physics, rendering, Python systems, the agent.

    python benchmarks/bench_trial_profile.py --graph runs/quick/graph.npz [--trials 4] [--reflex]

Runs reach trials like Exp 3's (seeded random final nodes, one seeded block, the paper profile's world)
under cProfile, and splits the wall time into:

- physics: Drake's C++ inside `Simulator.AdvanceTo` (SAP contact dynamics, geometry, the controllers),
  and the free-motion checks' distance queries;
- rendering: the agent's image reads at its percept nodes (RgbdSensor, RenderEngineVtk);
- python systems: the world's LeafSystems written in Python (the Palmar beam and reflex, the contact
  monitor, the kinematic placement), called from the simulator at every step or event;
- the agent: its LeafSystem's updates and its perception of every percept;
- other: the rest (the trial's bookkeeping, the ground truth's records, placing blocks).
"""
import argparse
import cProfile
import dataclasses
import json
import pstats
import time

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.logs import quiet_drake

SYSTEM_FILES = ("sim/palmar.py", "sim/contacts.py", "sim/world.py")
AGENT_FILES = ("agent/perception.py", "agent/system.py", "agent/grasp.py")


def buckets(stats: pstats.Stats, wall: float) -> dict:
    """Seconds per bucket from cProfile's table: C++ builtins' own time, Python functions' own time."""
    out = {"physics": 0.0, "rendering": 0.0, "python_systems": 0.0, "agent": 0.0}
    for (file, _, name), (_, _, own, cumulative, callers) in stats.stats.items():
        if name == "_percept" and file.endswith("agent/system.py"):
            out["rendering"] += cumulative  # the image reads: the rendering they trigger
            out["agent"] -= cumulative - own
        elif "AdvanceTo" in name or "ComputeSignedDistancePairwise" in name:
            out["physics"] += own
        elif file.endswith(SYSTEM_FILES):
            out["python_systems"] += own
        elif file.endswith(AGENT_FILES):
            out["agent"] += own
        elif file == "~" and any(caller[0].endswith(SYSTEM_FILES) for caller in callers):
            out["python_systems"] += own  # Drake calls made by the Python systems (geometry queries)
        elif file == "~" and any(caller[0].endswith(AGENT_FILES) and caller[2] != "_percept" for caller in callers):
            out["agent"] += own  # OpenCV and numpy under the agent's perception
    out["agent"] = max(out["agent"], 0.0)
    out["other"] = max(wall - sum(out.values()), 0.0)
    return {k: round(v, 2) for k, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reflex", action="store_true", help="the grasp stage's world (reflex on)")
    parser.add_argument("--free-motion", choices=("kinematic", "dynamic"), default="kinematic",
                        help="control.free_motion: free moves made kinematically (the default) or simulated")
    args = parser.parse_args()
    quiet_drake()
    config = RunConfig(seed=args.seed)
    control = dataclasses.replace(config.world.control, free_motion=args.free_motion)
    config = dataclasses.replace(config, world=dataclasses.replace(config.world, control=control))
    graph = PPSGraph.load(args.graph)
    world = TrialWorld(config, graph, ["red"], reflex=args.reflex)
    plans = []
    for i in range(args.trials):
        rng = np.random.default_rng([args.seed, 98, i])
        plans.append((world.place_blocks(rng), int(rng.integers(graph.n_nodes))))
    profiler = cProfile.Profile()
    sim_time = 0.0
    start = time.perf_counter()
    profiler.enable()
    for poses, n_f in plans:
        record = world.trial(poses, lambda objects, n_f=n_f: (n_f, None, {}))
        sim_time += record.sim_time
    profiler.disable()
    wall = time.perf_counter() - start
    shares = buckets(pstats.Stats(profiler), wall)
    print(json.dumps({"trials": args.trials, "reflex": args.reflex, "free_motion": args.free_motion,
                      "kinematic_moves": world.kinematic_moves, "wall_s": round(wall, 2),
                      "simulated_s": round(sim_time, 1), "real_time_factor": round(sim_time / wall, 2),
                      "seconds": shares, "share": {k: round(v / wall, 3) for k, v in shares.items()}}, indent=2))


if __name__ == "__main__":
    main()
