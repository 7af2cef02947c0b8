"""Fall detection: a witness function that ends the simulation with a verdict."""

from __future__ import annotations

from pydrake.systems.framework import (
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from drake_lippfm.model.params import RobotParams

__all__ = [
    "FELL_MESSAGE_PREFIX",
    "FallDetector",
]

#: Every fall's termination message starts with this.
FELL_MESSAGE_PREFIX = "fell"


class FallDetector(LeafSystem):
    """Ends a simulation when the robot falls.

    .. pydrake_system::

        name: FallDetector
        input_ports:
        - state

    A witness function ``fall_angle - |theta_a|`` crosses zero when the lean
    reaches ``params.fall_angle``; the Simulator localises the crossing and the
    event returns ``EventStatus.ReachedTermination``, so ``AdvanceTo`` returns
    early with ``SimulatorStatus.ReturnReason.kReachedTerminationCondition`` and
    a message starting with ``"fell"``. A per-step check catches a lean that
    jumps past the fall angle (a touchdown re-expresses the state about the new
    ankle) and ends the run the same way. With the default error-controlled
    integrator the context needs ``SetAccuracy`` (the diagram builders do it).
    """

    def __init__(self, params: RobotParams, fall_angle: float | None = None):
        LeafSystem.__init__(self)
        self._fall_angle = float(params.fall_angle if fall_angle is None else fall_angle)
        self._state = self.DeclareVectorInputPort("state", 4)
        self._witness = self.MakeWitnessFunction(
            "fall",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._margin,
            UnrestrictedUpdateEvent(self._on_fall),
        )
        # A discrete jump (a touchdown's support switch) can carry the lean past
        # the fall angle without a zero crossing for the witness to find.
        self.DeclarePerStepPublishEvent(self._after_step)

    @property
    def fall_angle(self) -> float:
        """|theta_a| declared a fall [rad]."""
        return self._fall_angle

    def _margin(self, context):
        return self._fall_angle - abs(self._state.Eval(context)[0])

    def _fell(self, context, how: str):
        theta = self._state.Eval(context)[0]
        return EventStatus.ReachedTermination(
            self,
            f"{FELL_MESSAGE_PREFIX} at t = {context.get_time():.4f} s: "
            f"|theta_a| = {abs(theta):.4f} rad {how} fall_angle = {self._fall_angle} rad",
        )

    def _on_fall(self, context, event, state):
        return self._fell(context, "reached")

    def _after_step(self, context):
        if abs(self._state.Eval(context)[0]) < self._fall_angle:
            return EventStatus.Succeeded()
        return self._fell(context, "jumped past (e.g. at a support switch)")

    def DoGetWitnessFunctions(self, context):
        return [self._witness]
