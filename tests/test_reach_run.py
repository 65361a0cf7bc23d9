"""The Exps. 2-7 sequence: exploration's stopping rule, per-trial checkpoints, resuming, the written results.

Real trials take minutes (tests/test_trials.py runs a few); here `ReachWorld.trial` is replaced by a
deterministic stand-in that returns what a trial records, so that the sequence itself can be checked.
"""
import dataclasses
import json

import numpy as np
import pytest

from pps_drake.config import ReachSettings
from pps_drake.perception import pack_masks
from pps_drake.trials import ReachExperiments, ReachWorld, write_reach_outputs


class Interrupt(Exception):
    pass


def synthetic_trial(calls, stop_after=None):
    def trial(self, poses, choose, aperture=100.0):
        calls.append(1)
        if stop_after is not None and len(calls) > stop_after:
            raise Interrupt()
        plan = self.plan(choose([]))
        n_f, info = plan.n_f, plan.info
        rng = np.random.default_rng(n_f)
        graph = self.graph
        ious = [float(rng.choice([rng.uniform(0.0, 0.3), rng.uniform(0.95, 1.0)], p=[0.3, 0.7])) for _ in poses]
        path = graph.shortest_path(graph.home, n_f)
        mask = graph.hand_mask(n_f)
        return {"placement": {c: X.translation().tolist() for c, X in poses.items()}, "path": path, "n_f": n_f,
                "q_f_star": None, "info": info, "n_waypoints": len(path) - 1, "executed_path": path,
                "stop_index": len(path) - 1, "change_seen_at": len(path) - 1, "occlusion_reruns": 0,
                "object_hues": [0.0] * len(poses), "ious": ious,
                "object_masks": [pack_masks(mask[None])[0].tolist() for _ in poses],
                "objects": [{"mask_pixels": int(mask.sum()), "depth_range": [1.0, 1.2], "center": [80.0, 60.0, 1.1],
                             "axis": [1.0, 0.0]} for _ in poses],
                "ground_truth": {c: {"robot_contact": v < 0.5, "hand_contact": v < 0.5, "touched_by": [],
                                     "moved_m": 0.0, "tilt_deg": 0.0, "moved": v < 0.5}
                                 for c, v in zip(poses, ious)},
                "sim_time": 1.0}
    return trial


def test_the_sequence_checkpoints_and_resumes_to_the_same_results(small_graph, tmp_path, monkeypatch):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=3, exp2_min_bumps=4, exp2_max_trajectories=40))
    whole_calls = []
    monkeypatch.setattr(ReachWorld, "trial", synthetic_trial(whole_calls))
    whole = ReachExperiments(config, graph, tmp_path / "whole").run()
    assert whole["exp2"]["cluster_sizes"]["bump"] >= 4 and whole["exp2"]["separated"]
    assert all(len(whole[e]["trials"]) == 3 for e in ("exp3", "exp5", "exp6", "exp7"))

    monkeypatch.setattr(ReachWorld, "trial", synthetic_trial([], stop_after=len(whole_calls) - 5))
    with pytest.raises(Interrupt):
        ReachExperiments(config, graph, tmp_path / "resumed").run()
    resumed_calls = []
    monkeypatch.setattr(ReachWorld, "trial", synthetic_trial(resumed_calls))
    resumed = ReachExperiments(config, graph, tmp_path / "resumed").run()
    assert len(resumed_calls) == 5  # only the trials not yet done
    assert json.dumps(resumed, default=str) == json.dumps(whole, default=str)

    write_reach_outputs(resumed, tmp_path / "resumed", config)
    written = json.loads((tmp_path / "resumed" / "reach.json").read_text())
    assert set(written) >= {"exp2", "exp4", "exp3", "exp5", "exp6", "exp7"}
    assert set(written["exp3"]["reliability"]) == {"l", "m", "r"}
    assert set(written["exp4"]["tables"]) == {"palm", "hand", "edge"}
    assert "object_masks" not in written["exp2"]["records"][0]
    for name in ("reach.md", "fig5.png", "fig7.png", "config.yaml"):
        assert (tmp_path / "resumed" / name).stat().st_size > 0


def test_a_checkpoint_of_another_run_is_refused(small_graph, tmp_path, monkeypatch):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=1, exp2_min_bumps=1, exp2_max_trajectories=2))
    monkeypatch.setattr(ReachWorld, "trial", synthetic_trial([], stop_after=1))
    with pytest.raises(Interrupt):
        ReachExperiments(config, graph, tmp_path).run()
    with pytest.raises(Exception, match="belongs to another run"):
        ReachExperiments(dataclasses.replace(config, seed=config.seed + 1), graph, tmp_path)
