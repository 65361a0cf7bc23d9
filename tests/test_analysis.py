"""The analysis layer on a small graph: estimators against known maps, edges, percepts, the command."""
import json

import numpy as np
import pytest

from pps_drake.analysis.checks import edge_safety, perception_check
from pps_drake.analysis.jacobians import (
    neighbour_fits,
    output_angles_deg,
    rel_frobenius_error,
    step_error,
    true_jacobians,
)
from pps_drake.analysis.study import analyze


def test_the_neighbour_estimator_recovers_a_linear_map_exactly(small_graph):
    graph, _, _ = small_graph
    J = np.random.default_rng(0).normal(0, 20, (7, 3))
    fits, used = neighbour_fits(graph, graph.q @ J)
    determined = used >= 7
    assert determined.sum() > 10
    assert np.allclose(fits[determined], J, atol=1e-8)
    assert np.allclose(rel_frobenius_error(fits[determined], np.repeat(J[None], determined.sum(), 0)), 0, atol=1e-9)
    assert np.allclose(output_angles_deg(fits[determined], np.repeat(J[None], determined.sum(), 0)), 0, atol=1e-4)
    exact = step_error(fits[determined], np.repeat(J[None], determined.sum(), 0), np.random.default_rng(1))
    assert np.allclose(exact, 0, atol=1e-9)


def test_true_jacobians_are_in_the_agents_units(small_graph, truth):
    graph, _, _ = small_graph
    J = true_jacobians(graph, truth, 100.0)
    assert J.shape == (graph.n_nodes, 7, 3)
    assert np.allclose(J[3], truth.image_jacobian(graph.q[3]).T * np.array([1.0, 1.0, 100.0]))


def test_babbled_chain_edges_are_all_safe(small_graph, truth):
    graph, _, _ = small_graph
    edges, safe = edge_safety(graph, truth)
    assert edges["chain_safe_fraction"] == 1.0 and safe.shape == (len(graph.edges),)
    assert 0.0 <= edges["heuristic_safe_fraction"] <= 1.0


def test_palm_percept_matches_the_markers_label_region(small_graph, truth):
    graph, _, config = small_graph
    largest = int(np.argmax(np.unpackbits(graph.palm_masks, axis=1).sum(axis=1)))  # the marker most fully in view
    check = perception_check(graph, config.world, truth, np.array([largest]))
    assert check["palm_iou"]["p50"] > 0.95
    assert check["center_error_px"]["p50"] < 1.5


def test_analyze_writes_the_study(small_graph, tmp_path):
    _, path, _ = small_graph
    results = analyze(path, tmp_path, perception_nodes=20)
    written = json.loads((tmp_path / "analysis.json").read_text())
    assert set(written) >= {"jacobian", "edges", "perception"}
    assert set(written["jacobian"]["paper"]) >= {"rel_frobenius_error", "step_error_10px", "output_angle_deg"}
    assert set(written["edges"]) >= {"chain_safe_fraction", "heuristic_safe_fraction"}
    assert set(written["jacobian"]) >= {"rel_frobenius_error", "oracle_rel_frobenius_error", "step_residual_px"}
    assert set(written["perception"]) >= {"palm_iou", "hand_iou", "center_error_px"}
    with np.load(tmp_path / "analysis_nodes.npz") as arrays:
        assert arrays["true_jacobian"].shape == arrays["paper_jacobian"].shape == (results["jacobian"]["nodes"], 7, 3)
    assert (tmp_path / "analysis.md").read_text().startswith("# What the agent learned")
    assert (tmp_path / "jacobian_errors.png").stat().st_size > 0
    assert set(written["jacobian"]) >= {"paper_by_graph_size", "paper_by_neighbour_distance", "paper_by_neighbour_count",
                                        "small_moves", "end_to_end_step_px"}


def test_central_differences_recover_a_linear_map_and_are_second_order():
    from pps_drake.agent.jacobian import central_difference_jacobian
    J = np.random.default_rng(3).normal(0, 20, (7, 3))
    q0 = np.zeros(7)
    assert np.allclose(central_difference_jacobian(q0, lambda q: q @ J, 0.05), J)
    curved = lambda q: q @ J + 3.0 * q[0] ** 3 * np.ones(3)  # d/dq0 at 0 is J[0]; the error is delta^2
    error = {d: np.abs(central_difference_jacobian(q0, curved, d)[0] - J[0]).max() for d in (0.04, 0.02)}
    assert error[0.02] == pytest.approx(error[0.04] / 4, rel=1e-6)


def test_a_joint_seen_on_one_side_only_gets_the_one_sided_difference():
    from pps_drake.agent.jacobian import central_difference_jacobian
    J = np.random.default_rng(4).normal(0, 20, (7, 3))

    def observe(q):  # the palm lost beyond q0 = 0.02 and wherever q1 moves at all
        return np.full(3, np.nan) if q[0] > 0.02 or abs(q[1]) > 1e-9 else q @ J
    central = central_difference_jacobian(np.zeros(7), observe, 0.05)
    rows = central_difference_jacobian(np.zeros(7), observe, 0.05, one_sided=True)
    assert np.isnan(central[:2]).all() and np.allclose(central[2:], J[2:])
    assert np.allclose(rows[0], J[0])  # the backward difference, against the palm seen at q
    assert np.isnan(rows[1]).all() and np.allclose(rows[2:], J[2:])  # both sides lost: still unknown


def test_small_moves_beat_the_paper_estimator(small_graph, truth):
    from pps_drake.agent import reach
    from pps_drake.analysis.jacobians import jacobian_study
    from pps_drake.sim.probe import SmallMoveProber
    graph, _, config = small_graph
    scale = reach.depth_scale(graph, truth.fx, 0.0)
    summary, _ = jacobian_study(graph, truth, scale, probe=SmallMoveProber(config, graph.self_model, scale),
                                probe_nodes=15)
    moves = summary["small_moves"]
    assert moves["rel_frobenius_error"]["p50"] < 0.15
    assert moves["rel_frobenius_error"]["p50"] < moves["paper_on_same_nodes_rel_frobenius_error"]["p50"] / 3
