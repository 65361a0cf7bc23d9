"""Experiments 2-7 in the dynamic world: the experimenter's side of learning a reliable reach.

Exp 2 explores with three blocks until the unusual outcome (a bump) has enough examples; Exp 4 and
Fig. 5 learn from it (`pps_drake.agent.reach`); Exps 3, 5, 6 and 7 evaluate the four reach policies on
the same seeded single-block placements. Every trial is checkpointed in DIR/reach.checkpoint.jsonl, and
scored with Drake's ground truth beside the agent's own verdict (Fig. 7's criteria).
"""
from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from pathlib import Path

import numpy as np

from pps_drake.agent import reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import scaled_centers
from pps_drake.agent.perception import unpack_masks
from pps_drake.agent.policies import Plan, plan_of
from pps_drake.config import RunConfig, stage_fingerprint
from pps_drake.experiments.checkpoint import TrialCheckpoint
from pps_drake.experiments.graph_world import require_graph_world
from pps_drake.experiments.pool import TrialPool
from pps_drake.experiments.runner import FixedPlan, ReachChoice, RunnerFactory, TrialJob
from pps_drake.experiments.sets import REACH_SETS, evaluation_placement_key
from pps_drake.experiments.trial_world import agent_depth_scale
from pps_drake.runlock import RunLock

EXP2_LOOKAHEAD = 4  # Exp 2 runs at most this many workers' worth of trajectories ahead of the stopping rule


def exp2_trajectory(graph: PPSGraph, seed: int, u: int) -> tuple[tuple, Plan]:
    """Exp 2's u-th trajectory as the experimenter seeds it: the rng key of the three blocks' placement, and
    the plan to a random final node (each from its own rng key)."""
    n_f = int(np.random.default_rng([seed, 2, u, 1]).integers(graph.n_nodes))
    return (seed, 2, u, 0), plan_of(graph, (n_f, None, {"policy": "random node"}))


def exp2_observations(graph: PPSGraph, trajectories: list[dict], boundary: float, scale: float) -> list[dict]:
    """Per trajectory and object: the intersection cells of the final percepts, the centre distances,
    and whether the IOU fell in the bump cluster (the data of Exp. 4 and Fig. 5)."""
    out = []
    centers = scaled_centers(graph.palm_center, scale)
    for t in trajectories:
        final = t["executed_path"][-1]
        for k, value in enumerate(t["ious"]):
            target = t["objects"][k]
            mask = unpack_masks(np.array(t["object_masks"][k], np.uint8), graph.image_shape)[0]
            target_center = scaled_centers(np.array(target["center"]), scale)
            distances = {f: (float(d[0]) if np.isfinite(d[0]) else None)
                         for f, d in reach.feature_distances(centers[final], target_center).items()}
            out.append({"cells": reach.intersection_cells(graph, t["executed_path"], mask, target["depth_range"]),
                        "distances": distances, "bump": bool(value < boundary)})
    return out


def score_reach(record: dict, boundary: float, color: str) -> dict:
    """Fig. 7: l a bump seen at the final node, m a bump seen at all, r a real contact that moved it."""
    observed = bool(record["ious"]) and record["ious"][0] < boundary
    truth = record["ground_truth"][color]
    return {"l": observed and record["change_seen_at"] == record["n_waypoints"], "m": observed,
            "r": truth["robot_contact"] and truth["moved"]}


class ReachExperiments:
    """Experiments 2-7 in order, each trial checkpointed in DIR/reach.checkpoint.jsonl.

    `make_runner` makes the trial runner of each worker (default: `RunnerFactory`, the real trials)."""

    def __init__(self, config: RunConfig, graph: PPSGraph, out_dir: str | Path,
                 progress: Callable[[str, int, int], None] | None = None, workers: int = 1,
                 make_runner: Callable | None = None, allow_world_mismatch: bool = False):
        self.config, self.graph, self.out = config, graph, Path(out_dir)
        self.world_mismatch = require_graph_world(graph, config, allow_world_mismatch)
        self.workers = workers
        self.make_runner = make_runner or RunnerFactory.of(config, graph)
        self.settings = config.reach
        self.progress = progress or (lambda *a: None)
        fingerprint = (stage_fingerprint(config, "reach")
                       + f"graph nodes {graph.n_nodes} edges {len(graph.edges)} q-sum {graph.q.sum():.12g}")
        self.checkpoint = TrialCheckpoint(self.out / "reach.checkpoint.jsonl", "reach", fingerprint)

    def _exp2_records(self) -> list[dict]:
        saved, records = self.checkpoint.records, []
        while f"exp2/{len(records)}" in saved:
            records.append(saved[f"exp2/{len(records)}"])
        return records

    def run(self) -> dict:
        with RunLock(self.out), TrialPool(self.make_runner, self.workers) as pool:
            results = self._run(pool)
        if self.world_mismatch:  # the user allowed it: the results say so
            results["world_mismatch_allowed"] = self.world_mismatch
        return results

    def _run(self, pool: TrialPool) -> dict:
        graph, s, seed = self.graph, self.settings, self.config.seed
        saved = self.checkpoint.records
        # Exp 2: explore with three blocks until the unusual outcome has enough examples. With several
        # workers, later trajectories run ahead, as many at a time as there are workers (so that one long
        # trajectory does not leave a worker idle); those past the stopping point are dropped, unread.
        records = self._exp2_records()
        self.progress("exp2", len(records), s.exp2_max_trajectories)
        clusters = reach.cluster_ious([v for r in records for v in r["ious"]])
        ahead: dict[int, Future] = {}
        window = 1 if pool.workers == 1 else EXP2_LOOKAHEAD * pool.workers  # one worker runs in this process

        def submit(u: int) -> None:
            placement_key, plan = exp2_trajectory(graph, seed, u)
            ahead[u] = pool.submit(TrialJob(f"exp2/{u}", placement_key, tuple(s.exp2_blocks), False, FixedPlan(plan)))
        while not reach.exploration_done(clusters, s.exp2_min_bumps, s.apparent_change_iou) and len(records) < s.exp2_max_trajectories:
            t = len(records)
            while True:
                u = max(ahead, default=t - 1) + 1
                while (u < min(t + window, s.exp2_max_trajectories)
                       and (u == t or sum(not f.done() for f in ahead.values()) < pool.workers)):
                    submit(u)
                    u += 1
                if ahead[t].done():
                    break
                wait([f for f in ahead.values() if not f.done()], return_when=FIRST_COMPLETED)
            record = ahead.pop(t).result()
            records.append(record)
            self.checkpoint.add(f"exp2/{t}", record)
            clusters = reach.cluster_ious([v for r in records for v in r["ious"]])
            self.progress("exp2", len(records), s.exp2_max_trajectories)
        for future in ahead.values():
            future.cancel()
        boundary = reach.learned_boundary(clusters, s.apparent_change_iou)
        scale = agent_depth_scale(self.config, graph)
        observations = exp2_observations(graph, records, boundary, scale)
        tables = reach.intersection_tables(observations)
        prop = reach.choose_property(tables)
        fig5 = reach.distance_table(observations, s.distance_thresholds)
        feature = reach.choose_feature(fig5)
        # Exps 3, 5, 6, 7: the same single-block placements, every trial independent of the others.
        jobs = [TrialJob(f"{name}/{i}", evaluation_placement_key(seed, i), (s.target_block,), False,
                         ReachChoice(name, prop, feature, (seed, int(name[3:]), i)))
                for name in REACH_SETS for i in range(s.trials) if f"{name}/{i}" not in saved]

        for name in REACH_SETS:
            self.progress(name, sum(f"{name}/{i}" in saved for i in range(s.trials)), s.trials)

        def done(job: TrialJob, record: dict) -> None:
            record["outcome"] = score_reach(record, boundary, s.target_block)
            self.checkpoint.add(job.key, record)
            name = job.key.split("/")[0]
            self.progress(name, sum(f"{name}/{i}" in saved for i in range(s.trials)), s.trials)
        pool.run(jobs, done)
        results = {}
        for name in REACH_SETS:
            trials = [saved[f"{name}/{i}"] for i in range(s.trials)]
            results[name] = {"reliability": reach.reliability(trials), "trials": trials}
        return {
            "exp2": {"trajectories": len(records), "iou_values": [v for r in records for v in r["ious"]],
                     "cluster_sizes": {"bump": clusters["sizes"][0], "no_change": clusters["sizes"][1]},
                     "centroids": clusters["centroids"], "learned_boundary": boundary,
                     "separated": clusters["separated"], "records": records},
            "exp4": {"tables": tables, "chosen": prop},
            "fig5": {"thresholds": list(s.distance_thresholds), "table": fig5, "chosen_feature": feature},
            "depth_scale_px_per_m": scale,
            **results,
        }
