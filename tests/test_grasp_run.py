"""The Exps. 8-12 sequence: which trials it runs, what it learns between them, checkpoints and resuming.

Real trials take seconds each (tests/test_grasp_mechanics.py runs a few); here the runner the experiments are
given runs a deterministic stand-in for the trial that returns a `TrialRecord`, with outcomes that depend
on the aperture and wrist angle, so that the sequence itself can be checked.
"""
import dataclasses
import functools
import json

import numpy as np
import pytest

from pps_drake.agent.perception import ObjectPercept
from pps_drake.agent.policies import plan_of
from pps_drake.config import GraspSettings, ReachSettings
from pps_drake.experiments.grasp_experiments import GraspExperiments
from pps_drake.experiments.records import TrialRecord
from pps_drake.experiments.runner import TrialRunner
from pps_drake.experiments.sets import GRASP_SETS, REACH_SETS
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.report.stages import write_grasp_outputs

TRIALS = 3


class Interrupt(Exception):
    pass


class StandIn(TrialRunner):
    """Real worlds and placements; a made-up trial: the block fits the hand from half open, and the aligned
    approach of Exp 11 always meets it; the grasp holds with each node's own w2, or a w2 from 0.2 below to
    0.4 above the final node's own."""

    def __init__(self, config, graph, calls, stop_after=None):
        super().__init__(config, graph)
        self.calls, self.stop_after = calls, stop_after
        self.target_node = int(np.flatnonzero(np.isfinite(graph.palm_center).all(axis=1))[5])

    def trial(self, world, poses, choose, aperture):
        graph = self.graph
        self.calls.append(aperture)
        if self.stop_after is not None and len(self.calls) > self.stop_after:
            raise Interrupt()
        mask = graph.hand_mask(self.target_node)
        center = graph.palm_center[self.target_node] + np.array([3.0, -2.0, 0.0])
        target = ObjectPercept(mask, graph.hand_depth_range[self.target_node], center, np.array([1.0, 0.0]), 0.0)
        plan = plan_of(graph, choose([target]))
        activated = aperture >= 50.0 and (plan.n_f % 2 == 0 or "across" in plan.info.get("policy", ""))
        own_w2 = (graph.q[plan.n_f] if plan.q_f_star is None else plan.q_f_star)[6]
        held = bool(activated and (plan.w2 is None or -0.25 < plan.w2 - own_w2 < 0.45))
        home = [plan.path[k] for k in range(len(plan.path) - 1, -1, -1)]
        return TrialRecord(
            placement={c: X.translation().tolist() for c, X in poses.items()}, path=plan.path, n_f=plan.n_f,
            q_f_star=None if plan.q_f_star is None else np.asarray(plan.q_f_star).tolist(),
            extra=[np.asarray(q).tolist() for q in plan.extra], replace_last=plan.replace_last, w2=plan.w2,
            info=plan.info, ious=[0.2 if plan.n_f % 3 else 0.99],
            objects=[{"mask_pixels": int(mask.sum()), "depth_range": target.depth_range.tolist(),
                      "center": center.tolist(), "axis": [1.0, 0.0]}],
            apertures=[aperture] * 3 + ([45.0] * 3 if activated else [aperture] * 3),
            commanded_aperture=aperture, reflex_active_truth=activated, return_nodes=home,
            return_hand_meets=[held] * len(home), return_held_truth=[held] * len(home),
            ground_truth={"red": {"robot_contact": plan.n_f % 3 != 0, "moved": plan.n_f % 3 != 0}})


def stand_in(config, graph, calls, stop_after=None):
    return lambda: StandIn(config, graph, calls, stop_after)


@pytest.fixture(scope="module")
def setup(small_graph):
    return make_setup(small_graph)


def make_setup(small_graph):
    graph, _, config = small_graph
    config = dataclasses.replace(config, reach=ReachSettings(trials=TRIALS),
                                 grasp=GraspSettings(exp9_apertures=[0.0, 50.0], w2_max_steps=2, exp12_max_rounds=2))
    world = TrialWorld(config, graph, ["red"])
    rng_nodes = np.random.default_rng(1)
    reach_results = {"exp2": {"learned_boundary": 0.6},
                     "exp4": {"chosen": {"mask": "hand", "cell": "mask_and_depth"}}}
    for name in REACH_SETS:
        trials = []
        for i in range(TRIALS):
            poses = world.place_blocks(np.random.default_rng([config.seed, 1, i]))
            n_f = int(rng_nodes.integers(1, graph.n_nodes))
            q_f = (graph.q[n_f] + 0.01).tolist() if name == "exp7" else None
            trials.append({"placement": {c: X.translation().tolist() for c, X in poses.items()},
                           "path": graph.shortest_path(graph.home, n_f), "n_f": n_f, "q_f_star": q_f})
        reach_results[name] = {"trials": trials}
    return graph, config, reach_results


def test_the_sequence_learns_between_experiments_checkpoints_and_resumes(setup, tmp_path):
    graph, config, reach_results = setup
    calls = []
    whole = GraspExperiments(config, graph, reach_results, tmp_path / "whole",
                             make_runner=stand_in(config, graph, calls)).run()
    assert set(GRASP_SETS) <= set(whole)
    for name in GRASP_SETS:
        assert len(whole[name]["records"]) == TRIALS
        assert abs(sum(whole[name]["outcomes"].values()) - 1.0) < 1e-9
        assert whole[name]["agreement"] == 1.0  # the stand-in's truth is what the agent senses
    assert list(whole["exp9"]["apertures"]) == ["0", "50", "100"]
    assert whole["exp9"]["apertures"]["0"]["activation_rate"] == 0.0
    assert whole["exp9"]["chosen_aperture"] in (50.0, 100.0)
    assert len(whole["exp10"]["tables"]) == 15  # every pair of eq. 14's six vectors
    if whole["exp11"]["preshape_offset"]["px"] > 0:  # learned from Exp 8's activations
        assert whole["exp11"]["preshape_offset"]["source"].startswith("mean final motion")
    assert whole["exp11"]["outcomes"]["grasp"] > 0 and whole["exp12"]["examples"]
    sources = {e["source"].split("/")[0] for e in whole["exp12"]["examples"]}
    assert {"exp11"} <= sources and sources & {"exp8_exp3", "exp8_exp5", "exp8_exp6", "exp8_exp7"}  # earlier grasps too
    lower, upper = graph.meta["joint_lower"][6], graph.meta["joint_upper"][6]
    for example in whole["exp12"]["examples"]:  # the search stepped 0.2 rad each way until it failed
        low, high = example["w2_range"]
        assert low <= example["ideal_w2"] <= high
        if example["source"].startswith("exp12/"):  # an Exp 12 success: its search starts at the w2 it was given
            continue
        own = example["q_final"][6]
        ks = [k for k in (-1, 0, 1, 2) if lower <= own + 0.2 * k <= upper]  # succeed, within the limits
        assert np.allclose(example["w2_range"], [own + 0.2 * min(ks), own + 0.2 * max(ks)])
        assert np.isclose(example["ideal_w2"], own + 0.1 * (min(ks) + max(ks)))
    exp12_keys = [r["key"] for r in whole["exp12"]["records"]]
    assert all(k.startswith("exp12/") or k.startswith("exp11/") for k in exp12_keys)

    with pytest.raises(Interrupt):
        GraspExperiments(config, graph, reach_results, tmp_path / "resumed",
                         make_runner=stand_in(config, graph, [], stop_after=len(calls) - 4)).run()
    resumed_calls = []
    resumed = GraspExperiments(config, graph, reach_results, tmp_path / "resumed",
                               make_runner=stand_in(config, graph, resumed_calls)).run()
    assert len(resumed_calls) == 4  # only the trials not yet done
    assert json.dumps(resumed, default=str) == json.dumps(whole, default=str)

    write_grasp_outputs(resumed, tmp_path / "resumed", config)
    written = json.loads((tmp_path / "resumed" / "grasp.json").read_text())
    assert set(written["exp8_exp7"]["outcomes"]) == {"grasp", "weak_grasp", "palmar_bump", "bump", "miss"}
    for name in ("grasp.md", "fig9.png", "fig11.png", "fig12.png", "config.yaml"):
        assert (tmp_path / "resumed" / name).stat().st_size > 0

    other = dataclasses.replace(config, grasp=dataclasses.replace(config.grasp, w2_step=0.3))
    with pytest.raises(Exception, match="belongs to another run"):
        GraspExperiments(other, graph, reach_results, tmp_path / "resumed")


def test_reach_results_from_other_placements_are_refused(setup, tmp_path):
    graph, config, reach_results = setup
    moved = json.loads(json.dumps(reach_results))
    moved["exp7"]["trials"][0]["placement"]["red"][0] += 0.01
    with pytest.raises(Exception, match="placement 0 differs"):
        GraspExperiments(config, graph, moved, tmp_path, make_runner=stand_in(config, graph, [])).run()
    with pytest.raises(Exception, match="lack exp7"):
        GraspExperiments(config, graph, {k: v for k, v in reach_results.items() if k != "exp7"}, tmp_path)


def test_a_saved_trial_asked_to_do_something_else_runs_again(setup, tmp_path):
    graph, config, reach_results = setup
    calls = []
    runner = stand_in(config, graph, calls)
    GraspExperiments(config, graph, reach_results, tmp_path, make_runner=runner).run()
    first = len(calls)
    GraspExperiments(config, graph, reach_results, tmp_path, make_runner=runner).run()
    assert len(calls) == first  # everything recalled
    changed = json.loads(json.dumps(reach_results))
    changed["exp7"]["trials"][0]["q_f_star"] = (np.array(changed["exp7"]["trials"][0]["q_f_star"]) + 0.02).tolist()
    with pytest.raises(Exception, match="belongs to another run"):  # other reach results: another run
        GraspExperiments(config, graph, changed, tmp_path)
    experiments = GraspExperiments(config, graph, reach_results, tmp_path, make_runner=runner)
    experiments.records["exp8_exp7/1"]["job"] = "something else"
    experiments.run()
    assert len(calls) == first + 1  # just that trial again


def test_idle_workers_run_w2_steps_ahead_to_the_same_results(setup, tmp_path):
    graph, config, reach_results = setup
    results = {workers: GraspExperiments(config, graph, reach_results, tmp_path / str(workers), workers=workers,
                                         make_runner=functools.partial(StandIn, config, graph, [])).run()
               for workers in (1, 4)}  # 4: the search's smaller batches leave workers idle
    assert results[1]["exp12"]["examples"]  # the w2 search ran
    assert json.dumps(results[4], sort_keys=True) == json.dumps(results[1], sort_keys=True)
    searched = {workers: {json.loads(line)["key"] for line in (tmp_path / str(workers) / "grasp.checkpoint.jsonl")
                          .read_text().splitlines()[1:] if "/search/" in json.loads(line)["key"]}
                for workers in (1, 4)}
    assert searched[1] < searched[4]  # steps run ahead that no success called for stay in the checkpoint only
