"""SwingFootAdjuster: the DCM step strategy as a Drake system (its law is in
drake_lippfm.model.step_law)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_law import AdjusterState, StepLaw
from drake_lippfm.systems.step_law_accessors import (
    StepLawAccessors,
    check_adjuster_planes,
    initial_adjuster_state,
)

__all__ = [
    "SwingFootAdjuster",
]


class SwingFootAdjuster(StepLawAccessors, LeafSystem):
    """Decides when to step and where the swing foot lands (the paper's DCM
    PD controller), for one plane (sagittal) or two (sagittal + lateral).

    .. pydrake_system::

        name: SwingFootAdjuster
        input_ports:
        - dcm
        - dcm_reference (optional)
        - com
        - actuation
        - unsaturated_actuation
        output_ports:
        - landing_position
        - step_request
        - stance_position
        - stance_sign
        - steps_taken
        - sagittal_touchdown
        - lateral_touchdown (two planes)

    With k planes (in :data:`STEPPING_PLANES` order), every vector input stacks
    the planes: ``dcm`` and ``dcm_reference`` are [zeta, zeta_dot] per plane
    [m, m/s] about the stance ankle in the plane's frame (``dcm_reference`` is
    zero when unconnected); ``com`` is the plant's ``com`` output per plane
    ([x_c, z_c, x_c_dot, z_c_dot], 4 each); ``actuation`` and
    ``unsaturated_actuation`` are the BalanceController's u and u* per plane
    (2 each) — their difference is the saturation status.

    Outputs: ``landing_position`` (k) where the swing foot would land now, in
    the world [m]: stance + sign · :func:`landing_offset` with the gains and
    limits of ``params.stepping`` and the leg-reach window L·sin(fall_angle)
    around the COM; ``step_request`` 1.0 while a swing is under way;
    ``stance_position`` (k) world stance ankle [m]; ``stance_sign`` (k) world
    axis = sign · plant axis; ``steps_taken`` [count, time of last touchdown];
    ``<plane>_touchdown`` [switch, landing_offset, mirror] for the plane's
    :class:`~drake_lippfm.systems.plant.LippfmPlant` ``touchdown`` input.

    Decisions happen in a periodic unrestricted update every
    ``stepping.update_period`` (:func:`adjuster_update`); the plants get the
    same period, so at a touchdown tick the plant's support switch and the
    adjuster's bookkeeping read the same pre-event context. Triggers:

    * ``"saturation"`` (the paper's): u* clipped at consecutive ticks for at
      least ``saturation_time``;
    * ``"capture"``: the DCM left the 0-step capture region of the stance foot
      (``capture_regions``, default :func:`capture_region` per plane, with
      ``stepping.capture_region``); before the first step, with
      ``stepping.capture_horizon`` > 0, the DCM looked ahead with its measured
      rate (:func:`trigger_dcm`).

    A triggered swing (``step_request`` = 1 from lift-off) lands
    ``swing_time`` later at the law's value at that instant (the DCM is
    measured through the swing). With ``stepping.abort_swing`` and
    ``capture_horizon`` > 0 the look-ahead only lifts the foot: from
    ``swing_time`` after lift-off it lands at the first tick the DCM itself is
    outside the region, stays up while the look-ahead DCM is, and is aborted
    (``step_request`` falls, no step) otherwise (:func:`adjuster_update`). At
    most ``max_steps``.
    """

    def __init__(
        self,
        params: RobotParams,
        *,
        planes: tuple[str, ...] = ("sagittal",),
        capture_regions: list[tuple[float, float]] | None = None,
        nominal=None,
        initial_stance=None,
        initial_sign=None,
    ):
        LeafSystem.__init__(self)
        params.validate()
        planes = check_adjuster_planes(planes)
        self._params = params
        self._planes = planes
        k = len(planes)
        self._k = k
        st = params.stepping
        self._stepping = st
        #: The one definition of the tick and the landing law (model.step_law).
        self._law = StepLaw.build(
            params, planes, capture_regions=capture_regions, nominal=nominal
        )
        initial = initial_adjuster_state(k, initial_stance, initial_sign)
        self._state_index = self.DeclareDiscreteState(
            BasicVector(initial.to_vector())
        )
        self._dcm = self.DeclareVectorInputPort("dcm", 2 * k)
        self._dcm_ref = self.DeclareVectorInputPort("dcm_reference", 2 * k)
        self._com = self.DeclareVectorInputPort("com", 4 * k)
        self._u = self.DeclareVectorInputPort("actuation", 2 * k)
        self._u_star = self.DeclareVectorInputPort("unsaturated_actuation", 2 * k)
        state_only = {self.discrete_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("landing_position", k, self._calc_landing)
        self.DeclareVectorOutputPort(
            "step_request", 1, self._calc_request, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "stance_position", k, self._calc_stance, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "stance_sign", k, self._calc_sign, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "steps_taken", 2, self._calc_steps, prerequisites_of_calc=state_only
        )
        for i, plane in enumerate(planes):
            self.DeclareVectorOutputPort(
                f"{plane}_touchdown", 3, lambda c, o, i=i: self._calc_touchdown(c, o, i)
            )
        self.DeclarePeriodicUnrestrictedUpdateEvent(st.update_period, 0.0, self._update)

    def get_state(self, context) -> AdjusterState:
        return AdjusterState.from_vector(
            context.get_discrete_state(self._state_index).CopyToVector()
        )

    def set_initial_stance(self, context, stance, sign) -> None:
        """Reset the discrete state to no steps with the given stance and signs."""
        context.SetDiscreteState(self._state_index, AdjusterState.initial(stance, sign).to_vector())

    # ----- the law (model.step_law.StepLaw) -----
    def offsets(self, dcm, dcm_ref, com) -> np.ndarray:
        """Landing offset per plane in the plane's frame [m] (the law)."""
        dcm = np.asarray(dcm, float).reshape(self._k, 2)
        ref = np.asarray(dcm_ref, float).reshape(self._k, 2)
        xc = np.asarray(com, float).reshape(self._k, 4)[:, 0]
        return self._law.offsets(dcm[:, 0], dcm[:, 1], ref[:, 0], ref[:, 1], com_x=xc)

    def _inputs(self, context):
        dcm = np.asarray(self._dcm.Eval(context)).reshape(self._k, 2)
        ref = (
            np.asarray(self._dcm_ref.Eval(context)).reshape(self._k, 2)
            if self._dcm_ref.HasValue(context)
            else np.zeros((self._k, 2))
        )
        xc = np.asarray(self._com.Eval(context)).reshape(self._k, 4)[:, 0]
        return dcm, ref, xc

    def _current_offsets(self, context):
        dcm, ref, xc = self._inputs(context)
        return self._law.offsets(dcm[:, 0], dcm[:, 1], ref[:, 0], ref[:, 1], com_x=xc)

    def _zeta(self, context) -> np.ndarray:
        return np.asarray(self._dcm.Eval(context)).reshape(self._k, 2)[:, 0]

    def _update(self, context, state):
        dcm, ref, xc = self._inputs(context)
        tick = self._law.tick(
            context.get_time(),
            self.get_state(context),
            zeta=dcm[:, 0],
            zeta_dot=dcm[:, 1],
            zeta_ref=ref[:, 0],
            zeta_ref_dot=ref[:, 1],
            com_x=xc,
            actuation=self._u.Eval(context),
            unsaturated_actuation=self._u_star.Eval(context),
        )
        state.get_mutable_discrete_state(self._state_index).SetFromVector(tick.state.to_vector())

    # ----- outputs -----
    def _calc_landing(self, context, output):
        s = self.get_state(context)
        output.SetFromVector(s.stance + s.sign * self._current_offsets(context))

    def _calc_request(self, context, output):
        output.SetFromVector([float(self.get_state(context).swing)])

    def _calc_stance(self, context, output):
        output.SetFromVector(self.get_state(context).stance)

    def _calc_sign(self, context, output):
        output.SetFromVector(self.get_state(context).sign)

    def _calc_steps(self, context, output):
        s = self.get_state(context)
        output.SetFromVector([float(s.steps), float(s.last_touchdown)])

    def _calc_touchdown(self, context, output, i):
        s = self.get_state(context)
        now = bool(self._law.touchdown(s, context.get_time(), self._zeta(context)))
        offset = self._current_offsets(context)[i] if now else 0.0
        output.SetFromVector([1.0 if now else 0.0, offset, float(self._law.mirror[i])])
