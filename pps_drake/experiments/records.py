"""The trial record: what one trial in the dynamic world recorded, as the agent saw it and as Drake knows it.

A `TrialRecord` is what `TrialWorld.trial` returns and what a checkpoint stores (as `to_dict()`, in the
key order of its fields). The experiments add their verdicts to the stored dict (`outcome` for the reach
experiments, `grasp` and the trial's `key`, `placement_index`, `target` and `job` digest for the grasp
experiments); `RECORD_EXTRAS` names them, so that a stored record is read back with nothing unknown.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from pps_drake.errors import PpsError

# What the experiments add to a stored record beside the trial's own fields.
RECORD_EXTRAS = ("outcome", "key", "placement_index", "target", "job", "grasp", "wall_time_s", "attempt", "reach")


@dataclass(kw_only=True)
class TrialRecord:
    """One trial: the placement, the plan and how it ran, the agent's percepts, and the ground truth.

    The agent's side: `object_hues`, `ious` (each object's final mask against its initial one),
    `object_masks` (packed), `objects` (mask size, depth range, centre, axis), `apertures` (every
    percept's), `return_nodes` and `return_hand_meets` (the target met by the stored hand percept at
    each graph node of the way home, section 5.1.1). The truth's: `ground_truth` (per block: contact,
    the bodies that touched it, how far it moved and tilted), `reflex_active_truth`, `return_held_truth`
    (both finger pads on the block at each node of the way home)."""
    placement: dict  # colour -> block position (m)
    placement_yaw: dict = field(default_factory=dict)
    path: list  # the graph path from home
    n_f: int
    q_f_star: list | None = None
    extra: list = field(default_factory=list)
    replace_last: bool = False
    w2: float | None = None
    watch_until: int | None = None
    stop_at_reflex: float | None = None
    past_own_hand: bool = False
    carry: list | None = None  # Exp 13's way home with the block in hand (`Plan.carry`, `Plan.carry_path`)
    carry_path: list | None = None
    carry_joint_speeds: list | None = None  # Exp 13: each joint's speed on the carry (`Plan.carry_joint_speeds`)
    hold_at_home_s: float | None = None  # Exp 13: the hold at home after a hand closed (`Plan.hold_at_home_s`)
    prompt_moves: bool | None = None  # Exp 13: True, each move started at once (`Plan.prompt_moves`)
    info: dict = field(default_factory=dict)
    n_waypoints: int = 0
    executed_path: list = field(default_factory=list)
    stop_index: int = 0
    change_seen_at: int | None = None
    occlusion_reruns: int = 0
    object_hues: list = field(default_factory=list)
    ious: list
    object_masks: list | None = None
    objects: list
    ground_truth: dict
    sim_time: float = 0.0
    apertures: list = field(default_factory=list)
    commanded_aperture: float = 100.0
    reflex_active_truth: bool = False
    return_nodes: list = field(default_factory=list)
    return_hand_meets: list | None = None  # None: no object was seen, so nothing to check on the way home
    return_held_truth: list | None = None
    # with `past_own_hand` (Exp 13): was the target seen at all (min_object_pixels) at each node of the way
    # home? Where its own hand hides it, the agent's check there is no evidence either way
    return_target_seen: list | None = None
    block_poses_after: dict = field(default_factory=dict)  # colour -> [qw, qx, qy, qz, x, y, z] at the end

    def to_dict(self) -> dict:
        """The stored form: every field in order, less the optional ones that were never set."""
        out = dataclasses.asdict(self)
        for name in ("carry", "carry_path", "carry_joint_speeds", "hold_at_home_s", "prompt_moves", "object_masks",
                     "return_hand_meets", "return_held_truth", "return_target_seen"):
            if out[name] is None:
                del out[name]
        return out

    @classmethod
    def from_dict(cls, stored: dict) -> TrialRecord:
        """A stored record read back (the experiments' own additions left out); unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(stored) - names - set(RECORD_EXTRAS)
        if unknown:
            raise PpsError(f"a stored trial record has unknown fields: {', '.join(sorted(unknown))}")
        try:
            return cls(**{k: v for k, v in stored.items() if k in names})
        except TypeError as e:
            raise PpsError(f"a stored trial record is incomplete ({e})") from None
