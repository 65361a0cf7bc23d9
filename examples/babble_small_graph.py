"""Build the world and babble a small PPS graph (Experiment 1), then print it beside the paper's counts.

    python examples/babble_small_graph.py --nodes 200 --out runs/examples/graph.npz
"""
import argparse
import dataclasses

from pps_drake.config import RunConfig
from pps_drake.experiments.babble import babble
from pps_drake.logs import quiet_drake


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/examples/graph.npz")
    args = parser.parse_args()
    quiet_drake()
    config = RunConfig(seed=args.seed)  # the paper's set-up; only the graph is smaller
    config = dataclasses.replace(config, babble=dataclasses.replace(config.babble, nodes=args.nodes))
    graph = babble(config, args.out)  # the agent babbles in the kinematic world; Drake's checks reject unsafe steps
    summary = graph.summary()
    print(f"{summary['nodes']} nodes, {summary['total_edges']} edges "
          f"({summary['heuristic_edges_added']} added by the mu_e rule); rejections {summary['rejections']}")
    print(f"palm seen at {summary['nodes_with_palm_seen']} nodes; home node {graph.home}; saved to {args.out}")


if __name__ == "__main__":
    main()
