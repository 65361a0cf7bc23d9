"""The Palmar reflex arc: a break-beam between the fingertips and the innate reflex that closes the fingers.

The beam is the segment across the pads' gap through the palm point. It is sensed as points every
2 mm along it: an object breaks the beam when one of them lies inside it (Drake's point-to-shape
signed distance, exact for boxes). The beam is no geometry, so it touches nothing. (A thin box and
a box-box distance query would do the same in principle, but Drake's box-box distance is wrong for
parallel, separated boxes: it reports corner-to-corner distances.)

The reflex is not a decision of the agent: while it is enabled, a broken beam latches the fingers
closed, and the agent only senses the closing through proprioception. The latch releases when the
agent itself commands a wider aperture than before (an intentional ungrasp).
"""
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import FrameId, GeometryId, QueryObject
from pydrake.systems.framework import BasicVector, LeafSystem

from pps_drake.config import FINGER_STROKE

BEAM_HALF_LENGTH = 0.0275  # m along the fingers' travel (palm y): the open pads' gap is 0.058 m
BEAM_SPACING = 0.002  # m between sensed points
N_COMMAND = 8  # 7 joint angles + aperture (percent open)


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


def beam_points() -> np.ndarray:
    """(n, 3) points of the beam in the palm frame."""
    n = int(round(2 * BEAM_HALF_LENGTH / BEAM_SPACING)) + 1
    return np.column_stack([np.zeros(n), np.linspace(-BEAM_HALF_LENGTH, BEAM_HALF_LENGTH, n), np.zeros(n)])


class PalmarBeamSensor(LeafSystem):
    """Outputs `palmar_signal` = [1] while any watched geometry crosses the beam, else [0]."""

    def __init__(self, palm_frame: FrameId, watched: list[GeometryId]):
        super().__init__()
        self._palm_frame = palm_frame
        self._watched = set(watched)
        self._points = beam_points()
        self.DeclareAbstractInputPort("geometry_query", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("palmar_signal", 1, self._calc_signal)

    def beam_broken(self, query: QueryObject) -> bool:
        if not self._watched:
            return False
        X_WP = query.GetPoseInWorld(self._palm_frame)
        for p_W in X_WP.multiply(self._points.T).T:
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
        if self.enabled and self._signal.Eval(context)[0] > 0.5:
            latched = 1.0
        discrete_state.set_value(self._state, np.array([latched, aperture]))

    def _calc_command(self, context, output: BasicVector) -> None:
        command = self._command.Eval(context)
        latched = context.get_discrete_state(self._state).value()[0] > 0.5
        fingers = fingers_from_aperture(0.0 if latched else command[7])
        output.SetFromVector(np.concatenate([command[:7], fingers]))

    def _calc_active(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state).value()[0])
