"""Figures like the paper's, drawn with matplotlib (headless). Those that show ground truth say so."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pps_drake.graph import PPSGraph  # noqa: E402


def figure_3a(graph: PPSGraph, path) -> None:
    """Like Fig. 3(a): every node's palm centre (u, v) over the empty-scene home percept, coloured and
    sized by depth (nearer: larger and redder). From the agent's own percepts."""
    seen = np.isfinite(graph.palm_center).all(axis=1)
    u, v, d = graph.palm_center[seen].T
    near = (d.max() - d) / max(d.max() - d.min(), 1e-9)
    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=120)
    ax.imshow(graph.home_rgb)
    points = ax.scatter(u, v, c=d, s=2 + 14 * near, cmap="jet_r", alpha=0.8, linewidths=0)
    fig.colorbar(points, ax=ax, label="palm depth d (m)")
    ax.set_title(f"palm centres c^p of {seen.sum()} of {graph.n_nodes} nodes (agent's percepts)")
    ax.set_xlim(-0.5, graph.image_shape[1] - 0.5)
    ax.set_ylim(graph.image_shape[0] - 0.5, -0.5)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figure_3b(graph: PPSGraph, truth, path) -> None:
    """Like Fig. 3(b): the nodes' true palm points in world coordinates, the table plane and the babbling
    chain. GROUND TRUTH from Drake's kinematics: not available to the agent."""
    points = np.array([truth.palm_point(q) for q in graph.q])
    scene = truth.config.scene
    fig = plt.figure(figsize=(7, 6), dpi=120)
    ax = fig.add_subplot(projection="3d")
    half = 0.913 / 2
    xs = np.array([-half, half]) + scene.table_xy[0]
    ys = np.array([-half, half]) + scene.table_xy[1]
    X, Y = np.meshgrid(xs, ys)
    ax.plot_surface(X, Y, np.full_like(X, scene.table_top_z), color="grey", alpha=0.3)
    chain = points[: min(len(points), 300)]
    ax.plot(*chain.T, "r:", linewidth=0.5, label="babbling chain (first 300 edges)")
    ax.scatter(*points.T, s=2, c="b", label="nodes")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("GROUND TRUTH: true palm points of the PPS graph's nodes (Drake)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
