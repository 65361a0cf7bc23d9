"""Experiment 1: the PPS graph built by motor babbling (paper section 3.2, eqs. 4, 5 and 9).

From the home configuration, each joint's step is drawn from N(0, 0.1 * range(q^k)) (eq. 9). A proposal
is rejected if it breaks a joint limit, if the hand would leave the field of view, or if the
configuration or the straight joint-space motion to it collides with the table or the robot's own body.
These checks ask Drake's kinematics and collision checker (`GroundTruth`): the analog of the paper's
"manufacturer-provided forward kinematics model ... used nowhere else", and indeed used nowhere else
by the agent (the robot's controller asks it once more, to refuse a move off the graph into the robot's
own body: `probe.SmallMoveProber.moves_to`, Exp 13). Accepted steps are executed by the agent in the
kinematic world, which takes a percept at each new node; the agent's perception turns it into the node's
stored masks, depth ranges and centres.

Babbling checkpoints every `checkpoint_every` nodes; a rerun with the same config and seed resumes from
the checkpoint and gives the same graph as an uninterrupted run.
"""
import dataclasses
import io
import json
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from pps_drake.agent.graph import GraphFileError, PPSGraph, read_archive
from pps_drake.agent.perception import SelfColorModel, pack_masks, perceive_hand
from pps_drake.config import RunConfig, dump_config, stage_fingerprint
from pps_drake.errors import PpsError
from pps_drake.experiments.checkpoint import (
    CheckpointDamaged,
    check_owner,
    load_checkpoint_file,
    remove_checkpoint_file,
    save_checkpoint_file,
)
from pps_drake.runlock import RunLock
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.world import build_world, follow_path

REJECTION_REASONS = ("joint_limit", "out_of_view", "configuration_collides", "motion_collides")
CHECKPOINT_SCHEMA = "pps_drake.babble-checkpoint/1"


class Babbler:
    """Rejection sampling of babbling steps (eq. 9), with the reasons for every rejection counted."""

    def __init__(self, truth: GroundTruth, sigma_fraction: float, view_margin_px: float, max_proposals: int,
                 aperture: float = 100.0):
        self.truth = truth
        self.lower, self.upper = truth.joint_limits()
        self.sigma = sigma_fraction * (self.upper - self.lower)
        self.view_margin_px = view_margin_px
        self.max_proposals = max_proposals
        self.aperture = aperture
        self.rejections = Counter({r: 0 for r in REJECTION_REASONS})

    def rejection(self, q_from: np.ndarray, q_to: np.ndarray) -> str | None:
        """Why q_to may not be the next node after q_from (None if it may)."""
        if np.any(q_to < self.lower) or np.any(q_to > self.upper):
            return "joint_limit"
        if not self.truth.in_view(self.truth.palm_uv_depth(q_to), self.view_margin_px)[0]:
            return "out_of_view"
        if not self.truth.config_collision_free(q_to, self.aperture):
            return "configuration_collides"
        if not self.truth.segment_collision_free(q_from, q_to, self.aperture):
            return "motion_collides"
        return None

    def step(self, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for _ in range(self.max_proposals):
            proposal = q + rng.normal(0.0, self.sigma)
            reason = self.rejection(q, proposal)
            if reason is None:
                return proposal
            self.rejections[reason] += 1
        raise PpsError(f"babbling found no acceptable step from a node in {self.max_proposals} proposals")


@dataclasses.dataclass
class BabbleProgress:
    """What is babbled so far: enough to resume exactly."""
    q: list = dataclasses.field(default_factory=list)
    palm_masks: list = dataclasses.field(default_factory=list)
    hand_masks: list = dataclasses.field(default_factory=list)
    palm_depth_range: list = dataclasses.field(default_factory=list)
    hand_depth_range: list = dataclasses.field(default_factory=list)
    palm_center: list = dataclasses.field(default_factory=list)
    hand_center: list = dataclasses.field(default_factory=list)
    home_rgb: np.ndarray | None = None
    home_depth: np.ndarray | None = None
    self_model: SelfColorModel | None = None
    rng_state: dict | None = None
    rejections: dict = dataclasses.field(default_factory=dict)
    wall_seconds: float = 0.0

    def add(self, q, hand) -> None:
        self.q.append(np.asarray(q, float))
        self.palm_masks.append(pack_masks(hand.palm_mask[None])[0])
        self.hand_masks.append(pack_masks(hand.hand_mask[None])[0])
        self.palm_depth_range.append(hand.palm_depth_range)
        self.hand_depth_range.append(hand.hand_depth_range)
        self.palm_center.append(hand.palm_center)
        self.hand_center.append(hand.hand_center)

    def arrays(self) -> dict:
        return {"palm_masks": np.array(self.palm_masks, np.uint8), "hand_masks": np.array(self.hand_masks, np.uint8),
                "palm_depth_range": np.array(self.palm_depth_range, float),
                "hand_depth_range": np.array(self.hand_depth_range, float),
                "palm_center": np.array(self.palm_center, float), "hand_center": np.array(self.hand_center, float)}


def checkpoint_path(out: Path) -> Path:
    return out.with_name(out.stem + ".checkpoint.npz")


def save_checkpoint(path: Path, progress: BabbleProgress, fingerprint: str) -> None:
    arrays = {"schema": np.array(CHECKPOINT_SCHEMA), "fingerprint": np.array(fingerprint),
              "q": np.array(progress.q), "home_rgb": progress.home_rgb, "home_depth": progress.home_depth,
              "rng_state": np.array(json.dumps(progress.rng_state)),
              "rejections": np.array(json.dumps(progress.rejections)),
              "wall_seconds": np.array(progress.wall_seconds), **progress.arrays(), **progress.self_model.to_arrays()}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    save_checkpoint_file(path, buffer.getvalue())


def load_checkpoint(path: Path, fingerprint: str) -> BabbleProgress:
    try:
        arrays = read_archive(path, CHECKPOINT_SCHEMA, required=("fingerprint", "q", "rng_state"))
    except GraphFileError as e:
        raise CheckpointDamaged(str(e).rpartition(": ")[2] if ": " in str(e) else str(e)) from None
    check_owner(path, CHECKPOINT_SCHEMA, str(arrays["fingerprint"]), CHECKPOINT_SCHEMA, fingerprint)
    progress = BabbleProgress(q=list(arrays["q"]), home_rgb=arrays["home_rgb"], home_depth=arrays["home_depth"],
                              self_model=SelfColorModel.from_arrays(arrays),
                              rng_state=json.loads(str(arrays["rng_state"])),
                              rejections=json.loads(str(arrays["rejections"])),
                              wall_seconds=float(arrays["wall_seconds"]))
    for key in ("palm_masks", "hand_masks", "palm_depth_range", "hand_depth_range", "palm_center", "hand_center"):
        setattr(progress, key, list(arrays[key]))
    return progress


def run_fingerprint(config: RunConfig) -> str:
    """What makes two babbling runs the same run: the config (with its seed), less the checkpoint interval."""
    same = dataclasses.replace(config, babble=dataclasses.replace(config.babble, checkpoint_every=1))
    return stage_fingerprint(same, "babble")


def babble(config: RunConfig, out: str | Path, progress_callback: Callable[[int, int], None] | None = None,
           stop_after: int | None = None) -> PPSGraph | None:
    """Build the PPS graph of `config.babble.nodes` nodes and save it at `out` (with a checkpoint beside it).

    `stop_after` ends the run (leaving the checkpoint) once that many nodes are done: for tests of resuming.
    Returns the graph, or None if stopped early.
    """
    config.validate()
    out = Path(out)
    fingerprint = run_fingerprint(config)
    checkpoint = checkpoint_path(out)
    with RunLock(out, folder=False):
        state = load_checkpoint_file(checkpoint, lambda path: load_checkpoint(path, fingerprint)) or BabbleProgress()
        return _babble(config, out, state, fingerprint, progress_callback, stop_after)


def _babble(config: RunConfig, out: Path, state: BabbleProgress, fingerprint: str, progress_callback,
            stop_after: int | None) -> PPSGraph | None:
    settings, perception = config.babble, config.perception
    world_config = config.world.for_babbling()
    checkpoint = checkpoint_path(out)
    started = time.perf_counter() - state.wall_seconds

    truth = GroundTruth(world_config)
    babbler = Babbler(truth, settings.sigma_fraction, settings.view_margin_px, settings.max_proposals_per_node,
                      world_config.home_aperture)
    babbler.rejections.update(state.rejections)
    rng = np.random.default_rng(config.seed)
    if state.rng_state is not None:
        rng.bit_generator.state = state.rng_state
    frames = []
    world = build_world(world_config, on_percept=frames.append)
    simulator = Simulator(world.diagram)
    context = simulator.get_mutable_context()
    q = np.asarray(state.q[-1] if state.q else world_config.home_q, float)
    world.reset(context, q)
    simulator.Initialize()

    total = settings.nodes
    while len(state.q) < total:
        done = len(state.q)
        # The first chunk is long enough to learn the self-colour model from its frames.
        size = max(settings.checkpoint_every, perception.self_model_frames) if done == 0 else settings.checkpoint_every
        size = min(size, total - done)
        nodes = [q] if done == 0 else []
        while len(nodes) < size:
            q = babbler.step(q, rng)
            nodes.append(q)
        frames.clear()
        waypoints = np.column_stack([nodes, np.full(len(nodes), world_config.home_aperture)])
        if not follow_path(world, simulator, waypoints):
            raise PpsError("the agent did not finish a babbling path in time")
        if len(frames) != len(nodes):
            raise PpsError(f"expected {len(nodes)} percepts, got {len(frames)}")
        if state.self_model is None:
            state.self_model = SelfColorModel.learn([f.rgb for f in frames[:perception.self_model_frames]], perception)
            state.home_rgb, state.home_depth = frames[0].rgb, frames[0].depth
        for node, percept in zip(nodes, frames):
            state.add(node, perceive_hand(percept.rgb, percept.depth, state.self_model, perception))
        state.rng_state = rng.bit_generator.state
        state.rejections = dict(babbler.rejections)
        state.wall_seconds = time.perf_counter() - started
        if progress_callback:
            progress_callback(len(state.q), total)
        if len(state.q) < total:
            save_checkpoint(checkpoint, state, fingerprint)
            if stop_after is not None and len(state.q) >= stop_after:
                return None

    meta = {"seed": config.seed, "config": dump_config(config), "rejections": state.rejections,
            "joint_lower": babbler.lower.tolist(), "joint_upper": babbler.upper.tolist(),
            "wall_seconds": time.perf_counter() - started, "schema_notes": "see pps_drake/graph.py"}
    graph = PPSGraph.from_babbling(np.array(state.q), np.full(total, world_config.home_aperture), state.arrays(),
                                   (world_config.camera.height, world_config.camera.width), state.self_model, meta,
                                   home_rgb=state.home_rgb, home_depth=state.home_depth)
    graph.save(out)
    remove_checkpoint_file(checkpoint)
    return graph
