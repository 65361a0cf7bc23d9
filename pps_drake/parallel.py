"""Independent trials on several cores: each worker process has its own worlds and runs whole trials.

A trial is deterministic given its placement (drawn from its own rng key), its policy and its aperture,
so where it runs changes nothing: results are the same with 1 worker or many. The caller gets each
record as it finishes (in any order) and checkpoints it under the trial's key. With one worker the
trials run in this process, through the same code.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from pps_drake.config import RunConfig
from pps_drake.graph import PPSGraph


@dataclass(frozen=True)
class TrialJob:
    """One trial: where the blocks stand (an rng key), who chooses the trajectory, with what aperture.

    `policy` is ("plan", Plan) for a trajectory fixed in advance, or (name, *args) of a policy that
    chooses after perceiving the scene at home, built in the worker by `make_policy`.
    """
    key: str
    placement_key: tuple
    blocks: tuple
    reflex: bool
    policy: tuple
    aperture: float = 100.0
    meta: dict = field(default_factory=dict, compare=False, hash=False)


def worker_count(requested: int) -> int:
    """0 means one per core."""
    return requested if requested > 0 else max(1, os.cpu_count() or 1)


class TrialRunner:
    """Runs TrialJobs in this process: the worlds and policies, made once and reused."""

    def __init__(self, config: RunConfig, graph: PPSGraph):
        self.config, self.graph = config, graph
        self._worlds, self._policies = {}, {}

    def world(self, blocks: tuple, reflex: bool):
        from pps_drake.trials import ReachWorld
        if (blocks, reflex) not in self._worlds:
            self._worlds[(blocks, reflex)] = ReachWorld(self.config, self.graph, list(blocks), reflex=reflex)
        return self._worlds[(blocks, reflex)]

    def policy(self, spec: tuple) -> Callable:
        from pps_drake.grasp_trials import Exp11Planner
        from pps_drake.trials import ReachPolicy
        kind = spec[0]
        if kind == "plan":
            plan = spec[1]
            return lambda objects: plan
        if kind == "reach":  # ("reach", experiment, prop, feature, rng key)
            _, name, prop, feature, rng_key = spec
            cache = ("reach", name, repr(prop), feature)
            if cache not in self._policies:
                self._policies[cache] = ReachPolicy(self.config, self.graph, name, prop, feature)
            rng = np.random.default_rng(list(rng_key))
            return lambda objects: self._policies[cache](objects, rng)
        if kind == "exp11":  # ("exp11", prop, offset)
            cache = ("exp11", repr(spec[1:]))
            if cache not in self._policies:
                self._policies[cache] = Exp11Planner(self.config, self.graph, *spec[1:])
            return self._policies[cache].choose
        raise ValueError(f"unknown policy {kind!r}")

    def run(self, job: TrialJob) -> dict:
        world = self.world(job.blocks, job.reflex)
        poses = world.place_blocks(np.random.default_rng(list(job.placement_key)))
        return world.trial(poses, self.policy(job.policy), job.aperture)


_runner: TrialRunner | None = None  # one per worker process


def _init_worker(config_yaml: str, graph: PPSGraph) -> None:
    global _runner
    import logging

    import pydrake.common  # noqa: F401  (sets up Drake's logger, which the next line quiets)
    from pydrake.common.yaml import yaml_load_typed
    logging.getLogger("drake").setLevel(logging.WARNING)
    _runner = TrialRunner(yaml_load_typed(schema=RunConfig, data=config_yaml), graph)


def _run_in_worker(job: TrialJob) -> dict:
    return _runner.run(job)


class TrialPool:
    """Runs batches of TrialJobs on `workers` processes (spawned: each builds its own Drake systems)."""

    def __init__(self, config: RunConfig, graph: PPSGraph, workers: int = 1):
        self.workers = worker_count(workers)
        self.local = TrialRunner(config, graph)
        self._pool = None
        self._init_args = None
        if self.workers > 1:
            from pps_drake.config import dump_config
            self._init_args = (dump_config(config), graph)

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_init_worker, initargs=self._init_args)
        return self._pool

    def submit(self, job: TrialJob) -> Future:
        if self.workers == 1:
            future = Future()
            future.set_result(self.local.run(job))
            return future
        return self._executor().submit(_run_in_worker, job)

    def run(self, jobs: Iterable[TrialJob], on_done: Callable[[TrialJob, dict], None]) -> None:
        """Every job, `on_done(job, record)` in this process as each finishes."""
        jobs = list(jobs)
        if self.workers == 1:
            for job in jobs:
                on_done(job, self.local.run(job))
            return
        pending = {self._executor().submit(_run_in_worker, job): job for job in jobs}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    on_done(pending.pop(future), future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> "TrialPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
