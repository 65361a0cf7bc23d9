"""Contacts in the dynamic world, as Drake's ground truth records them (for scoring only: the agent never
sees them)."""
from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem

from pps_drake.sim.models import SceneModels


@dataclass(frozen=True)
class ContactLog:
    """Per block colour: the robot bodies that touched it, and the time of the first contact.

    Immutable: Drake clones a system's abstract state at every update, and an immutable log is its own
    clone; an update that finds something new makes a new log."""
    touched_by: dict[str, frozenset] = field(default_factory=dict)
    first_time: dict[str, float] = field(default_factory=dict)

    def hand_touched(self, color: str, hand_bodies) -> bool:
        return bool(self.touched_by.get(color, frozenset()) & set(hand_bodies))

    def with_touches(self, touches: list[tuple[str, str]], t: float) -> ContactLog:
        """This log with (colour, robot body) touches at time t; itself if they are all known."""
        if all(body in self.touched_by.get(color, ()) for color, body in touches):
            return self
        touched = dict(self.touched_by)
        for color, body in touches:
            touched[color] = touched.get(color, frozenset()) | {body}
        return ContactLog(touched, {**{color: t for color, _ in touches}, **self.first_time})

    def __deepcopy__(self, memo):
        return self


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
        touches = [(self._block_bodies[block], self._robot_bodies[robot])
                   for robot, block in self._touches(self.get_input_port(0).Eval(context))]
        log = self.log(context)
        new = log.with_touches(touches, context.get_time()) if touches else log
        if new is not log:
            state.get_mutable_abstract_state(self._log).set_value(new)
