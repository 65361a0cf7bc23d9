"""Drake's ground truth: what the simulator knows and the agent does not.

The agent never reads this module (tests/test_architecture.py checks the imports). It serves three users:
the babbling sampler's rejection checks (the analog of the paper's "manufacturer-provided forward
kinematics model ... used nowhere else"), the robot's own collision avoidance, which refuses a move off
the graph into the robot's own body (`probe.SmallMoveProber.moves_to`, Exp 13), and the scoring and
analysis layers.

- `GroundTruth`: a kinematic model of the same robot and table (its own RobotDiagram), answering the
  3-D palm point, its projection to (u, v, depth), the image Jacobian d(u, v, depth)/dq, and collision
  checks of a configuration (against everything, or the robot against itself) and of a straight joint-space
  segment (SceneGraphCollisionChecker).
"""
from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.planning import RobotCollisionType, RobotDiagramBuilder, SceneGraphCollisionChecker

from pps_drake.config import WorldConfig
from pps_drake.sim.camera import camera_intrinsics, camera_pose
from pps_drake.sim.models import GRIPPER_BASE_FRAME, PALM_FRAME, add_scene, robot_joints
from pps_drake.sim.palmar import fingers_from_aperture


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
        self.position_indices = self._indices = np.array([j.position_start() for j in robot_joints(self.plant, models.robot)])
        self.palm_frame = self._palm = self.plant.GetFrameByName(PALM_FRAME, models.robot)
        self.gripper_base_frame = self._gripper_base = self.plant.GetFrameByName(GRIPPER_BASE_FRAME, models.robot)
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

    # ---- collisions -------------------------------------------------------------------------------
    def config_collision_free(self, q: np.ndarray, aperture: float = 100.0) -> bool:
        """No robot-table, robot-floor or robot self-collision at q."""
        return bool(self.checker.CheckConfigCollisionFree(self.full_q(q, aperture)))

    def self_collision_free(self, q: np.ndarray, aperture: float = 100.0) -> bool:
        """No part of the robot meets another (its links, torso or pedestal) at q; the table and floor
        are not asked about."""
        clearance = self.checker.CalcRobotClearance(self.full_q(q, aperture), 0.0)
        own = np.array([t == RobotCollisionType.kSelfCollision for t in clearance.collision_types()], bool)
        return not np.any(np.asarray(clearance.distances())[own] < 0.0)

    def segment_collision_free(self, q_a: np.ndarray, q_b: np.ndarray, aperture: float = 100.0) -> bool:
        """The straight joint-space motion from q_a to q_b is collision free (checked every edge_step_size)."""
        return bool(self.checker.CheckEdgeCollisionFree(self.full_q(q_a, aperture), self.full_q(q_b, aperture)))
