"""Experiments 2-7: learning a reliable reach (paper section 4, eqs. 10-13, Figs. 4-7).

The learning is plain Python on the agent's own data: IOUs of its object masks (eq. 10), the intersection
tables (Exp. 4), the candidate final nodes (eq. 11), the distance features (Fig. 5) and the local
Jacobian step (eqs. 12-13). The trials run in the dynamic world: the agent follows a graph path node by
node, checks its percept at each, and returns home. Ground truth (contacts, block poses) is recorded
beside each trial for scoring only (criterion r of Fig. 7).
"""
import numpy as np
from scipy.cluster.vq import kmeans2

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.perception import ranges_meet

MASK_KINDS = ("palm", "hand", "edge")
CELLS = ("mask_and_depth", "mask_only", "depth_only", "neither")
FEATURES = ("f_u", "f_v", "f_d", "f_c")


# ---- Experiment 2: the typical and the unusual outcome --------------------------------------------------
SEPARATION = 3.0  # "well-separated": the empty gap between the clusters, in spreads


def cluster_ious(values) -> dict:
    """Two clusters of IOU values by 1-D k-means: the typical outcome (no change) and the unusual (bump).

    The boundary is the midpoint of the two centroids; `separated` says whether the clusters stand apart
    as the paper's did (the empty gap between them wider than SEPARATION times either's spread).
    """
    x = np.asarray(values, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return {"boundary": None, "centroids": [float(x.mean())] * 2 if len(x) else [], "sizes": [0, len(x)],
                "separated": False}
    centroids, labels = kmeans2(x[:, None], np.array([[x.min()], [x.max()]]), minit="matrix", iter=50)
    low, high = sorted(centroids[:, 0])
    boundary = (low + high) / 2
    bump = x < boundary
    gap = x[~bump].min() - x[bump].max()
    spread = max(x[bump].std(), x[~bump].std())
    return {"boundary": float(boundary), "centroids": [float(low), float(high)],
            "sizes": [int(bump.sum()), int((~bump).sum())], "separated": bool(gap > SEPARATION * spread)}


UNUSUAL_SHARE = 0.25  # an outcome this common is not "unusual": with few IOUs, noise around 1 can split off


def unusual_is_a_change(clusters: dict, apparent_change: float) -> bool:
    """Is the unusual cluster (the lower IOUs) an apparent change on average: its centroid below the agent's
    innate apparent-change level? Noise around 1 (a block spun a little) splits off above it.

    This, and not `separated`, is what makes the clusters two outcomes: here the bumps' IOUs run on
    continuously to the still blocks' (a block pushed a little), so that an empty gap may never open.
    """
    return clusters["sizes"][0] > 0 and clusters["centroids"][0] < apparent_change


def exploration_done(clusters: dict, min_bumps: int, apparent_change: float) -> bool:
    """Exp 2 ends when the smaller cluster holds at least `min_bumps` values (the paper's step 8), that
    cluster is the unusual one (at most UNUSUAL_SHARE of all; paper: 21 of 306), and it is an apparent
    change (`unusual_is_a_change`)."""
    bumps, typical = clusters["sizes"]
    return (unusual_is_a_change(clusters, apparent_change) and bumps >= min_bumps
            and bumps <= UNUSUAL_SHARE * (bumps + typical))


def learned_boundary(clusters: dict, apparent_change: float) -> float:
    """The IOU under which an outcome is a bump: the clusters' boundary where the unusual cluster is a change,
    else the innate apparent-change level."""
    return clusters["boundary"] if unusual_is_a_change(clusters, apparent_change) else apparent_change


# ---- Experiment 4: which intersection property predicts a bump ------------------------------------------
def cell(mask_meets: bool, depth_meets: bool) -> str:
    return CELLS[(0 if mask_meets else 2) + (0 if depth_meets else 1)]


def final_percepts(graph: PPSGraph, path: list[int]) -> dict:
    """The stored masks and depth ranges at the end of a path: palm p_f, hand h_f, swept final edge s_pf."""
    f = path[-1]
    edge = graph.swept_edge(path[-2], f) if len(path) >= 2 else (graph.hand_mask(f), graph.hand_depth_range[f])
    return {"palm": (graph.palm_mask(f), graph.palm_depth_range[f]),
            "hand": (graph.hand_mask(f), graph.hand_depth_range[f]), "edge": edge}


def intersection_cells(graph: PPSGraph, path: list[int], target_mask, target_range) -> dict:
    return {kind: cell(bool(np.any(mask & target_mask)), bool(ranges_meet(depth, target_range)))
            for kind, (mask, depth) in final_percepts(graph, path).items()}


def intersection_tables(observations: list[dict]) -> dict:
    """{kind: {cell: [bumps, trials]}} over observations {"cells": {kind: cell}, "bump": bool}."""
    tables = {k: {c: [0, 0] for c in CELLS} for k in MASK_KINDS}
    for o in observations:
        for kind, c in o["cells"].items():
            tables[kind][c][0] += int(o["bump"])
            tables[kind][c][1] += 1
    return tables


def choose_property(tables: dict) -> dict:
    """The mask and intersection cell with the highest P(bump), smoothed (b + 1) / (n + 2) so that a cell
    seen once does not win; ties go to more bumps. A cell never seen is no evidence and is not chosen
    (unless no cell was seen at all)."""
    scored = [((b + 1) / (n + 2), b, kind, c) for kind in MASK_KINDS for c, (b, n) in tables[kind].items()
              if n > 0] or [(0.5, 0, "palm", "mask_and_depth")]
    p, bumps, kind, c = max(scored)
    return {"mask": kind, "cell": c, "p_bump_smoothed": p, "bumps": bumps, "trials": tables[kind][c][1]}


def bump_prone_cells(tables: dict, chosen: dict) -> list[str]:
    """The chosen cell and every intersection cell, of any mask, where Exp 4 saw a bump at least as likely as
    not (smoothed P(bump), as `choose_property` scores it, at least 1/2). The paper's choice is the likeliest
    cell alone; a close second, or a tie that `choose_property` settles by the cells' names, bumps too."""
    return sorted({chosen["cell"]} | {c for kind in MASK_KINDS for c, (b, n) in tables[kind].items()
                                      if n > 0 and (b + 1) / (n + 2) >= 0.5})


def candidate_final_nodes(graph: PPSGraph, target_mask, target_range, prop: dict) -> np.ndarray:
    """The nodes n_f whose stored percept has the chosen intersection property with the target (eq. 11)."""
    if prop["mask"] == "edge":
        _, predecessors = graph.shortest_paths_from(graph.home)
        hits = []
        for f in range(graph.n_nodes):
            if predecessors[f] < 0:  # home itself, or unreachable
                continue
            mask, depth = graph.swept_edge(int(predecessors[f]), f)
            if cell(bool(np.any(mask & target_mask)), bool(ranges_meet(depth, target_range))) == prop["cell"]:
                hits.append(f)
        return np.array(hits, int)
    meets = graph.intersecting_nodes(target_mask, target_range, kind=prop["mask"])
    cells = np.array([cell(m, d) for m, d in zip(meets["mask"], meets["depth"])])
    return np.flatnonzero(cells == prop["cell"])


# ---- Experiment 6: which distance measure ---------------------------------------------------------------
def feature_distances(centers: np.ndarray, target: np.ndarray) -> dict:
    """|du|, |dv|, |dd| and the Euclidean distance between palm centres (N, 3) and a target centre."""
    delta = np.atleast_2d(centers) - np.asarray(target)
    return {"f_u": np.abs(delta[:, 0]), "f_v": np.abs(delta[:, 1]), "f_d": np.abs(delta[:, 2]),
            "f_c": np.linalg.norm(delta, axis=1)}


def distance_table(observations: list[dict], thresholds) -> dict:
    """Fig. 5: P(bump | f < k) for each feature and threshold, as [bumps, trials]."""
    table = {f: [] for f in FEATURES}
    for f in FEATURES:
        for k in thresholds:
            hit = [o for o in observations if o["distances"][f] is not None and o["distances"][f] < k]
            table[f].append([sum(o["bump"] for o in hit), len(hit)])
    return table


def choose_feature(table: dict) -> str:
    """The feature whose smoothed P(bump | f < k), averaged over the thresholds where it was seen, is
    highest (a threshold no trial fell under is no evidence for or against a feature)."""
    def score(f):
        seen = [(b + 1) / (n + 2) for b, n in table[f] if n > 0]
        return np.mean(seen) if seen else 0.0
    return max(FEATURES, key=score)


def depth_scale(graph: PPSGraph, fx: float, configured: float) -> float:
    """Pixels per metre of depth: as configured, or the focal length over the graph's median palm depth
    (a depth change then weighs like a sideways move of the same size at that distance)."""
    if configured > 0:
        return configured
    return float(fx / np.nanmedian(graph.palm_center[:, 2]))


# ---- scoring ---------------------------------------------------------------------------------------------
def reliability(trials: list[dict]) -> dict:
    """Fig. 7's criteria as fractions: l bump observed at the final node, m observed anywhere, r real."""
    n = max(len(trials), 1)
    return {c: sum(t["outcome"][c] for t in trials) / n for c in ("l", "m", "r")}
