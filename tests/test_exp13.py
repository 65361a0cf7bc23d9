"""Experiment 13 (beyond the paper): the servo, the approach along the gripper axis, paths off the target,
and the experiment itself on real trials: its attempts, its results and report, its determinism, replay."""
import dataclasses
import json
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from pps_drake.agent import approach
from pps_drake.agent.approach import (
    ROLL,
    TOWARD_CAMERA,
    Ingredients,
    approach_goals,
    carry_route,
    carry_stops,
    face_offsets,
    first_kept,
    from_above,
    level_roll,
    path_avoiding,
    preferred,
    roll_axis,
    roll_lines,
    servo,
    walk_back,
)
from pps_drake.agent.grasp import bridged_gaps, seen_at_home
from pps_drake.agent.jacobian import central_difference_jacobian, scaled_centers
from pps_drake.agent.policies import replay_plan
from pps_drake.config import Exp13Settings, ReachSettings, RunConfig, dump_config
from pps_drake.errors import ConfigError
from pps_drake.experiments.exp13 import Exp13Experiment, Waves
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.pipeline import collect_results
from pps_drake.replay import replay
from pps_drake.report.stages import write_exp13_outputs
from pps_drake.report.tables import report_markdown

LOWER, UPPER = np.full(7, -3.0), np.full(7, 3.0)
MIXING = np.random.default_rng(3).normal(size=(7, 3)) * 20


def palm_seen(q):
    """A smooth, nonlinear palm map, standing in for the camera (scaled px)."""
    return np.sin(np.asarray(q, float)) @ MIXING + 80.0


def test_the_servo_closes_the_loop_where_one_linear_step_falls_short():
    q0 = np.full(7, 0.3)
    goal = palm_seen(q0 + np.array([0.5, -0.4, 0.3, 0.2, -0.3, 0.4, 0.1]))
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    q, residual, steps, *_ = servo(q0, goal, palm_seen, jacobian, 8, 0.5, 1.0, LOWER, UPPER)
    _, one_step, *_ = servo(q0, goal, palm_seen, jacobian, 1, 0.5, 1.0, LOWER, UPPER)
    assert residual < 0.5 and np.linalg.norm(palm_seen(q) - goal) == pytest.approx(residual)
    assert 1 < steps <= 8
    assert one_step > 2 * residual  # eq. 13 once: the linearisation's error is left


def test_the_servo_halves_a_step_that_would_lose_sight_of_the_palm():
    def observe(q):
        return np.full(3, np.nan) if q[0] > 0.4 else palm_seen(q)
    q0 = np.zeros(7)
    goal = palm_seen(np.array([1.0, 0, 0, 0, 0, 0, 0]))  # only reachable through the unseen region
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    q, residual, *_ = servo(q0, goal, observe, jacobian, 6, 0.5, 1.0, LOWER, UPPER)
    assert np.isfinite(observe(q)).all() and np.isfinite(residual)


def test_a_blind_servo_steps_on_where_the_palm_is_lost_and_sees_it_again():
    def observe(q):
        return np.full(3, np.nan) if 0.4 < q[0] < 0.8 else palm_seen(q)
    q0 = np.zeros(7)
    goal = palm_seen(np.array([1.0, 0, 0, 0, 0, 0, 0]))  # beyond a region where the palm is unseen
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    stopped, stopped_residual, *_ = servo(q0, goal, observe, jacobian, 10, 0.5, 0.3, LOWER, UPPER)
    q, residual, *_ = servo(q0, goal, observe, jacobian, 10, 0.5, 0.3, LOWER, UPPER, blind=True)
    assert stopped[0] <= 0.4 and stopped_residual > 5.0  # without sight it stops before the unseen region
    assert q[0] >= 0.8 and np.isfinite(observe(q)).all()  # blind, it crossed it and saw its palm again
    assert residual < 0.5 and np.linalg.norm(palm_seen(q) - goal) == pytest.approx(residual)


def test_a_blind_approach_goes_on_to_its_next_goal_from_the_predicted_palm():
    def observe(q):
        return np.full(3, np.nan) if q[0] > 0.4 else palm_seen(q)
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    goals = [palm_seen(np.array([x, 0, 0, 0, 0, 0, 0])) for x in (0.6, 0.8)]  # both where the palm is unseen
    q, residual, _, jac, palm = servo(np.zeros(7), goals[0], observe, jacobian, 10, 0.5, 0.3, LOWER, UPPER, blind=True)
    assert q[0] > 0.4 and residual < 0.5 and np.linalg.norm(palm - goals[0]) == pytest.approx(residual)
    lost, lost_residual, lost_steps, *_ = servo(q, goals[1], observe, jacobian, 4, 0.5, 0.3, LOWER, UPPER,
                                                reuse=jac, blind=True)
    assert lost_steps == 0 and lost_residual == np.inf  # unseen at q and nothing predicted: no step
    q, residual, steps, *_ = servo(q, goals[1], observe, jacobian, 4, 0.5, 0.3, LOWER, UPPER,
                                   reuse=jac, blind=True, palm=palm)
    assert steps > 0 and np.linalg.norm(palm_seen(q) - goals[1]) < 2.0  # open loop on the prediction


def test_the_servo_halves_a_step_the_robot_refuses_and_never_takes_it_blind():
    def moves_to(q):
        return q[0] <= 0.4  # beyond, the arm would meet the robot's own body
    q0 = np.zeros(7)
    goal = palm_seen(np.array([1.0, 0, 0, 0, 0, 0, 0]))
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    free, free_residual, *_ = servo(q0, goal, palm_seen, jacobian, 10, 0.5, 0.3, LOWER, UPPER, blind=True)
    q, residual, steps, *_ = servo(q0, goal, palm_seen, jacobian, 10, 0.5, 0.3, LOWER, UPPER, blind=True,
                                   moves_to=moves_to)
    assert free[0] > 0.4 and free_residual < 0.5  # unrefused, the goal is reached
    assert 0 < steps < 10 and 0.2 < q[0] <= 0.4  # refused: it came as near as the robot goes, then stopped
    assert residual == pytest.approx(np.linalg.norm(palm_seen(q) - goal)) and residual > 0.5


def test_the_servo_keeps_its_last_jacobian_where_a_new_one_cannot_be_probed():
    q0 = np.full(7, 0.3)
    goal = palm_seen(q0 + np.array([0.3, -0.2, 0.3, 0.2, -0.3, 0.2, 0.1]))
    probes = []

    def jacobian(q):  # only the first probe sees the palm on its moves
        probes.append(q)
        return central_difference_jacobian(q, palm_seen, 0.05) if len(probes) == 1 else None
    q, residual, steps, jac, _ = servo(q0, goal, palm_seen, jacobian, 12, 0.5, 0.2, LOWER, UPPER)
    assert len(probes) > 1 and steps > 1 and jac is not None  # it probed again, failed, and stepped on
    assert residual < 0.5 and np.linalg.norm(palm_seen(q) - goal) == pytest.approx(residual)


def test_the_servo_leaves_a_held_joint_where_it_is():
    q0 = np.full(7, 0.3)
    goal = palm_seen(q0 + np.array([0.3, -0.2, 0.3, 0.2, -0.3, 0.2, 0.0]))
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    q, residual, *_ = servo(q0, goal, palm_seen, jacobian, 8, 0.5, 1.0, LOWER, UPPER, hold=(ROLL,))
    assert q[ROLL] == q0[ROLL] and residual < 0.5  # the other six joints reach the goal alone


def test_the_servo_moves_the_other_joints_where_one_stands_at_its_limit():
    q0 = np.full(7, 0.3)
    goal = palm_seen(q0 + np.array([0.3, -0.2, 0.3, 0.2, -0.3, 0.2, 0.0]))
    lower, upper = LOWER.copy(), UPPER.copy()
    upper[1] = lower[4] = 0.3  # the goal's own configuration lies past them; another does not
    jacobian = lambda q: central_difference_jacobian(q, palm_seen, 0.05)  # noqa: E731
    q, residual, *_ = servo(q0, goal, palm_seen, jacobian, 2, 0.01, 1.0, lower, upper)
    assert q[1] <= 0.3 and q[4] >= 0.3 and residual < 0.01  # clipped instead, the palm falls 0.24 px short
    dq = approach.step_within_limits(np.ones(3), np.eye(7, 3), np.zeros(7), 10.0, np.full(7, -1.0),
                                     np.r_[1.0, 0.5, np.ones(5)])
    np.testing.assert_allclose(dq, [1.0, 0.0, 1.0, 0, 0, 0, 0])  # joint 1 held, not clipped to 0.5


def rolling_fingers(tilt):
    """A hand whose finger line turns with w2 in the plane spanned by (1, 0, 0) and (0, 0, 1), tilted from
    it by `tilt`; the palm unseen for w2 > 2.5."""
    def line(q):
        w = q[ROLL]
        if w > 2.5:
            return np.full(3, np.nan)
        v = np.array([np.cos(w), np.sin(tilt) * np.sin(w), np.cos(tilt) * np.sin(w)])
        return v / np.linalg.norm(v)
    return line


def test_the_roll_makes_the_finger_line_perpendicular_to_the_targets_axis():
    candidates = np.linspace(-3.0, 3.0, 61)
    q = np.zeros(7)
    q[ROLL] = 1.0
    upright = np.array([0.0, 0.0, 1.0])
    w2, cosine = level_roll(q, upright, roll_lines(q, rolling_fingers(0.0), candidates), candidates, 0.05)
    assert abs(np.cos(w2)) > 0.99 and cosine < 0.05  # the line along (1, 0, 0), across the target
    # of the level values (0 and +-pi) the one nearest the hand's own roll; the unseen ones never
    q[ROLL] = 2.9
    w2, _ = level_roll(q, upright, roll_lines(q, rolling_fingers(0.0), candidates), candidates, 0.05)
    assert w2 == pytest.approx(0.0, abs=0.06)
    # a tilted plane of roll: the least |cos| is still the line's crossing of the target's normal plane
    w2, cosine = level_roll(q, upright, roll_lines(q, rolling_fingers(0.6), candidates), candidates, 0.05)
    assert cosine < 0.05
    assert level_roll(q, upright, np.full((61, 3), np.nan), candidates, 0.05)[0] is None


def test_the_roll_shows_the_gripper_axis_as_the_normal_of_the_plane_its_finger_line_sweeps():
    candidates = np.linspace(-3.0, 3.0, 61)
    tilt = 0.6
    lines = roll_lines(np.zeros(7), rolling_fingers(tilt), candidates)
    normal = np.array([0.0, np.cos(tilt), -np.sin(tilt)])
    np.testing.assert_allclose(roll_axis(lines, np.array([0.2, 1.0, 0.0])), normal, atol=1e-9)
    np.testing.assert_allclose(roll_axis(lines, np.array([0.0, -1.0, 0.3])), -normal, atol=1e-9)  # signed
    noisy = lines + np.random.default_rng(0).normal(scale=0.05, size=lines.shape)
    assert np.degrees(np.arccos(roll_axis(noisy, normal) @ normal)) < 5.0
    assert np.isnan(roll_axis(lines[:2], normal)).all()  # two lines seen: no plane
    assert np.isnan(roll_axis(np.full((61, 3), np.nan), normal)).all()
    along_one = np.outer(np.cos(candidates), [1.0, 0.0, 0.0]) + [0.0, 0.01, 0.0]
    assert np.isnan(roll_axis(along_one, normal)).all()  # the lines never turn: they span no plane
    scattered = np.random.default_rng(1).normal(size=(61, 3))
    assert np.isnan(roll_axis(scattered, normal)).all()  # lines every which way: no plane either


def test_the_start_is_the_cheapest_whose_look_keeps_its_wishes_else_the_cheapest_looked_at():
    usable = np.array([True, True, False, True, True])
    cost = np.array([3.0, 1.0, 0.0, 2.0, 4.0])
    looked = []

    def look(kept):
        def at(k):
            looked.append(k)
            return (f"seen at {k}", k in kept)
        return at
    assert first_kept(usable, cost, look({3, 4}), 4) == (3, ("seen at 3", True), 2)
    assert looked == [1, 3]  # by cost, the unusable one never
    looked.clear()
    assert first_kept(usable, cost, look({4}), 2) == (1, ("seen at 1", False), 2)  # none of two: the first
    assert looked == [1, 3]
    looked.clear()
    assert first_kept(usable, cost, look(set()), 9) == (1, ("seen at 1", False), 4)  # all looked at once each
    assert sorted(looked) == [0, 1, 3, 4]


def test_a_start_whose_servo_falls_short_gives_way_to_the_next_else_the_nearest_is_kept():
    usable, worst = np.ones(5, bool), {0: 9.0, 1: 2.0, 2: 5.0, 3: 0.5, 4: 4.0}  # the servo's worst residual

    def pick(left):  # the cheapest left (index order), as first_kept picks, with one look each
        start = int(np.flatnonzero(left)[0])
        return start, f"look {start}", 1

    def approach_from(start, said):
        return SimpleNamespace(start=start, said=said, residuals=[0.1, worst[start]])

    chosen, tried, looks = approach.nearest_in_reach(usable, pick, approach_from, 3.0, 2)
    assert chosen.start == 1 and [a.start for a in tried] == [0, 1] and looks == 2  # 0 fell short
    chosen, tried, _ = approach.nearest_in_reach(usable, pick, approach_from, 1.0, 2)
    assert chosen.start == 1 and len(tried) == 3  # 0, 1 and 2 fall short: the nearest of them is kept
    assert approach.nearest_in_reach(usable, pick, approach_from, 1.0, 0)[0].start == 0  # no checks
    assert approach.nearest_in_reach(usable, pick, approach_from, 1.0, 9)[0].start == 3
    only = np.zeros(5, bool)
    only[2] = True
    assert len(approach.nearest_in_reach(only, pick, approach_from, 1.0, 9)[1]) == 1  # none left to try


def test_a_start_faces_the_target_when_its_level_gripper_vector_runs_along_a_face_normal():
    edges = 20.0  # the top face's edges in the image, degrees
    upright = np.array([0.0, 0.0, 1.0])
    azimuths = np.radians([20.0, 110.0, 65.0, 35.0, -160.0])
    directions = np.column_stack([np.cos(azimuths), np.sin(azimuths), np.zeros(5)])
    np.testing.assert_allclose(face_offsets(directions, upright, edges), [0.0, 0.0, 45.0, 15.0, 0.0], atol=1e-9)
    # the part along the target's axis (the hand pointing down into it) does not count
    tilted = directions + 0.7 * upright
    np.testing.assert_allclose(face_offsets(tilted, upright, edges), face_offsets(directions, upright, edges), atol=1e-9)
    # an axis not along d: levelled against it, not against the image
    axis = np.array([0.0, np.sin(0.3), np.cos(0.3)])
    level = np.array([1.0, 0.0, 0.0])
    assert face_offsets((level + 0.5 * axis)[None], axis, 0.0)[0] == pytest.approx(0.0, abs=1e-9)
    assert np.isnan(face_offsets(directions, upright, float("nan"))).all()


def test_a_target_lying_on_the_table_is_approached_from_above_and_a_standing_one_as_before():
    down = -TOWARD_CAMERA  # away from the camera, into the table
    level = np.array([1.0, 0.0, 0.0])
    tilted = np.cos(np.radians(48.0)) * down + np.sin(np.radians(48.0)) * level  # 48 degrees off straight down
    directions = np.array([down, tilted, 0.8 * down + 0.6 * level, level, -down, [np.nan] * 3])
    lying = np.array([0.0, np.cos(0.2), np.sin(0.2)])  # 0.2 rad off level as the agent sees it
    np.testing.assert_array_equal(from_above(directions, lying, 45.0), [True, False, True, False, False, False])
    np.testing.assert_array_equal(from_above(directions, lying, 50.0), [True, True, True, False, False, False])
    assert from_above(directions, down, 45.0) is None  # standing: along the line of sight
    assert from_above(directions, np.array([0.0, np.sin(0.6), np.cos(0.6)]), 45.0) is None  # 34 degrees off it
    assert from_above(directions, np.full(3, np.nan), 45.0) is None
    with pytest.raises(ConfigError, match="from_above_deg"):
        RunConfig(exp13=Exp13Settings(from_above_deg=90.0)).validate()


def test_each_wish_narrows_the_starts_unless_no_start_left_meets_it():
    usable = np.array([True, True, True, False, True])
    across = np.array([True, True, False, True, False])
    long_enough = np.array([False, True, True, True, False])
    facing = np.array([True, False, False, True, True])  # only the unusable one is also across and long
    np.testing.assert_array_equal(preferred(usable, across, long_enough, facing), [False, True, False, False, False])
    np.testing.assert_array_equal(preferred(usable, None, facing), [True, False, False, False, True])
    np.testing.assert_array_equal(preferred(usable), usable)


def test_the_approach_runs_along_the_gripper_vector_into_the_target():
    goals = approach_goals(np.array([50.0, 60.0, 140.0]), np.array([0.6, 0.0, 0.8]), np.array([10.0, 5.0, 0.0, -2.0]))
    np.testing.assert_allclose(goals[0], [44.0, 60.0, 132.0])
    np.testing.assert_allclose(goals[2], [50.0, 60.0, 140.0])
    steps = np.diff(goals, axis=0)
    np.testing.assert_allclose(steps / np.linalg.norm(steps, axis=1, keepdims=True), [[0.6, 0.0, 0.8]] * 3)


def test_a_path_keeps_off_the_nodes_it_is_told_to_avoid(small_graph):
    graph = small_graph[0]
    distance, predecessors = path_avoiding(graph, np.zeros(graph.n_nodes, bool))
    goal = int(np.argmax(np.where(np.isfinite(distance), distance, -1)))
    plain = walk_back(predecessors, graph.home, goal)
    avoid = np.zeros(graph.n_nodes, bool)
    avoid[plain[1:-1]] = True
    distance, predecessors = path_avoiding(graph, avoid)
    if np.isfinite(distance[goal]):
        detour = walk_back(predecessors, graph.home, goal)
        assert not avoid[detour[1:-1]].any() and detour[0] == graph.home and detour[-1] == goal
    assert np.isinf(path_avoiding(graph, np.ones(graph.n_nodes, bool))[0][goal])  # all avoided: unreachable


def test_the_nodes_and_edges_avoided_are_those_in_any_cell_exp4_ranks_with_its_choice(small_graph):
    graph = small_graph[0]
    target = np.zeros(graph.image_shape, bool)  # block-sized, where many hands are; a thin depth range
    u, v = np.round(np.nanmean(graph.palm_center[:, :2], axis=0)).astype(int)
    target[v - 8:v + 8, u - 3:u + 3] = True
    depth = np.full(2, np.nanmedian(graph.hand_depth_range[:, 0]))
    one = {cell: {"mask": "palm", "cell": cell} for cell in ("mask_and_depth", "mask_only")}
    both = {"mask": "palm", "cell": "mask_only", "avoid_cells": ["mask_and_depth", "mask_only"]}
    assert approach.bump_cells(both) == ["mask_and_depth", "mask_only"]
    assert approach.bump_cells(one["mask_only"]) == ["mask_only"]
    nodes = {k: approach.bumping_nodes(graph, target, depth, p) for k, p in one.items()}
    assert nodes["mask_and_depth"].any() and nodes["mask_only"].any()
    np.testing.assert_array_equal(approach.bumping_nodes(graph, target, depth, both),
                                  nodes["mask_and_depth"] | nodes["mask_only"])
    edges = {k: approach.bumping_edges(graph, target, depth, p) for k, p in one.items()}
    np.testing.assert_array_equal(approach.bumping_edges(graph, target, depth, both),
                                  edges["mask_and_depth"] | edges["mask_only"])


def edge_sweeping_past_its_ends(graph):
    """An edge (i, j) whose swept area holds pixels that neither end's hand covers, and those pixels."""
    for i, j in graph.edges:
        between = graph.swept_edge(i, j)[0] & ~(graph.hand_mask(i) | graph.hand_mask(j))
        if between.sum() >= 4 and np.isfinite(graph.hand_depth_range[[i, j]]).all():
            return i, j, between
    raise AssertionError("the small graph has no such edge")


def test_an_edge_that_sweeps_through_the_target_is_avoided_though_both_its_ends_keep_off(small_graph):
    graph = small_graph[0]
    prop = {"mask": "hand", "cell": "mask_and_depth"}
    i, j, between = edge_sweeping_past_its_ends(graph)
    target = np.zeros(graph.image_shape, bool)
    row, col = np.argwhere(between)[len(np.argwhere(between)) // 2]
    target[row, col] = True
    depth = graph.hand_depth_range[[i, j]].mean(axis=0)
    found = approach.bumping_edges(graph, target, depth, prop)
    index = next(k for k, e in enumerate(graph.edges) if tuple(e) == (i, j))
    assert found[index]
    # the same as hulling every edge of the graph, as section 4.1.1 defines s_ij; also for a block-sized
    # target that some edges' end hands cover
    block = np.zeros(graph.image_shape, bool)
    u, v = np.round(np.nanmean(graph.palm_center[:, :2], axis=0)).astype(int)
    block[v - 8:v + 8, u - 3:u + 3] = True
    for mask, found_here in ((target, found), (block, approach.bumping_edges(graph, block, depth, prop))):
        exact = [approach.reach.cell(bool((graph.swept_edge(a, b)[0] & mask).any()),
                                     bool(approach.ranges_meet(graph.swept_edge(a, b)[1], depth)))
                 == "mask_and_depth" for a, b in graph.edges]
        np.testing.assert_array_equal(found_here, exact)
    assert approach.bumping_edges(graph, block, depth, prop).sum() > found.sum()
    _, predecessors = path_avoiding(graph, np.zeros(graph.n_nodes, bool), found)
    assert predecessors[j] != i and predecessors[i] != j  # no shortest path runs along it
    skip = np.zeros(graph.n_nodes, bool)
    skip[i] = True
    assert not approach.bumping_edges(graph, target, depth, prop, skip=skip)[index]  # avoided with its node


def test_the_hand_at_a_configuration_is_looked_at_once_and_is_what_a_look_sees(small_graph):
    from pps_drake.sim import probe
    from pps_drake.sim.probe import SmallMoveProber
    graph, _, config = small_graph
    prober = SmallMoveProber(config, graph.self_model, 300.0)
    q = graph.q[graph.home]
    first = prober.hand(q)
    again = prober.hand(np.array(q.tolist()))  # the same angles, as a grown node's list gives them back
    assert prober.frames == 1 and again is first
    looked = prober._look(q)[0]
    np.testing.assert_array_equal(first.hand_mask, looked.hand_mask)
    np.testing.assert_array_equal(first.hand_depth_range, looked.hand_depth_range)
    for k in range(probe.HAND_CACHE - 1):  # full: the oldest (q's) gives way
        prober._hands[bytes([k % 256, k // 256])] = first
    prober.hand(q + 0.01)
    assert len(prober._hands) == probe.HAND_CACHE and q.tobytes() not in prober._hands


def test_the_palm_and_finger_line_at_a_configuration_are_looked_at_once_and_are_what_a_look_sees(small_graph):
    from pps_drake.agent.perception import finger_line
    from pps_drake.sim import probe
    from pps_drake.sim.probe import SmallMoveProber
    graph, _, config = small_graph
    prober = SmallMoveProber(config, graph.self_model, 300.0)
    q = graph.q[graph.home]
    palm = prober.observe(q)
    line = prober.finger_line(np.array(q.tolist()))  # the same angles: no second look
    assert prober.frames == 1
    hand, depth = prober._look(q)
    np.testing.assert_array_equal(palm, hand.palm_center * [1.0, 1.0, 300.0])
    np.testing.assert_array_equal(line, finger_line(hand, depth, 300.0))
    line[:] = 0.0  # a caller's copy: what was seen stays
    assert np.isfinite(prober.finger_line(q)).all() and np.abs(prober.finger_line(q)).sum() > 0
    for k in range(probe.SIGHT_CACHE - 1):  # full: the oldest (q's) gives way
        prober._sights[k.to_bytes(4, "little")] = prober._sights[q.tobytes()]
    prober.observe(q + 0.01)
    assert len(prober._sights) == probe.SIGHT_CACHE and q.tobytes() not in prober._sights


def test_the_robot_refuses_a_move_off_the_graph_into_its_own_body_and_is_asked_once(small_graph, truth):
    from pps_drake.sim.probe import SmallMoveProber
    graph, _, config = small_graph
    prober = SmallMoveProber(config, graph.self_model, 300.0)
    folded = np.array([0.16, 0.98, -1.05, 1.58, 2.89, -0.08, -0.44])  # the forearm in the pedestal
    assert prober.moves_to(graph.q[graph.home]) and not prober.moves_to(folded)
    assert prober.moves_to(folded) == truth.self_collision_free(folded)
    assert len(prober._moves) == 2 and prober.frames == 0  # asking renders nothing
    prober.moves_to(np.array(folded.tolist()))
    assert len(prober._moves) == 2


def test_a_move_off_the_graph_bumps_where_its_swept_area_or_its_end_meets_the_target(small_graph):
    graph = small_graph[0]
    prop = {"mask": "hand", "cell": "mask_and_depth"}
    i, j, between = edge_sweeping_past_its_ends(graph)  # a move from i's hand to j's
    start_hand = (graph.hand_mask(i), graph.hand_depth_range[i])
    seen_mask, seen_range = graph.hand_mask(j), graph.hand_depth_range[j]  # the hand seen where the move ends
    depth = graph.hand_depth_range[[i, j]].mean(axis=0)

    def bumps(pixel, depth_range):
        target = np.zeros(graph.image_shape, bool)
        target[tuple(pixel)] = True
        return approach.move_bumps(start_hand, (seen_mask, seen_range), target, np.asarray(depth_range), prop)

    assert bumps(np.argwhere(between)[0], depth)  # swept through on the way
    assert bumps(np.argwhere(seen_mask & ~graph.hand_mask(i))[0], seen_range)  # the hand at the grown node
    beyond = np.nanmax(graph.hand_depth_range[[i, j]]) + np.array([1.0, 2.0])  # behind both hands
    assert not bumps(np.argwhere(between)[0], beyond)
    outside = np.argwhere(~graph.swept_edge(i, j)[0])[0]
    assert not bumps(outside, depth)


def test_the_carry_route_keeps_the_hand_nearer_the_camera_than_the_lift(small_graph):
    graph = small_graph[0]
    palm = scaled_centers(graph.palm_center, 300.0)
    centre = palm[graph.home] + [0.0, 0.0, 20.0]  # a target 20 scaled px beyond home's palm
    q_lifted = graph.q[int(np.nanargmin(np.linalg.norm(palm - centre, axis=1)))]
    above = (palm - centre) @ TOWARD_CAMERA
    for height in (5.0, 0.0):
        route = carry_route(graph, palm, q_lifted, centre, TOWARD_CAMERA, height)
        assert route[-1] == graph.home and len(set(route)) == len(route)
        edges = graph.adjacency().tocsr()
        assert all(edges[a, b] > 0 for a, b in zip(route, route[1:]))
        assert (above[route[:-1]] >= height).all()  # what hangs from the hand keeps clear of the target's place
    too_high = carry_route(graph, palm, q_lifted, centre, TOWARD_CAMERA, 10 * np.nanmax(above))
    assert too_high and (above[too_high[:-1]] >= 0.0).all()  # the bar lowered until a path is found


@pytest.mark.parametrize("stride, stops", [(1, [9, 8, 7, 6, 5, 0]), (2, [9, 7, 5, 0]), (3, [9, 6, 5, 0]),
                                           (9, [9, 5, 0])])
def test_the_carry_stops_at_its_entry_every_stride_th_node_the_last_before_home_and_home(stride, stops):
    assert carry_stops([9, 8, 7, 6, 5, 0], stride) == stops
    assert carry_stops([4, 0], stride) == [4, 0] and carry_stops([], stride) == []
    with pytest.raises(ValueError, match="stride >= 1"):
        carry_stops([9, 0], 0)
    with pytest.raises(ConfigError, match="exp13.carry_stride must be at least 1"):
        RunConfig(exp13=Exp13Settings(carry_stride=0)).validate()


def test_a_target_its_own_hand_hides_on_the_way_home_is_no_evidence_of_a_lost_grasp():
    record = {"apertures": [100.0, 100.0, 40.0, 40.0], "commanded_aperture": 100.0, "ious": [0.1],
              "return_nodes": [5, 3, 0], "return_hand_meets": [True, False, True],
              "reflex_active_truth": True, "return_held_truth": [True, True, True],
              "ground_truth": {"red": {"robot_contact": True, "moved": True}}}
    assert score(record, 0.6, 20.0, "red")["agent"] == "weak_grasp"  # as Exps 8-12 judge it
    hidden = {**record, "return_target_seen": [True, False, True]}  # the hand hid it at node 3
    assert score(hidden, 0.6, 20.0, "red")["agent"] == "grasp"
    lost = {**record, "return_hand_meets": [True, False, False], "return_target_seen": [True, False, True]}
    assert score(lost, 0.6, 20.0, "red")["agent"] == "weak_grasp"  # seen away from the hand at home


def test_a_block_seen_apart_from_the_hand_before_it_is_seen_with_it_again_was_not_let_go():
    held, counted = bridged_gaps([True, False, True, False], [True, True, True, True])
    assert list(held) == [True, False, True, False] and list(counted) == [True, False, True, True]
    held, counted = bridged_gaps([False, False], [True, True])  # never with the hand: nothing to bridge
    assert list(counted) == [True, True]
    record = {"apertures": [100.0, 100.0, 40.0, 40.0, 40.0, 40.0], "commanded_aperture": 100.0, "ious": [0.1],
              "return_nodes": [5, 4, 3, 0], "return_hand_meets": [True, False, True, True],
              "return_target_seen": [True, True, True, True],
              "reflex_active_truth": True, "return_held_truth": [True] * 4,
              "ground_truth": {"red": {"robot_contact": True, "moved": True}}}
    assert score(record, 0.6, 20.0, "red")["agent"] == "grasp"  # node 4's stored hand missed the block
    assert score({**record, "return_hand_meets": [True, False, True, False]}, 0.6, 20.0, "red")["agent"] == "weak_grasp"
    shut = {**record, "apertures": [*record["apertures"][:-1], 0.2]}  # the hand shut on nothing at home
    assert score(shut, 0.6, 20.0, "red")["agent"] == "weak_grasp"
    exp12 = {k: v for k, v in record.items() if k != "return_target_seen"}
    assert score(exp12, 0.6, 20.0, "red")["agent"] == "weak_grasp"  # Exps 8-12 judge every node, as the paper


def test_where_the_hand_is_out_of_view_at_home_a_target_seen_there_lies_where_it_fell(small_graph):
    meets, known = np.array([True, True, False]), np.array([True, True, False])
    held, counted = seen_at_home(meets, known, [True, True, False], [True, True, True])
    assert list(held) == [True, True, False] and list(counted) == [True, True, True]  # home counts: not held
    for stored, seen in (([True] * 3, [True] * 3), ([True, True, False], [True, True, False])):
        held, counted = seen_at_home(meets, known, stored, seen)  # the hand seen at home, or the target not
        assert list(held) == list(meets) and list(counted) == list(known)
    graph = small_graph[0]
    stored = np.isfinite(graph.hand_depth_range).all(axis=1)
    out_of_view = int(np.flatnonzero(~stored)[0])  # a node whose hand was out of view, standing for home
    record = {"apertures": [100.0, 100.0, 40.0, 40.0], "commanded_aperture": 100.0, "ious": [0.1],
              "return_nodes": [*map(int, np.flatnonzero(stored)[:2]), out_of_view],
              "return_hand_meets": [True, True, False], "return_target_seen": [True, True, True],
              "reflex_active_truth": True, "return_held_truth": [True, True, False],
              "ground_truth": {"red": {"robot_contact": True, "moved": True}}}
    verdict = score(record, 0.6, 20.0, "red", graph)
    assert verdict["agent"] == verdict["truth"] == "weak_grasp"  # dropped on the last move: seen at home
    held = {**record, "return_target_seen": [True, True, False], "return_held_truth": [True] * 3}
    assert score(held, 0.6, 20.0, "red", graph)["agent"] == "grasp"  # held: out of view with the hand
    del record["return_target_seen"]
    assert score(record, 0.6, 20.0, "red", graph)["agent"] == "grasp"  # Exps 8-12 judge as the paper does


def test_a_hand_shut_on_nothing_at_home_holds_nothing_wherever_the_block_lies(small_graph):
    graph = small_graph[0]
    stored = np.isfinite(graph.hand_depth_range).all(axis=1)
    out_of_view = int(np.flatnonzero(~stored)[0])  # standing for home, where the hand is out of view
    dropped = {"apertures": [100.0, 100.0, 47.0, 47.0, 0.1], "commanded_aperture": 100.0, "ious": [0.1],
               "return_nodes": [*map(int, np.flatnonzero(stored)[:2]), out_of_view],
               "return_hand_meets": [True, True, False], "return_target_seen": [True, True, False],
               "reflex_active_truth": True, "return_held_truth": [True, True, False],
               "ground_truth": {"red": {"robot_contact": True, "moved": True}}}
    verdict = score(dropped, 0.6, 20.0, "red", graph)
    assert verdict["agent"] == verdict["truth"] == "weak_grasp"  # held on the way, not at home
    held = {**dropped, "apertures": [100.0, 100.0, 47.0, 47.0, 46.5], "return_held_truth": [True] * 3}
    assert score(held, 0.6, 20.0, "red", graph)["agent"] == "grasp"  # the fingers stopped at the block's width
    assert score({**dropped, "return_target_seen": None}, 0.6, 20.0, "red", graph)["agent"] == "grasp"  # Exps 8-12
    in_view = {**dropped, "return_nodes": list(map(int, np.flatnonzero(stored)[:3])),  # the hand seen at "home"
               "return_hand_meets": [True, True, True], "return_target_seen": [True, True, True]}
    assert score(in_view, 0.6, 20.0, "red", graph)["agent"] == "weak_grasp"  # shut, though the block meets its image
    assert score({**in_view, "apertures": held["apertures"]}, 0.6, 20.0, "red", graph)["agent"] == "grasp"


def test_each_ingredient_can_be_switched_off_alone():
    for name in approach.INGREDIENTS:
        off = Ingredients().without(name)
        assert not getattr(off, name) and sum(getattr(off, k) for k in approach.INGREDIENTS) == len(approach.INGREDIENTS) - 1
    with pytest.raises(ValueError, match="unknown ingredient"):
        Ingredients().without("luck")


def attempt(outcome: str, start: int, safe: bool) -> dict:
    """A scored attempt's record, as far as the waves read it."""
    pre = {"q": [0.1 * start] * 7, "palm": [1.0, 2.0, 3.0], "direction": [1.0, 0.0, 0.0], "length": 12.0, "path": [0, start],
           "waypoint": 2}
    return {"info": {"start_index": start, "pre_grasp": pre, "servo_residual_px": [0.5 if safe else 9.0]},
            "change_seen_at": None, "stop_index": 3, "grasp": {"agent": outcome},
            "block_poses_after": {"red": [1.0, 0.0, 0.0, 0.0, 0.7, 0.1, 0.8]}}


def test_waves_put_retries_first_grow_what_was_reached_safely_and_end_at_a_grasp_or_the_last_attempt():
    settings = Exp13Settings(attempts=2, wave=3)
    waves = Waves("m", range(4), Ingredients(), settings)
    assert waves.next_wave() == [(0, None), (1, None), (2, None)]
    waves.take(0, attempt("grasp", 5, safe=True))
    waves.take(1, attempt("bump", 6, safe=False))
    waves.take(2, attempt("miss", 7, safe=True))
    assert len(waves.grown) == 2 and waves.done == 1 and waves.tried(1) == (6,)
    retry = ((("red", (1.0, 0.0, 0.0, 0.0, 0.7, 0.1, 0.8)),))
    assert waves.next_wave() == [(1, retry), (2, retry), (3, None)]  # a wave holds `wave` attempts
    for i in (1, 2, 3):
        waves.take(i, attempt("bump", 8 + i, safe=False))
    assert waves.done == 3 and not waves.finished and waves.next_wave() == [(3, retry)]
    waves.take(3, attempt("bump", 12, safe=False))
    assert waves.finished and waves.done == 4 and [len(p["attempts"]) for p in waves.placements()] == [1, 2, 2, 2]
    no_retry = Waves("m", [0], Ingredients().without("retry").without("grow"), settings)
    no_retry.take(*no_retry.next_wave()[0][:1], attempt("bump", 1, safe=True))
    assert no_retry.finished and len(no_retry.grown) == 0


def exp13_inputs(small_graph, trials=2, ablation_placements=1):
    """The reach results Exp 13 reads (Exp 2's boundary, Exp 4's property, the placements), and its config."""
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=trials),
                                 exp13=Exp13Settings(attempts=2, wave=2, ablation_placements=ablation_placements))
    world = TrialWorld(config, graph, ["red"])
    placements = [{"placement": {"red": world.place_blocks(np.random.default_rng([config.seed, 1, i]))["red"]
                                 .translation().tolist()}} for i in range(trials)]
    reach = {"exp2": {"learned_boundary": 0.6}, "exp4": {"chosen": {"mask": "palm", "cell": "mask_and_depth"}},
             "exp7": {"trials": placements}}
    return graph, config, reach


@pytest.fixture(scope="module")
def exp13_run(small_graph, tmp_path_factory):
    graph, config, reach = exp13_inputs(small_graph)
    out = tmp_path_factory.mktemp("exp13")
    return Exp13Experiment(config, graph, reach, out / "exp13", workers=2).run(), out, config, reach


def test_exp13_runs_its_attempts_scores_them_and_reports(exp13_run, small_graph):
    results, out, config, _ = exp13_run
    e = results["exp13"]
    assert e["trials"] == 2 and len(e["placements"]) == 2
    for placement in e["placements"]:
        attempts = placement["attempts"]
        assert 1 <= len(attempts) <= 2
        assert all(a["grasp"]["agent"] != "grasp" for a in attempts[:-1])  # a grasp ends the placement
        for a in attempts:
            assert a["grasp"]["agent"] in ("grasp", "weak_grasp", "palmar_bump", "bump", "miss")
            assert a["commanded_aperture"] == 100.0 and a["stop_at_reflex"] == config.grasp.reflex_drop_percent
            assert a["past_own_hand"]  # a change judged where its own hand leaves the block visible
            assert a["prompt_moves"]  # each move started as the last one's percept was taken
            assert len(a["return_target_seen"]) == len(a["return_nodes"])
            if a.get("carry_path"):  # a way home with the block in hand, kept for its replay
                assert a["carry_path"][-1] == small_graph[0].home and len(a["carry"]) == len(config.exp13.lift_points_m)
                assert "carry_joint_speeds" not in a  # at the agent's speed, as by default
        for a in attempts:  # the target seen whole: its silhouette holds its colour mask's largest part
            if a["objects"]:
                assert a["objects"][0]["body_pixels"] >= 0.5 * a["objects"][0]["mask_pixels"]
        if len(attempts) == 2:  # the retry starts where the first attempt left the block, from another start
            np.testing.assert_allclose(attempts[1]["placement"]["red"], attempts[0]["block_poses_after"]["red"][4:],
                                       atol=0.1)  # once it has come to rest
            if "start_index" in attempts[0]["info"] and "start_index" in attempts[1]["info"]:
                assert attempts[1]["info"]["start_index"] != attempts[0]["info"]["start_index"]
    # the roll chosen from the finger line seen, held at every waypoint of the approach
    rolled = [a for p in e["placements"] for a in p["attempts"] if a["info"].get("roll")]
    assert rolled
    for a in rolled:
        servoed = a["extra"][-len(a["info"]["servo_steps"]):]  # (a grown start, before them, keeps its own)
        assert a["w2"] == a["info"]["roll"]["w2"] and all(q[ROLL] == a["w2"] for q in servoed)
        # along the axis that the roll showed, at most axis_checks starts looked at for each start approached
        e13 = config.exp13
        assert 1 <= a["info"]["axis_checks"] <= e13.axis_checks * (e13.reach_checks + 1)
        assert 0 <= a["info"]["starts_out_of_reach"] <= e13.reach_checks + 1
        # the plan's waypoints off the graph: a grown node's own, then the goals'
        assert len(a["extra"]) == (a["info"]["start"] == "grown node") + len(a["info"]["servo_steps"])
        assert np.linalg.norm(a["info"]["pre_grasp"]["direction"]) == pytest.approx(1.0)
    assert set(e["ablation"]) == {"placements", "all_on", *approach.INGREDIENTS}
    assert e["ablation"]["retry"]["attempts_per_trial"] == 1.0
    write_exp13_outputs(results, out / "exp13", config)
    collected = collect_results(out, config)
    assert set(collected["exp13"]) >= {"reach", "outcomes", "agreement_with_truth", "attempts_per_trial", "trials",
                                       "ablation"}
    assert set(collected["exp13"]["reach"]) == {"l", "m", "r"}
    report = report_markdown(collected, {}, {})
    assert "Experiment 13, beyond the paper" in report and "without servo" in report


def test_exp13_on_one_worker_repeats_its_run_on_two_exactly(exp13_run, small_graph, tmp_path):
    """Its placements only: the ablation's rows are more placements through the same pool, and would
    double the suite's longest test."""
    first = exp13_run[0]["exp13"]
    graph, config, reach = exp13_inputs(small_graph, ablation_placements=0)
    again = Exp13Experiment(config, graph, reach, tmp_path / "exp13", workers=1).run()["exp13"]

    def outcomes(e):
        return [[(a["grasp"]["agent"], a["grasp"]["truth"], a["extra"]) for a in p["attempts"]] for p in e["placements"]]
    assert outcomes(again) == outcomes(first)
    keys = ("reach", "outcomes", "truth_outcomes", "attempts_per_trial", "grown_nodes")
    assert {k: again[k] for k in keys} == {k: first[k] for k in keys}


def test_an_exp13_placement_replays_attempt_by_attempt(exp13_run, small_graph, tmp_path):
    results, out, config, _ = exp13_run
    graph_path = small_graph[1]
    shutil.copy(graph_path, out / "graph.npz")
    (out / "exp13" / "config.yaml").write_text(dump_config(config))
    (out / "exp13" / "exp13.json").write_text(json.dumps(results))
    for attempt in results["exp13"]["placements"][0]["attempts"]:  # the roll is replayed with the rest
        assert replay_plan(attempt).w2 == attempt["w2"] and replay_plan(attempt).past_own_hand
        assert replay_plan(attempt).carry_path == attempt.get("carry_path", []) and replay_plan(attempt).prompt_moves
    seen = replay(out, "exp13/0", tmp_path / "exp13.html")
    assert seen["outcome"] == seen["saved_outcome"]
    assert (tmp_path / "exp13.html").stat().st_size > 1000


def test_the_carrys_joint_speeds_are_none_or_seven_positive_ones():
    """(That the published limits are the model's: test_models, the joints' velocity limits.)"""
    RunConfig(exp13=Exp13Settings(carry_joint_speeds=[])).validate()
    RunConfig(exp13=Exp13Settings(carry_joint_speeds=[1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0])).validate()
    for bad in ([1.5] * 6, [1.5] * 6 + [0.0], [1.5] * 6 + [float("inf")]):
        with pytest.raises(ConfigError, match="exp13.carry_joint_speeds must be empty or 7 positive speeds"):
            RunConfig(exp13=Exp13Settings(carry_joint_speeds=bad)).validate()
