"""Why our mu_e rule adds fewer edges than the paper's 108,718: where the babbled nodes lie.

    python tools/exp1_edge_evidence.py runs/graph.npz

Prints each joint's spread over its range, the edges the rule would add with the joints that barely
move the palm left out of the distance, and with the nodes' joint-space spread shrunk about their mean
(mu_e held), and how much of the image the palm centres cover.
"""
import sys

import cv2
import numpy as np

from pps_drake.agent.graph import PPSGraph, chain_edges, edge_lengths, heuristic_edges

NAMES = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]


def main(path):
    graph = PPSGraph.load(path)
    q, mu = graph.q, graph.mean_chain_edge_length
    print("nodes", graph.n_nodes, "mu_e", round(mu, 3), "heuristic edges", len(graph.edges) - graph.n_chain_edges)
    print("5-95 % span over joint range:", dict(zip(NAMES, graph.joint_spread())))
    for drop in ([6], [4, 6], [2, 4, 6]):
        keep = [k for k in range(7) if k not in drop]
        sub = q[:, keep]
        chain = chain_edges(len(sub))
        m = edge_lengths(sub, chain).mean()
        print(f"distance without {[NAMES[k] for k in drop]}: mu_e {m:.3f}, edges added {len(heuristic_edges(sub, m, chain))}")
    for scale in (0.8, 0.7, 0.65, 0.6):
        shrunk = q.mean(axis=0) + scale * (q - q.mean(axis=0))
        print(f"spread x {scale}: edges added {len(heuristic_edges(shrunk, mu, chain_edges(len(q))))}")
    seen = np.isfinite(graph.palm_center).all(axis=1)
    hull = cv2.convexHull(graph.palm_center[seen, :2].astype(np.float32))
    print("palm centres' convex hull / image area:", round(cv2.contourArea(hull) / np.prod(graph.image_shape), 2))


if __name__ == "__main__":
    main(sys.argv[1])
