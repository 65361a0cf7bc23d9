"""Inverse kinematics for setting up scenes and checks (tests, benchmarks, tools): a collision-free arm
configuration that puts the palm at a point. The agent never solves inverse kinematics."""
from __future__ import annotations

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from pps_drake.sim.ground_truth import GroundTruth


def palm_inverse_kinematics(truth: GroundTruth, palm_xyz: np.ndarray, q_seed: np.ndarray, gripper_down: bool = True,
                       finger_axis: np.ndarray | None = None, tolerance: float = 0.002, attempts: int = 30,
                       seed: int = 0, approach: np.ndarray | None = None,
                       min_distance: float = 0.01) -> np.ndarray | None:
    """A collision-free q (7,) whose palm is at palm_xyz (world), the fingers pointing down if asked (or
    along `approach`, world, within 0.1 rad, if that is given), and the fingers' travel direction (gripper
    y) along `finger_axis` (world) if given, every robot geometry `min_distance` from everything else.

    For setting up scenes and checks only; the agent never solves inverse kinematics.
    """
    rng = np.random.default_rng(seed)
    lower, upper = truth.joint_limits()
    # IK's collision constraint needs a plant context wired to its SceneGraph: the checker's model's.
    model_context = truth.checker.model().CreateDefaultContext()
    plant_context = truth.plant.GetMyMutableContextFromRoot(model_context)
    target = np.asarray(palm_xyz, float)
    for k in range(attempts):
        ik = InverseKinematics(truth.plant, plant_context)
        ik.AddPositionConstraint(truth.palm_frame, np.zeros(3), truth.plant.world_frame(), target - tolerance,
                                 target + tolerance)
        if approach is not None:
            ik.AddAngleBetweenVectorsConstraint(truth.plant.world_frame(), np.asarray(approach, float),
                                                truth.gripper_base_frame, [0, 0, 1], 0.0, 0.1)
        elif gripper_down:
            ik.AddAngleBetweenVectorsConstraint(truth.plant.world_frame(), [0, 0, -1],
                                                truth.gripper_base_frame, [0, 0, 1], 0.0, 0.05)
        if finger_axis is not None:
            ik.AddAngleBetweenVectorsConstraint(truth.plant.world_frame(), np.asarray(finger_axis, float),
                                                truth.gripper_base_frame, [0, 1, 0], 0.0, 0.1)
        ik.AddMinimumDistanceLowerBoundConstraint(min_distance)
        # Restarts: the seed, then the seed perturbed, then anywhere (the solver is local).
        start = np.asarray(q_seed, float)
        if 0 < k <= attempts // 2:
            start = np.clip(start + rng.normal(0.0, 0.3, 7), lower, upper)
        elif k > attempts // 2:
            start = rng.uniform(lower, upper)
        prog = ik.get_mutable_prog()
        prog.AddQuadraticErrorCost(np.eye(truth.plant.num_positions()) * 0.01, truth.full_q(start), ik.q())
        prog.SetInitialGuess(ik.q(), truth.full_q(start))
        for i in truth.position_indices[7:]:  # fingers stay open
            prog.AddBoundingBoxConstraint(truth.full_q(start)[i], truth.full_q(start)[i], ik.q()[i])
        result = Solve(prog)
        if result.is_success():
            q = result.GetSolution(ik.q())[truth.position_indices[:7]]
            if truth.config_collision_free(q):
                return q
    return None
