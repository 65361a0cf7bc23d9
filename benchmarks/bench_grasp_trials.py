"""Wall time of grasp-stage trials: Exp 8's replays of a finished run's reach trajectories, reflex on.

    python benchmarks/bench_grasp_trials.py RUN_DIR [--trials 12] [--sets exp3,exp7]

Replays the first TRIALS placements of each reach set (Exp 8's trials, with the run's own config and
graph) in this process, after one trial that builds the world, and prints the wall time per trial and
how many outcomes (the agent's five-way verdict) match those in the run's grasp checkpoint. Run it with
the old code and the new, one after the other, for a speed ratio of the same trials.
"""
import argparse
import json
import time
from pathlib import Path

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import replay_plan
from pps_drake.config import load_run_config_text
from pps_drake.experiments.checkpoint import read_trial_records
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.runner import FixedPlan, TrialJob, TrialRunner
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.logs import quiet_drake


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--sets", default="exp3,exp7", help="reach sets whose trajectories are replayed")
    args = parser.parse_args()
    quiet_drake()
    config = load_run_config_text((args.run / "config.yaml").read_text())
    graph = PPSGraph.load(args.run / "graph.npz")
    reach = json.loads((args.run / "reach" / "reach.json").read_text())
    saved = read_trial_records(args.run / "grasp" / "grasp.checkpoint.jsonl")
    color = config.reach.target_block
    runner = TrialRunner(config, graph)

    def job(name: str, i: int) -> TrialJob:
        return TrialJob(f"exp8_{name}/{i}", evaluation_placement_key(config.seed, i), (color,), True,
                        FixedPlan(replay_plan(reach[name]["trials"][i])), 100.0)
    runner(job("exp3", 0))  # builds the world
    jobs = [job(name, i) for name in args.sets.split(",") for i in range(args.trials)]
    start, same = time.perf_counter(), 0
    for j in jobs:
        outcome = score(runner(j), reach["exp2"]["learned_boundary"], config.grasp.reflex_drop_percent, color,
                        graph)["agent"]
        same += outcome == saved[j.key]["grasp"]["agent"]
    wall = time.perf_counter() - start
    print(json.dumps({"trials": len(jobs), "wall_s": round(wall, 1), "s_per_trial": round(wall / len(jobs), 3),
                      "outcomes_as_in_the_run": same}, indent=2))


if __name__ == "__main__":
    main()
