"""How a sweep scales on a Dask cluster: the same seeds on a local cluster of 1 worker, then of 2.

    python benchmarks/bench_sweep_scaling.py [--seeds 4] [--until reach]

Each Dask worker is one process with one thread, as on a cluster node with one seed per core. The
config is a small one (a 300-node graph, 2 placements per evaluation) so that the benchmark takes
minutes; each seed's work is the same kind as a full run's. Prints the wall time with each cluster and
the parallel efficiency T1 / (2 T2) (target: at least 0.85). Needs `pip install '.[cluster]'`.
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
    print(json.dumps({"seeds": args.seeds, "until": args.until, "wall_s": {k: round(v, 1) for k, v in walls.items()},
                      "efficiency_1_to_2": round(walls[1] / (2 * walls[2]), 3)}, indent=2))


if __name__ == "__main__":
    main()
