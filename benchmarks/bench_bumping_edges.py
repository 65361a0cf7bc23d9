"""Wall time of `approach.bumping_edges` (Exp 13's swept-edge avoidance) against the code of an older commit,
in one process, on the same graph and targets.

    python benchmarks/bench_bumping_edges.py RUN_DIR [--base 586544b] [--targets 10]

RUN_DIR is a finished `reproduce` folder (its graph.npz). The targets are block-sized masks (16 x 8 px)
at the palm centres of randomly chosen nodes, each with that node's palm depth range, under Exp 4's
property `mask_and_depth`. The older commit's `pps_drake/agent/approach.py` is read by `git show` and
loaded as a module of its own beside today's. Prints the median time per target of each, their ratio,
and on the first three targets how many edges each gives differently from s_ij rasterised edge by edge
(`PPSGraph.swept_edge`, section 4.1.1's definition).
"""
import argparse
import importlib.util
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pps_drake.agent import approach, reach
from pps_drake.agent.graph import PPSGraph

PROPERTY = {"mask": "hand", "cell": "mask_and_depth"}


def module_at(revision: str):
    root = Path(__file__).resolve().parents[1]
    text = subprocess.run(["git", "-C", str(root), "show", f"{revision}:pps_drake/agent/approach.py"],
                          check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "approach_at_base.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("approach_at_base", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def block_targets(graph: PPSGraph, count: int, rng: np.random.Generator) -> list:
    seen = np.flatnonzero(np.isfinite(graph.palm_depth_range).all(axis=1))
    targets = []
    for node in rng.choice(seen, count, replace=False):
        u, v = np.round(graph.palm_center[node, :2]).astype(int)
        mask = np.zeros(graph.image_shape, bool)
        mask[max(v - 8, 0):v + 8, max(u - 4, 0):u + 4] = True
        targets.append((mask, graph.palm_depth_range[node]))
    return targets


def timed(function, graph, targets) -> tuple[float, list]:
    times, found = [], []
    for mask, depth in targets:
        start = time.perf_counter()
        found.append(function(graph, mask, depth, PROPERTY))
        times.append(time.perf_counter() - start)
    return statistics.median(times), found


def rasterised(graph: PPSGraph, mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    cells = []
    for i, j in graph.edges:
        swept, swept_range = graph.swept_edge(i, j)
        cells.append(reach.cell(bool((swept & mask).any()), bool(approach.ranges_meet(swept_range, depth))))
    return np.array(cells) == PROPERTY["cell"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--base", default="586544b", help="the older commit to measure against")
    parser.add_argument("--targets", type=int, default=10)
    args = parser.parse_args()
    if not (args.run / "graph.npz").is_file():
        sys.exit(f"error: {args.run / 'graph.npz'} is not a file (RUN_DIR must be a finished reproduce folder)")
    graph = PPSGraph.load(args.run / "graph.npz")
    targets = block_targets(graph, args.targets, np.random.default_rng(0))
    graph.hand_hulls()  # cached on the graph, as in a run; both versions use it
    base = module_at(args.base)
    base_s, base_found = timed(base.bumping_edges, graph, targets)
    now_s, now_found = timed(approach.bumping_edges, graph, targets)
    exact = [rasterised(graph, mask, depth) for mask, depth in targets[:3]]
    print(json.dumps({
        "edges": len(graph.edges), "targets": len(targets), "base": args.base,
        "base_median_s": round(base_s, 4), "now_median_s": round(now_s, 4), "speed_up": round(base_s / now_s, 2),
        "edges_cut_per_target_now": [int(f.sum()) for f in now_found],
        "differ_from_swept_edge_on_3_targets": {"base": int(sum((b != e).sum() for b, e in zip(base_found, exact))),
                                                "now": int(sum((n != e).sum() for n, e in zip(now_found, exact)))},
    }, indent=2))


if __name__ == "__main__":
    main()
