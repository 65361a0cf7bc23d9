"""The local Jacobian of the palm's image position with respect to the joint angles (paper section 4.3).

Plain NumPy on the agent's own data: the graph's nodes, their neighbourhoods and stored palm centres
(eq. 12), or the palm centres it sees after small moves off the graph (central differences).
"""
import numpy as np

from pps_drake.agent.graph import PPSGraph


def scaled_centers(centers: np.ndarray, depth_scale: float) -> np.ndarray:
    """(u, v, d) with d converted from metres to pixel-equivalent units."""
    return np.asarray(centers, float) * np.array([1.0, 1.0, depth_scale])


def fit_local_jacobian(delta_q: np.ndarray, delta_c: np.ndarray) -> np.ndarray:
    """J-hat (7x3), the least-squares solution of  Delta-Q J-hat = Delta-C  (eq. 12)."""
    solution, *_ = np.linalg.lstsq(np.asarray(delta_q, float), np.asarray(delta_c, float), rcond=None)
    return solution


MIN_NEIGHBOURS = 3  # fewer edges cannot fix even one output row in 7 unknowns sensibly


def neighbour_fit(graph: PPSGraph, i: int, centers: np.ndarray,
                  min_neighbours: int = MIN_NEIGHBOURS) -> tuple[np.ndarray | None, int]:
    """Eq. 12 at n_i with the given centres (N, 3): J-hat from the edges to the neighbours whose centre is
    known, and how many there were; None where n_i's own centre is unknown or too few neighbours are."""
    if not np.isfinite(centers[i]).all():
        return None, 0
    neighbours = graph.neighbors(i)
    neighbours = neighbours[np.isfinite(centers[neighbours]).all(axis=1)]
    if len(neighbours) < min_neighbours:
        return None, len(neighbours)
    return fit_local_jacobian(graph.q[neighbours] - graph.q[i], centers[neighbours] - centers[i]), len(neighbours)


def local_jacobian(graph: PPSGraph, i: int, depth_scale: float) -> np.ndarray | None:
    """J-hat(n_i) from the edges to its neighbours whose palm was seen (eq. 12); None if under-determined."""
    return neighbour_fit(graph, i, scaled_centers(graph.palm_center, depth_scale))[0]


def jacobian_step(q: np.ndarray, center: np.ndarray, target: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """q* = q + (c^t - c^p) J-hat^+ (eq. 13): the configuration whose palm centre should reach the target."""
    return np.asarray(q, float) + (np.asarray(target, float) - np.asarray(center, float)) @ np.linalg.pinv(jacobian)


def central_difference_jacobian(q: np.ndarray, observe, delta: float, one_sided: bool = False) -> np.ndarray:
    """J-hat (7x3) from the observed centres at q + delta e_k and q - delta e_k (`observe(q)` gives the
    palm centre seen there); NaN rows where either is unseen. Errors of second order in delta, instead of
    the neighbourhood's first-order curvature over ~1 rad.

    `one_sided`: where only one of a joint's two moves sees the palm, its row is the one-sided difference
    against the palm seen at q itself (first order in delta; one more frame, taken only if needed), instead
    of NaN. Near the edge of the palm's visibility one side of most joints loses it."""
    q = np.asarray(q, float)
    plus, minus = [], []
    for k in range(7):
        step = np.zeros(7)
        step[k] = delta
        plus.append(observe(q + step))
        minus.append(observe(q - step))
    plus, minus = np.array(plus, float), np.array(minus, float)
    rows = (plus - minus) / (2 * delta)
    missing = ~np.isfinite(rows).all(axis=1)
    if one_sided and missing.any():
        center = np.asarray(observe(q), float)
        forward, backward = (plus - center) / delta, (center - minus) / delta
        rows[missing] = np.where(np.isfinite(forward[missing]).all(axis=1, keepdims=True),
                                 forward[missing], backward[missing])
    return rows
