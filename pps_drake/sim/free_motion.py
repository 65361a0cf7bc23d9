"""Free motion, simulated kinematically: where nothing can touch, contact dynamics has nothing to add.

A trial's arm moves node to node, each move ending at rest (the agent waits to settle before it takes a
percept). A move whose whole straight joint-space segment keeps every robot geometry at least `margin`
from everything else in the scene (blocks, table, floor), and does not bring the robot into itself,
while every block is at rest, cannot make or change a contact. Such a move is made
kinematically: the arm is placed at the target at rest, and the contact dynamics resume for the next
move that comes near anything. The world knows the distances (Drake's geometry); the agent does not,
and senses the same things either way: its proprioception, and a percept rendered at the node.

What changes is only the arm's tracking on the way (the PD controllers' lag, which the agent never
sees) and simulated time, which does not pass during a kinematic move.
"""
from __future__ import annotations

import numpy as np
from pydrake.geometry import GeometryId

from pps_drake.config import ControlSettings
from pps_drake.sim.models import robot_joints

# A block standing on the table never comes fully to rest under SAP here: it sinks by about 0.1 mm/s and
# rocks at up to 0.15 rad/s and 8 mm/s (measured over 4 s, untouched). A block that was hit moves far
# faster. Below these speeds a block counts as at rest.
REST_LINEAR = 0.02  # m/s
REST_ANGULAR = 0.3  # rad/s


class FreeMotion:
    """Decides whether a move is free and makes it kinematically, in a dynamic world's context."""

    def __init__(self, world, settings: ControlSettings):
        self.world, self.margin, self.step = world, settings.free_motion_margin, settings.free_motion_step
        plant, models = world.plant, world.models
        self._scratch = world.diagram.CreateDefaultContext()  # for distance queries off the simulation
        self._plant_scratch = plant.GetMyMutableContextFromRoot(self._scratch)
        self._query_port = world.scene_graph.get_query_output_port()
        self._scene_scratch = world.scene_graph.GetMyContextFromRoot(self._scratch)
        self._robot: set[GeometryId] = {g for b in plant.GetBodyIndices(models.robot)
                                        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
        self._arm = robot_joints(plant, models.robot)[:7]
        self._blocks = list(models.blocks.values())

    def _blocks_at_rest(self, plant_context) -> bool:
        for block in self._blocks:
            v = self.world.plant.GetVelocities(plant_context, block)  # [angular (3), linear (3)]
            if np.abs(v[:3]).max() > REST_ANGULAR or np.abs(v[3:]).max() > REST_LINEAR:
                return False
        return True

    def is_free(self, context, q_to: np.ndarray) -> bool:
        """Can the arm go from where it is to q_to (7,) without anything of the robot coming within the
        margin of anything else (the robot's own links: without touching)?"""
        plant = self.world.plant
        plant_context = plant.GetMyContextFromRoot(context)
        if not self._blocks_at_rest(plant_context):
            return False
        positions = plant.GetPositions(plant_context)
        plant.SetPositions(self._plant_scratch, positions)
        q_from = np.array([j.get_angle(plant_context) for j in self._arm])
        q_to = np.asarray(q_to, float)
        samples = max(1, int(np.ceil(np.abs(q_to - q_from).max() / self.step)))
        for s in np.linspace(0.0, 1.0, samples + 1):
            for joint, value in zip(self._arm, q_from + s * (q_to - q_from)):
                joint.set_angle(self._plant_scratch, value)
            query = self._query_port.Eval(self._scene_scratch)
            for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=self.margin):
                a, b = pair.id_A in self._robot, pair.id_B in self._robot
                if (a != b) or (a and b and pair.distance < 0.0):
                    return False
        return True

    def move(self, context, q_to: np.ndarray) -> None:
        """Place the arm at q_to (7,), at rest; the fingers, the blocks and the reflex stay as they are."""
        plant = self.world.plant
        plant_context = plant.GetMyMutableContextFromRoot(context)
        for joint, value in zip(self._arm, np.asarray(q_to, float)):
            joint.set_angle(plant_context, value)
        plant.SetVelocities(plant_context, self.world.models.robot,
                            np.zeros(plant.num_velocities(self.world.models.robot)))
