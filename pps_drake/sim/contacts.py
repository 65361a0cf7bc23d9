"""Contacts in the dynamic world, as Drake's ground truth records them (for scoring only: the agent never
sees them)."""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem

from pps_drake.sim.models import SceneModels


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
