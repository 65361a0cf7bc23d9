"""The Exps. 2-7 sequence: exploration's stopping rule, per-trial checkpoints, resuming, the written results.

Real trials take minutes (tests/test_trials.py runs a few); here the runner the experiments are given runs a
deterministic stand-in for the trial that returns a `TrialRecord`, so that the sequence itself can be checked.
"""
import dataclasses
import functools
import json
import time

import numpy as np
import pytest

from pps_drake.agent.perception import pack_masks
from pps_drake.agent.policies import plan_of
from pps_drake.config import ReachSettings
from pps_drake.experiments.reach_experiments import ReachExperiments
from pps_drake.experiments.records import TrialRecord
from pps_drake.experiments.runner import TrialRunner
from pps_drake.report.stages import write_reach_outputs


class Interrupt(Exception):
    pass


class StandIn(TrialRunner):
    """Real worlds and placements; a made-up trial whose bumps follow its final node."""

    def __init__(self, config, graph, calls, stop_after=None):
        super().__init__(config, graph)
        self.calls, self.stop_after = calls, stop_after

    def trial(self, world, poses, choose, aperture):
        self.calls.append(1)
        if self.stop_after is not None and len(self.calls) > self.stop_after:
            raise Interrupt()
        graph = self.graph
        plan = plan_of(graph, choose([]))
        n_f, info = plan.n_f, plan.info
        rng = np.random.default_rng(n_f)
        ious = [float(rng.choice([rng.uniform(0.0, 0.3), rng.uniform(0.95, 1.0)], p=[0.3, 0.7])) for _ in poses]
        path = graph.shortest_path(graph.home, n_f)
        mask = graph.hand_mask(n_f)
        return TrialRecord(
            placement={c: X.translation().tolist() for c, X in poses.items()}, path=path, n_f=n_f, info=info,
            n_waypoints=len(path) - 1, executed_path=path, stop_index=len(path) - 1, change_seen_at=len(path) - 1,
            object_hues=[0.0] * len(poses), ious=ious, object_masks=[pack_masks(mask[None])[0].tolist() for _ in poses],
            objects=[{"mask_pixels": int(mask.sum()), "depth_range": [1.0, 1.2], "center": [80.0, 60.0, 1.1],
                      "axis": [1.0, 0.0]} for _ in poses],
            ground_truth={c: {"robot_contact": v < 0.5, "hand_contact": v < 0.5, "touched_by": [], "moved_m": 0.0,
                              "tilt_deg": 0.0, "moved": v < 0.5} for c, v in zip(poses, ious)},
            sim_time=1.0)


class UnevenStandIn(StandIn):
    """The stand-in with some trials far slower than others, as Exp 2's are, so that workers finish out of order,
    and bumps rare enough (one block in three can be bumped) for the stopping rule to end exploration."""

    def trial(self, world, poses, choose, aperture):
        record = super().trial(world, poses, choose, aperture)
        record.ious = record.ious[:1] + [0.97] * (len(record.ious) - 1)
        time.sleep(0.4 if record.n_f % 3 == 0 else 0.0)
        return record


def stand_in(config, graph, calls, stop_after=None):
    return lambda: StandIn(config, graph, calls, stop_after)


def test_the_sequence_checkpoints_and_resumes_to_the_same_results(small_graph, tmp_path):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=3, exp2_min_bumps=4, exp2_max_trajectories=40))
    whole_calls = []
    whole = ReachExperiments(config, graph, tmp_path / "whole", make_runner=stand_in(config, graph, whole_calls)).run()
    assert whole["exp2"]["cluster_sizes"]["bump"] >= 4 and whole["exp2"]["separated"]
    assert all(len(whole[e]["trials"]) == 3 for e in ("exp3", "exp5", "exp6", "exp7"))

    with pytest.raises(Interrupt):
        ReachExperiments(config, graph, tmp_path / "resumed",
                         make_runner=stand_in(config, graph, [], stop_after=len(whole_calls) - 5)).run()
    resumed_calls = []
    resumed = ReachExperiments(config, graph, tmp_path / "resumed",
                               make_runner=stand_in(config, graph, resumed_calls)).run()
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


def test_a_checkpoint_of_another_run_is_refused(small_graph, tmp_path):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=1, exp2_min_bumps=1, exp2_max_trajectories=2))
    with pytest.raises(Interrupt):
        ReachExperiments(config, graph, tmp_path, make_runner=stand_in(config, graph, [], stop_after=1)).run()
    with pytest.raises(Exception, match="belongs to another run"):
        ReachExperiments(dataclasses.replace(config, seed=config.seed + 1), graph, tmp_path)


def test_a_trial_record_round_trips_and_a_bad_one_is_named(tmp_path):
    from pps_drake.experiments.checkpoint import TrialCheckpoint
    record = TrialRecord(placement={"red": [0.8, 0.1, 0.83]}, path=[0, 3], n_f=3, ious=[0.97], objects=[],
                         ground_truth={"red": {"robot_contact": False, "moved": False}})
    stored = record.to_dict()
    assert "return_hand_meets" not in stored and "object_masks" not in stored  # never set: not stored
    assert TrialRecord.from_dict({**stored, "outcome": {"l": False}}) == record  # the experiments' additions
    with pytest.raises(Exception, match="unknown fields: colour"):
        TrialRecord.from_dict({**stored, "colour": "red"})
    with pytest.raises(Exception, match="incomplete"):
        TrialRecord.from_dict({k: v for k, v in stored.items() if k != "ious"})
    checkpoint = TrialCheckpoint(tmp_path / "c.jsonl", "reach", "fp")
    checkpoint.add("exp3/0", stored)
    assert TrialCheckpoint(tmp_path / "c.jsonl", "reach", "fp").records == {"exp3/0": stored}
    with pytest.raises(Exception, match="belongs to another run"):
        TrialCheckpoint(tmp_path / "c.jsonl", "grasp", "fp")  # one schema, but another stage's
    with open(tmp_path / "c.jsonl", "a") as f:
        f.write('{"key": "exp3/1", "record": {"colour": "red"}}\n')  # not a whole record: set aside, skipped
    assert TrialCheckpoint(tmp_path / "c.jsonl", "reach", "fp").records == {"exp3/0": stored}
    assert list(tmp_path.glob("c.jsonl.damaged-*"))


def test_exp2_runs_ahead_on_two_workers_to_the_same_results(small_graph, tmp_path):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=1, exp2_min_bumps=4, exp2_max_trajectories=40))
    results = {workers: ReachExperiments(config, graph, tmp_path / str(workers), workers=workers,
                                         make_runner=functools.partial(UnevenStandIn, config, graph, [])).run()
               for workers in (1, 2)}
    assert results[1]["exp2"]["trajectories"] < 40  # stopped by the rule, with trajectories run ahead and dropped
    assert json.dumps(results[2], default=str) == json.dumps(results[1], default=str)
