"""Running the grasp experiments in the dynamic world, reflex on: the experimenter's side of Exps 8-12.

The same single-block placements as the reach experiments (regenerated from the seed and checked
against the reach results). Each trial's outcome is classified by the agent from its own senses
(`grasp.py`); Drake's ground truth (the reflex latch, both finger pads touching the block at each node
of the way home, the block moved by the robot) is recorded beside it and scored against it, never shown
to the agent. Every trial is checkpointed under a key in DIR/grasp.checkpoint.jsonl, so an interrupted
run resumes with the trial it was in.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pps_drake.agent import grasp
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import replay_plan
from pps_drake.config import RunConfig, stage_fingerprint
from pps_drake.errors import PpsError
from pps_drake.experiments.checkpoint import TrialCheckpoint
from pps_drake.experiments.graph_world import require_graph_world
from pps_drake.experiments.pool import TrialPool
from pps_drake.experiments.runner import Exp11Choice, FixedPlan, RunnerFactory, TrialJob
from pps_drake.experiments.sets import EXP8_SETS, GRASP_SETS, REACH_SETS, evaluation_placement_key
from pps_drake.runlock import RunLock


def job_digest(policy, aperture: float) -> str:
    """A short fingerprint of what a trial was asked to do (its plan or policy, and aperture)."""
    text = json.dumps([policy, aperture], sort_keys=True,
                      default=lambda v: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else np.asarray(v).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def score(record: dict, boundary: float, drop_percent: float, color: str, graph: PPSGraph | None = None) -> dict:
    """The agent's outcome from its senses, and the ground truth's, side by side (section 5.1.1). With the
    graph, nodes of the way home that hold no stored hand percept are left out of the agent's check, and
    so are those where the record says the target was not seen (`return_target_seen`, Exp 13); where the
    hand is out of view at home, a target seen there is not in it (`grasp.seen_at_home`), a hand shut
    on nothing at home holds nothing (`grasp.shut_at_home`), and a node where the block seems apart from
    the hand, before one where it is with it again, says nothing (`grasp.bridged_gaps`; all Exp 13)."""
    apertures = np.asarray(record["apertures"], float)
    activated = grasp.reflex_activated(apertures, np.full(len(apertures), record["commanded_aperture"]),
                                       drop_percent)
    changed = bool(record["ious"]) and bool(record["ious"][0] < boundary)
    stored = None if graph is None else grasp.stored_hand_seen(graph, record.get("return_nodes", []))
    known, held_at = stored, record.get("return_hand_meets", [])
    seen = record.get("return_target_seen")
    if seen is not None:  # Exp 13 (`past_own_hand`): where its own hand hides the target, nothing is known
        known = np.asarray(seen, bool) if stored is None else stored & np.asarray(seen, bool)
        if stored is not None:
            held_at, known = grasp.seen_at_home(held_at, known, stored, seen)
        held_at, known = grasp.shut_at_home(held_at, known, float(apertures[-1]))
        held_at, known = grasp.bridged_gaps(held_at, known)
    agent = grasp.classify_outcome(activated, changed, held_at, known)
    t = record["ground_truth"][color]
    truth = grasp.classify_outcome(record["reflex_active_truth"], t["robot_contact"] and t["moved"],
                                   record.get("return_held_truth", []))
    return {"agent": agent, "truth": truth, "activated": activated, "changed": changed,
            "activated_truth": record["reflex_active_truth"], "agrees": agent == truth}


def summarize(records: list[dict]) -> dict:
    """Outcome fractions (the agent's), the ground-truth grasp rate, activation rates and agreement."""
    n = max(len(records), 1)
    return {"trials": len(records),
            "outcomes": grasp.outcome_fractions([r["grasp"]["agent"] for r in records]),
            "truth_outcomes": grasp.outcome_fractions([r["grasp"]["truth"] for r in records]),
            "ground_truth_grasp_rate": sum(r["grasp"]["truth"] == "grasp" for r in records) / n,
            "activation_rate": sum(r["grasp"]["activated"] for r in records) / n,
            "reach_rate": sum(r["grasp"]["agent"] != "miss" for r in records) / n,
            "ground_truth_reach_rate": sum(r["ground_truth"][r["target"]]["robot_contact"]
                                           and r["ground_truth"][r["target"]]["moved"] for r in records) / n,
            "agreement": sum(r["grasp"]["agrees"] for r in records) / n,
            # the grasp itself: the agent says grasp exactly when the block was held all the way home
            "grasp_agreement": sum((r["grasp"]["agent"] == "grasp") == (r["grasp"]["truth"] == "grasp")
                                   for r in records) / n,
            "disagreements": [{"trial": r["key"], "agent": r["grasp"]["agent"], "truth": r["grasp"]["truth"]}
                              for r in records if not r["grasp"]["agrees"]]}


class GraspExperiments:
    """Experiments 8-12 in order, on the reach results of the same graph, seed and world."""

    def __init__(self, config: RunConfig, graph: PPSGraph, reach_results: dict, out_dir: str | Path,
                 progress: Callable[[str, int, int], None] | None = None, workers: int = 1,
                 make_runner: Callable | None = None, allow_world_mismatch: bool = False):
        config.validate()
        self.world_mismatch = require_graph_world(graph, config, allow_world_mismatch)
        self.workers = workers
        self.make_runner = make_runner or RunnerFactory.of(config, graph)
        self.config, self.graph, self.reach, self.out = config, graph, reach_results, Path(out_dir)
        self.settings = config.grasp
        self.color = config.reach.target_block
        self.progress = progress or (lambda *a: None)
        missing = [k for k in ("exp2", "exp4", *REACH_SETS) if k not in reach_results]
        if missing:
            raise PpsError(f"the reach results lack {', '.join(missing)}: run `pps-drake reach` to the end first")
        self.trials = len(reach_results["exp7"]["trials"])
        for name in REACH_SETS:
            for record in reach_results[name]["trials"]:
                if max(record["path"]) >= graph.n_nodes:
                    raise PpsError("the reach results were made on another graph (a path leaves this graph)")
        digest = hashlib.sha256(json.dumps([[t["path"], t.get("q_f_star")] for k in REACH_SETS
                                            for t in reach_results[k]["trials"]]).encode()).hexdigest()
        fingerprint = (stage_fingerprint(config, "grasp")
                       + f"graph nodes {graph.n_nodes} q-sum {graph.q.sum():.12g} reach {digest}")
        self.checkpoint = TrialCheckpoint(self.out / "grasp.checkpoint.jsonl", "grasp", fingerprint,
                                          "config, seed, graph or reach results")
        self.records = self.checkpoint.records
        self.boundary = reach_results["exp2"]["learned_boundary"]
        self.pool: TrialPool | None = None

    # ---- plumbing --------------------------------------------------------------------------------------
    def _batch(self, name: str, trials: list[tuple[str, int, object, float]]) -> dict[str, dict]:
        """Run (or recall from the checkpoint) trials (key, placement i, policy, aperture); records by key.

        The placements are the reach experiments' (the same rng keys), checked against their records."""
        todo = []
        for key, i, policy, aperture in trials:
            digest = job_digest(policy, aperture)
            saved = self.records.get(key)
            # A saved trial is reused only if it was run for the same plan or policy.
            if saved is not None and saved.get("job") == digest:
                saved["grasp"] = self._score(saved)  # scored again from what was recorded
                continue
            todo.append(TrialJob(key, evaluation_placement_key(self.config.seed, i), (self.color,), True, policy, aperture,
                                 meta={"i": i, "digest": digest}))
        done_count = [len(trials) - len(todo)]
        self.progress(name, done_count[0], len(trials))

        def done(job: TrialJob, record: dict) -> None:
            i = job.meta["i"]
            recorded = np.array(self.reach["exp7"]["trials"][i]["placement"][self.color])
            if not np.allclose(record["placement"][self.color], recorded, atol=1e-9):
                raise PpsError(f"placement {i} differs from the reach results' (another seed or world config?)")
            record.pop("object_masks", None)
            record.update(key=job.key, placement_index=i, target=self.color, job=job.meta["digest"])
            record["grasp"] = self._score(record)
            self.checkpoint.add(job.key, record)
            done_count[0] += 1
            self.progress(name, done_count[0], len(trials))
        self.pool.run(todo, done)
        return {key: self.records[key] for key, *_ in trials}

    def _score(self, record: dict) -> dict:
        return score(record, self.boundary, self.settings.reflex_drop_percent, self.color, self.graph)

    def _set(self, name: str, policy_of: Callable[[int], object], aperture: float) -> list[tuple]:
        """One trial per placement: (key, i, policy, aperture)."""
        return [(f"{name}/{i}", i, policy_of(i), aperture) for i in range(self.trials)]

    # ---- the experiments -------------------------------------------------------------------------------
    def run(self) -> dict:
        with RunLock(self.out), TrialPool(self.make_runner, self.workers) as self.pool:
            results = self._run()
        if self.world_mismatch:  # the user allowed it: the results say so
            results["world_mismatch_allowed"] = self.world_mismatch
        return results

    def _run(self) -> dict:
        results = {}
        # Exp 8: the reach trajectories of Exps 3, 5, 6, 7 again, with the reflex on; and Exp 9: Exp 7's
        # trajectories with narrower apertures (100 % is Exp 8's). All planned already: one batch.
        def replay(name: str) -> Callable[[int], FixedPlan]:
            return lambda i: FixedPlan(replay_plan(self.reach[name]["trials"][i]))
        sets = {exp8: self._set(exp8, replay(name), 100.0) for name, exp8 in zip(REACH_SETS, EXP8_SETS)}
        for a in self.settings.exp9_apertures:
            sets[f"exp9_{a:g}"] = self._set(f"exp9_{a:g}", replay("exp7"), float(a))
        records = self._batch("exps 8, 9", [t for trials in sets.values() for t in trials])
        for name, trials in sets.items():
            results[name] = [records[key] for key, *_ in trials]
        exp9 = {100.0: results["exp8_exp7"], **{float(a): results[f"exp9_{a:g}"] for a in self.settings.exp9_apertures}}
        rates = {a: summarize(r)["activation_rate"] for a, r in exp9.items()}
        aperture = grasp.choose_aperture(rates)
        # Exp 10: cosine similarities of eq. 14's vectors against the activations of Exp 8 (Exp 7's reaches).
        vectors = [self._vectors(r) for r in results["exp8_exp7"]]
        activated = [r["grasp"]["activated"] for r in results["exp8_exp7"]]
        tables = grasp.cosine_tables(vectors, activated)
        criterion = grasp.approach_criterion(tables)
        offset = self._preshape_offset(results)
        # Exp 11: n_f across the axis, q_f* by eq. 13, pre-shape q_p* by eq. 15 (planned at home, in the worker).
        planner = Exp11Choice(self.reach["exp4"]["chosen"], offset)
        exp11 = self._batch("exp11", self._set("exp11", lambda i: planner, aperture))
        results["exp11"] = list(exp11.values())
        # Exp 12: the wrist angle w2 copied from the nearest successful grasp, among all the agent has seen
        # with this aperture (Exp 8's, made with the hand fully open, and Exp 11's).
        earlier = [r for name in EXP8_SETS for r in results[name]] if aperture == 100.0 else []
        exp12, examples, rounds = self._exp12(results["exp11"], aperture, earlier)
        results["exp12"] = exp12
        return self._results(results, exp9, rates, aperture, tables, criterion, offset, examples, rounds)

    def _vectors(self, record: dict) -> dict:
        path = record["path"]
        n_f = int(record["n_f"])
        n_p = int(path[-2]) if len(path) >= 2 else n_f
        target = record["objects"][0] if record["objects"] else None
        if target is None:
            return {v: np.full(2, np.nan) for v in grasp.VECTORS}
        return grasp.approach_vectors(self.graph, n_p, n_f, np.array(target["center"]), np.array(target["axis"]))

    def _preshape_offset(self, results: dict) -> dict:
        """Eq. 15's offset: as configured, or the mean final-motion length of every Exp 8 activation."""
        lengths = []
        for name in EXP8_SETS:
            for r in results[name]:
                if r["grasp"]["activated"] and len(r["path"]) >= 2 and r["objects"]:
                    target = np.array(r["objects"][0]["center"]) if r["q_f_star"] is not None else None
                    lengths.append(grasp.final_motion_length(self.graph, r["path"][-2], r["n_f"], target))
        lengths = [v for v in lengths if np.isfinite(v)]
        if self.settings.preshape_offset_px > 0:
            return {"px": self.settings.preshape_offset_px, "source": "configured", "activations": len(lengths)}
        if not lengths:
            return {"px": 0.0, "source": "no activation in Exp 8: no pre-shape", "activations": 0}
        return {"px": float(np.mean(lengths)), "source": "mean final motion of the Exp 8 activations",
                "activations": len(lengths)}

    def _exp12(self, exp11: list[dict], aperture: float, earlier: list[dict]):
        """Exp 12: a linear w2 search around each successful grasp (the earlier ones and Exp 11's), then
        every Exp 11 trial with the ideal w2 of its nearest example; again while new successes (new
        examples) change a failing trial's nearest example."""
        examples: list[dict] = []
        current = dict(enumerate(exp11))
        assigned: dict[int, int] = {}
        rounds = []
        for round_index in range(self.settings.exp12_max_rounds):
            have = {e["source"] for e in examples}
            pool = (earlier if round_index == 0 else []) + list(current.values())
            examples += self._w2_searches([r for r in pool if r["grasp"]["agent"] == "grasp" and r["key"] not in have],
                                          aperture)
            if not examples:
                break
            nearest = {i: grasp.nearest_example(self._final_q(exp11[i]), examples) for i in current}
            redo = [i for i in current if i not in assigned
                    or (current[i]["grasp"]["agent"] != "grasp" and nearest[i] != assigned[i])]
            if not redo:
                break
            trials = []
            for i in redo:
                example = examples[nearest[i]]
                plan = replay_plan(exp11[i])
                plan.w2 = example["ideal_w2"]
                plan.info = {**plan.info, "w2_example": example["source"], "w2": example["ideal_w2"]}
                trials.append((f"exp12/round{round_index}/{i}", i, FixedPlan(plan), aperture))
                assigned[i] = nearest[i]
            records = self._batch(f"exp12 round {round_index}", trials)
            for (key, i, *_) in trials:
                current[i] = records[key]
            rounds.append({"round": round_index, "retried": len(redo), "examples": len(examples),
                           "grasps": sum(r["grasp"]["agent"] == "grasp" for r in current.values())})
        if not examples:  # nothing to copy from: Exp 12 is Exp 11
            return [dict(r) for r in exp11], examples, rounds
        return [current[i] for i in range(len(exp11))], examples, rounds

    def _final_q(self, record: dict) -> np.ndarray:
        return np.asarray(record["q_f_star"] if record["q_f_star"] is not None else self.graph.q[record["n_f"]])

    def _w2_searches(self, successes: list[dict], aperture: float) -> list[dict]:
        """For each success, the longest run of successful w2 values (one w2 at every node) around the one it
        succeeded with (its final node's own, or the one it was given), stepping outwards 1, 2, ... steps
        until a failure or the joint limit. The searches advance together, one step of each per batch.

        A batch with fewer trials than workers also runs, on the idle workers, steps of the next batch that
        a success would call for; the next batch recalls them from the checkpoint, and the results are the
        same as without (a step that is never called for stays in the checkpoint, unused)."""
        s = self.settings
        lower, upper = (np.array(self.graph.meta[k])[grasp.W2] for k in ("joint_lower", "joint_upper"))
        centres = [float(r["w2"] if r.get("w2") is not None else self._final_q(r)[grasp.W2]) for r in successes]
        tried = [dict() for _ in successes]  # per search: step k -> (w2, grasp?)
        alive = [{0} for _ in successes]  # the steps to try next (0 first, then the two directions)

        def following(n: int, k: int) -> list[int]:
            """The steps that search n tries after a success at step k."""
            steps = [k + step for step in ((-1, 1) if k == 0 else (int(np.sign(k)),))]
            return [j for j in steps if lower <= centres[n] + j * s.w2_step <= upper]

        def trial(n: int, k: int) -> tuple:
            plan = replay_plan(successes[n])
            plan.w2 = centres[n] + k * s.w2_step
            return (f"exp12/search/{successes[n]['key']}/{k:+d}", successes[n]["placement_index"], FixedPlan(plan),
                    aperture)
        for wave in range(s.w2_max_steps + 1):
            trials = [trial(n, k) for n in range(len(successes)) for k in sorted(alive[n])]
            if not trials:
                break
            ahead = [] if wave == s.w2_max_steps else [trial(n, j) for n in range(len(successes))
                                                       for k in sorted(alive[n]) for j in following(n, k)]
            records = self._batch(f"exp12 w2 search, step {wave}", trials + ahead[:max(self.pool.workers - len(trials), 0)])
            for n, (record, centre) in enumerate(zip(successes, centres)):
                nxt = set()
                for k in alive[n]:
                    ok = records[f"exp12/search/{record['key']}/{k:+d}"]["grasp"]["agent"] == "grasp"
                    tried[n][k] = (centre + k * s.w2_step, ok)
                    if ok and wave < s.w2_max_steps:
                        nxt.update(following(n, k))
                alive[n] = nxt
        return [self._example(record, centre, t) for record, centre, t in zip(successes, centres, tried)]

    def _example(self, record: dict, centre: float, tried: dict) -> dict:
        ks = sorted(tried)
        values = np.array([tried[k][0] for k in ks])
        ok = np.array([tried[k][1] for k in ks])
        if tried[0][1]:
            low, high = grasp.succeeding_range(values, ok, ks.index(0))
            ideal = (low + high) / 2
        else:  # the grasp did not repeat with one w2 at every node: keep the final node's own
            low = high = ideal = centre
        return {"source": record["key"], "placement_index": record["placement_index"],
                "q_final": self._final_q(record).tolist(),
                "w2_range": [low, high], "ideal_w2": float(ideal), "repeated_at_own_w2": bool(tried[0][1]),
                "tried": [{"w2": tried[k][0], "grasp": tried[k][1]} for k in ks]}

    def _results(self, results, exp9, rates, aperture, tables, criterion, offset, examples, rounds) -> dict:
        out = {name: {**summarize(results[name]), "records": results[name]} for name in GRASP_SETS}
        out["exp9"] = {"apertures": {f"{a:g}": {**{k: v for k, v in summarize(r).items() if k != "disagreements"},
                                                "outcomes": summarize(r)["outcomes"]}
                                     for a, r in sorted(exp9.items())},
                       "chosen_aperture": aperture}
        activations = sum(r["grasp"]["activated"] for r in results["exp8_exp7"])
        out["exp10"] = {"tables": tables, "criterion": criterion, "trajectories": len(results["exp8_exp7"]),
                        "activations": activations,
                        "agrees_with_paper": criterion["motion_cosine"] == 1.0 and criterion["axis_abs_cosine"] == 0.0}
        out["exp11"]["preshape_offset"] = offset
        out["exp12"]["examples"] = examples
        out["exp12"]["rounds"] = rounds
        out["agreement"] = {name: out[name]["agreement"] for name in GRASP_SETS}
        out["learned_boundary"] = self.boundary  # Exp 2's IOU boundary, with which the outcomes were scored
        return out
