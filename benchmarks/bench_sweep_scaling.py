"""How a sweep scales on a Dask cluster: the same seeds on a local cluster of 1 worker, then of 2.

    python benchmarks/bench_sweep_scaling.py [--seeds 4] [--until reach]

Each Dask worker is one process with one thread, as on a cluster node with one seed per core. The
config is a small one (a 300-node graph, 2 placements per evaluation) so that the benchmark takes
minutes; each seed's work is the same kind as a full run's. Prints the wall time with each cluster, the
parallel efficiency T1 / (2 T2) (target: at least 0.85), each seed's own time, and what two workers
could do with seeds of those lengths: at best, and with no overhead in Dask's order (so that the seeds'
imbalance shows apart from Dask's overhead). Needs `pip install '.[cluster]'`.
"""
import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

from pps_drake.config import BabbleSettings, ReachSettings, RunConfig
from pps_drake.sweep import sweep


def small_config() -> RunConfig:
    return RunConfig(babble=BabbleSettings(nodes=300), reach=ReachSettings(trials=2, exp2_min_bumps=2,
                                                                          exp2_max_trajectories=6))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--until", default="reach", choices=("babble", "reach", "grasp", "analysis"))
    args = parser.parse_args()
    from dask.distributed import LocalCluster
    config = small_config()
    seeds = list(range(args.seeds))
    walls = {}
    with tempfile.TemporaryDirectory() as scratch:
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
                start = time.perf_counter()
                sweep(dataclasses.replace(config), seeds, Path(scratch) / f"w{workers}",
                      scheduler=cluster.scheduler_address, until=args.until)
                walls[workers] = time.perf_counter() - start
                if workers == 1:
                    per_seed = [seed_wall(Path(scratch) / "w1" / f"seed-{seed}") for seed in seeds]
    # The seeds' own imbalance, apart from anything Dask adds: two workers can do no better than the larger
    # of half the work and the longest seed, and a scheduler with no overhead, giving each seed in turn to
    # the first free worker (as Dask does here), needs `greedy_2`.
    best_2 = max(sum(per_seed) / 2, max(per_seed))
    free = [0.0, 0.0]
    for t in per_seed:
        free[free.index(min(free))] += t
    greedy_2 = max(free)
    print(json.dumps({"seeds": args.seeds, "until": args.until, "wall_s": {k: round(v, 1) for k, v in walls.items()},
                      "efficiency_1_to_2": round(walls[1] / (2 * walls[2]), 3),
                      "per_seed_s": [round(t, 1) for t in per_seed],
                      "best_possible_2_workers_s": round(best_2, 1),
                      "greedy_schedule_2_workers_s": round(greedy_2, 1),
                      "efficiency_of_the_seeds_themselves": round(walls[1] / (2 * greedy_2), 3),
                      "dask_against_the_greedy_schedule": round(greedy_2 / walls[2], 3)}, indent=2))


def seed_wall(folder: Path) -> float:
    """A seed's stage wall times, summed (from its stages.json)."""
    stages = json.loads((folder / "stages.json").read_text())["stages"]
    return sum(s["wall_time_s"] for s in stages.values())


if __name__ == "__main__":
    main()
