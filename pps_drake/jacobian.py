"""The local Jacobian of the palm's image position with respect to the joint angles (paper section 4.3).

Plain NumPy on the agent's own data: the graph's nodes, their neighbourhoods and stored palm centres.
"""
import numpy as np

from pps_drake.graph import PPSGraph


def scaled_centers(centers: np.ndarray, depth_scale: float) -> np.ndarray:
    """(u, v, d) with d converted from metres to pixel-equivalent units."""
    return np.asarray(centers, float) * np.array([1.0, 1.0, depth_scale])


def fit_local_jacobian(delta_q: np.ndarray, delta_c: np.ndarray) -> np.ndarray:
    """J-hat (7x3), the least-squares solution of  Delta-Q J-hat = Delta-C  (eq. 12)."""
    solution, *_ = np.linalg.lstsq(np.asarray(delta_q, float), np.asarray(delta_c, float), rcond=None)
    return solution


def local_jacobian(graph: PPSGraph, i: int, depth_scale: float) -> np.ndarray | None:
    """J-hat(n_i) from the edges to its neighbours whose palm was seen (eq. 12); None if under-determined."""
    centers = scaled_centers(graph.palm_center, depth_scale)
    if not np.isfinite(centers[i]).all():
        return None
    neighbours = [j for j in graph.neighbors(i) if np.isfinite(centers[j]).all()]
    if len(neighbours) < 3:  # fewer than 3 edges cannot fix even one output row in 7 unknowns sensibly
        return None
    return fit_local_jacobian(graph.q[neighbours] - graph.q[i], centers[neighbours] - centers[i])


def jacobian_step(q: np.ndarray, center: np.ndarray, target: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """q* = q + (c^t - c^p) J-hat^+ (eq. 13): the configuration whose palm centre should reach the target."""
    return np.asarray(q, float) + (np.asarray(target, float) - np.asarray(center, float)) @ np.linalg.pinv(jacobian)
