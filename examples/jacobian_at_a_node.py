"""Compare the agent's learned local Jacobian (eq. 12) at a graph node with Drake's true image Jacobian.

    python examples/jacobian_at_a_node.py --graph runs/examples/graph.npz [--node N]
"""
import argparse

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import local_jacobian
from pps_drake.analysis.study import run_config_of
from pps_drake.experiments.trial_world import agent_depth_scale
from pps_drake.sim.ground_truth import GroundTruth


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--node", type=int, default=None, help="default: the first node with a learned Jacobian")
    args = parser.parse_args()
    graph = PPSGraph.load(args.graph)
    config = run_config_of(graph)  # the world the graph was babbled in
    scale = agent_depth_scale(config, graph)  # the agent's pixels per metre of depth
    nodes = [args.node] if args.node is not None else range(graph.n_nodes)
    node, learned = next((n, j) for n in nodes if (j := local_jacobian(graph, n, scale)) is not None)
    # Drake's truth: d(u, v, depth)/dq (3x7) in the agent's units, as the paper's 7x3 layout.
    true = GroundTruth(config.world).image_jacobian(graph.q[node]).T * np.array([1.0, 1.0, scale])
    error = np.linalg.norm(learned - true) / np.linalg.norm(true)
    np.set_printoptions(precision=1, suppress=True)
    print(f"node {node}, {len(graph.neighbors(node))} neighbours")
    print("learned J-hat (rows s0..w2; columns u, v, s*d):\n", learned)
    print("Drake's true image Jacobian:\n", true)
    print(f"relative Frobenius error {error:.2f}")


if __name__ == "__main__":
    main()
