"""Running Experiment 13 (beyond the paper) in the dynamic world, reflex on: the experimenter's side.

The same single-block placements as Exps 3-12. For each, the agent plans with `approach.Exp13Planner`
and, after an outcome it classifies as anything but a grasp, tries again from where the block now stands
(the experimenter does not put it back), up to `exp13.attempts` times. Attempts run in waves of
`exp13.wave`: the pre-grasp configurations reached safely in one wave are grown nodes for the waves
after it, so the results do not depend on the number of workers. Each attempt is scored as Exps 8-12 are
(the agent's five-way outcome and Drake's, side by side) and checkpointed in DIR/exp13.checkpoint.jsonl.
The ablation runs the first `exp13.ablation_placements` placements again with each ingredient off,
side by side with the main run (each one's next wave in one batch, which keeps every worker busy).

On the way in, the agent judges an apparent change only on the pixels its own hand leaves visible
(`Plan.past_own_hand`, with the self-colour model it learned in Exp 1): its hand passing in front of the
block is no change of the block. The paper's agent turns home at such an occlusion and, finding nothing
changed there, runs the trajectory again past that waypoint (Exps 3-12 keep that).
"""
from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pps_drake.agent import grasp, reach
from pps_drake.agent.approach import INGREDIENTS, GrownNodes, Ingredients
from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig, stage_fingerprint
from pps_drake.errors import PpsError
from pps_drake.experiments.checkpoint import TrialCheckpoint
from pps_drake.experiments.graph_world import require_graph_world
from pps_drake.experiments.grasp_experiments import job_digest, score
from pps_drake.experiments.pool import TrialPool
from pps_drake.experiments.runner import Exp13Choice, RunnerFactory, TrialJob
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.runlock import RunLock

APERTURE = 100.0  # the approach straddles the block: the hand fully open, as it babbled
REST_S = 1.0  # before a retry the experimenter lets a knocked block come to rest (simulated seconds)


def reached(record: dict, verdict: dict) -> dict:
    """Exp 13's reach criteria (Fig. 7's, for an approach with a final motion): l the agent sensed the target
    at the end of its approach (a change seen at home, or its hand closing) with no change seen on the way
    in; m sensed at all; r a real contact that moved the block (Drake)."""
    sensed = verdict["changed"] or verdict["activated"]
    pre_grasp = record["info"].get("pre_grasp", {}).get("waypoint", record["n_waypoints"])
    early = record["change_seen_at"] is not None and record["change_seen_at"] < pre_grasp
    truth = record["ground_truth"][record["target"]]
    return {"l": bool(sensed and not early), "m": bool(sensed),
            "r": bool(truth["robot_contact"] and truth["moved"])}


def safe_pre_grasp(record: dict, tolerance: float) -> bool:
    """Did the agent reach its pre-grasp point seeing no change (a node it may grow)? Its own senses only."""
    info = record["info"]
    pre = info.get("pre_grasp")
    if pre is None or not info.get("servo_residual_px") or info["servo_residual_px"][0] > tolerance:
        return False
    seen = record["change_seen_at"]
    return record["stop_index"] >= pre["waypoint"] and (seen is None or seen > pre["waypoint"])


def summarize(placements: list[dict]) -> dict:
    """Per placement its attempts; the rates over placements (final outcome, reach by any attempt)."""
    n = max(len(placements), 1)
    finals = [p["attempts"][-1] for p in placements]
    wall = [a["wall_time_s"] for p in placements for a in p["attempts"] if "wall_time_s" in a]
    return {"trials": len(placements),
            "reach": {c: sum(any(a["reach"][c] for a in p["attempts"]) for p in placements) / n for c in "lmr"},
            "outcomes": grasp.outcome_fractions([f["grasp"]["agent"] for f in finals]),
            "truth_outcomes": grasp.outcome_fractions([f["grasp"]["truth"] for f in finals]),
            "ground_truth_grasp_rate": sum(f["grasp"]["truth"] == "grasp" for f in finals) / n,
            # every attempt's verdict against Drake's, and the grasp-or-not verdict alone
            "agreement_with_truth": (sum(a["grasp"]["agrees"] for p in placements for a in p["attempts"])
                                     / max(sum(len(p["attempts"]) for p in placements), 1)),
            "grasp_agreement": sum((f["grasp"]["agent"] == "grasp") == (f["grasp"]["truth"] == "grasp")
                                   for f in finals) / n,
            "attempts_per_trial": sum(len(p["attempts"]) for p in placements) / n,
            "disagreements": [{"trial": a["key"], "agent": a["grasp"]["agent"], "truth": a["grasp"]["truth"]}
                              for p in placements for a in p["attempts"] if not a["grasp"]["agrees"]],
            "wall_time_per_attempt_s": {"median": float(np.median(wall)) if wall else None,
                                        "mean": float(np.mean(wall)) if wall else None}}


class Waves:
    """One method's placements, attempt by attempt, in waves of `settings.wave`: the retries the last wave
    left, then first attempts. The pre-grasp configurations reached safely in a wave are grown nodes for
    the waves after it."""

    def __init__(self, name: str, placements, ingredients: Ingredients, settings):
        self.name, self.ingredients, self.settings = name, ingredients, settings
        self.attempts_allowed = settings.attempts if ingredients.retry else 1
        self.grown = GrownNodes()
        self.attempts: dict[int, list[dict]] = {i: [] for i in placements}
        self.waiting = list(placements)  # first attempts, in order
        self.retries: list[tuple[int, tuple]] = []
        self.done = 0

    @property
    def finished(self) -> bool:
        """No attempt is left to hand out (those of the wave handed out last are taken first)."""
        return not (self.waiting or self.retries)

    def next_wave(self) -> list[tuple[int, tuple | None]]:
        """(placement, the block poses a retry starts from, or None for a first attempt) for each attempt."""
        room = max(self.settings.wave - len(self.retries), 0)
        wave = self.retries + [(i, None) for i in self.waiting[:room]]
        self.waiting, self.retries = self.waiting[room:], []
        return wave

    def tried(self, i: int) -> tuple:
        """The starts of placement i's attempts so far."""
        return tuple(a["info"]["start_index"] for a in self.attempts[i] if "start_index" in a["info"])

    def take(self, i: int, record: dict) -> None:
        """Placement i's scored attempt: grow its pre-grasp configuration if it was reached safely, and try
        again after anything but a grasp, while attempts remain."""
        self.attempts[i].append(record)
        if self.ingredients.grow and safe_pre_grasp(record, self.settings.servo_tolerance_px):
            pre = record["info"]["pre_grasp"]
            self.grown.add(pre["q"], pre["palm"], pre["direction"], pre["length"], pre["path"])
        if record["grasp"]["agent"] != "grasp" and len(self.attempts[i]) < self.attempts_allowed:
            self.retries.append((i, tuple(sorted((c, tuple(p)) for c, p in record["block_poses_after"].items()))))
        else:
            self.done += 1

    def placements(self) -> list[dict]:
        return [{"placement_index": i, "attempts": a} for i, a in self.attempts.items()]


class Exp13Experiment:
    """Experiment 13 and its ablation, on the reach results (Exp 2's boundary, Exp 4's property, the placements)
    of the same graph, seed and world."""

    def __init__(self, config: RunConfig, graph: PPSGraph, reach_results: dict, out_dir: str | Path,
                 progress: Callable[[str, int, int], None] | None = None, workers: int = 1,
                 make_runner: Callable | None = None, allow_world_mismatch: bool = False):
        config.validate()
        self.world_mismatch = require_graph_world(graph, config, allow_world_mismatch)
        missing = [k for k in ("exp2", "exp4", "exp7") if k not in reach_results]
        if missing:
            raise PpsError(f"the reach results lack {', '.join(missing)}: run `pps-drake reach` to the end first")
        self.config, self.graph, self.reach, self.out = config, graph, reach_results, Path(out_dir)
        self.settings, self.color, self.workers = config.exp13, config.reach.target_block, workers
        self.make_runner = make_runner or RunnerFactory.of(config, graph)
        self.progress = progress or (lambda *a: None)
        self.boundary = reach_results["exp2"]["learned_boundary"]
        chosen, tables = reach_results["exp4"]["chosen"], reach_results["exp4"].get("tables")
        # Exp 4's property, and every cell where it saw bumps at least as often as not: the avoidance shuns them
        # (reach results that kept no tables: the chosen cell alone)
        avoid = reach.bump_prone_cells(tables, chosen) if tables else [chosen["cell"]]
        self.prop = {**chosen, "avoid_cells": avoid}
        self.trials = len(reach_results["exp7"]["trials"])
        digest = hashlib.sha256(json.dumps([self.boundary, self.prop]).encode()).hexdigest()[:16]
        fingerprint = (stage_fingerprint(config, "exp13")
                       + f"graph nodes {graph.n_nodes} q-sum {graph.q.sum():.12g} learned {digest}")
        self.checkpoint = TrialCheckpoint(self.out / "exp13.checkpoint.jsonl", "exp13", fingerprint,
                                          "config, seed, graph or reach results")
        self.records = self.checkpoint.records
        self.pool: TrialPool | None = None

    def run(self) -> dict:
        k = min(self.settings.ablation_placements, self.trials)
        full = Waves("exp13", range(self.trials), Ingredients(), self.settings)
        ablation = [Waves(f"exp13_without_{name}", range(k), Ingredients().without(name), self.settings)
                    for name in (INGREDIENTS if k else ())]
        with RunLock(self.out), TrialPool(self.make_runner, self.workers) as self.pool:
            self._side_by_side([full, *ablation])
        placements = full.placements()
        results = {"exp13": {**summarize(placements), "placements": placements,
                             "grown_nodes": len(full.grown),
                             "learned": {"boundary": self.boundary, "exp4_property": self.prop},
                             "ablation": {"placements": k,
                                          "all_on": self._ablation_row(placements[:k]),
                                          **{name: self._ablation_row(w.placements())
                                             for name, w in zip(INGREDIENTS, ablation)}}}}
        if self.world_mismatch:
            results["world_mismatch_allowed"] = self.world_mismatch
        return results

    @staticmethod
    def _ablation_row(placements: list[dict]) -> dict:
        s = summarize(placements)
        return {"reach_l": s["reach"]["l"], "grasps": s["outcomes"]["grasp"],
                "ground_truth_grasp_rate": s["ground_truth_grasp_rate"], "attempts_per_trial": s["attempts_per_trial"]}

    def _side_by_side(self, methods: list[Waves]) -> None:
        """Every method's waves, the next wave of each in one batch, so that a worker idle at the end of one
        method's wave runs another's. Each method's waves are what they would be alone."""
        while any(not w.finished for w in methods):
            jobs, stepped = [], []
            for w in methods:
                wave = w.next_wave()
                if wave:
                    stepped.append(w)
                grown_so_far = w.grown.to_dict()
                for i, poses in wave:
                    policy = Exp13Choice(self.prop, self.settings, w.ingredients, grown_so_far,
                                         self.config.grasp.reflex_drop_percent, self.color, w.tried(i))
                    key = f"{w.name}/{i}/attempt{len(w.attempts[i])}"
                    jobs.append((w, TrialJob(key, evaluation_placement_key(self.config.seed, i), (self.color,), True,
                                             policy, APERTURE, start_poses=poses, rest_s=REST_S if poses else 0.0,
                                             timed=True,
                                             meta={"i": i, "digest": job_digest([policy, poses, REST_S], APERTURE)})))
            records = self._batch([job for _, job in jobs])
            for w, job in jobs:  # in the batch's order, so that what grows does not depend on the workers
                w.take(job.meta["i"], records[job.key])
            for w in stepped:
                self.progress(w.name, w.done, len(w.attempts))

    def _batch(self, jobs: list[TrialJob]) -> dict[str, dict]:
        """Run (or recall from the checkpoint) the jobs; their scored records by key."""
        todo = []
        for job in jobs:
            saved = self.records.get(job.key)
            if saved is not None and saved.get("job") == job.meta["digest"]:
                self._score(saved)
                continue
            todo.append(job)

        def done(job: TrialJob, record: dict) -> None:
            i = job.meta["i"]
            if job.start_poses is None:
                recorded = np.array(self.reach["exp7"]["trials"][i]["placement"][self.color])
                if not np.allclose(record["placement"][self.color], recorded, atol=1e-9):
                    raise PpsError(f"placement {i} differs from the reach results' (another seed or world config?)")
            record.pop("object_masks", None)
            record.update(key=job.key, placement_index=i, target=self.color, job=job.meta["digest"],
                          attempt=int(job.key.rsplit("attempt", 1)[1]))
            self._score(record)
            self.checkpoint.add(job.key, record)
        self.pool.run(todo, done)
        return {job.key: self.records[job.key] for job in jobs}

    def _score(self, record: dict) -> None:
        record["grasp"] = score(record, self.boundary, self.config.grasp.reflex_drop_percent, self.color, self.graph)
        record["reach"] = reached(record, record["grasp"])
