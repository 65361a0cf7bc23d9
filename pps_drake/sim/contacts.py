"""Contacts in the dynamic world, as Drake's ground truth records them (for scoring only: the agent never
sees them)."""
from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem, ValueProducer

from pps_drake.sim.models import SceneModels


@dataclass
class ContactLog:
    """Per block colour: the robot bodies that touched it, and the time of the first contact."""
    touched_by: dict[str, frozenset] = field(default_factory=dict)
    first_time: dict[str, float] = field(default_factory=dict)

    def hand_touched(self, color: str, hand_bodies) -> bool:
        return bool(self.touched_by.get(color, frozenset()) & set(hand_bodies))

    def add(self, touches: list[tuple[str, str]], t: float) -> None:
        """Record (colour, robot body) touches at time t."""
        for color, body in touches:
            self.touched_by[color] = self.touched_by.get(color, frozenset()) | {body}
            self.first_time.setdefault(color, t)

    def clear(self) -> None:
        self.touched_by.clear()
        self.first_time.clear()


class ContactMonitor(LeafSystem):
    """Reads the plant's contact results every `period` and logs robot-block contacts (scoring only).

    The log lives in a cache entry that depends on nothing, added to by a publish event, as Drake's own
    `VectorLogSink` keeps its log: an update event would instead copy the world's whole state at every
    step, about 5 % of a grasp trial's time."""

    def __init__(self, plant: MultibodyPlant, models: SceneModels, period: float):
        super().__init__()
        self._robot_bodies = {int(b): plant.get_body(b).name() for b in plant.GetBodyIndices(models.robot)}
        self._block_bodies = {int(b): color for color, m in models.blocks.items() for b in plant.GetBodyIndices(m)}
        # Hydroelastic results name geometries, not bodies.
        self._geometry_body = {g: index for index in list(self._robot_bodies) + list(self._block_bodies)
                               for g in plant.GetCollisionGeometriesForBody(plant.get_body(BodyIndex(index)))}
        self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._log = self.DeclareCacheEntry("contact_log", ValueProducer(allocate=lambda: AbstractValue.Make(ContactLog()),
                                                                         calc=lambda context, value: None),
                                           {self.nothing_ticket()})
        # From the first step on: until a discrete plant has stepped, its contact results are sampled ones,
        # those of the last step before the state was set (the trial before, in a reused context).
        self.DeclarePeriodicPublishEvent(period, period, self._update)

    def log(self, context) -> ContactLog:
        return self._mutable_log(context)

    def reset(self, context) -> None:
        self._mutable_log(context).clear()

    def _mutable_log(self, context) -> ContactLog:
        # Storage, never computed: the entry stays "out of date", the state in which Drake lets it be changed.
        return self._log.get_mutable_cache_entry_value(context).GetMutableValueOrThrow()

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

    def _update(self, context) -> None:
        touches = [(self._block_bodies[block], self._robot_bodies[robot])
                   for robot, block in self._touches(self.get_input_port(0).Eval(context))]
        if touches:
            self._mutable_log(context).add(touches, context.get_time())
