"""The trial world: the dynamic world in which the agent runs one trajectory, and what it records.

The experimenter places the blocks (seeded, unoccluded, in view), lets the agent act, and records
Drake's ground truth (contacts, block poses, the reflex latch, the fingers on the block) beside the
agent's own percepts, in a `TrialRecord`, for scoring. The agent's choices come from
`pps_drake.agent.policies`, and it sees only its own percepts.
"""
import dataclasses
import time
from collections.abc import Callable

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from pps_drake.agent import reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.grasp import return_intersections
from pps_drake.agent.perception import (
    apparent_change,
    depth_range,
    iou,
    object_mask_by_hue,
    own_hand_absent,
    pack_masks,
    perceive_objects,
)
from pps_drake.agent.policies import plan_of
from pps_drake.config import RunConfig
from pps_drake.errors import PpsError
from pps_drake.experiments.placement import sample_unoccluded_placements
from pps_drake.experiments.records import TrialRecord
from pps_drake.sim.camera import camera_intrinsics
from pps_drake.sim.free_motion import FreeMotion
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.models import HAND_BODIES
from pps_drake.sim.palmar import PAD_BODIES
from pps_drake.sim.world import build_world, follow_path


def block_poses_of(stored: dict) -> dict:
    """Block poses as a record stores them (`block_poses_after`: colour -> [qw, qx, qy, qz, x, y, z])."""
    return {color: RigidTransform(Quaternion(np.asarray(p[:4], float)), np.asarray(p[4:], float))
            for color, p in dict(stored).items()}


def agent_depth_scale(config: RunConfig, graph: PPSGraph) -> float:
    """The agent's pixels per metre of depth (reach.depth_scale) for this camera and graph."""
    return reach.depth_scale(graph, camera_intrinsics(config.world.camera)[0], config.reach.depth_scale_px_per_m)


@dataclasses.dataclass(frozen=True)
class MoveTime:
    """One move of a trial, for benchmarks: its part of the trial ("home": the first percept; "way in"; "way
    home", the carry included; "hold": the hold at home and the look after it), the simulated seconds it
    took (0 for a kinematic move) and the wall seconds."""
    part: str
    simulated_s: float
    wall_s: float


class TrialWorld:
    """The dynamic world with the given blocks, in which the agent runs graph trajectories."""

    def __init__(self, config: RunConfig, graph: PPSGraph, blocks: list[str], reflex: bool = False,
                 log_commands: bool = False, meshcat=None):
        scene = dataclasses.replace(config.world.scene, blocks=list(blocks), palm_marker=False)
        self.config = dataclasses.replace(config.world, mode="dynamic", scene=scene,
                                          reflex=dataclasses.replace(config.world.reflex, enabled=reflex))
        self.frames = []
        self.world = build_world(self.config, on_percept=self.frames.append, log_commands=log_commands,
                                 meshcat=meshcat)
        self.truth = GroundTruth(self.config)
        self.simulator = Simulator(self.world.diagram)
        self.context = self.simulator.get_mutable_context()
        self.graph = graph
        self.perception = config.perception
        self.settings = config.reach
        self.scale = agent_depth_scale(config, graph)
        kinematic = self.config.control.free_motion == "kinematic"
        self.free_motion = FreeMotion(self.world, self.config.control) if kinematic else None
        self.kinematic_moves = 0  # moves made kinematically so far (for benchmarks)
        self.move_times: list[MoveTime] = []  # the last trial's moves (for benchmarks)

    def place_blocks(self, rng: np.random.Generator, colors: list[str] | None = None) -> dict:
        return sample_unoccluded_placements(self.world, self.truth, rng, colors)

    def place_blocks_by_key(self, key) -> dict:
        """The blocks placed by the rng that `key` seeds (a placement's key: `sets.evaluation_placement_key`,
        or a trial job's), so that every trial and tool with the key sees the same placement."""
        return self.place_blocks(np.random.default_rng(list(key)))

    def rest(self, poses: dict, seconds: float) -> dict:
        """The experimenter waits `seconds` (simulated), the arm at home, for the blocks posed as given (as a
        trial left them, perhaps still falling) to come to rest; returns their poses then."""
        self.world.reset(self.context, self.graph.q[self.graph.home], 100.0, poses)
        self.context.SetTime(0.0)
        self.simulator.Initialize()
        self.simulator.AdvanceTo(seconds)
        return self.world.block_poses(self.context)

    def _go(self, q: np.ndarray, aperture: float = 100.0, may_be_kinematic: bool = True,
            closed_drop: float | None = None, part: str = "way in", prompt: bool = False, joint_speeds=None):
        """Move to one configuration and return the percept taken there (a free move kinematically). With
        `closed_drop`, a hand that closes unbidden on the way ends the move once it is still there; with
        `prompt`, the move ends at the agent's next update after that percept; with `joint_speeds`, each
        joint moves at up to its own speed (`follow_path`). The move's times are kept in `move_times` as
        `part` of the trial."""
        wall, simulated = time.perf_counter(), self.context.get_time()
        percept = self._move(q, aperture, may_be_kinematic, closed_drop, prompt, joint_speeds)
        self.move_times.append(MoveTime(part, self.context.get_time() - simulated, time.perf_counter() - wall))
        return percept

    def _move(self, q: np.ndarray, aperture: float, may_be_kinematic: bool, closed_drop: float | None,
              prompt: bool, joint_speeds=None):
        self.frames.clear()
        if may_be_kinematic and self.free_motion is not None and self.free_motion.is_free(self.context, q):
            self.free_motion.move(self.context, q)
            agent = self.world.agent
            agent_context = agent.GetMyMutableContextFromRoot(self.context)
            agent.reset(agent_context, np.concatenate([q, [aperture]]))
            self.kinematic_moves += 1
            self.frames.append(agent.sense(agent_context))  # the percept, as a simulated move delivers it
        elif not follow_path(self.world, self.simulator, np.concatenate([q, [aperture]])[None],
                             closed_drop=closed_drop, prompt=prompt, joint_speeds=joint_speeds):
            raise PpsError("the agent did not reach a waypoint in time")
        return self.frames[-1]

    def start_at_home(self, poses: dict, aperture: float = 100.0) -> tuple:
        """The blocks placed as `poses` and the arm at home: the agent's first percept there (a simulated
        move, so that the blocks settle as placed) and the objects it sees in it."""
        graph, home_q = self.graph, self.graph.q[self.graph.home]
        self.world.reset(self.context, home_q, aperture, poses)
        self.context.SetTime(0.0)
        self.simulator.Initialize()
        self.move_times.clear()
        start = self._go(home_q, aperture, may_be_kinematic=False, part="home")
        return start, perceive_objects(start.rgb, start.depth, graph.self_model, self.perception, graph.home_depth)

    def trial(self, poses: dict, choose: Callable, aperture: float = 100.0) -> TrialRecord:
        """One trajectory: perceive at home, let `choose(objects)` plan it (a `Plan`, or (n_f, q_f*, info)),
        go, and return home the way it came.

        At each waypoint the agent compares every object's mask with its initial one; an apparent change
        (IOU under `apparent_change_iou`; with `plan.past_own_hand`, on the pixels its hand leaves visible)
        or arriving at the end sends it back home along the path. If home does not confirm the change (an
        occlusion), the trajectory runs again, past that waypoint. A hand that closed unbidden after
        `plan.watch_until` goes home by `plan.carry_waypoints` if the plan has them (each joint at up to
        `plan.carry_joint_speeds`, if set), and holds still there
        `plan.hold_at_home_s` before its last look, Drake's truth taken then too (Exp 13); with
        `plan.prompt_moves`, each move after the first percept ends at the agent's next update after its
        percept. Every
        percept's aperture is kept (the Palmar reflex is sensed through it), and on the last way home the
        target's mask and depth range at each graph node (the grasp check of section 5.1.1).
        """
        graph, world = self.graph, self.world
        home_q = graph.q[graph.home]
        start, objects = self.start_at_home(poses, aperture)
        hues = [o.hue for o in objects]
        initial = [o.mask for o in objects]
        plan = plan_of(graph, choose(objects))
        waypoints, nodes = plan.waypoints(graph)
        prompt = plan.prompt_moves
        last = len(waypoints)
        skip, occlusions = 0, 0
        apertures = [float(start.q[7])]
        while True:
            stop, triggered, closed = last, None, False
            for k, q in enumerate(waypoints, start=1):
                percept = self._go(q, aperture, closed_drop=plan.stop_at_reflex, part="way in", prompt=prompt)
                apertures.append(float(percept.q[7]))
                if plan.stop_at_reflex is not None and percept.q[7] < aperture - plan.stop_at_reflex:
                    stop, closed = k, True  # the hand closed unbidden: the grasp is made, go home with it
                    break
                if k <= skip or (plan.watch_until is not None and k > plan.watch_until):
                    continue
                current = [object_mask_by_hue(percept.rgb, graph.self_model, h, self.perception) for h in hues]
                visible = own_hand_absent(percept.rgb, graph.self_model) if plan.past_own_hand else None
                if any(apparent_change(a, b, self.settings.apparent_change_iou, visible, self.perception.min_object_pixels)
                       for a, b in zip(initial, current)):
                    stop, triggered = k, k
                    break
            speeds = None
            if closed and plan.carry_path and (plan.watch_until is None or stop > plan.watch_until):
                back = plan.carry_waypoints(graph)  # lifted, then home over nodes kept high
                speeds = plan.carry_joint_speeds
            else:
                back = list(zip(waypoints, nodes))[:max(stop - 1, 0)][::-1]  # the way it came
                back.append((home_q, graph.home))
            way_home = []
            for q, n in back:
                final_percept = self._go(q, aperture, part="way home", prompt=prompt, joint_speeds=speeds)
                apertures.append(float(final_percept.q[7]))
                if n >= 0 and hues:
                    way_home.append((n, final_percept, self._held_truth(plan.target_color)))
            if closed and plan.hold_at_home_s:  # still at home a while, then look there again
                wall = time.perf_counter()
                self.simulator.AdvanceTo(self.context.get_time() + plan.hold_at_home_s)
                self.move_times.append(MoveTime("hold", plan.hold_at_home_s, time.perf_counter() - wall))
                final_percept = self._go(home_q, aperture, may_be_kinematic=False, part="hold", prompt=prompt)
                apertures.append(float(final_percept.q[7]))
                if way_home and way_home[-1][0] == graph.home:
                    way_home[-1] = (graph.home, final_percept, self._held_truth(plan.target_color))
            final = [object_mask_by_hue(final_percept.rgb, graph.self_model, h, self.perception) for h in hues]
            ious = [iou(a, b) for a, b in zip(initial, final)]
            confirmed = any(v < self.settings.apparent_change_iou for v in ious)
            if triggered is not None and triggered < last and not confirmed and occlusions < last:
                occlusions += 1
                skip = triggered
                continue
            break
        reflex_truth = bool(world.port("reflex_active").Eval(self.context)[0] > 0.5)  # the latch holds to the end
        record = self._record(poses, objects, plan, last, stop, triggered, occlusions, ious)
        record.apertures = apertures
        record.commanded_aperture = float(aperture)
        record.reflex_active_truth = reflex_truth
        record.return_nodes = [n for n, _, _ in way_home]
        if hues:  # the first object is the target
            masks = np.array([object_mask_by_hue(p.rgb, graph.self_model, hues[0], self.perception)
                              for _, p, _ in way_home])
            ranges = np.array([depth_range(m, p.depth) for m, (_, p, _) in zip(masks, way_home)])
            border = self.perception.past_hand_border_px if plan.past_own_hand else 0
            meets = return_intersections(graph, record.return_nodes, masks, ranges, border) if len(way_home) else []
            record.return_hand_meets = [bool(v) for v in meets]
            record.return_held_truth = [h for _, _, h in way_home]
            if plan.past_own_hand:  # Exp 13: where its own hand hides the target, the check says nothing
                record.return_target_seen = [bool(m.sum() >= self.perception.min_object_pixels) for m in masks]
        return record

    def _held_truth(self, color: str | None) -> bool:
        """Ground truth: both finger pads touch the block now (scoring only)."""
        if color is None:
            return False
        monitor = self.world.contact_monitor
        touching = monitor.touching(monitor.GetMyContextFromRoot(self.context)).get(color, set())
        return set(PAD_BODIES) <= touching

    def _record(self, poses, objects, plan, last, stop, triggered, occlusions, ious) -> TrialRecord:
        monitor = self.world.contact_monitor
        log = monitor.log(monitor.GetMyContextFromRoot(self.context))
        after = self.world.block_poses(self.context)
        truth = {}
        for color, before in poses.items():
            moved_m = float(np.linalg.norm(after[color].translation() - before.translation()))
            tilt = float(np.degrees(np.arccos(np.clip(after[color].rotation().matrix()[2, 2], -1.0, 1.0))))
            truth[color] = {"robot_contact": bool(log.touched_by.get(color)),
                            "hand_contact": log.hand_touched(color, HAND_BODIES),
                            "touched_by": sorted(log.touched_by.get(color, set())), "moved_m": moved_m,
                            "tilt_deg": tilt,
                            "moved": moved_m > self.settings.moved_threshold_m or tilt > 5.0}
        path = plan.path
        return TrialRecord(
            placement={c: X.translation().tolist() for c, X in poses.items()},
            placement_yaw={c: float(RollPitchYaw(X.rotation()).yaw_angle()) for c, X in poses.items()},
            path=path, n_f=plan.n_f,
            q_f_star=None if plan.q_f_star is None else np.asarray(plan.q_f_star).tolist(),
            extra=[np.asarray(q).tolist() for q in plan.extra], replace_last=plan.replace_last,
            w2=plan.w2, watch_until=plan.watch_until, stop_at_reflex=plan.stop_at_reflex,
            past_own_hand=plan.past_own_hand, info=plan.info,
            carry=[np.asarray(q).tolist() for q in plan.carry] if plan.carry_path else None,
            carry_path=[int(n) for n in plan.carry_path] if plan.carry_path else None,
            carry_joint_speeds=([float(v) for v in plan.carry_joint_speeds]
                                if plan.carry_path and plan.carry_joint_speeds is not None else None),
            hold_at_home_s=plan.hold_at_home_s, prompt_moves=True if plan.prompt_moves else None,
            n_waypoints=last, executed_path=path[: stop + 1], stop_index=stop,
            change_seen_at=triggered, occlusion_reruns=occlusions,
            object_hues=[o.hue for o in objects], ious=ious,
            object_masks=[pack_masks(o.mask[None])[0].tolist() for o in objects],
            objects=[{"mask_pixels": int(o.mask.sum()), "depth_range": o.depth_range.tolist(),
                      "center": o.center.tolist(), "axis": o.axis.tolist(),
                      **({} if o.body is None else {"body_pixels": int(o.body.mask.sum()),
                                                    "body_center": o.body.center.tolist()})}
                     for o in objects],
            ground_truth=truth, sim_time=self.context.get_time(),
            block_poses_after={c: [*X.rotation().ToQuaternion().wxyz(), *X.translation()] for c, X in after.items()})
