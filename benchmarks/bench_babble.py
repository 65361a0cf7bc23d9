"""Experiment 1's cost: babbling N nodes against the bare cost of its frames and collision checks.

    python benchmarks/bench_babble.py [--nodes 3000] [--seed 0]

Prints the wall time and peak memory of `babble`, the bare cost measured in the same process (the same
number of rendered colour + depth frames, at the graph's own nodes, and of configuration and segment
collision checks), their ratio (target: within 1.5x), and the time to intersect one target mask and
depth range with every node's palm mask (target: under 20 ms for 3000 nodes).
"""
import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from pps_drake.config import BabbleSettings, RunConfig
from pps_drake.experiments.babble import babble
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.world import build_world


def bare_cost(graph, config) -> dict:
    """Seconds for the frames and collision checks that babbling needed, done alone."""
    world = build_world(config.world)
    context = world.create_context()
    world.port("color_image").Eval(context)
    start = time.perf_counter()
    for q in graph.q:
        world.place(context, q)
        world.port("color_image").Eval(context)
        world.port("depth_image").Eval(context)
    frames = time.perf_counter() - start
    rejections = graph.meta["rejections"]
    n_config = graph.n_nodes + rejections["configuration_collides"] + rejections["motion_collides"]
    n_segment = graph.n_nodes + rejections["motion_collides"]
    truth = GroundTruth(config.world)
    nodes = np.resize(np.arange(graph.n_nodes), n_config)
    start = time.perf_counter()
    for i in nodes:
        truth.config_collision_free(graph.q[i])
    configs = time.perf_counter() - start
    chain = np.resize(np.arange(graph.n_chain_edges), n_segment)
    start = time.perf_counter()
    for i in chain:
        truth.segment_collision_free(graph.q[i], graph.q[i + 1])
    segments = time.perf_counter() - start
    return {"frames_s": frames, "config_checks_s": configs, "segment_checks_s": segments,
            "n_frames": graph.n_nodes, "n_config_checks": int(n_config), "n_segment_checks": int(n_segment)}


def intersect_ms(graph, repeats: int = 200) -> float:
    rng = np.random.default_rng(0)
    targets = rng.integers(0, graph.n_nodes, repeats)
    start = time.perf_counter()
    for i in targets:
        graph.intersecting_nodes(graph.hand_mask(i), graph.hand_depth_range[i], kind="palm")
    return 1e3 * (time.perf_counter() - start) / repeats


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = RunConfig(seed=args.seed, babble=BabbleSettings(nodes=args.nodes))
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        graph = babble(config, Path(tmp) / "graph.npz")
        wall = time.perf_counter() - start
        size_mb = (Path(tmp) / "graph.npz").stat().st_size / 2**20
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    bare = bare_cost(graph, config)
    bare_total = bare["frames_s"] + bare["config_checks_s"] + bare["segment_checks_s"]
    print(json.dumps({
        "nodes": graph.n_nodes,
        "babble_wall_s": round(wall, 1),
        "bare_cost_s": round(bare_total, 1),
        "ratio_to_bare": round(wall / bare_total, 2),
        "bare": {k: round(v, 2) if isinstance(v, float) else v for k, v in bare.items()},
        "peak_memory_mb_after_babble": round(peak_mb),
        "graph_file_mb": round(size_mb, 1),
        "intersect_one_target_with_all_palm_masks_ms": round(intersect_ms(graph), 2),
        "summary": {k: v for k, v in graph.summary().items() if k in ("total_edges", "heuristic_edges_added")},
    }, indent=2))


if __name__ == "__main__":
    main()
