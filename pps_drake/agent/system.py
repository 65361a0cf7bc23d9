"""The agent as a Drake LeafSystem: it follows a joint-space path and takes percepts at its nodes.

It knows nothing of its kinematics. It senses proprioception (7 joint angles and the aperture), the
colour and depth images and the Palmar signal; it outputs a commanded configuration. Moving along an
edge is linear interpolation of every joint angle (paper, section 3.2), at a speed bounded by
`max_joint_speed` for the fastest joint (infinite in kinematic mode: the arm is placed), or, on a path
given its own joint speeds, each joint bounded by its own (Exp 13's carry home). At a node
marked for observation it waits until proprioception says the arm has arrived and is still, then
hands a `Percept` to the `on_percept` callback: what is learned from it is plain Python elsewhere.
"""
from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U

from pps_drake.config import N_COMMAND, AgentSettings

CLOSED_STILL_PERCENT = 1.0  # aperture % per update: fingers that closed unbidden have stopped on what they hold


@dataclass
class Percept:
    """What the agent senses while paused at a node."""
    time: float
    node: int  # index of the waypoint in the path being followed
    q: np.ndarray  # (8,) measured joint angles and aperture
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres (inf where nothing is in range)
    palmar: float
    settled: bool  # False if the arm had not come to rest before the timeout


@dataclass
class PathState:
    """The agent's abstract state: the path it follows and where it is on it."""
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, N_COMMAND)))
    observe: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    index: int = 0  # next waypoint
    start: np.ndarray = field(default_factory=lambda: np.zeros(N_COMMAND))  # segment start command
    progress: float = 0.0  # 0..1 along the current segment
    command: np.ndarray = field(default_factory=lambda: np.zeros(N_COMMAND))
    arrived: bool = False  # the command has reached the waypoint; waiting for the arm to settle
    waited: float = 0.0
    previous: np.ndarray = field(default_factory=lambda: np.full(N_COMMAND, np.nan))
    done: bool = True
    closed_drop: float | None = None  # end a waypoint once the hand has closed this far (%) unbidden
    joint_speeds: np.ndarray | None = None  # (7,) rad/s, each joint's own bound; None: `max_joint_speed` for all

    def __deepcopy__(self, memo):
        # Drake clones abstract state at every update; the path arrays are never mutated in place.
        return copy.copy(self)


class Agent(LeafSystem):
    def __init__(self, settings: AgentSettings, image_size: tuple[int, int], max_joint_speed: float | None = None,
                 on_percept: Callable[[Percept], None] | None = None):
        super().__init__()
        self.settings = settings
        self.max_joint_speed = settings.max_joint_speed if max_joint_speed is None else max_joint_speed
        self.on_percept = on_percept
        width, height = image_size
        self._proprioception = self.DeclareVectorInputPort("proprioception", N_COMMAND)
        self._color = self.DeclareAbstractInputPort("color_image", AbstractValue.Make(ImageRgba8U(width, height)))
        self._depth = self.DeclareAbstractInputPort("depth_image", AbstractValue.Make(ImageDepth32F(width, height)))
        self._palmar = self.DeclareVectorInputPort("palmar_signal", 1)
        self._state = self.DeclareAbstractState(AbstractValue.Make(PathState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(settings.update_period, 0.0, self._update)
        self.DeclareVectorOutputPort("commanded_configuration", N_COMMAND, self._calc_command,
                                     prerequisites_of_calc={self.abstract_state_ticket(self._state)})

    # ---- driving the agent from Python -------------------------------------------------------------
    def reset(self, context, command: np.ndarray) -> None:
        """Hold `command` (8,) with no path."""
        command = np.asarray(command, float).copy()
        self._set(context, PathState(start=command, command=command))

    def set_path(self, context, waypoints: np.ndarray, observe: np.ndarray | None = None,
                 closed_drop: float | None = None, joint_speeds=None) -> None:
        """Follow `waypoints` (k, 8) from the current command; observe marks the nodes to take percepts at.
        With `closed_drop` (%), a waypoint also ends once the hand has closed unbidden, its aperture that
        much below the command, and the arm and fingers are still: what the hand holds stops it there.
        With `joint_speeds` (7 rad/s), each segment takes as long as its slowest joint needs at its own
        speed, instead of its largest angle at `max_joint_speed`."""
        waypoints = np.atleast_2d(np.asarray(waypoints, float))
        if waypoints.ndim != 2 or waypoints.shape[1] != N_COMMAND or not np.all(np.isfinite(waypoints)):
            raise ValueError(f"a path is a (k, {N_COMMAND}) array of finite joint angles + aperture, "
                             f"not shape {waypoints.shape}")
        observe = np.ones(len(waypoints), bool) if observe is None else np.asarray(observe, bool)
        if observe.shape != (len(waypoints),):
            raise ValueError(f"observe needs one flag per waypoint ({len(waypoints)}), not {observe.shape}")
        if joint_speeds is not None:
            joint_speeds = np.asarray(joint_speeds, float)
            if joint_speeds.shape != (7,) or not np.all(np.isfinite(joint_speeds) & (joint_speeds > 0)):
                raise ValueError(f"joint speeds are 7 positive rad/s, not {joint_speeds.tolist()}")
        current = self.state(context).command
        self._set(context, PathState(path=waypoints, observe=observe, start=current.copy(),
                                     command=current.copy(), done=len(waypoints) == 0, closed_drop=closed_drop,
                                     joint_speeds=joint_speeds))

    def state(self, context) -> PathState:
        return context.get_abstract_state(self._state).get_value()

    def is_done(self, context) -> bool:
        return self.state(context).done

    def _set(self, context, state: PathState) -> None:
        context.get_mutable_abstract_state(self._state).set_value(state)

    # ---- the sensorimotor loop ---------------------------------------------------------------------
    def _update(self, context, state) -> None:
        s = copy.copy(self.state(context))
        measured = self._proprioception.Eval(context)
        if not s.done:
            self._step(context, s, measured)
        s.previous = measured.copy()
        state.get_mutable_abstract_state(self._state).set_value(s)

    def _step(self, context, s: PathState, measured: np.ndarray) -> None:
        dt = self.settings.update_period
        target = s.path[s.index]
        if not s.arrived:
            span = float(np.max(np.abs(target[:7] - s.start[:7])))
            if s.joint_speeds is not None and not math.isinf(self.max_joint_speed):
                duration = float(np.max(np.abs(target[:7] - s.start[:7]) / s.joint_speeds))
                s.progress = 1.0 if duration < 1e-12 else min(1.0, s.progress + dt / duration)
            elif math.isinf(self.max_joint_speed) or span < 1e-12:
                s.progress = 1.0
            else:
                s.progress = min(1.0, s.progress + self.max_joint_speed * dt / span)
            s.command = s.start + s.progress * (target - s.start)
            if s.progress >= 1.0:
                s.command = target.copy()
                s.arrived, s.waited = True, 0.0
            return
        s.waited += dt
        tolerance = self.settings.settle_tolerance
        near = float(np.max(np.abs(measured[:7] - target[:7]))) < tolerance
        still = bool(np.all(np.abs(measured[:7] - s.previous[:7]) < tolerance))
        timed_out = s.waited >= self.settings.settle_timeout
        held = (s.closed_drop is not None and still and measured[7] < target[7] - s.closed_drop
                and abs(measured[7] - s.previous[7]) < CLOSED_STILL_PERCENT)
        if not ((near and still) or held or timed_out):
            return
        if s.observe[s.index] and self.on_percept is not None:
            self.on_percept(self._percept(context, s.index, measured, settled=near and still))
        s.index += 1
        s.start, s.progress, s.arrived = s.command.copy(), 0.0, False
        s.done = s.index >= len(s.path)

    def sense(self, context, node: int = -1) -> Percept:
        """A percept now, with the arm at rest where it is (after a move the world made without the agent's
        path-following, e.g. a kinematic one)."""
        measured = np.array(self._proprioception.Eval(context))
        return self._percept(context, node, measured, settled=True)

    def _percept(self, context, node: int, measured: np.ndarray, settled: bool) -> Percept:
        rgb = np.array(self._color.Eval(context).data[:, :, :3])
        depth = np.array(self._depth.Eval(context).data[:, :, 0])
        return Percept(time=context.get_time(), node=node, q=measured.copy(), rgb=rgb, depth=depth,
                       palmar=float(self._palmar.Eval(context)[0]), settled=settled)

    def _calc_command(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.state(context).command)
