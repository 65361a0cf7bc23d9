"""Experiment 1: the babbled PPS graph, checked against ground truth, its file, and resuming."""
import dataclasses
import zipfile

import numpy as np
import pytest

from pps_drake.agent.graph import GraphFileError, PPSGraph, chain_edges, edge_lengths, heuristic_edges
from pps_drake.config import BabbleSettings, RunConfig
from pps_drake.experiments.babble import Babbler, babble, checkpoint_path


def test_babbling_steps_follow_eq_9(truth, monkeypatch):
    babbler = Babbler(truth, 0.1, 2.0, 10)
    monkeypatch.setattr(babbler, "rejection", lambda a, b: None)  # the proposal distribution itself
    rng = np.random.default_rng(0)
    q = np.array(truth.config.home_q)
    steps = np.array([babbler.step(q, rng) - q for _ in range(6000)])
    lower, upper = truth.joint_limits()
    assert np.allclose(steps.std(axis=0), 0.1 * (upper - lower), rtol=0.05)
    assert np.all(np.abs(steps.mean(axis=0)) < 4 * 0.1 * (upper - lower) / np.sqrt(len(steps)))


def test_every_node_and_chain_edge_is_safe_and_the_palm_in_view(small_graph, truth):
    graph, _, config = small_graph
    assert graph.n_nodes == 120 and graph.n_chain_edges == 119
    assert np.allclose(graph.q[0], config.world.home_q) and graph.home == 0
    lower, upper = truth.joint_limits()
    for q in graph.q:
        assert np.all(q >= lower) and np.all(q <= upper)
        assert truth.config_collision_free(q)
        assert truth.in_view(truth.palm_uv_depth(q), config.babble.view_margin_px)[0]
    for i, j in graph.edges[: graph.n_chain_edges]:
        assert j == i + 1 and truth.segment_collision_free(graph.q[i], graph.q[j])
    assert sum(graph.meta["rejections"].values()) > 0


def test_mu_e_rule_equals_a_brute_force_check():
    rng = np.random.default_rng(1)
    q = np.cumsum(rng.normal(0, 0.3, (150, 7)), axis=0)
    chain = chain_edges(len(q))
    mu = edge_lengths(q, chain).mean()
    added = heuristic_edges(q, mu, chain)
    brute = {(i, j) for i in range(len(q)) for j in range(i + 1, len(q))
             if np.linalg.norm(q[i] - q[j]) < mu and j != i + 1}
    assert {tuple(e) for e in added.tolist()} == brute


def test_graph_edges_and_paths(small_graph):
    graph, _, _ = small_graph
    lengths = graph.lengths
    mu = graph.mean_chain_edge_length
    assert np.all(lengths[graph.n_chain_edges:] < mu)
    path = graph.shortest_path(graph.home, graph.n_nodes - 1)
    assert path[0] == graph.home and path[-1] == graph.n_nodes - 1
    steps = set(map(tuple, np.sort(np.array([path[:-1], path[1:]]).T, axis=1).tolist()))
    assert steps <= set(map(tuple, graph.edges.tolist()))
    along = sum(np.linalg.norm(graph.q[a] - graph.q[b]) for a, b in zip(path[:-1], path[1:]))
    assert along <= sum(lengths[: graph.n_chain_edges]) + 1e-9  # no longer than the chain itself
    summary = graph.summary()
    assert summary["total_edges"] == summary["chain_edges"] + summary["heuristic_edges_added"]


def test_intersections_with_all_nodes_equal_an_unpacked_check(small_graph):
    graph, _, _ = small_graph
    target = graph.hand_mask(5)
    depth = graph.hand_depth_range[5]
    hits = graph.intersecting_nodes(target, depth, kind="palm")
    for i in range(graph.n_nodes):
        assert hits["mask"][i] == bool(np.any(graph.palm_mask(i) & target))
        lo, hi = graph.palm_depth_range[i]
        assert hits["depth"][i] == bool(lo <= depth[1] and hi >= depth[0])
    mask, depth_range = graph.swept_edge(0, 1)
    assert np.all(mask[graph.hand_mask(0)]) and np.all(mask[graph.hand_mask(1)])
    assert depth_range[0] <= np.nanmin(graph.hand_depth_range[[0, 1], 0])


def test_save_load_round_trip(small_graph, tmp_path):
    graph, _, _ = small_graph
    path = graph.save(tmp_path / "g.npz")
    loaded = PPSGraph.load(path)
    for key in ("q", "aperture", "edges", "palm_masks", "hand_masks", "palm_center", "hand_center", "home_rgb"):
        assert np.array_equal(getattr(loaded, key), getattr(graph, key), equal_nan=key.endswith("center"))
    assert np.allclose(loaded.palm_depth_range, graph.palm_depth_range, equal_nan=True)
    assert loaded.summary() == graph.summary()


def test_bad_graph_files_are_one_line_errors(small_graph, tmp_path):
    _, path, _ = small_graph
    cases = {"missing": tmp_path / "nope.npz", "truncated": tmp_path / "cut.npz", "foreign": tmp_path / "other.npz",
             "text": tmp_path / "text.npz"}
    cases["truncated"].write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    np.savez(cases["foreign"], x=np.zeros(3))
    cases["text"].write_text("not a graph")
    words = {"missing": "not found", "truncated": "truncated or corrupt", "foreign": "not a pps_drake graph",
             "text": "truncated or corrupt"}
    for name, bad in cases.items():
        with pytest.raises(GraphFileError) as error:
            PPSGraph.load(bad)
        assert words[name] in str(error.value) and "\n" not in str(error.value)


def test_wrong_shapes_are_named(small_graph, tmp_path):
    _, path, _ = small_graph
    with np.load(path) as archive:
        arrays = {k: archive[k] for k in archive.files}
    arrays["q"] = arrays["q"][:, :6]
    bad = tmp_path / "shape.npz"
    np.savez(bad, **arrays)
    with pytest.raises(GraphFileError, match="'q' has shape"):
        PPSGraph.load(bad)


def test_an_interrupted_run_resumes_to_the_same_graph(tmp_path):
    config = RunConfig(seed=3, babble=BabbleSettings(nodes=90, checkpoint_every=25))
    whole = babble(dataclasses.replace(config, babble=dataclasses.replace(config.babble, checkpoint_every=1000)),
                   tmp_path / "whole.npz")
    out = tmp_path / "resumed.npz"
    assert babble(config, out, stop_after=50) is None
    assert checkpoint_path(out).exists() and not out.exists()
    done = []
    resumed = babble(config, out, progress_callback=lambda d, n: done.append(d))
    assert done[0] > 50  # finished nodes were not redone
    assert not checkpoint_path(out).exists()
    for key in ("q", "edges", "palm_masks", "hand_masks", "palm_center", "hand_center"):
        assert np.array_equal(getattr(resumed, key), getattr(whole, key), equal_nan=True), key


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    config = RunConfig(seed=3, babble=BabbleSettings(nodes=60, checkpoint_every=20))
    out = tmp_path / "g.npz"
    assert babble(config, out, stop_after=40) is None  # the first checkpoint: 40 nodes (the self-model frames)
    with pytest.raises(Exception, match="belongs to another run"):
        babble(dataclasses.replace(config, seed=4), out)
    with zipfile.ZipFile(checkpoint_path(out)) as archive:
        assert "fingerprint.npy" in archive.namelist()
