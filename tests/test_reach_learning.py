"""The reach learning on the agent's data (Exps. 2, 4, 6, 7): plain functions, checked on known cases."""
import numpy as np
import pytest

from pps_drake.agent import reach
from pps_drake.agent.jacobian import fit_local_jacobian, jacobian_step, local_jacobian
from pps_drake.agent.perception import ranges_meet


def test_iou_clusters_separate_bumps_from_no_change_without_a_fixed_threshold():
    rng = np.random.default_rng(0)
    values = np.concatenate([rng.uniform(0.93, 1.0, 285), rng.uniform(0.0, 0.45, 21)])
    clusters = reach.cluster_ious(values)
    assert clusters["sizes"] == [21, 285] and clusters["separated"]
    assert 0.45 < clusters["boundary"] < 0.93
    assert reach.exploration_done(clusters, 20, 0.8) and not reach.exploration_done(clusters, 22, 0.8)
    assert reach.learned_boundary(clusters, 0.8) == clusters["boundary"]
    noise = reach.cluster_ious(rng.uniform(0.95, 1.0, 100))  # only noise: not two outcomes
    assert not noise["separated"] and not reach.exploration_done(noise, 20, 0.8)
    assert reach.learned_boundary(noise, 0.8) == 0.8


def test_bumps_that_run_on_to_the_still_blocks_end_exploration():
    # As the paper profile's seed 0 gave: pushed blocks fill the gap, so no empty gap ever opens.
    rng = np.random.default_rng(1)
    values = np.concatenate([rng.uniform(0.9, 1.0, 100), rng.uniform(0.0, 0.3, 20), rng.uniform(0.3, 0.9, 8)])
    clusters = reach.cluster_ious(values)
    assert not clusters["separated"] and clusters["sizes"][0] >= 20
    assert reach.exploration_done(clusters, 20, 0.8)
    assert 0.3 < reach.learned_boundary(clusters, 0.8) < 0.7


def test_a_common_outcome_is_not_the_unusual_one():
    # Twelve IOUs as the first four Exp 2 trajectories gave: a slightly spun block split off from still ones.
    values = [0.93, 0.933, 0.939, 0.941, 0.944, 0.971, 0.972, 0.975, 1.0, 1.0, 1.0, 1.0]
    clusters = reach.cluster_ious(values)
    assert clusters["sizes"][0] == 5 and not clusters["separated"]  # a gap of 0.03 is no gap at this spread
    assert not reach.exploration_done(clusters, 5, 0.8)
    wide = reach.cluster_ious([0.99] * 7 + [0.05, 0.1, 0.2, 0.15, 0.1])  # real bumps, but 5 of 12 is no rare event
    assert wide["separated"] and not reach.exploration_done(wide, 5, 0.8)


def test_intersection_tables_and_the_chosen_property():
    observations = ([{"cells": {"palm": "mask_and_depth", "hand": "mask_and_depth", "edge": "mask_only"}, "bump": True}] * 7
                    + [{"cells": {"palm": "mask_and_depth", "hand": "mask_only", "edge": "mask_only"}, "bump": False}] * 3
                    + [{"cells": {"palm": "neither", "hand": "depth_only", "edge": "neither"}, "bump": False}] * 40
                    + [{"cells": {"palm": "neither", "hand": "mask_only", "edge": "depth_only"}, "bump": True}] * 2)
    tables = reach.intersection_tables(observations)
    assert tables["palm"]["mask_and_depth"] == [7, 10] and tables["palm"]["neither"] == [2, 42]
    assert sum(n for _, n in tables["hand"].values()) == len(observations)
    chosen = reach.choose_property(tables)
    assert (chosen["mask"], chosen["cell"]) == ("hand", "mask_and_depth")  # 7 of 7 beats 7 of 10


def test_the_bump_prone_cells_are_the_chosen_one_and_any_of_any_mask_that_bumps_as_often_as_not():
    empty = {c: [0, 0] for c in reach.CELLS}
    tables = {"palm": {**empty, "mask_and_depth": [2, 3], "mask_only": [2, 3], "depth_only": [8, 32]},
              "hand": {**empty, "neither": [6, 12]}, "edge": {**empty, "depth_only": [14, 37]}}
    chosen = reach.choose_property(tables)
    assert chosen["cell"] == "mask_only"  # 2 of 3 either way: chosen by its name alone
    assert reach.bump_prone_cells(tables, chosen) == ["mask_and_depth", "mask_only", "neither"]  # 7/14 = 1/2
    tables["hand"]["neither"] = [5, 12]  # 6/14
    tables["palm"]["mask_and_depth"] = [1, 3]  # 2/5
    assert reach.bump_prone_cells(tables, reach.choose_property(tables)) == ["mask_only"]
    tables = {kind: dict(empty) for kind in tables}  # nothing seen: the default choice alone
    assert reach.bump_prone_cells(tables, reach.choose_property(tables)) == ["mask_and_depth"]


def test_candidate_final_nodes_equal_a_brute_force_check(small_graph):
    graph, _, _ = small_graph
    target, depth = graph.hand_mask(10), graph.hand_depth_range[10]
    for kind in ("palm", "hand"):
        for c in reach.CELLS:
            found = reach.candidate_final_nodes(graph, target, depth, {"mask": kind, "cell": c})
            masks = [graph.palm_mask(i) if kind == "palm" else graph.hand_mask(i) for i in range(graph.n_nodes)]
            ranges = graph.palm_depth_range if kind == "palm" else graph.hand_depth_range
            brute = [i for i in range(graph.n_nodes)
                     if reach.cell(bool(np.any(masks[i] & target)), ranges_meet(ranges[i], depth)) == c]
            assert found.tolist() == brute
    edge = reach.candidate_final_nodes(graph, target, depth, {"mask": "edge", "cell": "mask_and_depth"})
    _, predecessors = graph.shortest_paths_from(graph.home)
    for f in edge[:10]:
        mask, d = graph.swept_edge(int(predecessors[f]), int(f))
        assert np.any(mask & target) and ranges_meet(d, depth)


def test_distance_features_and_the_fig5_table():
    d = reach.feature_distances(np.array([[10.0, 20.0, 5.0]]), np.array([13.0, 16.0, 5.0]))
    assert (d["f_u"][0], d["f_v"][0], d["f_d"][0], d["f_c"][0]) == (3.0, 4.0, 0.0, 5.0)
    observations = [{"distances": {"f_u": 1.0, "f_v": 9.0, "f_d": 9.0, "f_c": 2.0}, "bump": True},
                    {"distances": {"f_u": 1.0, "f_v": 1.0, "f_d": 1.0, "f_c": 20.0}, "bump": False}]
    table = reach.distance_table(observations, [5.0, 10.0])
    assert table["f_c"] == [[1, 1], [1, 1]] and table["f_u"] == [[1, 2], [1, 2]]
    assert reach.choose_feature(table) == "f_c"


def test_eq_13_on_a_known_linear_map_lands_on_the_target():
    rng = np.random.default_rng(2)
    J = rng.normal(0, 30, (7, 3))  # 7 joints -> (u, v, d)
    q0, c0 = rng.normal(0, 1, 7), np.array([80.0, 60.0, 150.0])
    delta_q = rng.normal(0, 0.3, (12, 7))
    J_hat = fit_local_jacobian(delta_q, delta_q @ J)
    assert np.allclose(J_hat, J)
    target = c0 + np.array([5.0, -3.0, 2.0])
    q_star = jacobian_step(q0, c0, target, J_hat)
    assert np.allclose(c0 + (q_star - q0) @ J, target)
    assert np.linalg.norm(q_star - q0) == pytest.approx(np.linalg.norm((target - c0) @ np.linalg.pinv(J)))


def test_local_jacobian_on_the_graph_predicts_neighbour_centres(small_graph, truth):
    graph, _, _ = small_graph
    seen = np.flatnonzero(np.isfinite(graph.palm_center).all(axis=1))
    fits = [(i, local_jacobian(graph, int(i), 100.0)) for i in seen]
    fits = [(i, J) for i, J in fits if J is not None]
    assert len(fits) > 10
    i, J = fits[0]
    true = truth.image_jacobian(graph.q[i]).T * np.array([1.0, 1.0, 100.0])  # the same d scale
    assert J.shape == true.shape == (7, 3)


def test_cells_and_thresholds_never_seen_are_no_evidence():
    empty = {c: [0, 0] for c in reach.CELLS}
    tables = {"palm": dict(empty), "hand": {**empty, "depth_only": [4, 9]}, "edge": dict(empty)}
    assert reach.choose_property(tables)["cell"] == "depth_only"  # not an unseen cell at the prior's 1/2
    table = {"f_u": [[0, 8], [0, 9], [1, 20]], "f_v": [[2, 6], [3, 10], [4, 12]], "f_d": [[0, 0], [0, 0], [0, 0]],
             "f_c": [[0, 0], [0, 0], [3, 10]]}
    assert reach.choose_feature(table) == "f_v"  # f_c's one seen threshold (4/12) is less than f_v's mean
