"""The Palmar reflex arc: a break-beam between the fingertips and the innate reflex that closes the fingers.

The beam runs between the inner faces of the two finger pads, at their centres, so it follows the
fingers: it is 5.8 cm long with the hand open and 1.6 cm when closed (nothing as wide as a block fits
then). It is sensed as `BEAM_POINTS` points strictly between the faces: an object breaks the beam when
one of them lies inside it (Drake's point-to-shape signed distance, exact for boxes). The beam is no
geometry, so it touches nothing. (A thin box and a box-box distance query would do the same in
principle, but Drake's box-box distance is wrong for parallel, separated boxes: it reports
corner-to-corner distances.)

The reflex is not a decision of the agent: while it is enabled, a broken beam latches the fingers
closed, and the agent only senses the closing through proprioception. The latch releases when the
agent itself commands a wider aperture than before (an intentional ungrasp).
"""
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, FrameId, GeometryId, QueryObject
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from pps_drake.config import FINGER_STROKE, N_COMMAND

PAD_BODIES = ("l_gripper_l_finger_tip", "l_gripper_r_finger_tip")
BEAM_POINTS = 31  # sensed points between the pads: under 2 mm apart with the hand open


def fingers_from_aperture(aperture_percent: float) -> np.ndarray:
    """Finger joint positions (l, r) for an aperture: 0 % closed, 100 % fully open (published stroke)."""
    q = FINGER_STROKE * float(np.clip(aperture_percent, 0.0, 100.0)) / 100.0
    return np.array([q, -q])


def proprioception_matrix() -> np.ndarray:
    """8x9 map from the robot's joint positions (7 arm, l and r finger) to (7 angles, aperture %)."""
    m = np.zeros((8, 9))
    m[:7, :7] = np.eye(7)
    m[7, 7], m[7, 8] = 50.0 / FINGER_STROKE, -50.0 / FINGER_STROKE
    return m


def pad_inner_faces(plant: MultibodyPlant, robot: ModelInstanceIndex, inspector) -> list[tuple[FrameId, np.ndarray]]:
    """For each finger pad: its body's geometry frame and the centre of the pad face that looks at the
    other pad, in that frame (from the pads' collision boxes, so the beam follows the model)."""
    bodies = [plant.GetBodyByName(name, robot) for name in PAD_BODIES]
    context = plant.CreateDefaultContext()
    centres = []
    for body in bodies:
        geometry = next(g for g in plant.GetCollisionGeometriesForBody(body)
                        if isinstance(inspector.GetShape(g), Box))
        X_BG = inspector.GetPoseInFrame(geometry)
        half = np.array(inspector.GetShape(geometry).size()) / 2.0
        centres.append((body, X_BG, half))
    faces = []
    for k, (body, X_BG, half) in enumerate(centres):
        other_body, X_OG, _ = centres[1 - k]
        X_WB = body.EvalPoseInWorld(context)
        other_W = other_body.EvalPoseInWorld(context).multiply(X_OG.translation())
        toward = X_BG.inverse().multiply(X_WB.inverse().multiply(other_W))  # the other pad, in this pad's box
        axis = int(np.argmin(half))  # the pad's thin direction faces the other pad
        offset = np.zeros(3)
        offset[axis] = np.sign(toward[axis]) * half[axis]
        faces.append((plant.GetBodyFrameIdOrThrow(body.index()), X_BG.multiply(offset)))
    return faces


def beam_fractions() -> np.ndarray:
    """Where the sensed points lie between the two faces (0 and 1 are the faces themselves, excluded)."""
    return np.linspace(0.0, 1.0, BEAM_POINTS + 2)[1:-1]


class PalmarBeamSensor(LeafSystem):
    """Outputs `palmar_signal` = [1] while any watched geometry crosses the beam, else [0]."""

    def __init__(self, faces: list[tuple[FrameId, np.ndarray]], watched: list[GeometryId]):
        super().__init__()
        self._faces = faces
        self._watched = set(watched)
        fractions = beam_fractions()
        self._fractions = fractions[:, None]
        # the points tested from the middle outward: what breaks the beam most often lies across its middle
        self._middle_out = np.argsort(np.abs(fractions - 0.5), kind="stable")
        self.DeclareAbstractInputPort("geometry_query", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("palmar_signal", 1, self._calc_signal)

    def beam_points(self, query: QueryObject) -> np.ndarray:
        """(BEAM_POINTS, 3) world points of the beam."""
        (frame_a, p_a), (frame_b, p_b) = self._faces
        a = query.GetPoseInWorld(frame_a).multiply(p_a)
        b = query.GetPoseInWorld(frame_b).multiply(p_b)
        return a + self._fractions * (b - a)

    def beam_broken(self, query: QueryObject) -> bool:
        if not self._watched:
            return False
        beam = self.beam_points(query)
        reach = 0.5 * np.linalg.norm(beam[-1] - beam[0]) + 1e-6
        points = beam[self._middle_out]
        # Every point lies within half the beam's length of its middle point: if no watched shape comes
        # that close to it, none can hold a point (one query instead of BEAM_POINTS, most of the time). The
        # same query says whether the middle point itself lies inside one.
        near = [r for r in query.ComputeSignedDistanceToPoint(points[0], threshold=reach) if r.id_G in self._watched]
        if not near:
            return False
        if any(r.distance < 0.0 for r in near):
            return True
        for p_W in points[1:]:
            if any(r.id_G in self._watched and r.distance < 0.0
                   for r in query.ComputeSignedDistanceToPoint(p_W, threshold=0.0)):
                return True
        return False

    def _calc_signal(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, 1.0 if self.beam_broken(self.get_input_port(0).Eval(context)) else 0.0)


class PalmarReflex(LeafSystem):
    """Between the agent's command and the joints: passes the arm through, closes the fingers on a beam break.

    Inputs: `commanded_configuration` (7 angles + aperture %), `palmar_signal`.
    Outputs: `robot_position_command` (7 angles + l, r finger positions), `reflex_active` ([1] while latched).
    """

    def __init__(self, enabled: bool, period: float):
        super().__init__()
        self.enabled = enabled
        self._command = self.DeclareVectorInputPort("commanded_configuration", N_COMMAND)
        self._signal = self.DeclareVectorInputPort("palmar_signal", 1)
        # state: [latched, aperture the agent commanded at the last check]
        self._state = self.DeclareDiscreteState(np.array([0.0, 100.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("robot_position_command", 9, self._calc_command,
                                     prerequisites_of_calc={self.xd_ticket(), self._command.ticket()})
        self.DeclareVectorOutputPort("reflex_active", 1, self._calc_active,
                                     prerequisites_of_calc={self.xd_ticket()})

    def reset(self, context, commanded_aperture: float) -> None:
        context.SetDiscreteState(self._state, np.array([0.0, commanded_aperture]))

    def _update(self, context, discrete_state) -> None:
        latched, last = context.get_discrete_state(self._state).value()
        aperture = self._command.Eval(context)[7]
        if aperture > last + 1e-9:  # the agent opens the hand on purpose: release
            latched = 0.0
        # a latch that holds needs no look at the beam (the costly part of the check)
        if self.enabled and latched < 0.5 and self._signal.Eval(context)[0] > 0.5:
            latched = 1.0
        discrete_state.set_value(self._state, np.array([latched, aperture]))

    def _calc_command(self, context, output: BasicVector) -> None:
        command = self._command.Eval(context)
        latched = context.get_discrete_state(self._state).value()[0] > 0.5
        fingers = fingers_from_aperture(0.0 if latched else command[7])
        output.SetFromVector(np.concatenate([command[:7], fingers]))

    def _calc_active(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state).value()[0])
