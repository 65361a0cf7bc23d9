"""Drake's ground truth: what the simulator knows and the agent does not.

The agent never reads this module (tests/test_firewall.py checks the imports). It serves two users:
the babbling sampler's rejection checks (the analog of the paper's "manufacturer-provided forward
kinematics model ... used nowhere else"), and the scoring and analysis layers.

- `GroundTruth`: a kinematic model of the same robot and table (its own RobotDiagram), answering the
  3-D palm point, its projection to (u, v, depth), the image Jacobian d(u, v, depth)/dq, and collision
  checks of a configuration and of a straight joint-space segment (SceneGraphCollisionChecker).
- `ContactMonitor`: a LeafSystem in the dynamic world that records which robot bodies touched each block.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable
from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker
from pydrake.systems.framework import LeafSystem

from pps_drake.camera import camera_intrinsics, camera_pose
from pps_drake.config import WorldConfig
from pps_drake.models import GRIPPER_BASE_FRAME, PALM_FRAME, SceneModels, add_scene, robot_joints
from pps_drake.palmar import fingers_from_aperture


class GroundTruth:
    """Kinematics, projection and collision checks of the robot and table, from Drake's own model."""

    def __init__(self, config: WorldConfig, edge_step_size: float = 0.05, padding: float = 0.0):
        config.validate()
        self.config = config
        builder = RobotDiagramBuilder(time_step=0.0)
        models = add_scene(builder.plant(), config.scene, with_blocks=False, with_marker=False)
        self.checker = SceneGraphCollisionChecker(model=builder.Build(), robot_model_instances=[models.robot],
                                                  edge_step_size=edge_step_size, env_collision_padding=padding,
                                                  self_collision_padding=padding)
        self.plant: MultibodyPlant = self.checker.plant()
        self.models = models
        self._context = self.plant.CreateDefaultContext()
        self._indices = np.array([j.position_start() for j in robot_joints(self.plant, models.robot)])
        self._palm = self.plant.GetFrameByName(PALM_FRAME, models.robot)
        self._gripper_base = self.plant.GetFrameByName(GRIPPER_BASE_FRAME, models.robot)
        self.X_WC = camera_pose(config.camera)
        self.X_CW = self.X_WC.inverse()
        self.fx, self.fy, self.cx, self.cy = camera_intrinsics(config.camera)
        self.width, self.height = config.camera.width, config.camera.height

    # ---- configurations ---------------------------------------------------------------------------
    def full_q(self, q: np.ndarray, aperture: float = 100.0) -> np.ndarray:
        """The model's position vector for 7 joint angles and an aperture (percent)."""
        full = np.zeros(self.plant.num_positions())
        full[self._indices] = np.concatenate([np.asarray(q, float)[:7], fingers_from_aperture(aperture)])
        return full

    def _set(self, q: np.ndarray, aperture: float = 100.0) -> None:
        self.plant.SetPositions(self._context, self.full_q(q, aperture))

    def within_limits(self, q: np.ndarray) -> bool:
        lower = self.plant.GetPositionLowerLimits()[self._indices[:7]]
        upper = self.plant.GetPositionUpperLimits()[self._indices[:7]]
        return bool(np.all(q >= lower) and np.all(q <= upper))

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return (self.plant.GetPositionLowerLimits()[self._indices[:7]].copy(),
                self.plant.GetPositionUpperLimits()[self._indices[:7]].copy())

    # ---- the palm in the world and in the image ---------------------------------------------------
    def palm_point(self, q: np.ndarray) -> np.ndarray:
        """The 3-D palm point (centre of the region between the pads) in world coordinates."""
        self._set(q)
        return self._palm.CalcPoseInWorld(self._context).translation().copy()

    def frame_point(self, q: np.ndarray, frame: str) -> np.ndarray:
        """The origin of one of the robot's frames (e.g. "left_gripper_base") in world coordinates."""
        self._set(q)
        return self.plant.GetFrameByName(frame, self.models.robot).CalcPoseInWorld(self._context).translation().copy()

    def project(self, points_W: np.ndarray) -> np.ndarray:
        """(N, 3) world points -> (N, 3) rows of (u, v, depth): pixels (column, row) and metres along +z."""
        p = np.atleast_2d(points_W)
        p_C = (self.X_CW.rotation().matrix() @ p.T).T + self.X_CW.translation()
        z = p_C[:, 2]
        return np.column_stack([self.fx * p_C[:, 0] / z + self.cx, self.fy * p_C[:, 1] / z + self.cy, z])

    def palm_uv_depth(self, q: np.ndarray) -> np.ndarray:
        return self.project(self.palm_point(q))[0]

    def in_view(self, uvd: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """Whether each (u, v, depth) row lies inside the image (by margin_px) and in front of the camera."""
        uvd = np.atleast_2d(uvd)
        return ((uvd[:, 0] >= margin_px - 0.5) & (uvd[:, 0] <= self.width - 0.5 - margin_px)
                & (uvd[:, 1] >= margin_px - 0.5) & (uvd[:, 1] <= self.height - 0.5 - margin_px)
                & (uvd[:, 2] > self.config.camera.z_near))

    def image_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d(u, v, depth)/dq at q: 3x7 (rows u, v, depth). The paper's J-hat (eq. 12) is its transpose."""
        self._set(q)
        world = self.plant.world_frame()
        J_W = self.plant.CalcJacobianTranslationalVelocity(self._context, JacobianWrtVariable.kQDot, self._palm,
                                                           np.zeros(3), world, world)[:, self._indices[:7]]
        R_CW = self.X_CW.rotation().matrix()
        x, y, z = R_CW @ self._palm.CalcPoseInWorld(self._context).translation() + self.X_CW.translation()
        d_projection = np.array([[self.fx / z, 0.0, -self.fx * x / z ** 2],
                                 [0.0, self.fy / z, -self.fy * y / z ** 2],
                                 [0.0, 0.0, 1.0]])
        return d_projection @ R_CW @ J_W

    def inverse_kinematics(self, palm_xyz: np.ndarray, q_seed: np.ndarray, gripper_down: bool = True,
                           finger_axis: np.ndarray | None = None, tolerance: float = 0.002, attempts: int = 30,
                           seed: int = 0) -> np.ndarray | None:
        """A collision-free q (7,) whose palm is at palm_xyz (world), the fingers pointing down if asked,
        and the fingers' travel direction (gripper y) along `finger_axis` (world) if given.

        For setting up scenes and checks only; the agent never solves inverse kinematics.
        """
        from pydrake.multibody.inverse_kinematics import InverseKinematics
        from pydrake.solvers import Solve
        rng = np.random.default_rng(seed)
        lower, upper = self.joint_limits()
        # IK's collision constraint needs a plant context wired to its SceneGraph: the checker's model's.
        model_context = self.checker.model().CreateDefaultContext()
        plant_context = self.plant.GetMyMutableContextFromRoot(model_context)
        target = np.asarray(palm_xyz, float)
        for k in range(attempts):
            ik = InverseKinematics(self.plant, plant_context)
            ik.AddPositionConstraint(self._palm, np.zeros(3), self.plant.world_frame(), target - tolerance,
                                     target + tolerance)
            if gripper_down:
                ik.AddAngleBetweenVectorsConstraint(self.plant.world_frame(), [0, 0, -1],
                                                    self._gripper_base, [0, 0, 1], 0.0, 0.05)
            if finger_axis is not None:
                ik.AddAngleBetweenVectorsConstraint(self.plant.world_frame(), np.asarray(finger_axis, float),
                                                    self._gripper_base, [0, 1, 0], 0.0, 0.1)
            ik.AddMinimumDistanceLowerBoundConstraint(0.01)
            # Restarts: the seed, then the seed perturbed, then anywhere (the solver is local).
            start = np.asarray(q_seed, float)
            if 0 < k <= attempts // 2:
                start = np.clip(start + rng.normal(0.0, 0.3, 7), lower, upper)
            elif k > attempts // 2:
                start = rng.uniform(lower, upper)
            prog = ik.get_mutable_prog()
            prog.AddQuadraticErrorCost(np.eye(self.plant.num_positions()) * 0.01, self.full_q(start), ik.q())
            prog.SetInitialGuess(ik.q(), self.full_q(start))
            for i in self._indices[7:]:  # fingers stay open
                prog.AddBoundingBoxConstraint(self.full_q(start)[i], self.full_q(start)[i], ik.q()[i])
            result = Solve(prog)
            if result.is_success():
                q = result.GetSolution(ik.q())[self._indices[:7]]
                if self.config_collision_free(q):
                    return q
        return None

    # ---- collisions -------------------------------------------------------------------------------
    def config_collision_free(self, q: np.ndarray, aperture: float = 100.0) -> bool:
        """No robot-table, robot-floor or robot self-collision at q."""
        return bool(self.checker.CheckConfigCollisionFree(self.full_q(q, aperture)))

    def segment_collision_free(self, q_a: np.ndarray, q_b: np.ndarray, aperture: float = 100.0) -> bool:
        """The straight joint-space motion from q_a to q_b is collision free (checked every edge_step_size)."""
        return bool(self.checker.CheckEdgeCollisionFree(self.full_q(q_a, aperture), self.full_q(q_b, aperture)))


# ---- contacts in the dynamic world ------------------------------------------------------------------
@dataclass
class ContactLog:
    """Per block colour: the robot bodies that touched it, and the first and last times of contact."""
    touched_by: dict[str, set] = field(default_factory=dict)
    first_time: dict[str, float] = field(default_factory=dict)
    last_time: dict[str, float] = field(default_factory=dict)

    def hand_touched(self, color: str, hand_bodies) -> bool:
        return bool(self.touched_by.get(color, set()) & set(hand_bodies))

    def __deepcopy__(self, memo):
        return ContactLog({k: set(v) for k, v in self.touched_by.items()}, dict(self.first_time),
                          dict(self.last_time))


class ContactMonitor(LeafSystem):
    """Reads the plant's contact results every `period` and logs robot-block contacts (scoring only)."""

    def __init__(self, plant: MultibodyPlant, models: SceneModels, period: float):
        super().__init__()
        self._robot_bodies = {int(b): plant.get_body(b).name() for b in plant.GetBodyIndices(models.robot)}
        self._block_bodies = {int(b): color for color, m in models.blocks.items() for b in plant.GetBodyIndices(m)}
        # Hydroelastic results name geometries, not bodies.
        self._geometry_body = {g: index for index in list(self._robot_bodies) + list(self._block_bodies)
                               for g in plant.GetCollisionGeometriesForBody(plant.get_body(BodyIndex(index)))}
        self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._log = self.DeclareAbstractState(AbstractValue.Make(ContactLog()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)

    def log(self, context) -> ContactLog:
        return context.get_abstract_state(self._log).get_value()

    def reset(self, context) -> None:
        context.get_mutable_abstract_state(self._log).set_value(ContactLog())

    def touching(self, context) -> dict[str, set]:
        """Per block colour, the robot bodies in contact with it now."""
        now: dict[str, set] = {}
        for robot, block in self._touches(self.get_input_port(0).Eval(context)):
            now.setdefault(self._block_bodies[block], set()).add(self._robot_bodies[robot])
        return now

    def _touches(self, results: ContactResults):
        """(robot body, block body) index pairs in contact."""
        for a, b in self._pairs(results):
            if a in self._robot_bodies and b in self._block_bodies:
                yield a, b
            elif b in self._robot_bodies and a in self._block_bodies:
                yield b, a

    def _pairs(self, results: ContactResults):
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            yield int(info.bodyA_index()), int(info.bodyB_index())
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            yield self._geometry_body.get(surface.id_M(), -1), self._geometry_body.get(surface.id_N(), -1)

    def _update(self, context, state) -> None:
        touches = list(self._touches(self.get_input_port(0).Eval(context)))
        if not touches:
            return
        log = copy.deepcopy(self.log(context))
        t = context.get_time()
        for robot, block in touches:
            color = self._block_bodies[block]
            log.touched_by.setdefault(color, set()).add(self._robot_bodies[robot])
            log.first_time.setdefault(color, t)
            log.last_time[color] = t
        state.get_mutable_abstract_state(self._log).set_value(log)
