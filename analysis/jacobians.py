"""Learned local Jacobians (eq. 12) against Drake's true image Jacobian, node by node.

Everything is in the agent's units: c = (u, v, s * depth), rows of J-hat per joint (the paper's 7x3).
- `true_jacobians`: d(u, v, s d)/dq from Drake's kinematics and the camera projection.
- `paper_jacobians`: the agent's fit from its graph neighbours and its own percepts (eq. 12).
- `oracle_jacobians`: the same neighbours' Delta-q but the true Delta-c (projected palm points): the
  neighbourhood's linearisation error alone, without perception error.
"""
import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import neighbour_fit, scaled_centers


def true_jacobians(graph: PPSGraph, truth, scale: float) -> np.ndarray:
    units = np.array([1.0, 1.0, scale])
    return np.array([truth.image_jacobian(q).T * units for q in graph.q])


def true_centers(graph: PPSGraph, truth, scale: float) -> np.ndarray:
    return np.array([truth.palm_uv_depth(q) for q in graph.q]) * np.array([1.0, 1.0, scale])


def neighbour_fits(graph: PPSGraph, centers: np.ndarray, min_neighbours: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(N, 7, 3) eq. 12 fits from each node's graph neighbours, as the agent makes them (NaN where fewer than
    min_neighbours usable neighbours), and (N,) the number of neighbours used."""
    fits = np.full((graph.n_nodes, 7, 3), np.nan)
    used = np.zeros(graph.n_nodes, int)
    for i in np.flatnonzero(np.isfinite(centers).all(axis=1)):
        fit, used[i] = neighbour_fit(graph, i, centers, min_neighbours)
        if fit is not None:
            fits[i] = fit
    return fits, used


def paper_jacobians(graph: PPSGraph, scale: float) -> tuple[np.ndarray, np.ndarray]:
    return neighbour_fits(graph, scaled_centers(graph.palm_center, scale))


def oracle_jacobians(graph: PPSGraph, true_c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same nodes and neighbours as the agent's fit (where it saw its palm), with the true centres."""
    seen = np.isfinite(graph.palm_center).all(axis=1)
    return neighbour_fits(graph, np.where(seen[:, None], true_c, np.nan))


def rel_frobenius_error(estimate: np.ndarray, true: np.ndarray) -> np.ndarray:
    """||J-hat - J||_F / ||J||_F per node (N,); NaN where there is no estimate."""
    return np.linalg.norm(estimate - true, axis=(1, 2)) / np.linalg.norm(true, axis=(1, 2))


def output_angles_deg(estimate: np.ndarray, true: np.ndarray) -> np.ndarray:
    """(N, 3): the angle between each learned and true output column (the gradient of u, v, d over q)."""
    dot = np.einsum("nij,nij->nj", estimate, true)
    norms = np.linalg.norm(estimate, axis=1) * np.linalg.norm(true, axis=1)
    return np.degrees(np.arccos(np.clip(dot / norms, -1.0, 1.0)))


def step_error(estimate: np.ndarray, true: np.ndarray, rng: np.random.Generator, size_px: float = 10.0) -> np.ndarray:
    """The error of the eq. 13 step: for a random desired Delta-c of `size_px`, the true change that the
    pseudo-inverse step makes, relative to the desired one (N,)."""
    desired = rng.normal(size=(len(true), 3))
    desired *= size_px / np.linalg.norm(desired, axis=1, keepdims=True)
    errors = np.full(len(true), np.nan)
    for i in np.flatnonzero(np.isfinite(estimate).all(axis=(1, 2))):
        dq = desired[i] @ np.linalg.pinv(estimate[i])
        errors[i] = np.linalg.norm(dq @ true[i] - desired[i]) / size_px
    return errors


def percentiles(values: np.ndarray, qs=(10, 50, 90)) -> dict:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return {f"p{q}": float(np.percentile(v, q)) for q in qs} | {"n": int(v.size)} if v.size else {"n": 0}


def jacobian_study(graph: PPSGraph, truth, scale: float, seed: int = 0, probe=None, probe_nodes: int = 150,
                   probe_delta: float = 0.05) -> tuple[dict, dict]:
    """Summary (percentiles per estimator and metric) and per-node arrays.

    With `probe` (a `pps_drake.probe.SmallMoveProber`), the small-move estimator is measured too, on
    `probe_nodes` seeded nodes where the palm was seen, beside the paper's estimator on the same nodes.
    """
    true = true_jacobians(graph, truth, scale)
    true_c = true_centers(graph, truth, scale)
    paper, used = paper_jacobians(graph, scale)
    oracle, _ = oracle_jacobians(graph, true_c)
    rng = np.random.default_rng(seed)
    summary = {"depth_scale_px_per_m": scale, "nodes": graph.n_nodes,
               "nodes_without_a_determined_fit": int(np.sum(~np.isfinite(paper).all(axis=(1, 2)))),
               "neighbours_used": percentiles(used)}
    arrays = {"true_jacobian": true, "paper_jacobian": paper, "oracle_jacobian": oracle, "neighbours_used": used}
    for name, estimate in (("paper", paper), ("oracle", oracle)):
        rel = rel_frobenius_error(estimate, true)
        angles = output_angles_deg(estimate, true)
        summary[name] = {"rel_frobenius_error": percentiles(rel),
                         "output_angle_deg": {k: percentiles(angles[:, j]) for j, k in enumerate("uvd")},
                         "step_error_10px": percentiles(step_error(estimate, true, rng))}
        arrays[f"{name}_rel_frobenius_error"] = rel
    summary["rel_frobenius_error"] = summary["paper"]["rel_frobenius_error"]  # the key names
    summary["oracle_rel_frobenius_error"] = summary["oracle"]["rel_frobenius_error"]
    summary["paper_by_graph_size"] = error_by_graph_size(graph, true, scale)
    distance = neighbour_distance(graph)
    summary["paper_by_neighbour_distance"] = error_by_neighbour_distance(arrays["paper_rel_frobenius_error"], distance)
    summary["paper_by_neighbour_count"] = {label: percentiles(arrays["paper_rel_frobenius_error"][(used >= lo) & (used < hi)])
                                           for label, lo, hi in (("3-6", 3, 7), ("7-14", 7, 15), ("15+", 15, 10**9))}
    arrays["neighbour_distance"] = distance
    if probe is not None:
        seen = np.flatnonzero(np.isfinite(graph.palm_center).all(axis=1))
        nodes = np.sort(np.random.default_rng(seed).choice(seen, min(probe_nodes, len(seen)), replace=False))
        frames = probe.frames
        estimate = np.array([probe.jacobian(graph.q[i], probe_delta) for i in nodes])
        rel = rel_frobenius_error(estimate, true[nodes])
        summary["small_moves"] = {
            "delta_rad": probe_delta, "nodes": int(len(nodes)),
            "determined_fraction": float(np.isfinite(rel).mean()),
            "frames_per_node": (probe.frames - frames) / max(len(nodes), 1),
            "rel_frobenius_error": percentiles(rel),
            "paper_on_same_nodes_rel_frobenius_error": percentiles(rel_frobenius_error(paper[nodes], true[nodes])),
            "step_error_10px": percentiles(step_error(estimate, true[nodes], np.random.default_rng(seed + 1))),
            "paper_on_same_nodes_step_error_10px": percentiles(step_error(paper[nodes], true[nodes],
                                                                          np.random.default_rng(seed + 1)))}
        arrays["small_moves_nodes"], arrays["small_moves_jacobian"] = nodes, estimate
        summary["end_to_end_step_px"] = end_to_end_steps(graph, paper, probe, scale, seed=seed, delta=probe_delta)
        summary["step_residual_px"] = {"before": summary["end_to_end_step_px"]["before"],
                                       "after_paper": summary["end_to_end_step_px"]["paper"],
                                       "after_small_moves": summary["end_to_end_step_px"]["small_moves"]}
    return summary, arrays


def prefix_graph(graph: PPSGraph, n: int) -> PPSGraph:
    """The graph an n-node babbling run with the same seed would have built: its first n nodes (the chain is
    sequential), with the mu_e rule applied anew."""
    keys = ("palm_masks", "hand_masks", "palm_depth_range", "hand_depth_range", "palm_center", "hand_center")
    return PPSGraph.from_babbling(graph.q[:n], graph.aperture[:n], {k: getattr(graph, k)[:n] for k in keys},
                                  graph.image_shape, graph.self_model, graph.meta, home_rgb=graph.home_rgb,
                                  home_depth=graph.home_depth)


def error_by_graph_size(graph: PPSGraph, true: np.ndarray, scale: float, sizes=(500, 1000, 2000)) -> dict:
    """The paper's estimator's error on graphs of fewer nodes (prefixes of the same babbling run)."""
    out = {}
    for n in [s for s in sizes if s < graph.n_nodes] + [graph.n_nodes]:
        fits, _ = paper_jacobians(prefix_graph(graph, n), scale)
        out[str(n)] = percentiles(rel_frobenius_error(fits, true[:n]))
    return out


def neighbour_distance(graph: PPSGraph) -> np.ndarray:
    """Each node's median distance (rad) to its graph neighbours."""
    adjacency = graph.adjacency()
    return np.array([np.median(adjacency.data[adjacency.indptr[i]:adjacency.indptr[i + 1]])
                     if adjacency.indptr[i + 1] > adjacency.indptr[i] else np.nan for i in range(graph.n_nodes)])


def error_by_neighbour_distance(rel: np.ndarray, distance: np.ndarray, edges=(0.0, 0.6, 0.8, 1.0, 2.0)) -> dict:
    return {f"{lo:.1f}-{hi:.1f} rad": percentiles(rel[(distance >= lo) & (distance < hi)])
            for lo, hi in zip(edges[:-1], edges[1:])}


def end_to_end_steps(graph: PPSGraph, paper: np.ndarray, probe, scale: float, targets: int = 60, seed: int = 0,
                     delta: float = 0.05) -> dict:
    """One eq. 13 step towards a seeded target, measured by rendering the adjusted configuration.

    A target is another node's observed palm centre; the step starts at the node nearest to it in the
    image (the agent's own choice, as in Exp. 6), and the rendered palm's distance to the target (pixels;
    d in pixel-equivalent units) is compared before and after, with the paper's and the small-move J-hat.
    """
    from pps_drake.agent.jacobian import jacobian_step
    centers = scaled_centers(graph.palm_center, scale)
    seen = np.flatnonzero(np.isfinite(centers).all(axis=1) & np.isfinite(paper).all(axis=(1, 2)))
    rng = np.random.default_rng(seed)
    rows = {"before": [], "paper": [], "small_moves": []}
    for j in rng.choice(seen, min(targets, len(seen)), replace=False):
        others = seen[seen != j]
        i = others[np.argmin(np.linalg.norm(centers[others] - centers[j], axis=1))]
        rows["before"].append(np.linalg.norm(centers[i] - centers[j]))
        for name, J in (("paper", paper[i]), ("small_moves", probe.jacobian(graph.q[i], delta))):
            if not np.isfinite(J).all():
                rows[name].append(np.nan)
                continue
            reached = probe.observe(jacobian_step(graph.q[i], centers[i], centers[j], J))
            rows[name].append(np.linalg.norm(reached - centers[j]))
    return {k: percentiles(np.array(v)) for k, v in rows.items()} | {
        "step_helped_fraction": {k: float(np.nanmean(np.array(rows[k]) < np.array(rows["before"])))
                                 for k in ("paper", "small_moves")}}
