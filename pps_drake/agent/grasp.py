"""Experiments 8-12: learning a reliable grasp (paper section 5, eqs. 14-15, Figs. 8-12).

Plain Python on the agent's own data. The agent senses a Palmar reflex activation through
proprioception alone (its aperture drops to a new fixed point while it commanded no change), and
classifies the outcome of a trial from its stored hand masks and its percepts on the way home
(section 5.1.1). It then learns from the activations: the aperture to approach with (Exp. 9), the
cosine-similarity criterion for the approach (eq. 14, Exp. 10), the pre-shape configuration (eq. 15,
Exp. 11) and a wrist angle w2 copied from the nearest successful grasp (Exp. 12).
"""
from __future__ import annotations

from itertools import combinations

import cv2
import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.perception import ranges_meet

OUTCOMES = ("grasp", "weak_grasp", "palmar_bump", "bump", "miss")
VECTORS = ("g_p", "g_f", "m_pf", "m_pt", "m_ft", "o")  # eq. 14
PAIRS = tuple(combinations(VECTORS, 2))
COSINE_LEVELS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
W2 = 6  # index of the last wrist joint in q
# Fingers that the reflex closes on nothing close all the way (0 %); on a block they stop at its width. A
# hand's aperture under this (percent) holds nothing.
EMPTY_HAND_PERCENT = 5.0


# ---- Experiment 8: what happened, from the agent's senses -------------------------------------------------
def reflex_activated(measured: np.ndarray, commanded: np.ndarray, drop_percent: float) -> bool:
    """Section 5.1.1: "a rapid decrease of openness to a new fixed point", sensed by proprioception.

    `measured` and `commanded` are the apertures (%) at the agent's successive percepts, each taken with
    the arm at rest. Activated when the hand, unbidden, has settled more than `drop_percent` below the
    command by the end of the trial: the new fixed point. On the way there the aperture may wander (a
    block held at a slant pushes the fingers apart a little); a dip that reopens is no activation.
    """
    measured, commanded = np.asarray(measured, float), np.asarray(commanded, float)
    return bool(len(measured)) and bool(measured[-1] < commanded[-1] - drop_percent)


def return_intersections(graph: PPSGraph, nodes: list[int], target_masks: np.ndarray,
                         target_depth_ranges: np.ndarray, border_px: int = 0) -> np.ndarray:
    """For each node of the return to home: do its stored hand mask h_i and depth range D(h_i) meet the
    target's mask and depth range perceived there? (section 5.1.1; the full hand, since closed fingers
    may hide the part of the object in the palm). With `border_px` (Exp 13, which judges past its own
    hand), h_i grown by that many pixels: an object held behind the hand shows only beside it."""
    nodes = np.asarray(nodes, int)
    if len(nodes) == 0:
        return np.zeros(0, bool)
    masks = np.asarray(target_masks, bool).reshape(len(nodes), -1)
    hands = graph.hand_masks[nodes]
    if border_px > 0:
        kernel = np.ones((2 * border_px + 1,) * 2, np.uint8)
        grown = [cv2.dilate(graph.hand_mask(n).astype(np.uint8), kernel).astype(bool) for n in nodes]
        hands = np.packbits(np.reshape(grown, (len(nodes), -1)), axis=1)
    meets_mask = np.bitwise_and(hands, np.packbits(masks, axis=1)).any(axis=1)
    meets_depth = ranges_meet(graph.hand_depth_range[nodes], np.asarray(target_depth_ranges, float).reshape(len(nodes), 2))
    return meets_mask & meets_depth


def stored_hand_seen(graph: PPSGraph, nodes: list[int]) -> np.ndarray:
    """Whether the graph holds a hand percept for each node (the hand was in view when it was stored);
    a node without one can say nothing about the object being in the hand."""
    nodes = np.asarray(nodes, int)
    return np.isfinite(graph.hand_depth_range[nodes]).all(axis=1) if len(nodes) else np.zeros(0, bool)


def seen_at_home(held_at: np.ndarray, known: np.ndarray, hand_stored: np.ndarray,
                 target_seen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exp 13's way home ends at home. Where the hand is out of the camera's view there (the graph keeps
    no hand percept for home: `hand_stored` False at the last node), a block held in it is out of view
    with it, so a target seen there (at least `min_object_pixels`) lies where it fell: the home node then
    counts, as not holding it. Per node of the return, home last: `held_at`, the hand-meets-object check;
    `known`, the nodes that count; `target_seen`. Returns (held_at, known)."""
    held_at, known = np.asarray(held_at, bool).copy(), np.asarray(known, bool).copy()
    if len(held_at) and not bool(np.asarray(hand_stored, bool)[-1]) and bool(np.asarray(target_seen, bool)[-1]):
        held_at[-1], known[-1] = False, True
    return held_at, known


def shut_at_home(held_at: np.ndarray, known: np.ndarray, home_aperture: float) -> tuple[np.ndarray, np.ndarray]:
    """Exp 13: a hand whose aperture at home (proprioception, percent) is under `EMPTY_HAND_PERCENT` has
    shut on nothing, whatever the camera shows there (the block fell out of view, or lies where the hand's
    image is): the home node (the last) then counts, as not holding it. Returns (held_at, known)."""
    held_at, known = np.asarray(held_at, bool).copy(), np.asarray(known, bool).copy()
    if len(held_at) and home_aperture < EMPTY_HAND_PERCENT:
        held_at[-1], known[-1] = False, True
    return held_at, known


def bridged_gaps(held_at: np.ndarray, known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exp 13: a node of the way home where the block seems apart from the hand, before a node where it is
    with it again, says nothing: the hand never opened on the way, and a block it let go could not come
    back into it (the block held there stood out of the stored hand's mask). Such nodes stop counting;
    run after `shut_at_home`, so that a hand shut on nothing at home ends any bridge. Per node of the
    return, home last. Returns (held_at, known)."""
    held_at, known = np.asarray(held_at, bool).copy(), np.asarray(known, bool).copy()
    met = np.flatnonzero(held_at & known)
    if len(met):
        known[:met[-1]] &= held_at[:met[-1]]
    return held_at, known


def classify_outcome(activated: bool, changed: bool, held_at: np.ndarray, known: np.ndarray | None = None) -> str:
    """Section 5.1.1: after an activation, the return shows the object with the hand at every node
    (grasp), at some (weak grasp) or at none (Palmar bump, if the object did move); without one, the
    reach outcomes: bump (the object changed) or miss. `known` marks the nodes with a stored hand
    percept; the others are left out (default: all count)."""
    held_at = np.asarray(held_at, bool)
    if known is not None:
        held_at = held_at[np.asarray(known, bool)]
    if activated and held_at.size and held_at.all():
        return "grasp"
    if activated and held_at.any():
        return "weak_grasp"
    if changed:
        return "palmar_bump" if activated else "bump"
    return "miss"


def outcome_fractions(outcomes: list[str]) -> dict:
    n = max(len(outcomes), 1)
    return {k: sum(o == k for o in outcomes) / n for k in OUTCOMES}


# ---- Experiment 9: the aperture the data favour ------------------------------------------------------------
def choose_aperture(activation_rates: dict[float, float]) -> float:
    """The aperture with the highest rate of reflex activations (ties: the wider hand)."""
    return max(activation_rates, key=lambda a: (activation_rates[a], a))


# ---- Experiment 10: cosine similarities of the approach vectors (eq. 14) ------------------------------------
def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)[:2]
    n = np.linalg.norm(v)
    return v / n if np.isfinite(n) and n > 1e-9 else np.full(2, np.nan)


def oriented_axis(axis: np.ndarray) -> np.ndarray:
    """The target's major axis is a line; give it a fixed sense (pointing down the image, v >= 0) so that
    cosines with it are reproducible."""
    axis = unit(axis)
    return -axis if axis[1] < 0 or (axis[1] == 0 and axis[0] < 0) else axis


def approach_vectors(graph: PPSGraph, n_p: int, n_f: int, target_center: np.ndarray,
                     target_axis: np.ndarray) -> dict:
    """Eq. 14, in the image (u, v): the gripper vectors at n_p and n_f (hand centre through palm centre),
    the final motion along the edge (c_p^p to c_f^p), the modified final motion (c_p^p to c^t), the
    displacement left at n_f (c_f^p to c^t), and the target's major axis o. NaN where unseen."""
    palm, hand, target = graph.palm_center, graph.hand_center, np.asarray(target_center, float)
    return {"g_p": unit(palm[n_p] - hand[n_p]), "g_f": unit(palm[n_f] - hand[n_f]),
            "m_pf": unit(palm[n_f] - palm[n_p]), "m_pt": unit(target - palm[n_p]),
            "m_ft": unit(target - palm[n_f]), "o": oriented_axis(target_axis)}


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.dot(unit(a), unit(b)))  # nan if either is undefined


def discretize_cosine(c: float) -> float | None:
    """The nearest of {-1, -0.5, 0, 0.5, 1} (Exp. 10); None for an undefined cosine."""
    if not np.isfinite(c):
        return None
    return float(COSINE_LEVELS[int(np.argmin(np.abs(COSINE_LEVELS - c)))])


def cosine_tables(vectors: list[dict], activated: list[bool]) -> dict:
    """Exp. 10: for each pair of eq. 14's vectors, [activations, trajectories] per discretised cosine."""
    tables = {}
    for a, b in PAIRS:
        table = {str(level): [0, 0] for level in COSINE_LEVELS}
        for v, act in zip(vectors, activated):
            level = discretize_cosine(cosine(v[a], v[b]))
            if level is not None:
                table[str(level)][0] += int(act)
                table[str(level)][1] += 1
        tables[f"{a},{b}"] = table
    return tables


def _best_level(table: dict) -> float:
    """The level with the highest smoothed activation rate (a + 1) / (n + 2); ties go to more activations."""
    return float(max(table, key=lambda k: ((table[k][0] + 1) / (table[k][1] + 2), table[k][0])))


def approach_criterion(tables: dict) -> dict:
    """What the agent concludes from Exp. 10: the cosine level at which activations are likeliest, pooled
    over the pairs among the hand's and motion's vectors (paper: 1, all parallel) and over the pairs with
    the object's axis (paper: 0, perpendicular). |C| is pooled for the axis, whose sense is arbitrary."""
    motion = {str(level): [0, 0] for level in COSINE_LEVELS}
    axis = {str(level): [0, 0] for level in (0.0, 0.5, 1.0)}
    for pair, table in tables.items():
        pooled, fold = (axis, True) if pair.endswith(",o") else (motion, False)
        for level, (a, n) in table.items():
            key = str(abs(float(level))) if fold else level
            pooled[key][0] += a
            pooled[key][1] += n
    return {"motion_cosine": _best_level(motion), "axis_abs_cosine": _best_level(axis),
            "pooled_motion": motion, "pooled_axis": axis}


# ---- Experiment 11: choosing n_f and the pre-shape (eq. 15) -------------------------------------------------
def aligned_candidate(graph: PPSGraph, candidates: np.ndarray, target_axis: np.ndarray,
                      axis_abs_cosine: float = 0.0) -> int | None:
    """The candidate final node whose gripper vector g_f meets the target's axis at |cosine| nearest
    `axis_abs_cosine`: by default 0, the paper's Exp 11 (the one minimising |C(g_f, o)|). None without any
    usable candidate."""
    candidates = np.asarray(candidates, int)
    if len(candidates) == 0:
        return None
    g = graph.palm_center[candidates, :2] - graph.hand_center[candidates, :2]
    norms = np.linalg.norm(g, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.abs(g @ unit(target_axis)) / norms
    score = np.where(np.isfinite(c), np.abs(c - axis_abs_cosine), np.inf)
    if not np.isfinite(score).any():
        return None
    return int(candidates[int(np.argmin(score))])


def preshape_configuration(q_final: np.ndarray, gripper_vector: np.ndarray, offset_px: float,
                           jacobian: np.ndarray) -> np.ndarray:
    """q_p* = q_f* + J-hat^+ (offset * -g_f / ||g_f||)  (eq. 15): the final configuration moved back
    `offset_px` in the image against the gripper vector (depth unchanged), so that the final motion
    from q_p* to q_f* runs along g_f."""
    shift = np.zeros(jacobian.shape[1])
    shift[:2] = -offset_px * unit(gripper_vector)
    return np.asarray(q_final, float) + shift @ np.linalg.pinv(jacobian)


def final_motion_length(graph: PPSGraph, n_p: int, n_f: int, target_center: np.ndarray | None) -> float:
    """The image length (px) of a trial's final motion: from c_p^p to c^t when the final configuration
    was adjusted by eq. 13, else to c_f^p."""
    end = graph.palm_center[n_f, :2] if target_center is None else np.asarray(target_center, float)[:2]
    return float(np.linalg.norm(end - graph.palm_center[n_p, :2]))


def nearest_node(graph: PPSGraph, q: np.ndarray) -> int:
    """n_n, the node minimising ||q - q_n|| (section 5.3.2)."""
    return int(np.argmin(np.linalg.norm(graph.q - np.asarray(q, float), axis=1)))


# ---- Experiment 12: the wrist angle ---------------------------------------------------------------------
def succeeding_range(values: np.ndarray, succeeded: np.ndarray, start: int) -> tuple[float, float]:
    """The longest run of successes around index `start` of a sorted w2 grid: its (low, high) ends."""
    succeeded = np.asarray(succeeded, bool)
    lo = hi = start
    while lo - 1 >= 0 and succeeded[lo - 1]:
        lo -= 1
    while hi + 1 < len(succeeded) and succeeded[hi + 1]:
        hi += 1
    return float(values[lo]), float(values[hi])


def nearest_example(q_final: np.ndarray, examples: list[dict]) -> int | None:
    """The example grasp nearest by the other six joint angles of the final configuration (Exp. 12)."""
    if not examples:
        return None
    others = np.array([e["q_final"][:W2] for e in examples], float)
    return int(np.argmin(np.linalg.norm(others - np.asarray(q_final, float)[:W2], axis=1)))


def with_wrist(configurations: np.ndarray, w2: float) -> np.ndarray:
    """The configurations with the last wrist joint set to w2 at every node (Exp. 12)."""
    out = np.array(configurations, float, copy=True)
    out[..., W2] = w2
    return out
