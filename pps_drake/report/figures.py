"""Figures like the paper's, drawn with matplotlib's `Figure` API (no pyplot, no global backend: a
notebook's own backend is left alone). Those that show ground truth say so."""
import io

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.grasp import OUTCOMES
from pps_drake.experiments.sets import GRASP_SETS, REACH_SETS
from pps_drake.fileio import write_atomic
from pps_drake.report.paper import GRASP_OUTCOMES, GRASP_SET_TITLES
from pps_drake.sim.models import TABLE_HALF


def save(fig: Figure, path) -> None:
    """Write the figure as PNG, atomically (it appears whole or not at all)."""
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    write_atomic(path, buffer.getvalue())


def figure_3a(graph: PPSGraph, path) -> None:
    """Like Fig. 3(a): every node's palm centre (u, v) over the empty-scene home percept, coloured and
    sized by depth (nearer: larger and redder). From the agent's own percepts."""
    seen = np.isfinite(graph.palm_center).all(axis=1)
    u, v, d = graph.palm_center[seen].T
    near = (d.max() - d) / max(d.max() - d.min(), 1e-9)
    fig = Figure(figsize=(6.4, 5.2), dpi=120)
    ax = fig.subplots()
    ax.imshow(graph.home_rgb)
    points = ax.scatter(u, v, c=d, s=2 + 14 * near, cmap="jet_r", alpha=0.8, linewidths=0)
    fig.colorbar(points, ax=ax, label="palm depth d (m)")
    ax.set_title(f"palm centres c^p of {seen.sum()} of {graph.n_nodes} nodes (agent's percepts)")
    ax.set_xlim(-0.5, graph.image_shape[1] - 0.5)
    ax.set_ylim(graph.image_shape[0] - 0.5, -0.5)
    save(fig, path)


def figure_3b(graph: PPSGraph, truth, path) -> None:
    """Like Fig. 3(b): the nodes' true palm points in world coordinates, the table plane and the babbling
    chain. GROUND TRUTH from Drake's kinematics: not available to the agent."""
    points = np.array([truth.palm_point(q) for q in graph.q])
    scene = truth.config.scene
    fig = Figure(figsize=(7, 6), dpi=120)
    ax = fig.add_subplot(projection="3d")
    half = TABLE_HALF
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
    save(fig, path)


def figure_5(fig5: dict, path) -> None:
    """Like Fig. 5: P(bump | f < k) for the centre-distance features f_u, f_v, f_d, f_c over thresholds k."""
    fig = Figure(figsize=(6, 4), dpi=120)
    ax = fig.subplots()
    for feature, cells in fig5["table"].items():
        p = [b / n if n else np.nan for b, n in cells]
        ax.plot(fig5["thresholds"], p, marker="o", label=feature + (" (chosen)" if feature == fig5["chosen_feature"] else ""))
    ax.set_xlabel("threshold k (pixels; d in pixel-equivalent units)")
    ax.set_ylabel("P(bump | f < k)")
    ax.set_title("Exp. 6: which distance to the target predicts a bump (Exp. 2 data)")
    ax.legend()
    save(fig, path)


def figure_7(results: dict, paper: dict, path) -> None:
    """Like Fig. 7: reach reliability by criteria l, m, r for Exps. 3, 5, 6, 7, with the paper's l."""
    names = REACH_SETS
    fig = Figure(figsize=(7, 4), dpi=120)
    ax = fig.subplots()
    x = np.arange(len(names))
    for k, criterion in enumerate("lmr"):
        ax.bar(x + (k - 1) * 0.22, [results[n]["reliability"][criterion] for n in names], 0.2, label=f"ours ({criterion})")
    ax.scatter(x - 0.22, [paper[n] for n in names], color="k", marker="_", s=400, zorder=3, label="paper (l)")
    ax.set_xticks(x, ["3: random node", "5: random candidate", "6: closest candidate", "7: + Jacobian"])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("reliability")
    ax.set_title("Reach reliability: l bump seen at n_f, m seen anywhere, r real (ground truth)")
    ax.legend(fontsize=8)
    save(fig, path)


OUTCOME_COLORS = {"grasp": "tab:green", "weak_grasp": "tab:olive", "palmar_bump": "tab:purple", "bump": "tab:orange",
                  "miss": "tab:grey"}


def figure_9(exp9: dict, path) -> None:
    """Like Fig. 9: for each aperture, the share of Exp 7's trajectories with an observed bump, a real one
    (ground truth) and a Palmar reflex activation."""
    apertures = list(exp9["apertures"])
    rows = [exp9["apertures"][a] for a in apertures]
    x = np.arange(len(apertures))
    fig = Figure(figsize=(6.4, 4), dpi=120)
    ax = fig.subplots()
    for k, (key, label, color) in enumerate([("reach_rate", "bump observed (agent)", "tab:orange"),
                                             ("ground_truth_reach_rate", "bump real (ground truth)", "gold"),
                                             ("activation_rate", "Palmar reflex activated (agent)", "tab:purple")]):
        ax.bar(x + (k - 1) * 0.27, [r[key] for r in rows], 0.25, label=label, color=color)
    ax.set_xticks(x, [f"{float(a):g} %" for a in apertures])
    ax.set_xlabel("gripper aperture a during the approach")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction of trajectories")
    ax.set_title(f"Exp. 9: aperture against reach and reflex (chosen: {exp9['chosen_aperture']:g} %)")
    ax.legend(fontsize=8)
    save(fig, path)


def figure_11(results: dict, path) -> None:
    """Like Fig. 11: the outcome fractions of every grasp trial set, stacked, with the paper's grasp rates."""
    fig = Figure(figsize=(8, 4.2), dpi=120)
    ax = fig.subplots()
    x = np.arange(len(GRASP_SETS))
    bottom = np.zeros(len(GRASP_SETS))
    for outcome in OUTCOMES:
        values = np.array([results[name]["outcomes"][outcome] for name in GRASP_SETS])
        ax.bar(x, values, 0.6, bottom=bottom, label=outcome.replace("_", " "), color=OUTCOME_COLORS[outcome])
        bottom += values
    ax.scatter(x, [GRASP_OUTCOMES[name][0] for name in GRASP_SETS], color="k", marker="_", s=500, zorder=3,
               label="paper: grasp")
    ax.scatter(x, [results[name]["ground_truth_grasp_rate"] for name in GRASP_SETS], color="w", edgecolor="k",
               marker="o", s=30, zorder=4, label="ground-truth grasp")
    ax.set_xticks(x, ["8 (3)", "8 (5)", "8 (6)", "8 (7)", "11", "12"])
    ax.set_xlabel("experiment (reach policy)")
    ax.set_ylabel("fraction of trials")
    ax.set_ylim(0, 1.0)
    ax.set_title("Grasp outcomes as the agent classified them")
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    save(fig, path)


def figure_12(results: dict, config, path) -> None:
    """Like Fig. 12: the block placements on the table (world x, y from the experimenter's record),
    coloured by the agent's outcome, one panel per trial set."""
    (tx, ty), half = config.world.scene.table_xy, TABLE_HALF
    fig = Figure(figsize=(10, 6.6), dpi=120)
    axes = fig.subplots(2, 3, sharex=True, sharey=True)
    for ax, name in zip(axes.ravel(), GRASP_SETS):
        for outcome, color in OUTCOME_COLORS.items():
            xy = np.array([r["placement"][r["target"]][:2] for r in results[name]["records"]
                           if r["grasp"]["agent"] == outcome]).reshape(-1, 2)
            ax.scatter(xy[:, 1], xy[:, 0], s=28, color=color, label=outcome.replace("_", " "), edgecolor="k",
                       linewidths=0.3)
        ax.add_patch(Rectangle((ty - half, tx - half), 2 * half, 2 * half, fill=False, color="k", linewidth=0.8))
        ax.set_xlim(ty + half + 0.02, ty - half - 0.02)  # the robot's left on the right, seen from behind it
        ax.set_ylim(tx - half - 0.02, tx + half + 0.02)
        ax.set_title(GRASP_SET_TITLES[name], fontsize=8)
        ax.set_aspect("equal")
    axes[0, 0].legend(fontsize=6, loc="lower left")
    for ax in axes[1]:
        ax.set_xlabel("y (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("x (m, away from the robot)")
    fig.suptitle("Block placements on the table top by outcome (positions: experimenter's record; robot below)")
    save(fig, path)
