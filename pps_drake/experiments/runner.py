"""What a trial is, and the runner that runs one: the experiments' side of the pool (`pool.py`).

A `TrialJob` says where the blocks stand (an rng key, or the poses a previous attempt left), which
blocks, whether the reflex is on, with what aperture, and who chooses the trajectory: a policy spec. A
spec is a small frozen dataclass that builds the agent's policy in the worker (`FixedPlan`, `ReachChoice`,
`Exp11Choice`, `Exp13Choice`), so a job pickles cheaply and its digest names exactly what it was asked to
do.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import Exp11Planner, JacobianSource, Plan, ReachPolicy
from pps_drake.config import RunConfig, dump_config, load_run_config_text
from pps_drake.experiments.records import TrialRecord


@dataclass(frozen=True)
class FixedPlan:
    """A trajectory fixed in advance (Exp 2's random nodes, Exp 8's and 9's replays, Exp 12's)."""
    plan: Plan

    def build(self, runner: TrialRunner) -> Callable:
        return lambda objects: self.plan


@dataclass(frozen=True)
class ReachChoice:
    """The reach policy of Exp 3, 5, 6 or 7 (`experiment`), choosing at home with its own rng key."""
    experiment: str
    prop: dict
    feature: str
    rng_key: tuple

    def build(self, runner: TrialRunner) -> Callable:
        cache = ("reach", self.experiment, repr(self.prop), self.feature)
        if cache not in runner.policies:
            runner.policies[cache] = ReachPolicy(runner.jacobians(), self.experiment, self.prop, self.feature)
        rng = np.random.default_rng(list(self.rng_key))
        policy = runner.policies[cache]
        return lambda objects: policy(objects, rng)


@dataclass(frozen=True)
class Exp11Choice:
    """Exp 11's planner (the candidate across the target's axis, eq. 15's pre-shape)."""
    prop: dict
    offset: dict

    def build(self, runner: TrialRunner) -> Callable:
        cache = ("exp11", repr(self.prop), repr(self.offset))
        if cache not in runner.policies:
            runner.policies[cache] = Exp11Planner(runner.jacobians(), self.prop, self.offset)
        return runner.policies[cache].choose


@dataclass(frozen=True)
class Exp13Choice:
    """Exp 13's planner with the ingredients on, Exp 4's property, the nodes grown so far, and the starts
    (`Exp13Planner.choose`'s info["start_index"]) its earlier attempts at this placement tried."""
    prop: dict
    settings: object  # Exp13Settings
    ingredients: object  # approach.Ingredients
    grown: dict
    drop_percent: float
    target_color: str
    tried: tuple = ()

    def build(self, runner: TrialRunner) -> Callable:
        from pps_drake.agent.approach import Exp13Planner, GrownNodes
        return Exp13Planner(runner.jacobians(), self.prop, self.settings, self.ingredients,
                            GrownNodes.from_dict(self.grown), self.drop_percent, self.target_color,
                            self.tried).choose


@dataclass(frozen=True)
class TrialJob:
    """One trial: where the blocks stand (an rng key), who chooses the trajectory, with what aperture."""
    key: str
    placement_key: tuple
    blocks: tuple
    reflex: bool
    policy: FixedPlan | ReachChoice | Exp11Choice | Exp13Choice
    aperture: float = 100.0
    start_poses: tuple | None = None  # ((colour, [qw, qx, qy, qz, x, y, z]), ...): a retry's blocks as left
    rest_s: float = 0.0  # with start_poses: let the blocks come to rest this long (simulated) first
    timed: bool = False  # record the trial's wall time (not in results that must repeat exactly)
    meta: dict = field(default_factory=dict, compare=False, hash=False)


class TrialRunner:
    """Runs TrialJobs in this process: the worlds and policies, made once and reused. `meshcat`, if
    given, draws every world it makes (live viewing, in this process only)."""

    def __init__(self, config: RunConfig, graph: PPSGraph, meshcat=None):
        self.config, self.graph, self.meshcat = config, graph, meshcat
        self.worlds, self.policies = {}, {}
        self._jacobians: JacobianSource | None = None

    def world(self, blocks: tuple, reflex: bool):
        from pps_drake.experiments.trial_world import TrialWorld
        if (blocks, reflex) not in self.worlds:
            self.worlds[(blocks, reflex)] = TrialWorld(self.config, self.graph, list(blocks), reflex=reflex,
                                                       meshcat=self.meshcat)
        return self.worlds[(blocks, reflex)]

    def jacobians(self) -> JacobianSource:
        """The agent's local Jacobians, with small moves made in a kinematic world of their own if asked."""
        if self._jacobians is None:
            from pps_drake.experiments.trial_world import agent_depth_scale
            from pps_drake.sim.probe import SmallMoveProber
            scale = agent_depth_scale(self.config, self.graph)
            self._jacobians = JacobianSource(self.graph, scale, self.config.reach,
                                             lambda: SmallMoveProber(self.config, self.graph.self_model, scale))
        return self._jacobians

    def trial(self, world, poses: dict, choose: Callable, aperture: float) -> TrialRecord:
        """The trial itself (a subclass may stand in for the world here, e.g. in tests of the sequences)."""
        return world.trial(poses, choose, aperture)

    def __call__(self, job: TrialJob) -> dict:
        world = self.world(job.blocks, job.reflex)
        if job.start_poses is None:
            poses = world.place_blocks_by_key(job.placement_key)
        else:
            from pps_drake.experiments.trial_world import block_poses_of
            poses = block_poses_of(job.start_poses)
            if job.rest_s > 0:
                poses = world.rest(poses, job.rest_s)
        start = time.perf_counter()
        record = self.trial(world, poses, job.policy.build(self), job.aperture).to_dict()
        if job.timed:
            record["wall_time_s"] = time.perf_counter() - start
        return record


@dataclass(frozen=True)
class RunnerFactory:
    """A picklable `make_runner` for the pool: the config as YAML text (Drake's own typed form), the graph,
    and the runner class."""
    config_yaml: str
    graph: PPSGraph
    runner: type = TrialRunner

    @classmethod
    def of(cls, config: RunConfig, graph: PPSGraph, runner: type = TrialRunner) -> RunnerFactory:
        return cls(dump_config(config), graph, runner)

    def __call__(self) -> TrialRunner:
        return self.runner(load_run_config_text(self.config_yaml), self.graph)
