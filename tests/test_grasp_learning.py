"""The agent's grasp learning on arrays (pps_drake/grasp.py): what each function of section 5 concludes."""
import cv2
import numpy as np
import pytest

from pps_drake.agent import grasp


def test_the_reflex_is_sensed_as_an_unbidden_drop_of_aperture_that_stays():
    commanded = np.full(6, 100.0)
    assert grasp.reflex_activated([100, 100, 100, 46, 45, 45], commanded, 20.0)  # closed on a block
    assert grasp.reflex_activated([100, 100, 0, 0, 0, 0], commanded, 20.0)  # closed on nothing
    assert not grasp.reflex_activated([100, 99, 97, 100, 100, 100], commanded, 20.0)  # a finger nudged
    assert not grasp.reflex_activated([100, 100, 50, 100, 100, 100], commanded, 20.0)  # reopened: no fixed point
    assert grasp.reflex_activated([100, 100, 77, 77, 87, 70, 64], np.full(7, 100.0), 20.0)  # held at a slant
    # a narrow command is not a drop: only the unbidden part counts
    assert not grasp.reflex_activated([25, 25, 25], np.full(3, 25.0), 20.0)
    assert grasp.reflex_activated([25, 25, 0], np.full(3, 25.0), 20.0)


@pytest.mark.parametrize("activated, changed, held, expected", [
    (True, True, [True, True, True], "grasp"),
    (True, True, [True, False, False], "weak_grasp"),
    (True, True, [False, False, False], "palmar_bump"),
    (False, True, [True, False], "bump"),  # the hand passing over the block is no grasp without the reflex
    (False, False, [False], "miss"),
    (True, False, [], "miss"),
])
def test_outcomes_follow_section_5_1_1(activated, changed, held, expected):
    assert grasp.classify_outcome(activated, changed, held) == expected


def test_return_intersections_match_a_per_node_check(small_graph):
    graph, _, _ = small_graph
    rng = np.random.default_rng(0)
    nodes = rng.choice(graph.n_nodes, 12, replace=False)
    masks = np.array([graph.hand_mask(int(n)) if k % 2 else np.roll(graph.hand_mask(int(n)), 60, axis=1)
                      for k, n in enumerate(nodes)])
    ranges = np.array([graph.hand_depth_range[int(n)] + (0.0 if k % 3 else 5.0) for k, n in enumerate(nodes)])
    fast = grasp.return_intersections(graph, list(nodes), masks, ranges)
    for k, n in enumerate(nodes):
        mask_meets = bool((graph.hand_mask(int(n)) & masks[k]).any())
        lo, hi = graph.hand_depth_range[int(n)]
        depth_meets = bool(lo <= ranges[k][1] and hi >= ranges[k][0])
        assert fast[k] == (mask_meets and depth_meets)


def test_an_object_beside_the_hand_meets_it_only_within_the_border(small_graph):
    """Exp 13: a block held behind the hand shows only beside the hand mask; grown by border_px it meets."""
    graph, _, _ = small_graph
    n = int(np.flatnonzero(graph.hand_masks.any(axis=1))[0])
    hand = graph.hand_mask(n)
    distance = cv2.distanceTransform((~hand).astype(np.uint8), cv2.DIST_L2, 5)  # px to the hand mask
    beside, farther = (distance > 0) & (distance <= 3), distance > 8
    depth = np.array([graph.hand_depth_range[n]] * 2)
    assert not grasp.return_intersections(graph, [n, n], np.array([beside, farther]), depth).any()
    assert grasp.return_intersections(graph, [n, n], np.array([beside, farther]), depth, 4).tolist() == [True, False]
    assert not grasp.return_intersections(graph, [n], beside[None], depth[:1] + 5.0, 4)[0]  # depth still counts


def test_cosines_are_discretised_to_the_nearest_level_and_tabulated():
    assert grasp.discretize_cosine(0.8) == 1.0
    assert grasp.discretize_cosine(-0.3) == -0.5
    assert grasp.discretize_cosine(0.2) == 0.0
    assert grasp.discretize_cosine(float("nan")) is None
    right, down = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    parallel = {v: right for v in grasp.VECTORS[:-1]} | {"o": down}  # all along, the axis across
    crooked = {v: (right if k % 2 else down) for k, v in enumerate(grasp.VECTORS[:-1])} | {"o": right}
    tables = grasp.cosine_tables([parallel, parallel, crooked], [True, True, False])
    assert tables["g_p,g_f"]["1.0"] == [2, 2] and tables["g_p,g_f"]["0.0"] == [0, 1]
    assert tables["g_f,o"]["0.0"] == [2, 2]
    assert sum(n for _, n in tables["m_pf,o"].values()) == 3
    criterion = grasp.approach_criterion(tables)
    assert criterion["motion_cosine"] == 1.0 and criterion["axis_abs_cosine"] == 0.0


def test_the_axis_is_a_line_with_a_fixed_sense():
    assert np.allclose(grasp.oriented_axis([0.6, -0.8]), [-0.6, 0.8])
    assert np.allclose(grasp.oriented_axis([-1.0, 0.0]), [1.0, 0.0])


def test_the_aligned_candidate_has_its_gripper_across_the_axis(small_graph):
    graph, _, _ = small_graph
    seen = np.flatnonzero(np.isfinite(graph.palm_center).all(axis=1) & np.isfinite(graph.hand_center).all(axis=1))
    axis = np.array([0.0, 1.0])
    best = grasp.aligned_candidate(graph, seen, axis)
    g = graph.palm_center[seen, :2] - graph.hand_center[seen, :2]
    cosines = np.abs(g[:, 1]) / np.linalg.norm(g, axis=1)
    assert best == seen[int(np.argmin(cosines))]
    assert grasp.aligned_candidate(graph, np.array([], int), axis) is None


def test_eq_15_moves_back_against_the_gripper_vector_in_the_image():
    rng = np.random.default_rng(3)
    jacobian = rng.normal(size=(7, 3))  # delta-c = delta-q J (the paper's layout)
    q_final = rng.normal(size=7)
    g = np.array([3.0, 4.0])
    q_pre = grasp.preshape_configuration(q_final, g, 10.0, jacobian)
    assert np.allclose((q_pre - q_final) @ jacobian, [-6.0, -8.0, 0.0])


def test_the_w2_search_keeps_the_run_around_the_start_and_examples_are_nearest_by_six_joints():
    values = np.array([-0.4, -0.2, 0.0, 0.2, 0.4, 0.6])
    assert grasp.succeeding_range(values, [True, False, True, True, True, False], 3) == (0.0, 0.4)
    examples = [{"q_final": [0, 0, 0, 0, 0, 0, 3.0]}, {"q_final": [1, 1, 1, 1, 1, 1, -3.0]}]
    assert grasp.nearest_example(np.array([0.1, 0, 0, 0, 0, 0, -3.0]), examples) == 0  # w2 does not count
    assert grasp.nearest_example(np.zeros(7), []) is None
    assert np.allclose(grasp.with_wrist(np.zeros((3, 7)), 1.5)[:, 6], 1.5)


def test_the_aperture_with_the_most_activations_is_kept():
    assert grasp.choose_aperture({0.0: 0.0, 50.0: 0.2, 100.0: 0.2}) == 100.0
    assert grasp.choose_aperture({0.0: 0.0, 50.0: 0.3, 100.0: 0.2}) == 50.0


def test_nodes_without_a_stored_hand_percept_are_left_out(small_graph):
    graph, _, _ = small_graph
    unseen = np.flatnonzero(~np.isfinite(graph.hand_depth_range).all(axis=1))
    seen = np.flatnonzero(np.isfinite(graph.hand_depth_range).all(axis=1))
    assert len(unseen) and len(seen)
    nodes = [int(seen[0]), int(unseen[0]), int(seen[1])]
    known = grasp.stored_hand_seen(graph, nodes)
    assert known.tolist() == [True, False, True]
    # the unseen node cannot meet the object; without the rule a real grasp would pass for a weak one
    assert grasp.classify_outcome(True, True, [True, False, True]) == "weak_grasp"
    assert grasp.classify_outcome(True, True, [True, False, True], known) == "grasp"
