"""Configuration: dataclasses that Drake's YAML loader reads, with checks that fail in one clear line.

(No `from __future__ import annotations` here: Drake's YAML reads the fields' real types.)

A YAML file holds any subset of the fields of `WorldConfig`; what it leaves out keeps the defaults here.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from pps_drake.errors import ConfigError

JOINT_NAMES = ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2")
FINGER_JOINT_NAMES = ("l_gripper_l_finger_joint", "l_gripper_r_finger_joint")
N_COMMAND = len(JOINT_NAMES) + 1  # the agent's command and proprioception: 7 joint angles + aperture (percent open)
FINGER_STROKE = 0.020833  # m, published travel of each finger (0 = closed)
NEUTRAL_Q = (0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0)  # baxter_interface Limb.move_to_neutral
# Home: neutral with the shoulder turned in (s0 = -0.4), so that the hand rests in view just beyond the
# table's left edge, 23 cm above it (at neutral itself it is 0.84 m to the left, out of the camera's view).
HOME_Q = (-0.4, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0)
BLOCK_COLORS = ("red", "green", "blue")


@dataclass
class CameraSettings:
    """The fixed RGB-D camera, placed by a position and a point it looks at (world frame, metres).

    The paper reports neither the pose nor the lens. The default is the camera `pps-drake identify` found
    closest to the paper's held-in figures: 1.40 m high over the table's near edge, a 50 degree view. It
    holds the table top and the hand in most poses, but not the hand at home. The study started from a
    camera above and in front of Baxter's head (2.05 m, 45 degrees), which holds the home hand too; it
    stays as the profile `handpicked` (docs/experiments.md).
    """
    width: int = 160
    height: int = 120
    # A Kinect-class sensor's colour view is about 62 x 48 degrees, its depth view about 58 x 45; other RGB-D
    # sensors of the time range from about 40 (zoomed) to 70 degrees vertically: 20..75 is allowed.
    fov_y_degrees: float = 50.0
    # Mounted on a tripod or on Baxter's head: within 3 m of the robot's base and 0.2..2.5 m above the floor.
    position: list[float] = field(default_factory=lambda: [0.55, 0.05, 1.40])
    look_at: list[float] = field(default_factory=lambda: [0.75, 0.05, 0.80])
    # The depth sensor's working range (m): nearer or farther surfaces return no depth. A Kinect returns
    # nothing nearer than about 0.5 m (0.4 m in near mode) and little beyond 4-6 m; 0.1 is an ideal sensor.
    z_near: float = 0.1
    z_far: float = 6.0


@dataclass
class SceneSettings:
    """Where things stand. Heights follow the published Baxter set-up (base 0.93 m, table top 0.775 m)."""
    robot_base_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.93])
    # The table's centre (x, y) in the robot's frame (m). Unreported in the paper: its top must lie within
    # the left arm's reach (about 1.2 m from the shoulder) and clear of the base: x within 0.5..1.3 m.
    table_xy: list[float] = field(default_factory=lambda: [0.88, 0.0])  # published 1.0; see README
    # Unreported: tables and benches a Baxter works at stand 0.6..1.0 m high (the pedestal's base is 0.93 m).
    table_top_z: float = 0.775
    blocks: list[str] = field(default_factory=list)  # colours, each once: red, green, blue
    palm_marker: bool = True
    # "Rectangular prism blocks with a single long dimension" (paper, section 4.1), of unreported size: the
    # width must pass between the open finger pads (0.058 m apart) and not between the closed ones (0.016 m),
    # the length stand out as the long one (0.06..0.25 m).
    block_size: list[float] = field(default_factory=lambda: [0.035, 0.035, 0.11])


@dataclass
class ControlSettings:
    """Dynamic mode: the discrete plant and the joint PD controllers (SAP, JointActuator gains)."""
    time_step: float = 0.002
    arm_kp: list[float] = field(default_factory=lambda: [800.0, 800.0, 400.0, 400.0, 100.0, 100.0, 50.0])
    arm_kd: list[float] = field(default_factory=lambda: [60.0, 60.0, 25.0, 25.0, 4.0, 4.0, 2.0])
    finger_kp: float = 2000.0
    finger_kd: float = 20.0
    # Baxter's own controller compensates gravity; we model that by switching gravity off for the robot.
    robot_gravity: bool = False
    # "kinematic": a move that keeps every robot geometry free_motion_margin from everything else, while
    # the blocks rest, is made without the contact dynamics (pps_drake/sim/free_motion.py); about 4-6x
    # faster trials, with the same outcomes on the paper profile (docs/experiments.md). "dynamic": every
    # move is simulated, as before.
    free_motion: str = "kinematic"
    free_motion_margin: float = 0.05  # m
    free_motion_step: float = 0.01  # rad: the segment is checked at most this far apart (max over joints)


@dataclass
class AgentSettings:
    """How the agent follows a joint-space path and when it takes a percept."""
    update_period: float = 0.02  # s
    max_joint_speed: float = 1.0  # rad/s of the fastest joint on a segment (dynamic mode; Baxter: 1.5)
    settle_tolerance: float = 0.005  # rad: |measured - commanded| per joint to count as arrived
    settle_timeout: float = 2.0  # s: take the percept anyway (the arm is blocked)


@dataclass
class ReflexSettings:
    """The innate Palmar reflex: when enabled and the beam is broken, the fingers close."""
    enabled: bool = False
    period: float = 0.004  # s between checks of the beam


@dataclass
class PerceptionSettings:
    """How the agent segments its percepts (OpenCV HSV units: hue 0-179, saturation and value 0-255)."""
    self_model_frames: int = 40  # babbling frames from which the agent learns its own colours
    change_threshold: int = 40  # colour change (max over channels) that counts as motion
    self_ratio: float = 0.5  # a colour bin is "self" when at least this share of its pixels moved
    palm_hue: list[int] = field(default_factory=lambda: [20, 40])  # the yellow marker (paper Fig. 2)
    palm_min_saturation: int = 80
    palm_min_value: int = 40  # shaded yellow stays yellow; the table (hue ~14) stays out
    hand_radius_factor: float = 2.5  # hand = self pixels within this many palm radii of the palm
    min_palm_pixels: int = 3
    min_object_pixels: int = 6
    object_hue_tolerance: float = 15.0  # an object's mask: novel pixels within this of its hue (shading shifts it)
    object_min_saturation: int = 30  # objects are coloured: black and grey pixels have no hue to match
    object_min_value: int = 20
    # An object's whole silhouette (Exp 13): its mask grown within this many pixels over those standing at
    # least this far (m) nearer than the empty scene seen from home
    silhouette_margin_px: int = 10
    silhouette_stand_off_m: float = 0.008
    # Exp 13's check that the target is with the hand on the way home: an object held behind the hand shows
    # only beside it, so the stored hand mask counts grown by this many pixels
    past_hand_border_px: int = 4
    # The object's top face (Exp 13, its yaw): the silhouette's pixels within this far (m) of its nearest depth
    top_face_depth_m: float = 0.02


@dataclass
class BabbleSettings:
    """Experiment 1: the PPS graph from motor babbling (paper section 3.2)."""
    nodes: int = 3000
    sigma_fraction: float = 0.1  # eq. 9: sigma_k = 0.1 * range(q^k)
    view_margin_px: float = 2.0  # the palm point must project this far inside the image
    max_proposals_per_node: int = 10000
    checkpoint_every: int = 250  # nodes between checkpoints


@dataclass
class ReachSettings:
    """Experiments 2-7: learning a reliable reach (paper section 4)."""
    trials: int = 40  # single-block placements for Exps 3, 5, 6, 7
    exp2_blocks: list[str] = field(default_factory=lambda: ["red", "green", "blue"])
    exp2_min_bumps: int = 20  # stop exploring when the smaller IOU cluster holds this many
    exp2_max_trajectories: int = 300
    target_block: str = "red"  # the single block of the evaluations
    apparent_change_iou: float = 0.8  # a mask this unlike its initial self at a node sends the arm home
    moved_threshold_m: float = 0.005  # ground truth: a block counts as moved beyond this (or 5 degrees)
    # The agent's centre c = (u, v, s * depth): s converts metres to pixel-equivalent units. 0 means
    # "derive it": the camera's focal length over the graph's median palm depth.
    depth_scale_px_per_m: float = 0.0
    distance_thresholds: list[float] = field(default_factory=lambda: [4.0, 8.0, 12.0, 16.0, 24.0, 32.0])
    # Exp 7's local Jacobian: "paper" (eq. 12, from the graph neighbours) or "small_moves" (pps_drake/probe.py:
    # central differences of the palm seen with the marker, as probed while the graph is built).
    jacobian_estimator: str = "paper"
    probe_delta: float = 0.05  # rad, for "small_moves"


@dataclass
class GraspSettings:
    """Experiments 8-12: learning a reliable grasp with the Palmar reflex (paper section 5)."""
    exp9_apertures: list[float] = field(default_factory=lambda: [0.0, 25.0, 50.0, 75.0])  # 100 % is Exp 8's
    reflex_drop_percent: float = 20.0  # an unbidden aperture drop this large, kept, is a reflex activation
    # Exp 11: the pre-shape offset of eq. 15 in pixels. 0 means "learn it": the mean image length of the
    # final motions of the Exp 8 trials that activated the reflex (the paper's 21 px was its own figure).
    preshape_offset_px: float = 0.0
    w2_step: float = 0.2  # rad between the wrist angles of Exp 12's linear search
    w2_max_steps: int = 8  # search at most this many steps each way from the example's own angle
    exp12_max_rounds: int = 3  # rounds of re-trying with new examples' wrist angles


@dataclass
class Exp13Settings:
    """Experiment 13, beyond the paper: a closed-loop approach along the gripper's own axis (exp13.py)."""
    # The palm's goals along the gripper axis, measured from the target's centre (m; positive: before it).
    # The first is the pre-grasp, reached while watching for a change; the rest are the final motion.
    approach_points_m: list[float] = field(default_factory=lambda: [0.08, 0.05, 0.03, 0.015, 0.0, -0.015])
    servo_iterations: int = 8  # eq. 13 steps at most to reach the pre-grasp (then 2 at each later point)
    servo_tolerance_px: float = 1.0  # the palm is there when its percept is this near the goal (scaled px)
    servo_max_step: float = 0.3  # rad: the largest joint-space step of one servo iteration
    # A start node's gripper vector shorter than this (scaled px; the hand seen end-on) gives a poor axis:
    # it costs `short_gripper_cost` px per px short when the start is chosen.
    gripper_vector_px: float = 10.0
    short_gripper_cost: float = 5.0
    # Exp 10's best bin for the gripper vector against the target's major axis, C(g, o) ~ 0: the start is
    # chosen among the configurations whose |C(g, o)| is under this, if there are any
    across_cosine: float = 0.25
    # A target whose major axis lies more than this many degrees from the line of sight is lying on the table:
    # the start is then chosen among the configurations whose gripper vector points within this many degrees
    # of straight down into the table (away from the camera), if there are any. 45: halfway.
    from_above_deg: float = 45.0
    # The start is chosen among the configurations whose gripper vector, made level, lies within this many
    # degrees of a normal of the target's top face (its yaw), if there are any: the pads close on two faces
    face_tolerance_deg: float = 10.0
    # The wrist's roll w2 is chosen among this many values over its babbled range, by the finger line seen
    # at each; values within `roll_tolerance` of the best |cos(finger line, o)| count as level.
    roll_candidates: int = 36
    roll_tolerance: float = 0.05
    # Starts checked, best first, by the gripper axis their roll shows (ingredient "sweep"): the first whose
    # axis so seen keeps the wishes it was chosen for is taken, else the first checked
    axis_checks: int = 4
    # A start from which the servo leaves one of its goals more than `reach_tolerance_px` away (scaled px)
    # gives way to the next best, `reach_checks` more at most; then the one that came nearest is kept
    reach_tolerance_px: float = 3.0
    reach_checks: int = 2
    # Once the block is in hand, the palm is lifted toward the camera to these heights above the block's
    # centre (m; servoed, `lift_iterations` steps at most each), and carried home over nodes at least that high.
    lift_points_m: list[float] = field(default_factory=lambda: [0.05, 0.1])
    lift_iterations: int = 2
    # The carry home stops at every `carry_stride`-th node of its route (1: at each), and at the last before
    # home: each stop waits for the arm, loaded, to settle. 2 halves the stops, each chord spanning two edges.
    carry_stride: int = 2
    # The carry's speeds (rad/s), each joint its own, from the lift on; empty: the fastest joint at
    # `agent.max_joint_speed`, as every other move. Baxter's published limits, [1.5, 1.5, 1.5, 1.5, 4, 4, 4],
    # make a grasp 1.2x faster, but blocks then slide out of the fingers at home after the last look (README)
    carry_joint_speeds: list[float] = field(default_factory=list)
    attempts: int = 5  # per placement, the first included: a detected miss or bump is tried again
    wave: int = 8  # attempts run in waves: nodes grown in a wave are there for the waves after it
    ablation_placements: int = 10  # the first this many placements (at most all) run with each ingredient off


@dataclass
class AnalysisSettings:
    """The ground-truth study of the graph (analysis/study.py)."""
    perception_nodes: int = 200  # nodes whose palm percepts are re-rendered and checked against the labels
    probe_nodes: int = 150  # nodes at which the small-move estimator is measured (0: skip)


@dataclass
class WorldConfig:
    mode: str = "kinematic"  # "kinematic" (no dynamics) or "dynamic" (contact physics)
    home_q: list[float] = field(default_factory=lambda: list(HOME_Q))
    home_aperture: float = 100.0  # percent open
    camera: CameraSettings = field(default_factory=CameraSettings)
    scene: SceneSettings = field(default_factory=SceneSettings)
    control: ControlSettings = field(default_factory=ControlSettings)
    agent: AgentSettings = field(default_factory=AgentSettings)
    reflex: ReflexSettings = field(default_factory=ReflexSettings)

    def for_babbling(self) -> "WorldConfig":
        """This world as babbling sees it: kinematic, no blocks, the palm marker held between the fingers."""
        return dataclasses.replace(self, mode="kinematic",
                                   scene=dataclasses.replace(self.scene, blocks=[], palm_marker=True))

    def validate(self) -> "WorldConfig":
        _check(self.mode in ("kinematic", "dynamic"), f"mode must be 'kinematic' or 'dynamic', not {self.mode!r}")
        _check_len("home_q", self.home_q, 7)
        _check(0.0 <= self.home_aperture <= 100.0, f"home_aperture must be within 0..100 %, not {self.home_aperture}")
        c = self.camera
        _check(8 <= c.width <= 4096 and 8 <= c.height <= 4096, f"camera size {c.width}x{c.height} is out of range")
        _check_len("camera.position", c.position, 3)
        _check_len("camera.look_at", c.look_at, 3)
        _check(0.0 < c.z_near < c.z_far, "camera needs 0 < z_near < z_far")
        _check(20.0 <= c.fov_y_degrees <= 75.0,
               f"camera.fov_y_degrees must be within 20..75 (an RGB-D sensor's lens), not {c.fov_y_degrees}")
        _check(math.hypot(c.position[0], c.position[1]) <= 3.0 and 0.2 <= c.position[2] <= 2.5,
               f"camera.position must be within 3 m of the robot and 0.2..2.5 m high, not {list(c.position)}")
        _check(0.05 <= c.z_near <= 1.0, f"camera.z_near (the depth sensor's nearest range) must be within 0.05..1.0 m, "
                                        f"not {c.z_near}")
        s = self.scene
        _check_len("scene.robot_base_xyz", s.robot_base_xyz, 3)
        _check_len("scene.table_xy", s.table_xy, 2)
        _check(0.5 <= s.table_xy[0] <= 1.3 and abs(s.table_xy[1]) <= 0.6,
               f"scene.table_xy must be within x 0.5..1.3 m and |y| <= 0.6 m (the left arm's reach), not {list(s.table_xy)}")
        _check(0.6 <= s.table_top_z <= 1.0, f"scene.table_top_z must be within 0.6..1.0 m, not {s.table_top_z}")
        _check_len("scene.block_size", s.block_size, 3)
        _check(0.016 < min(s.block_size[:2]) and max(s.block_size[:2]) < 0.058 and 0.06 <= s.block_size[2] <= 0.25,
               f"scene.block_size must be [x, y, z] m with x and y within (0.016, 0.058) (between the closed and the "
               f"open finger pads) and z within 0.06..0.25, not {list(s.block_size)}")
        for b in s.blocks:
            _check(b in BLOCK_COLORS, f"unknown block colour {b!r}; choose from {', '.join(BLOCK_COLORS)}")
        _check(len(set(s.blocks)) == len(s.blocks), "each block colour may appear once in scene.blocks")
        k = self.control
        _check(0.0 < k.time_step <= 0.01, f"control.time_step must be within (0, 0.01] s, not {k.time_step}")
        _check_len("control.arm_kp", k.arm_kp, 7)
        _check_len("control.arm_kd", k.arm_kd, 7)
        _check(all(v > 0 for v in k.arm_kp + [k.finger_kp]), "controller gains kp must be positive")
        _check(k.free_motion in ("kinematic", "dynamic"),
               f"control.free_motion must be 'kinematic' or 'dynamic', not {k.free_motion!r}")
        _check(0.0 < k.free_motion_margin <= 1.0 and 0.0 < k.free_motion_step <= 0.1,
               "control.free_motion_margin must be within (0, 1] m and free_motion_step within (0, 0.1] rad")
        a = self.agent
        _check(a.update_period > 0 and a.max_joint_speed > 0 and a.settle_tolerance > 0 and a.settle_timeout > 0,
               "agent.update_period, max_joint_speed, settle_tolerance and settle_timeout must be positive")
        _check(self.reflex.period > 0, "reflex.period must be positive")
        return self


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ConfigError(message)


def _check_len(name: str, value, n: int) -> None:
    _check(len(value) == n and all(math.isfinite(float(v)) for v in value),
           f"{name} must hold {n} finite numbers, not {list(value)!r}")


@dataclass
class RunConfig:
    """One run of the experiments: the seed, the world, and the settings of each stage."""
    seed: int = 0
    world: WorldConfig = field(default_factory=WorldConfig)
    perception: PerceptionSettings = field(default_factory=PerceptionSettings)
    babble: BabbleSettings = field(default_factory=BabbleSettings)
    reach: ReachSettings = field(default_factory=ReachSettings)
    grasp: GraspSettings = field(default_factory=GraspSettings)
    exp13: Exp13Settings = field(default_factory=Exp13Settings)
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)

    def validate(self) -> "RunConfig":
        _check(isinstance(self.seed, int) and self.seed >= 0, f"seed must be a non-negative integer, not {self.seed}")
        self.world.validate()
        p = self.perception
        _check(p.self_model_frames >= 2, "perception.self_model_frames must be at least 2")
        _check(0.0 < p.self_ratio < 1.0, f"perception.self_ratio must be within (0, 1), not {p.self_ratio}")
        _check(len(p.palm_hue) == 2 and 0 <= p.palm_hue[0] <= p.palm_hue[1] <= 179,
               f"perception.palm_hue must be [low, high] within 0..179, not {p.palm_hue}")
        _check(p.hand_radius_factor > 0, "perception.hand_radius_factor must be positive")
        _check(1 <= p.silhouette_margin_px <= 100,
               f"perception.silhouette_margin_px must be within 1..100, not {p.silhouette_margin_px}")
        _check(0 <= p.past_hand_border_px <= 20,
               f"perception.past_hand_border_px must be within 0..20, not {p.past_hand_border_px}")
        _check(0.0 < p.top_face_depth_m <= 0.5,
               f"perception.top_face_depth_m must be within (0, 0.5] m, not {p.top_face_depth_m}")
        _check(0.0 < p.silhouette_stand_off_m <= 0.5,
               f"perception.silhouette_stand_off_m must be within (0, 0.5] m, not {p.silhouette_stand_off_m}")
        b = self.babble
        _check(2 <= b.nodes <= 100000, f"babble.nodes must be within 2..100000, not {b.nodes}")
        _check(0.0 < b.sigma_fraction <= 1.0, f"babble.sigma_fraction must be within (0, 1], not {b.sigma_fraction}")
        _check(b.checkpoint_every >= 1 and b.max_proposals_per_node >= 1,
               "babble.checkpoint_every and max_proposals_per_node must be at least 1")
        r = self.reach
        _check(1 <= r.trials <= 10000, f"reach.trials must be within 1..10000, not {r.trials}")
        _check(r.exp2_min_bumps >= 1 and r.exp2_max_trajectories >= 1, "reach.exp2_* counts must be at least 1")
        for c in r.exp2_blocks + [r.target_block]:
            _check(c in BLOCK_COLORS, f"unknown block colour {c!r}; choose from {', '.join(BLOCK_COLORS)}")
        _check(0.0 < r.apparent_change_iou < 1.0, "reach.apparent_change_iou must be within (0, 1)")
        _check(r.depth_scale_px_per_m >= 0.0, "reach.depth_scale_px_per_m must be >= 0 (0: derive it)")
        _check(r.jacobian_estimator in ("paper", "small_moves"),
               f"reach.jacobian_estimator must be 'paper' or 'small_moves', not {r.jacobian_estimator!r}")
        _check(0.0 < r.probe_delta <= 0.5, f"reach.probe_delta must be within (0, 0.5] rad, not {r.probe_delta}")
        g = self.grasp
        _check(all(0.0 <= a < 100.0 for a in g.exp9_apertures) and len(set(g.exp9_apertures)) == len(g.exp9_apertures),
               f"grasp.exp9_apertures must be distinct values within [0, 100) %, not {g.exp9_apertures}")
        _check(0.0 < g.reflex_drop_percent < 100.0, "grasp.reflex_drop_percent must be within (0, 100)")
        _check(g.preshape_offset_px >= 0.0, "grasp.preshape_offset_px must be >= 0 (0: learn it)")
        _check(0.0 < g.w2_step <= 1.0, f"grasp.w2_step must be within (0, 1] rad, not {g.w2_step}")
        _check(g.w2_max_steps >= 1 and g.exp12_max_rounds >= 1, "grasp.w2_max_steps and exp12_max_rounds must be >= 1")
        e = self.exp13
        _check(len(e.approach_points_m) >= 1 and all(-0.05 <= b <= 0.2 for b in e.approach_points_m),
               f"exp13.approach_points_m must be one or more offsets within -0.05..0.2 m, not {e.approach_points_m}")
        _check(e.servo_iterations >= 1 and e.attempts >= 1 and e.wave >= 1,
               "exp13.servo_iterations, attempts and wave must be at least 1")
        _check(e.gripper_vector_px >= 0 and e.short_gripper_cost >= 0,
               "exp13.gripper_vector_px and exp13.short_gripper_cost must be >= 0")
        _check(e.servo_tolerance_px > 0 and 0 < e.servo_max_step <= 1.0,
               "exp13.servo_tolerance_px must be positive and exp13.servo_max_step within (0, 1] rad")
        _check(0.0 < e.across_cosine <= 1.0, f"exp13.across_cosine must be within (0, 1], not {e.across_cosine}")
        _check(0.0 < e.from_above_deg < 90.0, f"exp13.from_above_deg must be within (0, 90) degrees, not {e.from_above_deg}")
        _check(0.0 < e.face_tolerance_deg <= 45.0,
               f"exp13.face_tolerance_deg must be within (0, 45] degrees, not {e.face_tolerance_deg}")
        _check(e.roll_candidates >= 2 and 0 <= e.roll_tolerance < 1,
               "exp13.roll_candidates must be at least 2 and exp13.roll_tolerance within [0, 1)")
        _check(e.axis_checks >= 1, f"exp13.axis_checks must be at least 1, not {e.axis_checks}")
        _check(e.reach_tolerance_px > 0 and e.reach_checks >= 0,
               f"exp13.reach_tolerance_px must be positive and exp13.reach_checks at least 0, not "
               f"{e.reach_tolerance_px} and {e.reach_checks}")
        _check(len(e.lift_points_m) >= 1 and all(0 < h <= 0.3 for h in e.lift_points_m) and e.lift_iterations >= 1,
               f"exp13.lift_points_m must be one or more heights within (0, 0.3] m and exp13.lift_iterations "
               f"at least 1, not {e.lift_points_m} and {e.lift_iterations}")
        _check(e.carry_stride >= 1, f"exp13.carry_stride must be at least 1 (a stop at every node), not {e.carry_stride}")
        _check(not e.carry_joint_speeds or (len(e.carry_joint_speeds) == 7
                                             and all(math.isfinite(v) and v > 0 for v in e.carry_joint_speeds)),
               f"exp13.carry_joint_speeds must be empty or 7 positive speeds (rad/s), not {e.carry_joint_speeds}")
        _check(e.ablation_placements >= 0, f"exp13.ablation_placements must be >= 0, not {e.ablation_placements}")
        a = self.analysis
        _check(a.perception_nodes >= 1 and a.probe_nodes >= 0,
               "analysis.perception_nodes must be >= 1 and analysis.probe_nodes >= 0")
        return self


def _load(schema, path, defaults):
    if path is None:
        return defaults
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file not found: {p}")
    try:
        return yaml_load_typed(schema=schema, filename=str(p), defaults=defaults)
    except Exception as e:  # Drake's YAML errors are long; keep the first line
        raise ConfigError(f"config file {p} is not a valid {schema.__name__}: {str(e).splitlines()[0]}") from None


def load_run_config_text(text: str) -> RunConfig:
    """A RunConfig from YAML text (a graph's or a worker's copy of a run's config), checked like a file."""
    try:
        config = yaml_load_typed(schema=RunConfig, data=text, defaults=RunConfig())
    except Exception as e:
        raise ConfigError(f"a stored config is not a valid RunConfig: {str(e).splitlines()[0]}") from None
    return config.validate()


def load_world_config(path: str | Path | None = None, **overrides) -> WorldConfig:
    """Defaults, then the YAML file at `path` (if any), then keyword overrides of top-level fields."""
    return dataclasses.replace(_load(WorldConfig, path, WorldConfig()), **overrides).validate()


def load_run_config(path: str | Path | None = None, **overrides) -> RunConfig:
    """Defaults, then the YAML file at `path` (if any), then keyword overrides of top-level fields."""
    return dataclasses.replace(_load(RunConfig, path, RunConfig()), **overrides).validate()


def dump_config(config) -> str:
    return yaml_dump_typed(config)


def _flatten(value, prefix: str) -> dict:
    if dataclasses.is_dataclass(value):
        value = dataclasses.asdict(value)
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in _flatten(item, f"{prefix}.{key}").items()}
    return {prefix: value}


# What shapes a percept: a graph's stored masks, depth ranges and centres mean nothing in a world that
# differs in any of these (the blocks and the palm marker differ between babbling and trials by design).
PERCEPT_WORLD = ("world.camera", "world.scene", "world.home_q", "world.home_aperture", "perception")
NOT_PERCEPT_WORLD = ("world.scene.blocks", "world.scene.palm_marker")


def world_differences(built: RunConfig, used: RunConfig) -> list[str]:
    """The settings that shape percepts (PERCEPT_WORLD) in which two run configs differ, by dotted name."""
    a = {**_flatten(built.world, "world"), **_flatten(built.perception, "perception")}
    b = {**_flatten(used.world, "world"), **_flatten(used.perception, "perception")}
    return sorted(k for k in a.keys() | b.keys()
                  if k.startswith(PERCEPT_WORLD) and not k.startswith(NOT_PERCEPT_WORLD) and a.get(k) != b.get(k))


# The config sections each stage's results depend on: a change elsewhere (a later stage's settings) leaves an
# earlier stage's checkpoint and results valid.
STAGE_SECTIONS = {"babble": ("world", "perception", "babble"), "reach": ("world", "perception", "reach"),
                  "grasp": ("world", "perception", "reach", "grasp"),
                  "exp13": ("world", "perception", "reach", "grasp", "exp13"), "analysis": ("analysis",)}


def stage_fingerprint(config: RunConfig, stage: str) -> str:
    """The seed and the config sections that `stage` depends on (STAGE_SECTIONS), as text."""
    return config_fingerprint(config, *STAGE_SECTIONS[stage])


def config_fingerprint(config: RunConfig, *sections: str) -> str:
    """The seed and the named sections of a run's config, as text: what a stage's results depend on (a
    change elsewhere, e.g. to a later stage's settings, leaves an earlier stage's checkpoint valid)."""
    return f"seed: {config.seed}\n" + "".join(f"{name}:\n{yaml_dump_typed(getattr(config, name))}"
                                                for name in sections)
