"""Wall time of the Exp 13 stage, its ablation included, at this checkout against an older commit, in one run.

    python benchmarks/bench_exp13_stage.py [--base 7e5fd97] [--placements 2] [--ablation 1] [--workers 2]

A small graph (the hand-picked profile, 120 nodes, seed 7, as the tests babble it) is babbled once; then
the stage (`Exp13Experiment(...).run()`) runs on it twice, one after the other, each in its own process:
with the code at BASE (`git archive` into a temporary folder, first on the path) and with this checkout.
It prints both wall times, their ratio, and whether the two results are the same once wall times are
left out. The defaults are the test suite's size, where a method's wave holds one attempt.
"""
import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import base_code

REPO = base_code.REPO


def config(placements: int, ablation: int):
    from pps_drake.config import Exp13Settings, ReachSettings
    from pps_drake.pipeline import load_profile
    c = load_profile("handpicked", seed=7)
    return dataclasses.replace(c, babble=dataclasses.replace(c.babble, nodes=120, checkpoint_every=50),
                               reach=ReachSettings(trials=placements),
                               exp13=Exp13Settings(attempts=2, wave=2, ablation_placements=ablation))


def without_wall_times(value):
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items() if "wall" not in k}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def stage(graph_path: Path, out: Path, placements: int, ablation: int, workers: int) -> None:
    """The child: Exp 13 on the graph, with the reach results it reads made as the tests make them."""
    import numpy as np

    import pps_drake
    from pps_drake.agent.graph import PPSGraph
    from pps_drake.experiments.exp13 import Exp13Experiment
    from pps_drake.experiments.trial_world import TrialWorld
    c, graph = config(placements, ablation), PPSGraph.load(graph_path)
    world = TrialWorld(c, graph, ["red"])
    trials = [{"placement": {"red": world.place_blocks(np.random.default_rng([c.seed, 1, i]))["red"]
                             .translation().tolist()}} for i in range(placements)]
    reach = {"exp2": {"learned_boundary": 0.6}, "exp4": {"chosen": {"mask": "palm", "cell": "mask_and_depth"}},
             "exp7": {"trials": trials}}
    start = time.perf_counter()
    results = Exp13Experiment(c, graph, reach, out.parent / f"{out.stem}-exp13", workers=workers).run()
    wall = time.perf_counter() - start
    out.write_text(json.dumps({"code": pps_drake.__file__, "wall_s": wall, "results": without_wall_times(results)},
                              sort_keys=True, default=lambda v: np.asarray(v).tolist()))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="7e5fd97", help="the older commit to measure against")
    parser.add_argument("--placements", type=int, default=2)
    parser.add_argument("--ablation", type=int, default=1, help="placements run again with each ingredient off")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--child", nargs=2, metavar=("GRAPH", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        stage(Path(args.child[0]), Path(args.child[1]), args.placements, args.ablation, args.workers)
        return 0
    from pps_drake.experiments.babble import babble
    work = Path(tempfile.mkdtemp(prefix="bench-exp13-stage-"))
    babble(config(args.placements, args.ablation), work / "graph.npz")
    base = base_code.extract(args.base, work / "base")
    runs = {}
    for name, path in (("base", str(base)), ("now", str(REPO))):
        out = work / f"{name}.json"
        child = [sys.executable, __file__, "--child", str(work / "graph.npz"), str(out), "--placements",
                 str(args.placements), "--ablation", str(args.ablation), "--workers", str(args.workers)]
        subprocess.run(child, check=True, env={**os.environ, "PYTHONPATH": path},
                       stderr=subprocess.DEVNULL)
        runs[name] = json.loads(out.read_text())
        if not runs[name]["code"].startswith(path):
            print(f"the {name} run imported {runs[name]['code']}, not the code under {path}", file=sys.stderr)
            return 1
    print(json.dumps({"base": args.base, "placements": args.placements, "ablation_placements": args.ablation,
                      "workers": args.workers, "base_wall_s": round(runs["base"]["wall_s"], 1),
                      "now_wall_s": round(runs["now"]["wall_s"], 1),
                      "speed_up": round(runs["base"]["wall_s"] / runs["now"]["wall_s"], 2),
                      "same_results": runs["base"]["results"] == runs["now"]["results"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
