"""The walking gait reference as a Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.ranges import check_choice
from drake_lippfm.systems.optional_input import optional_scalar
from drake_lippfm.systems.step_law_accessors import check_adjuster_planes
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.lippfm_reference import (
    TORSO_POSTURES,
    lippfm_reference,
    torso_reference,
)

__all__ = ["GaitReference"]


class GaitReference(LeafSystem):
    """The DCM walking reference of a :class:`~drake_lippfm.walking.footsteps.FootstepPlan`,
    about the current stance ankle in each plane's plant frame.

    .. pydrake_system::

        name: GaitReference
        input_ports:
        - step_clock (optional)
        - state (optional)
        - stop_phase (optional)
        output_ports:
        - sagittal_desired_state
        - sagittal_feedforward_actuation
        - lateral_desired_state (two planes)
        - lateral_feedforward_actuation (two planes)
        - dcm_reference

    ``step_clock`` = [phase index i, phase start time t_i] from the footstep
    adjuster (so the reference switches stance exactly when the plants do, and
    follows the adjuster's touchdown times); unconnected, the plan's own
    schedule is used. ``state`` stacks the plants' states per plane
    [theta_a, theta_w, theta_a_dot, theta_w_dot]: connected, the lateral
    desired hip angle follows the measured one by 1 - s, s =
    ``walking.lateral_torso_stiffness``
    (:func:`~drake_lippfm.walking.lippfm_reference.torso_reference`; the
    LQR keeps the share s of its hip-angle feedback there); unconnected, the
    reference's own hip angle. At time t the reference is that of the plan's phase i,
    t - t_i into it (:meth:`~drake_lippfm.walking.dcm_plan.DcmPlan.evaluate`),
    about the *actual* stance ankle: the plan ahead is re-anchored on where the
    foot landed. ``stop_phase`` (the adjuster's; zero when unconnected) = s > 0
    takes the reference from the plan stopped on foothold s after a push
    (:meth:`~drake_lippfm.walking.footsteps.FootstepPlan.stop_dcm_plan`).

    Outputs per plane: ``<plane>_desired_state`` [theta_a, 0, theta_a_dot, 0]
    [rad, rad/s] (with ``torso="upright"`` [theta_a, -theta_a, theta_a_dot,
    -theta_a_dot]: the torso held at zero pitch,
    :data:`~drake_lippfm.walking.lippfm_reference.TORSO_POSTURES`) and
    ``<plane>_feedforward_actuation`` [tau_a, tau_w] [N·m]
    (:func:`~drake_lippfm.walking.lippfm_reference.lippfm_reference`) for a
    :class:`~drake_lippfm.systems.controller.BalanceController`; ``dcm_reference``
    [xi, xi_dot] per plane [m, m/s], stacked, for the footstep adjuster.
    The robot's constants (for the inverse dynamics) are a numeric parameter.
    """

    def __init__(
        self,
        params: RobotParams,
        plan: FootstepPlan,
        *,
        planes=("sagittal", "lateral"),
        torso: str = "leg",
    ):
        LeafSystem.__init__(self)
        planes = check_adjuster_planes(planes)
        check_choice("torso", torso, TORSO_POSTURES)
        self._torso = torso
        params.validate()
        self._plan = plan
        self._planes = planes
        self._c_index = self.DeclareNumericParameter(
            BasicVector(dynamics.constants_from_params(params).to_vector())
        )
        self._clock = self.DeclareVectorInputPort("step_clock", 2)
        self._state = self.DeclareVectorInputPort("state", 4 * len(planes))
        self._stop = self.DeclareVectorInputPort("stop_phase", 1)
        for i, plane in enumerate(planes):
            stiffness = plan.walking.torso_stiffness(plane)
            # [desired state (4), feed-forward (2)], computed once per time/clock.
            cache = self.DeclareCacheEntry(
                f"{plane}_reference",
                ValueProducer(
                    allocate=AbstractValue.Make(np.zeros(6)).Clone,
                    calc=lambda ctx, v, p=plane: v.set_value(np.concatenate(self._lippfm(ctx, p))),
                ),
                prerequisites_of_calc=self._deps(),
            )
            self.DeclareVectorOutputPort(
                f"{plane}_desired_state",
                4,
                lambda ctx, out, c=cache, i=i, s=stiffness: out.SetFromVector(
                    self._desired(ctx, c.Eval(ctx)[:4], i, s)
                ),
                prerequisites_of_calc={cache.ticket(), self._state.ticket()},
            )
            self.DeclareVectorOutputPort(
                f"{plane}_feedforward_actuation",
                2,
                lambda ctx, out, c=cache: out.SetFromVector(c.Eval(ctx)[4:]),
                prerequisites_of_calc={cache.ticket()},
            )
        self.DeclareVectorOutputPort(
            "dcm_reference", 2 * len(planes), self._calc_dcm, prerequisites_of_calc=self._deps()
        )

    def _deps(self):
        return {
            self.time_ticket(),
            self._clock.ticket(),
            self._stop.ticket(),
            self.all_parameters_ticket(),
        }

    @property
    def plan(self) -> FootstepPlan:
        return self._plan

    @property
    def planes(self) -> tuple[str, ...]:
        return self._planes

    def phase(self, context) -> tuple[int, float]:
        """(phase index, time into it [s]) at ``context``."""
        t = context.get_time()
        if self._clock.HasValue(context):
            i, t0 = self._clock.Eval(context)
            i = int(round(i))
        else:
            i = int(self._plan.dcm_plans["sagittal"].phase_at(t))
            t0 = self._plan.start_times[i]
        return i, t - t0

    def stop_phase(self, context) -> int:
        """The ``stop_phase`` input (0 when unconnected: no stop)."""
        return int(round(optional_scalar(self._stop, context)))

    def plane_reference(self, context, plane: str):
        """The :class:`~drake_lippfm.walking.dcm_plan.PlaneReference` of ``plane``."""
        i, s = self.phase(context)
        return self._plan.stop_dcm_plan(plane, self.stop_phase(context)).evaluate(i, s)

    def _lippfm(self, context, plane):
        ref = self.plane_reference(context, plane)
        c = dynamics.LippfmConstants.from_vector(
            context.get_numeric_parameter(self._c_index).CopyToVector()
        )
        x, u = lippfm_reference(c, ref.x, ref.x_dot, ref.x_ddot, self._torso)
        return x.ravel(), u.ravel()

    def _desired(self, context, desired, i, stiffness):
        """The desired state, its hip angle re-anchored by ``stiffness`` when
        ``state`` is connected."""
        if stiffness == 1.0 or not self._state.HasValue(context):
            return desired
        hip = self._state.Eval(context)[4 * i + 1]
        return torso_reference(desired, hip, stiffness)

    def _calc_dcm(self, context, output):
        out = []
        for plane in self._planes:
            ref = self.plane_reference(context, plane)
            out += [float(ref.xi), float(ref.xi_dot)]
        output.SetFromVector(np.array(out))
