"""Experiment 13, beyond the paper: a grasp made reliable from the agent's own experience.

Plain Python on the agent's own data: its graph, the target it sees at home, what Exps 2-12 taught it
(Exp 4's intersection property, Exp 10's criterion that the final motion runs along the gripper vector)
and its palm percepts after moves it makes itself. The ingredients, each of which can be switched off
(`Ingredients`) to measure what it adds:

- servo: eq. 13 taken again and again, perceiving the palm after each step, until its centre is within a
  tolerance of the goal (`servo`), instead of one linear step; a joint that a step would push past the
  limits it babbled within is held and the others take its share (`step_within_limits`), a step that
  the robot's collision avoidance refuses (the arm into its own body) is halved, never taken blind, and
  a start from which the servo leaves a goal far off gives way to the next best (`nearest_in_reach`);
- axis: the approach along the gripper's own axis (Exp 10: cos(m, g) = 1), from a pre-grasp point
  before the target's centre, in a straight final motion into it (`approach_goals`);
- across: the start chosen among the configurations whose gripper vector is perpendicular to the target's
  major axis (Exp 10's other finding, C(g, o) ~ 0; Exp 11's criterion for n_f), so that the fingers close
  across the block's middle instead of on its end;
- above: for a target lying on the table (its major axis more than 45 degrees from the line of sight, which
  is within about 30 degrees of the vertical), the start chosen first among the configurations whose gripper
  vector points within 45 degrees of straight down into the table (`from_above`): a block lying is lower
  than the fingers are long, so fingers coming down onto it straddle it, where from the side the lower
  finger meets the table or the block first;
- face: the start chosen among those whose gripper vector, made level (its part along the target's major
  axis taken away), points at a face of the target in the image, within a tolerance (`face_offsets`, with
  the top face's edges from `perception.top_face_angle`), so that the pads close on two faces of a square
  block instead of squeezing it by two corners, which pushes it out;
- avoid: a graph path home -> start that keeps off the nodes whose stored hand percept, and the edges whose
  swept-edge percept, Exp 4's property says meets the target (`bumping_nodes`, `bumping_edges`,
  `path_avoiding`); a grown node is reached over such a path to the node it was first reached from, and
  its move off the graph from there judged the same way on the hand the agent sees at the grown node
  (`move_bumps`);
- grow: the pre-grasp configurations reached safely become new nodes for later attempts (`GrownNodes`);
- retry: after a detected miss or bump the agent tries again from what it now sees, from a start it has
  not tried at this placement (exp13.py);
- roll: the wrist's roll w2 chosen so that the finger line it sees is perpendicular to the target's major
  axis (`level_roll`), the gripper plane that section 5.4.1 calls the most reliable, and held there;
- sweep: the approach runs along the gripper's axis as the roll shows it, the normal of the plane that the
  finger line sweeps as the wrist rolls (`roll_axis`), instead of the start's stored gripper vector, which
  can lie far off where the hand is foreshortened; a start whose axis so seen fails a wish that its stored
  vector met (above, across, face) gives way to the next best, and the grown nodes keep the axis seen;
- silhouette: the target as its whole silhouette in depth (`perception.silhouette`), with the faces in
  shade that the colour mask leaves out: its centre (the aim is the block's middle, not its lit face's),
  its mask and depth range (the path keeps off the whole block) and its major axis (for the roll; the lit
  top face alone is square and has none);
- carry: once the hand closes on the block, it lifts it toward the camera (off the table, which lies beyond
  the block) and carries it home over nodes whose palm is at least that much nearer the camera than the
  block's centre (`carry_route`), instead of back down the way it came, where the block hanging below the
  fingers meets the table; it stops at every `carry_stride`-th node of that route (`carry_stops`), each
  joint moving at up to its own speed if `exp13.carry_joint_speeds` gives them.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from pps_drake.agent import grasp, reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import scaled_centers
from pps_drake.agent.perception import ranges_meet, swept_area
from pps_drake.agent.policies import Plan

INGREDIENTS = ("servo", "axis", "across", "above", "face", "avoid", "grow", "retry", "roll", "sweep", "silhouette",
               "carry")
ROLL = grasp.W2  # q^7 rolls the hand about the forearm, barely moving it in the image (section 5.4.1)
# The camera looks down on the table from above it: off the table, toward the camera, along the line of
# sight (depth falling, the image point kept) is up, within about 30 degrees (scaled (u, v, d)).
TOWARD_CAMERA = np.array([0.0, 0.0, -1.0])
# s: a block slipping from the hand as it arrives home falls 0.2 m in 0.2 s, and the fingers, still
# squeezing, then shut on nothing; holding still this long lets the last look at home see which it was
HOLD_AT_HOME_S = 0.5


@dataclass(frozen=True)
class Ingredients:
    """Which of Exp 13's ingredients are on (all, by default); the ablation switches one off at a time."""
    servo: bool = True
    axis: bool = True
    across: bool = True
    above: bool = True
    face: bool = True
    avoid: bool = True
    grow: bool = True
    retry: bool = True
    roll: bool = True
    sweep: bool = True
    silhouette: bool = True
    carry: bool = True

    def without(self, name: str) -> Ingredients:
        if name not in INGREDIENTS:
            raise ValueError(f"unknown ingredient {name!r}; choose from {', '.join(INGREDIENTS)}")
        return Ingredients(**{k: (k != name) and getattr(self, k) for k in INGREDIENTS})


def gripper_directions(graph: PPSGraph, scale: float) -> np.ndarray:
    """Each node's gripper vector g (hand centre through palm centre, Fig. 2(c)) in scaled (u, v, d),
    as a unit vector; NaN where the hand was unseen."""
    g = scaled_centers(graph.palm_center - graph.hand_center, scale)
    norm = np.linalg.norm(g, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 1e-9, g / norm, np.nan)


def from_above(directions: np.ndarray, axis: np.ndarray, angle_deg: float) -> np.ndarray | None:
    """Which gripper directions (scaled (u, v, d) unit vectors) point within `angle_deg` of straight down into
    the table (away from the camera, `TOWARD_CAMERA` reversed), if the target's major axis `axis` lies more than
    `angle_deg` from the line of sight (the target is lying on the table); None (no wish) if it stands or its
    axis is unknown."""
    axis = np.asarray(axis, float)
    threshold = np.cos(np.radians(angle_deg))
    if not np.isfinite(axis).all() or abs(axis @ TOWARD_CAMERA) >= threshold:
        return None
    with np.errstate(invalid="ignore"):  # NaN (unseen) compares False
        return np.asarray(directions, float) @ -TOWARD_CAMERA > threshold


def face_offsets(directions: np.ndarray, axis: np.ndarray, face_angle: float) -> np.ndarray:
    """For each gripper direction (scaled (u, v, d) unit vectors), the angle in degrees (0 to 45) in the image
    between it, made level, and the nearest normal of the target's top face, whose edges run at
    `face_angle` (degrees; a square face's normals lie along its edges). Level: its part along the target's
    major axis `axis` (upright, the vertical as the agent sees it) taken away, if that axis is known. nan
    where undefined."""
    directions = np.asarray(directions, float)
    axis = np.asarray(axis, float)
    if np.isfinite(axis).all():
        directions = directions - np.outer(directions @ axis, axis)
    azimuth = np.degrees(np.arctan2(directions[:, 1], directions[:, 0]))
    return np.abs((azimuth - face_angle + 45.0) % 90.0 - 45.0)


def none_if_nan(x: float) -> float | None:
    """A number for a record (JSON has no NaN): None where it is undefined."""
    return None if np.isnan(x) else float(x)


def preferred(usable: np.ndarray, *wishes: np.ndarray | None) -> np.ndarray:
    """`usable` narrowed by each wish in turn (None: no wish), where some start still usable has it: a wish
    that no usable start meets is passed over, not allowed to leave none."""
    usable = np.asarray(usable, bool).copy()
    for wish in wishes:
        if wish is not None and (usable & wish).any():
            usable &= wish
    return usable


def approach_goals(target: np.ndarray, direction: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """The palm's goals c^t - b g (scaled), for each offset b before the target's centre: the final motion
    along the gripper vector g that Exp 10 found (motion and gripper parallel), the generalisation of
    eq. 15's pre-shape from the image to depth."""
    return np.asarray(target, float)[None] - np.asarray(offsets, float)[:, None] * np.asarray(direction, float)[None]


def bump_cells(prop: dict) -> list[str]:
    """The intersection cells that Exp 4's property says bump: its chosen cell, and with `avoid_cells` (from
    `reach.bump_prone_cells`) every cell where its bumps were at least as likely as not."""
    return sorted({prop["cell"], *prop.get("avoid_cells", ())})


def bumping_nodes(graph: PPSGraph, target_mask: np.ndarray, target_range: np.ndarray, prop: dict) -> np.ndarray:
    """The nodes whose stored hand percept has Exp 4's intersection property (`bump_cells`) with the target:
    where the hand would meet it on the way in. The hand mask, not the palm's, as the whole hand bumps."""
    meets = graph.intersecting_nodes(target_mask, target_range, kind="hand")
    cells = np.array([reach.cell(m, d) for m, d in zip(meets["mask"], meets["depth"])])
    return np.isin(cells, bump_cells(prop))


def bumping_edges(graph: PPSGraph, target_mask: np.ndarray, target_range: np.ndarray, prop: dict,
                  skip: np.ndarray | None = None) -> np.ndarray:
    """The edges whose swept-edge percept s_ij (the convex hull of both hand masks and their joint depth
    range, section 4.1.1; one of Exp 4's three percepts) has Exp 4's intersection property (`bump_cells`) with the
    target: where the hand would sweep through it between two nodes that each keep off it. Edges with an
    end in `skip` (nodes avoided anyway) are not tested, and are False."""
    edges = graph.edges
    rows, cols = np.nonzero(target_mask)
    ranges = graph.hand_depth_range[edges]  # (E, 2 ends, [min, max])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an edge whose hand was seen at neither end
        swept_range = np.column_stack([np.nanmin(ranges[:, :, 0], axis=1), np.nanmax(ranges[:, :, 1], axis=1)])
    meets_depth = ranges_meet(swept_range, target_range)
    (hulls, boxes), pixels = graph.hand_hulls(), np.column_stack([cols, rows]).astype(np.int32)
    tested = np.ones(len(edges), bool) if skip is None else ~(skip[edges[:, 0]] | skip[edges[:, 1]])
    if len(pixels) == 0:
        return np.zeros(len(edges), bool)
    # only an edge whose hulls' joint box meets the target's box can sweep through it
    low = np.fmin(boxes[edges[:, 0], :2], boxes[edges[:, 1], :2])
    high = np.fmax(boxes[edges[:, 0], 2:], boxes[edges[:, 1], 2:])
    near = (low <= pixels.max(axis=0)).all(axis=1) & (high >= pixels.min(axis=0)).all(axis=1)  # NaN: not near
    avoided = bump_cells(prop)
    if avoided == ["mask_and_depth"]:
        near &= meets_depth  # the only mask meets that can matter
    # an end whose own hand mask meets the target needs no hull: s_ij holds both masks
    end_meets = graph.intersecting_nodes(target_mask, target_range, kind="hand")["mask"]
    meets_mask = end_meets[edges[:, 0]] | end_meets[edges[:, 1]]
    candidates = np.flatnonzero(near & tested & ~meets_mask)
    # s_ij rasterised exactly as `PPSGraph.swept_edge` does (cv2.fillConvexPoly on the whole image: a
    # smaller canvas clips the polygon and moves its edge pixels), read only over the target's box
    (u0, v0), (u1, v1) = pixels.min(axis=0), pixels.max(axis=0) + 1
    box, canvas = target_mask[v0:v1, u0:u1], np.empty(target_mask.shape, np.uint8)
    for k in candidates:
        canvas[v0:v1, u0:u1] = 0  # fillConvexPoly only adds; only the box is read
        ends = [h for h in (hulls[edges[k, 0]], hulls[edges[k, 1]]) if h is not None]
        cv2.fillConvexPoly(canvas, cv2.convexHull(np.vstack(ends)), 1)
        meets_mask[k] = bool(canvas[v0:v1, u0:u1][box].any())
    cells = np.where(meets_mask, 0, 2) + np.where(meets_depth, 0, 1)  # indices into reach.CELLS, as reach.cell
    return np.isin(cells, [reach.CELLS.index(c) for c in avoided]) & tested


def move_bumps(start_hand: tuple, end_hand: tuple, target_mask: np.ndarray, target_range: np.ndarray,
               prop: dict) -> bool:
    """Whether one straight move between two configurations where the agent sees its hand as `start_hand` and
    `end_hand` (each (mask, depth range)) would meet the target by Exp 4's property (`bump_cells`): the hand at the
    end, or the area swept on the way (s_ij, the convex hull of both hand masks with their joint depth range,
    section 4.1.1), as `bumping_nodes` and `bumping_edges` judge the graph's own nodes and edges."""
    end_mask, end_range = np.asarray(end_hand[0], bool), np.asarray(end_hand[1], float)
    swept, swept_range = swept_area(*start_hand, end_mask, end_range)
    target_mask = np.asarray(target_mask, bool)
    cells = [reach.cell(bool((m & target_mask).any()), bool(ranges_meet(r, target_range)))
             for m, r in ((end_mask, end_range), (swept, swept_range))]
    return not set(cells).isdisjoint(bump_cells(prop))


def path_avoiding(graph: PPSGraph, avoid: np.ndarray,
                  avoid_edges: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Distances and predecessors from home over the graph without the `avoid` nodes and the `avoid_edges`
    (scipy's Dijkstra on the edge lengths). Home itself is never avoided."""
    keep = ~np.asarray(avoid, bool)
    keep[graph.home] = True
    adjacency = graph.adjacency().tocsr()
    if avoid_edges is not None and np.any(avoid_edges):
        i, j = graph.edges[np.asarray(avoid_edges, bool)].T
        cut = csr_matrix((np.ones(2 * len(i)), (np.r_[i, j], np.r_[j, i])), shape=adjacency.shape)
        adjacency = adjacency - adjacency.multiply(cut.astype(bool))
    mask = keep.astype(float)
    pruned = adjacency.multiply(mask[:, None]).multiply(mask[None, :]).tocsr()
    pruned.eliminate_zeros()
    return dijkstra(pruned, indices=graph.home, return_predecessors=True)


def walk_back(predecessors: np.ndarray, home: int, goal: int) -> list[int]:
    path = [int(goal)]
    while path[-1] != home:
        path.append(int(predecessors[path[-1]]))
    return path[::-1]


def step_within_limits(error: np.ndarray, jacobian: np.ndarray, q: np.ndarray, max_step: float,
                       lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Eq. 13's step dq = (goal - c^p) J-hat^+, at most `max_step` long, with each joint that it would push
    past its limit held where it is (its row of J-hat taken as zero) and the step solved again, so that the
    other joints take that joint's share of the move; clipping it afterwards would leave the palm short."""
    jacobian = np.array(jacobian, float)
    q = np.asarray(q, float)
    for _ in range(len(q)):
        dq = np.asarray(error, float) @ np.linalg.pinv(jacobian)
        norm = np.linalg.norm(dq)
        if norm > max_step:
            dq *= max_step / norm
        past = ((q + dq > upper) & (dq > 0)) | ((q + dq < lower) & (dq < 0))
        if not past.any():
            break
        jacobian[past] = 0.0
    return dq


def servo(q: np.ndarray, goal: np.ndarray, observe: Callable[[np.ndarray], np.ndarray],
          jacobian: Callable[[np.ndarray], np.ndarray], iterations: int, tolerance: float, max_step: float,
          lower: np.ndarray, upper: np.ndarray, reuse: np.ndarray | None = None,
          hold: tuple[int, ...] = (), blind: bool = False, palm: np.ndarray | None = None,
          moves_to: Callable[[np.ndarray], bool] | None = None
          ) -> tuple[np.ndarray, float, int, np.ndarray | None, np.ndarray]:
    """Eq. 13 closed: q <- q + (goal - c^p(q)) J-hat(q)^+ (`step_within_limits`), perceiving the palm after
    each step, until it is within `tolerance` of the goal or `iterations` steps are made. A step that would lose sight of the
    palm is halved (at most three times); if the palm is still unseen, the servo stops there, or with
    `blind` takes the whole step without sight, the palm predicted by the last J-hat (eq. 13 open loop, as
    the paper's agent always moves) until it is seen again. Where J-hat cannot be probed again (its moves
    lose the palm), the last one is kept. `reuse`: a Jacobian to start with instead of probing one; `hold`:
    joints the steps leave where they are (their rows of J-hat taken as zero); `palm`: with `blind`, where
    the palm is if it is unseen at q (the prediction an earlier servo left), so that a blind approach
    goes on to its next goal; `moves_to`: whether the robot makes a move to a configuration, or its
    collision avoidance refuses it. A refused step is halved as an unseen one is, and never taken blind:
    if every halving is refused, the servo stops where it is.

    Returns (q, the palm's remaining distance to the goal (predicted, if unseen), the steps made, the last
    Jacobian, the palm seen or predicted at q)."""
    q = np.asarray(q, float)
    current, seen = np.asarray(observe(q), float), True
    if blind and palm is not None and not np.isfinite(current).all():
        current, seen = np.asarray(palm, float), False
    jac = reuse
    for step in range(iterations):
        if not np.isfinite(current).all():
            return q, float("inf"), step, jac, current
        error = np.asarray(goal, float) - current
        if np.linalg.norm(error) < tolerance:
            return q, float(np.linalg.norm(error)), step, jac, current
        if jac is None or (step > 0 and seen):
            fresh = jacobian(q)
            if fresh is not None and np.isfinite(fresh).all():
                jac = fresh
            # else the last J-hat serves (the palm is still seen here: the loop stays closed)
        if jac is None or not np.isfinite(jac).all():
            return q, float(np.linalg.norm(error)), step, None, current
        if hold:
            jac = jac.copy()
            jac[list(hold)] = 0.0
        dq = step_within_limits(error, jac, q, max_step, lower, upper)
        for halving in range(4):
            candidate = np.clip(q + dq * 0.5 ** halving, lower, upper)
            if moves_to is not None and not moves_to(candidate):
                continue
            seen_there, seen = observe(candidate), True
            if np.isfinite(seen_there).all():
                break
        else:
            candidate = np.clip(q + dq, lower, upper)
            if not blind or (moves_to is not None and not moves_to(candidate)):
                return q, float(np.linalg.norm(error)), step, jac, current
            seen_there, seen = current + (candidate - q) @ jac, False
        q, current = candidate, np.asarray(seen_there, float)
    return q, float(np.linalg.norm(np.asarray(goal, float) - current)), iterations, jac, current


def roll_lines(q: np.ndarray, finger_line: Callable[[np.ndarray], np.ndarray], candidates: np.ndarray) -> np.ndarray:
    """The finger lines the agent sees at q with its wrist's roll w2 set to each candidate value in turn
    (K x 3, scaled (u, v, d); nan rows where the palm was unseen)."""
    q = np.asarray(q, float)
    return np.array([finger_line(np.r_[q[:ROLL], w, q[ROLL + 1:]]) for w in candidates])


def level_roll(q: np.ndarray, object_axis: np.ndarray, lines: np.ndarray, candidates: np.ndarray,
               tolerance: float) -> tuple[float | None, float]:
    """The wrist roll w2 that makes the gripper plane perpendicular to the target's major axis o (section
    5.4.1's intuition, which the paper's agent had no percept for): among the candidate values, the one whose
    finger line f, seen after the move (`lines`, from `roll_lines`), minimises |C(f, o)|. Values within
    `tolerance` of the least count as level, and the one nearest q's own w2 is taken (the least roll). None
    if no finger line was seen.

    Returns (w2, its |C(f, o)|)."""
    cosine = np.abs(np.asarray(lines, float) @ np.asarray(object_axis, float))
    if not np.isfinite(cosine).any():
        return None, float("nan")
    level = cosine <= np.nanmin(cosine) + tolerance  # NaN compares False: unseen values are never level
    choice = int(np.argmin(np.where(level, np.abs(candidates - np.asarray(q, float)[ROLL]), np.inf)))
    return float(candidates[choice]), float(cosine[choice])


def roll_axis(lines: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The gripper's axis as the agent sees it: the normal of the plane that its finger line sweeps as the
    wrist rolls (w2 turns the hand about that axis, so every finger line is perpendicular to it), signed to
    point along `reference` (the gripper vector, hand toward palm). A unit scaled (u, v, d) vector; nan if
    fewer than three lines were seen, or they span no plane: they must turn (their second spread at least
    a tenth of their first) and lie near a plane (their least spread under a quarter of the second)."""
    lines = np.asarray(lines, float)
    lines = lines[np.isfinite(lines).all(axis=1)]
    if len(lines) < 3:
        return np.full(3, np.nan)
    spread, vectors = np.linalg.eigh(lines.T @ lines)
    if spread[1] < 0.1 * spread[2] or spread[0] > 0.25 * spread[1]:
        return np.full(3, np.nan)
    normal = vectors[:, 0]
    return -normal if normal @ np.asarray(reference, float) < 0 else normal


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two vectors in degrees (nan if either is undefined)."""
    norms = np.linalg.norm(a) * np.linalg.norm(b)
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b) / norms, -1.0, 1.0)))) if norms > 0 else float("nan")


def carry_route(graph: PPSGraph, palm: np.ndarray, q_lifted: np.ndarray, centre: np.ndarray, up: np.ndarray,
                height: float) -> list[int]:
    """The graph nodes from near the lifted hand to home, every one with its palm at least `height` above
    the target's centre along `up` (scaled), so that what hangs from the hand clears where the target
    stood. The entry is the nearest such node to q_lifted in joint space (a short move). If no path keeps
    that high, the bar is lowered by quarters (at 0 it keeps the nodes above the centre). Empty if home
    cannot be reached at all.

    `palm`: every node's palm centre (scaled)."""
    above = (np.asarray(palm, float) - np.asarray(centre, float)[None]) @ np.asarray(up, float)
    for fraction in (1.0, 0.75, 0.5, 0.25, 0.0):
        keep = np.isfinite(above) & (above >= fraction * height)
        distance, predecessors = path_avoiding(graph, ~keep)
        reachable = keep & np.isfinite(distance)
        reachable[graph.home] = False
        if reachable.any():
            joint_distance = np.linalg.norm(graph.q - np.asarray(q_lifted, float)[None], axis=1)
            entry = int(np.argmin(np.where(reachable, joint_distance, np.inf)))
            return walk_back(predecessors, graph.home, entry)[::-1]
    return []


def carry_stops(route: list[int], stride: int) -> list[int]:
    """The nodes of a carry route (its entry first, home last) at which the loaded arm stops: the entry,
    every `stride`-th node after it, the last before home, and home. Each stop costs the settle of an arm
    holding a block, and the percept there is one more look whether the block is still in the hand;
    between stops the arm moves straight in joint space, across nodes that the graph joins by edges."""
    if stride < 1:
        raise ValueError(f"a carry stops at every stride-th node, stride >= 1, not {stride}")
    route = [int(n) for n in route]
    keep = set(range(0, len(route) - 1, stride)) | {len(route) - 2, len(route) - 1}
    return [n for i, n in enumerate(route) if i in keep]


def first_kept(usable: np.ndarray, cost: np.ndarray, look: Callable[[int], tuple], checks: int) -> tuple[int, tuple, int]:
    """The usable starts looked at in order of cost, `checks` at most, until one keeps its wishes (`look(k)`
    returns a tuple whose last item says so); if none does, the first looked at.

    Returns (the start, what `look` said of it, how many were looked at)."""
    usable = np.asarray(usable, bool).copy()
    seen = []
    while len(seen) < checks and usable.any():
        start = int(np.argmin(np.where(usable, cost, np.inf)))
        seen.append((start, look(start)))
        if seen[-1][1][-1]:
            return *seen[-1], len(seen)
        usable[start] = False
    return *seen[0], len(seen)


def nearest_in_reach(usable: np.ndarray, pick: Callable[[np.ndarray], tuple],
                     approach: Callable[[int, tuple], Approach], tolerance: float,
                     checks: int) -> tuple[Approach, list[Approach], int]:
    """Starts picked in turn from those still usable (`pick(usable)` returns (start, what its look said, the
    looks made), as `first_kept`), each approached (`approach(start, said)` returns an `Approach`, or
    anything with the servo's `residuals` at its goals), until one leaves none of them more than `tolerance`
    away, `checks` more have been tried, or no start is left. The approach kept is the one that came nearest
    (the least largest residual; the earlier of equals).

    Returns (that approach, every approach tried, the looks made)."""
    usable = np.asarray(usable, bool).copy()
    tried, looks = [], 0
    while True:
        start, said, looked = pick(usable)
        looks += looked
        tried.append(approach(start, said))
        usable[start] = False
        if max(tried[-1].residuals) <= tolerance or len(tried) > checks or not usable.any():
            return min(tried, key=lambda a: max(a.residuals)), tried, looks


@dataclass
class Approach:
    """An approach planned from one start: its graph path and the waypoints off the graph before the servo
    (a grown node's own q), the axis seen by rolling and the direction taken, the roll (w2, its |C(f, o)|,
    the joints held), the palm's goals along the axis, and for each goal the servo's end (`extra`), its
    remaining distance and its steps; the last J-hat and the palm seen or predicted at the end."""
    start: int
    seen: np.ndarray
    path: list
    prefix: list
    direction: np.ndarray
    goals: np.ndarray
    w2: float | None
    roll_cosine: float | None
    hold: tuple
    extra: list
    residuals: list
    steps: list
    jac: np.ndarray | None
    palm: np.ndarray | None


@dataclass
class GrownNodes:
    """Configurations the agent reached safely near earlier targets (goal-directed growth): each with the
    palm centre it saw there (scaled), its gripper direction, and the graph path that led to it."""
    q: list = field(default_factory=list)
    palm: list = field(default_factory=list)
    direction: list = field(default_factory=list)
    length: list = field(default_factory=list)  # the gripper vector's length (scaled px) it was taken from
    path: list = field(default_factory=list)

    def add(self, q, palm, direction, length, path) -> None:
        self.q.append(np.asarray(q, float).tolist())
        self.palm.append(np.asarray(palm, float).tolist())
        self.direction.append(np.asarray(direction, float).tolist())
        self.length.append(float(length))
        self.path.append([int(n) for n in path])

    def __len__(self) -> int:
        return len(self.q)

    def to_dict(self) -> dict:
        return {"q": self.q, "palm": self.palm, "direction": self.direction, "length": self.length, "path": self.path}

    @classmethod
    def from_dict(cls, d: dict) -> GrownNodes:
        return cls(q=[list(v) for v in d["q"]], palm=[list(v) for v in d["palm"]],
                   direction=[list(v) for v in d["direction"]], length=[float(v) for v in d["length"]],
                   path=[list(v) for v in d["path"]])


class Exp13Planner:
    """Exp 13's policy: from the target seen at home, a graph path that keeps off it, then the palm servoed
    to a pre-grasp point on the start node's gripper axis and along that axis into the target's centre.

    `jacobians` gives the agent's palm percepts after its own moves (`observe`) and the small-move
    Jacobian at any configuration (`probe`); `prop` is Exp 4's chosen property; `grown` the nodes grown
    by earlier attempts; `tried` the starts (indices into the graph's nodes, then the grown nodes) of earlier
    attempts at the same placement, not chosen again while another will do."""

    def __init__(self, jacobians, prop: dict, settings, ingredients: Ingredients, grown: GrownNodes,
                 drop_percent: float, target_color: str, tried: tuple = ()):
        self.jacobians, self.graph, self.prop = jacobians, jacobians.graph, prop
        self.settings, self.ingredients, self.drop_percent = settings, ingredients, drop_percent
        self.grown = grown if ingredients.grow else GrownNodes()
        self.target_color, self.tried = target_color, [int(k) for k in tried]
        self.scale = jacobians.scale
        self.palm = scaled_centers(self.graph.palm_center, self.scale)
        self.directions = gripper_directions(self.graph, self.scale)
        self.lengths = np.linalg.norm(scaled_centers(self.graph.palm_center - self.graph.hand_center, self.scale), axis=1)
        # the graph node each grown node was reached from (the last node of the path that led to it)
        self.grown_entries = np.array([path[-1] for path in self.grown.path], int)

    def stay_home(self, why: str):
        graph = self.graph
        return Plan(path=[graph.home], n_f=graph.home, info={"policy": f"exp13: {why}: stay home"},
                         target_color=self.target_color)

    def _start(self, start: int, predecessors: np.ndarray) -> tuple[list[int], list[np.ndarray], np.ndarray]:
        """A start's graph path from home (over `predecessors`, so that it keeps off this target), the
        waypoints after it (a grown node's own q) and its q. A grown node is reached over the path to the
        node it was first reached from, planned again: its old path kept off an earlier target, not this one."""
        if start < self.graph.n_nodes:
            return walk_back(predecessors, self.graph.home, start), [], self.graph.q[start]
        k = start - self.graph.n_nodes
        q = np.asarray(self.grown.q[k], float)
        return walk_back(predecessors, self.graph.home, self.grown_entries[k]), [q], q

    def _hand(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The hand the agent sees at q: its mask and depth range."""
        hand = self.jacobians.hand(q)
        return hand.hand_mask, hand.hand_depth_range

    @staticmethod
    def _keeps_wishes(start: int, seen: np.ndarray, wishes: list) -> bool:
        """Whether the axis seen at a start still meets every wish that its stored gripper vector met; True if
        no axis was seen. `wishes`: (which starts met the wish, or None if it is off; a test of a start and
        an axis) pairs."""
        if not np.isfinite(seen).all():
            return True
        return all(test(start, seen) for met, test in wishes if met is not None and met[start])

    def choose(self, objects):
        graph, s, use = self.graph, self.settings, self.ingredients
        if not objects:
            return self.stay_home("no target seen")
        target = objects[0].body if use.silhouette and objects[0].body is not None else objects[0]
        centre = scaled_centers(target.center, self.scale)
        offsets = np.asarray(s.approach_points_m if use.axis else [0.0], float) * self.scale
        avoid = (bumping_nodes(graph, target.mask, target.depth_range, self.prop) if use.avoid
                 else np.zeros(graph.n_nodes, bool))
        avoid_edges = (bumping_edges(graph, target.mask, target.depth_range, self.prop, skip=avoid) if use.avoid
                       else np.zeros(len(graph.edges), bool))
        distance, predecessors = path_avoiding(graph, avoid, avoid_edges)
        # Where to start: the known configuration (node or grown node) nearest its own pre-grasp point.
        palms = np.vstack([self.palm, np.reshape(self.grown.palm, (-1, 3))])
        directions = np.vstack([self.directions, np.reshape(self.grown.direction, (-1, 3))])
        usable = np.isfinite(palms).all(axis=1) & np.isfinite(directions).all(axis=1)
        reachable = np.isfinite(distance) & ~avoid
        entries = self.grown_entries
        usable &= np.r_[reachable, reachable[entries]]  # a grown node by the node it was reached from
        # A grown node is reached in one straight move from that node, which no stored percept covers: the
        # agent looks at its hand there, and keeps off a move that Exp 4's property says meets the target.
        avoid_grown = np.zeros(len(self.grown), bool)
        if use.avoid:
            for k in np.flatnonzero(usable[graph.n_nodes:]):
                entry = (graph.hand_mask(entries[k]), graph.hand_depth_range[entries[k]])
                avoid_grown[k] = move_bumps(entry, self._hand(self.grown.q[k]), target.mask, target.depth_range,
                                            self.prop)
            usable[graph.n_nodes:] &= ~avoid_grown
        if not usable.any():
            return self.stay_home("no node to start from")
        axis = target.major_axis_3d(self.scale)
        cosines = np.abs(directions @ axis) if np.isfinite(axis).all() else np.full(len(directions), np.nan)
        # The wishes, in turn: from above, if it lies; across the target's axis; facing one of its faces; not
        # tried before here.
        faces = face_offsets(directions, axis, target.face_angle)
        untried = np.ones(len(usable), bool)
        untried[[k for k in self.tried if k < len(untried)]] = False
        with np.errstate(invalid="ignore"):  # NaN (unseen) compares False: never preferred
            across = cosines < s.across_cosine if use.across else None
            facing = faces < s.face_tolerance_deg if use.face else None
        down = from_above(directions, axis, s.from_above_deg)  # None: it stands, or its axis is unknown
        above = down if use.above else None
        usable = preferred(usable, above, across, facing, untried)
        wishes = [(above, lambda k, g: from_above(g[None], axis, s.from_above_deg)[0]),
                  (across, lambda k, g: abs(g @ axis) < s.across_cosine),
                  (facing, lambda k, g: face_offsets(g[None], axis, target.face_angle)[0] < s.face_tolerance_deg)]
        # A short gripper vector (the hand seen end-on) gives an unreliable axis: such a start pays for it.
        lengths = np.concatenate([self.lengths, np.reshape(self.grown.length, -1)])
        cost = (np.linalg.norm(palms - (centre[None] - offsets[0] * directions), axis=1)
                + s.short_gripper_cost * np.maximum(0.0, s.gripper_vector_px - lengths))
        lower, upper = self.jacobians.lower, self.jacobians.upper
        candidates = np.linspace(lower[ROLL], upper[ROLL], s.roll_candidates)
        # The start's axis seen by rolling its wrist: a start whose seen axis fails a wish that its stored
        # gripper vector met gives way to the next best, `axis_checks` at most (else the first is kept).
        # A start is looked at once: when a start out of reach gives way, the next pick looks again at
        # those it passed over, and what the agent saw there has not changed.
        looks: dict[int, tuple] = {}

        def look(start: int) -> tuple[np.ndarray | None, np.ndarray, bool]:
            if start not in looks:
                lines = (roll_lines(self._start(start, predecessors)[2], self.jacobians.finger_line, candidates)
                         if use.roll else None)
                seen = roll_axis(lines, directions[start]) if use.sweep and use.roll else np.full(3, np.nan)
                looks[start] = (lines, seen, self._keeps_wishes(start, seen, wishes))
            return looks[start]

        def approach_from(start: int, lines: np.ndarray | None, seen: np.ndarray) -> Approach:
            """From a start, with the finger lines its roll showed and the axis seen: the roll, and the palm
            servoed to each goal along the axis."""
            path, prefix, q = self._start(start, predecessors)
            direction = seen if np.isfinite(seen).all() else directions[start]
            goals = approach_goals(centre, direction, offsets)
            w2, roll_cosine = None, None
            if use.roll:
                w2, roll_cosine = level_roll(q, axis, lines, candidates, s.roll_tolerance)
                if w2 is not None:
                    q = np.r_[q[:ROLL], w2, q[ROLL + 1:]]
            hold = (ROLL,) if w2 is not None else ()
            extra, residuals, steps, jac, palm = [], [], [], None, None
            for k, goal in enumerate(goals):
                iterations = (s.servo_iterations if k == 0 else 2) if use.servo else 1
                q, residual, made, jac, palm = servo(q, goal, self.jacobians.observe, self.jacobians.probe,
                                                     iterations, s.servo_tolerance_px, s.servo_max_step, lower,
                                                     upper, reuse=None if k == 0 else jac, hold=hold,
                                                     blind=use.servo, palm=palm, moves_to=self.jacobians.moves_to)
                extra.append(q.copy())
                residuals.append(residual)
                steps.append(made)
            return Approach(start, seen, path, prefix, direction, goals, w2, roll_cosine, hold, extra, residuals,
                            steps, jac, palm)

        # A start from which the servo leaves a goal more than `reach_tolerance_px` away (beyond the arm's
        # reach along that axis, or the palm lost) gives way to the next best (`nearest_in_reach`)
        checks = s.axis_checks if use.sweep and use.roll else 1
        chosen, approaches, checked = nearest_in_reach(
            usable, lambda left: first_kept(left, cost, look, checks),
            lambda start, said: approach_from(start, said[0], said[1]), s.reach_tolerance_px,
            s.reach_checks if use.servo else 0)
        start, path, prefix, direction, w2, extra = (chosen.start, chosen.path, chosen.prefix, chosen.direction,
                                                     chosen.w2, chosen.extra)
        jac, palm = chosen.jac, chosen.palm
        carry, carry_path, lift = [], [], None
        if use.carry:
            q_lift = extra[-1]
            for height in np.asarray(s.lift_points_m, float) * self.scale:
                q_lift, residual, _, jac, palm = servo(q_lift, centre + height * TOWARD_CAMERA, self.jacobians.observe,
                                                       self.jacobians.probe, s.lift_iterations, s.servo_tolerance_px,
                                                       s.servo_max_step, lower, upper, reuse=jac, hold=chosen.hold,
                                                       blind=use.servo, palm=palm, moves_to=self.jacobians.moves_to)
                carry.append(q_lift.copy())
            route = carry_route(graph, self.palm, carry[-1], centre, TOWARD_CAMERA, height)
            carry_path = carry_stops(route, s.carry_stride)
            lift = {"height_px": float(height), "residual_px": float(residual),
                    "carry_nodes": len(carry_path), "carry_route_nodes": len(route)}
        before_final = len(path) - 1 + len(prefix)
        watched = before_final + 1 if use.axis else before_final
        info = {"policy": "exp13: along the gripper axis" if use.axis else "exp13: to the target's centre",
                "start": "grown node" if prefix else "graph node", "start_node": int(path[-1]), "start_index": start,
                "avoided_nodes": int(avoid.sum()), "avoided_edges": int(avoid_edges.sum()), "avoided_grown": int(avoid_grown.sum()),
                "approach_cosine": none_if_nan(abs(direction @ axis)), "face_angle": none_if_nan(target.face_angle),
                "target_lying": down is not None, "from_above": none_if_nan(direction @ -TOWARD_CAMERA),
                "face_offset": none_if_nan(face_offsets(direction[None], axis, target.face_angle)[0]),
                "axis_checks": checked, "starts_out_of_reach": sum(max(a.residuals) > s.reach_tolerance_px for a in approaches),
                "seen_axis_turn_deg": none_if_nan(angle_deg(chosen.seen, directions[start])),
                "servo_residual_px": [float(r) for r in chosen.residuals],
                "servo_steps": chosen.steps, "grown_nodes": len(self.grown),
                "roll": None if w2 is None else {"w2": w2, "cosine": chosen.roll_cosine}, "lift": lift,
                "pre_grasp": {"q": extra[0].tolist(), "palm": chosen.goals[0].tolist(), "direction": direction.tolist(),
                              "length": float(lengths[start]), "path": [int(n) for n in path],
                              "waypoint": before_final + 1}}
        # w2 set at every waypoint, as Exp 12 sets it: no sudden roll near the target
        return Plan(path=[int(n) for n in path], n_f=int(path[-1]), extra=prefix + extra, q_f_star=extra[-1],
                         w2=w2, info=info, target_color=self.target_color, watch_until=watched,
                         stop_at_reflex=self.drop_percent, past_own_hand=True,
                         carry=carry if carry_path else [], carry_path=carry_path,
                         carry_joint_speeds=tuple(s.carry_joint_speeds) if carry_path and s.carry_joint_speeds else None,
                         hold_at_home_s=HOLD_AT_HOME_S,
                         prompt_moves=True)
