"""The LQR balance controller and the saturation of what a foot and hip can give.

The gain comes from Drake's ``LinearQuadraticRegulator`` on the plant linearised
about upright rest; the command is clipped by Drake's ``Saturation`` to the
foot's centre-of-pressure range (tau_a) and the hip torque limit (tau_w).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Gain,
    Linearize,
    MatrixGain,
    Saturation,
)

from drake_lippfm.exceptions import ControllerDesignError
from drake_lippfm.model.capture import capture_dcm_row
from drake_lippfm.model.control_law import ControlLaw, LqrDesign
from drake_lippfm.model.controller_weights import CalibratedWeights, calibrate_weights
from drake_lippfm.model.dynamics import (
    HIP_INDICES,
    PENDULUM_INDICES,
    THREE_STATE_INDICES,
    hip_locked_model,
)
from drake_lippfm.model.params import (
    CONTROLLER_DESIGNS,
    ControllerParams,
    RobotParams,
    validate_controller,
)
from drake_lippfm.model.weights_cache import cached_weights, calibration_key
from drake_lippfm.systems.plant import LippfmPlant

__all__ = [
    "AddBalanceController",
    "BalanceController",
    "derived_controller",
    "derived_weights",
    "design_balance_controller",
    "resolved_controller",
    "solve_lqr",
    "linearize_plant",
]


def _check_stabilizable_detectable(A, B, Q):
    n = A.shape[0]
    eig = np.linalg.eigvals(A)
    # Q^{1/2} via eigen-decomposition (Q is PSD by validation).
    w, v = np.linalg.eigh(Q)
    c = (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T
    for lam in eig:
        if lam.real < -1e-9:
            continue
        if np.linalg.matrix_rank(np.hstack([A - lam * np.eye(n), B]), tol=1e-9) < n:
            raise ControllerDesignError(
                f"(A, B) is not stabilisable: the mode with eigenvalue {lam:.4g} "
                "cannot be moved by the inputs; allowed: every mode with Re >= 0 controllable"
            )
        if np.linalg.matrix_rank(np.vstack([A - lam * np.eye(n), c]), tol=1e-9) < n:
            raise ControllerDesignError(
                f"(A, Q^1/2) is not detectable: the mode with eigenvalue {lam:.4g} "
                "carries no cost in Q; allowed: Q that weights every unstable or "
                "marginal mode (e.g. a positive definite Q)"
            )


def solve_lqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """(K, S) of the continuous LQR, with clear errors for bad inputs.

    Raises:
        ControllerDesignError: shapes disagree, Q is not symmetric PSD, R not
            symmetric PD, or the pair is not stabilisable/detectable.
    """
    A, B, Q, R = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, Q, R))
    n, k = B.shape
    if A.shape != (n, n) or Q.shape != (n, n) or R.shape != (k, k):
        raise ControllerDesignError(
            f"shapes A {A.shape}, B {B.shape}, Q {Q.shape}, R {R.shape} disagree; "
            f"allowed: A and Q {n}×{n}, R {k}×{k}"
        )
    for name, m, pd in (("Q", Q, False), ("R", R, True)):
        if not np.allclose(m, m.T, atol=1e-12 * max(1.0, np.abs(m).max())):
            raise ControllerDesignError(f"{name} is not symmetric; allowed: {name} = {name}ᵀ")
        lo = np.linalg.eigvalsh(m).min()
        if (pd and lo <= 0.0) or (not pd and lo < -1e-12 * max(1.0, np.abs(m).max())):
            kind = "positive definite" if pd else "positive semi-definite"
            raise ControllerDesignError(
                f"{name} has minimum eigenvalue {lo:.4g}; allowed: {name} {kind}"
            )
    _check_stabilizable_detectable(A, B, Q)
    try:
        K, S = LinearQuadraticRegulator(A, B, Q, R)
    except RuntimeError as e:  # pragma: no cover - guarded by the checks above
        raise ControllerDesignError(f"Drake's LQR failed: {e}") from e
    return np.asarray(K), np.asarray(S)


def linearize_plant(plant: LippfmPlant, context=None):
    """(A, B) of ``plant`` about upright rest with Drake's ``Linearize``."""
    ctx = plant.CreateDefaultContext() if context is None else context.Clone()
    ctx.SetContinuousState(np.zeros(4))
    plant.GetInputPort("actuation").FixValue(ctx, np.zeros(2))
    lin = Linearize(
        plant,
        ctx,
        input_port_index=plant.GetInputPort("actuation").get_index(),
        output_port_index=plant.GetOutputPort("state").get_index(),
    )
    return np.asarray(lin.A()), np.asarray(lin.B())


def design_balance_controller(
    params: RobotParams,
    *,
    design: str | None = None,
    plant: LippfmPlant | None = None,
    linearization: tuple[np.ndarray, np.ndarray] | None = None,
) -> LqrDesign:
    """Design the balance LQR for ``params`` (weights from ``params.controller``).

    ``design`` overrides ``params.controller.design``. The four-state design
    uses ``LinearQuadraticRegulator(plant, context, Q, R)`` directly; the
    three-state (paper) design solves it on the [theta_a, theta_a_dot,
    theta_w_dot] subset of the same linearisation and puts a zero gain on theta_w.

    The ``"hip_locked"`` (ankle-strategy) design holds the hip rigid: tau_a is
    the LQR of the rigid pendulum (:func:`hip_locked_model`, weights Q and R on
    [theta_a, theta_a_dot] and tau_a); tau_w is the torque that keeps
    theta_w'' = 0 for the commanded tau_a plus a hip PD, the LQR of the hip's
    double integrator theta_w'' = B[3,1]·tau_w with the theta_w weights of Q and
    R. The closed loop is block-triangular (the hip is independent of the
    pendulum), so its eigenvalues are those of the two designs. ``S``, ``A``,
    ``B``, ``Q`` are the rigid pendulum's.

    ``linearization`` (A, B), when the caller already has it (many designs of one
    robot), skips building and linearising the plant and the four-state design's
    cross-check against the system form of Drake's LQR.
    """
    validate_controller(params.controller, None)
    params = params.replace(controller=resolved_controller(params))
    design = params.controller.design if design is None else design
    if design not in CONTROLLER_DESIGNS:
        raise ControllerDesignError(
            f"design = {design!r} is invalid: allowed one of {list(CONTROLLER_DESIGNS)}"
        )
    if linearization is None:
        plant = LippfmPlant(params) if plant is None else plant
        A, B = linearize_plant(plant)
    else:
        A, B = (np.asarray(m, dtype=float) for m in linearization)
    Q, R = params.controller.Q_matrix, params.controller.R_matrix
    if design == "hip_locked":
        idx, hidx = list(PENDULUM_INDICES), list(HIP_INDICES)
        A_d, B_d, g_z, g_a = hip_locked_model(A, B)
        Q_d = Q[np.ix_(idx, idx)]
        K_a, S = solve_lqr(A_d, B_d, Q_d, R[:1, :1])
        a_h = np.array([[0.0, 1.0], [0.0, 0.0]])
        b_h = np.array([[0.0], [B[3, 1]]])
        K_w, _ = solve_lqr(a_h, b_h, Q[np.ix_(hidx, hidx)], R[1:, 1:])
        K_full = np.zeros((2, 4))
        K_full[0, idx] = K_a[0]
        K_full[1, idx] = -(g_z - g_a * K_a[0])
        K_full[1, hidx] = K_w[0]
        eig = np.linalg.eigvals(A - B @ K_full)
        coupling = np.array([[0.0, 0.0], [g_a, 0.0]])
        return LqrDesign(design, K_full, S, A_d, B_d, Q_d, R, eig, coupling)
    if design == "four_state":
        K, S = solve_lqr(A, B, Q, R)
        if linearization is None:
            ctx = plant.CreateDefaultContext()
            plant.GetInputPort("actuation").FixValue(ctx, np.zeros(2))
            lqr = LinearQuadraticRegulator(
                plant, ctx, Q, R, input_port_index=plant.GetInputPort("actuation").get_index()
            )
            K_sys = -np.asarray(lqr.D())
            if not np.allclose(K_sys, K, rtol=1e-8, atol=1e-8):  # pragma: no cover
                raise ControllerDesignError("system and matrix LQR forms disagree")
        K_full, A_d, B_d, Q_d = K, A, B, Q
    else:
        idx = list(THREE_STATE_INDICES)
        A_d, B_d, Q_d = A[np.ix_(idx, idx)], B[idx, :], Q[np.ix_(idx, idx)]
        K3, S = solve_lqr(A_d, B_d, Q_d, R)
        K_full = np.zeros((2, 4))
        K_full[:, idx] = K3
        K = K3
    eig = np.linalg.eigvals(A_d - B_d @ K)
    out = LqrDesign(design, K_full, S, A_d, B_d, Q_d, R, eig)
    return _with_short_side(params, out, design, plant, (A, B))


_CALIBRATED: dict[str, CalibratedWeights] = {}


def derived_weights(params: RobotParams) -> CalibratedWeights:
    """The calibration of the weights derived from the robot
    (:func:`drake_lippfm.model.controller_weights.calibrate_weights`, the design
    callback being this module's LQR), cached per robot (its physical fields and design)
    in the process and on disk (:mod:`drake_lippfm.model.weights_cache`)."""
    key = calibration_key(params, code_files=(__file__,))
    if key not in _CALIBRATED:
        ctl = params.controller
        ab = linearize_plant(LippfmPlant(params))

        def design(q, r, qs):
            c = dataclasses.replace(ctl, Q=q.tolist(), R=r.tolist(), Q_short_side=list(qs))
            return design_balance_controller(params.replace(controller=c), linearization=ab)

        _CALIBRATED[key] = cached_weights(key, lambda: calibrate_weights(params, design))
    return _CALIBRATED[key]


def derived_controller(params: RobotParams) -> ControllerParams:
    """``params.controller`` with the weights derived from the robot (:func:`derived_weights`)."""
    w = derived_weights(params)
    return dataclasses.replace(
        params.controller, Q=w.Q.tolist(), R=w.R.tolist(), Q_short_side=w.Q_short_side.tolist()
    )


def resolved_controller(params: RobotParams) -> ControllerParams:
    """``params.controller`` as the LQR is designed from it: its own weights, or
    (when the file gives none) the ones derived from the robot (:func:`derived_controller`)."""
    return params.controller if len(params.controller.Q) else derived_controller(params)


def _with_short_side(params, lqr, design, plant, linearization):
    """Add the short-side term of ``controller.Q_short_side`` (if any) to ``lqr``.

    K_s is the same design's gain with Q_short_side; G = (K_s - K) c / (c·c) is
    the least-squares rank-one part of the difference along the capture-DCM row
    c (:func:`drake_lippfm.model.capture.capture_dcm_row`, in the state's order),
    so on the short side
    the gain is K + G c, the closest gain to K_s that differs from K only
    through the DCM (and so stays continuous where the DCM changes sign).
    """

    ctl = params.controller
    toe, heel = params.foot.toe, params.foot.heel
    if len(ctl.Q_short_side) == 0 or toe == heel:
        return lqr
    other = params.replace(controller=dataclasses.replace(ctl, Q=ctl.Q_short_side, Q_short_side=[]))
    k_s = design_balance_controller(other, design=design, linearization=linearization).K
    row = capture_dcm_row(params)
    gain = (k_s - lqr.K) @ row / (row @ row)
    sign = -1.0 if heel < toe else 1.0
    return dataclasses.replace(lqr, short_side_gain=gain, short_side_row=row, short_side_sign=sign)


class BalanceController(Diagram):
    """LQR tracking law with actuator saturation.

    .. pydrake_system::

        name: BalanceController
        input_ports:
        - state
        - desired_state
        - feedforward_actuation
        output_ports:
        - actuation
        - unsaturated_actuation

    The law is :class:`~drake_lippfm.model.control_law.ControlLaw` (attribute
    ``control_law``), built from Drake primitives with its matrices and limits.
    ``unsaturated_actuation`` is the paper's u* = u_ff - K (x - x_d) [N·m]
    (with the short-side term if any; for a design with a
    ``saturation_coupling`` C, u* + C (sat(u*) - u*)); ``actuation`` is u*
    clipped element-wise by Drake's ``Saturation`` to
    tau_a ∈ [-Fz·toe, Fz·heel] and |tau_w| <= hip.torque_limit, with
    Fz = (m + M)·g. Inputs are required (Drake diagrams do not default
    unconnected inputs); :func:`AddBalanceController` connects zero sources for
    the ones a caller leaves out.

    Attributes:
        lqr_design: the :class:`LqrDesign` used.
        params: the robot the gain and limits were designed for.
        actuation_lower, actuation_upper: the saturation limits [N·m].
    """

    def __init__(
        self,
        params: RobotParams,
        *,
        design: str | None = None,
        lqr_design: LqrDesign | None = None,
        actuation_limits: tuple[np.ndarray, np.ndarray] | None = None,
    ):
        Diagram.__init__(self)
        self.params = params
        self.lqr_design = (
            design_balance_controller(params, design=design) if lqr_design is None else lqr_design
        )
        lo, hi = params.actuation_limits if actuation_limits is None else actuation_limits
        #: The one definition of the law; every primitive below is built from it.
        self.control_law = law = ControlLaw.from_design(self.lqr_design, (lo, hi))
        self.actuation_lower, self.actuation_upper = law.lower, law.upper
        b = DiagramBuilder()
        negate = b.AddNamedSystem("negate_desired_state", Gain(-1.0, 4))
        error = b.AddNamedSystem("state_error", Adder(2, 4))
        gain = b.AddNamedSystem("lqr_gain", MatrixGain(-law.K))
        ff = b.AddNamedSystem("add_feedforward", Adder(2, 2))
        sat = b.AddNamedSystem(
            "actuation_saturation",
            Saturation(min_value=self.actuation_lower, max_value=self.actuation_upper),
        )
        b.ExportInput(error.get_input_port(0), "state")
        b.Connect(negate.get_output_port(), error.get_input_port(1))
        b.ExportInput(negate.get_input_port(), "desired_state")
        b.Connect(error.get_output_port(), gain.get_input_port())
        b.Connect(gain.get_output_port(), ff.get_input_port(0))
        b.ExportInput(ff.get_input_port(1), "feedforward_actuation")
        command = ff.get_output_port()
        if law.short_side_gain is not None:
            command = self._add_short_side(b, error.get_output_port(), command)
        if law.coupling is not None:
            command = self._add_saturation_coupling(b, command)
        b.Connect(command, sat.get_input_port())
        b.ExportOutput(sat.get_output_port(), "actuation")
        b.ExportOutput(command, "unsaturated_actuation")
        b.BuildInto(self)
        self.set_name("balance_controller")

    def _add_short_side(self, b, error, u_star):
        """u* - G·s·max(s·c·e, 0) from Drake primitives; returns its port."""
        d = self.control_law
        s = d.short_side_sign
        side = b.AddNamedSystem("short_side_dcm", MatrixGain(s * d.short_side_row.reshape(1, 4)))
        clip = b.AddNamedSystem("short_side_clip", Saturation(min_value=[0.0], max_value=[np.inf]))
        gain = b.AddNamedSystem("short_side_gain", MatrixGain(-s * d.short_side_gain.reshape(2, 1)))
        out = b.AddNamedSystem("short_side_command", Adder(2, 2))
        b.Connect(error, side.get_input_port())
        b.Connect(side.get_output_port(), clip.get_input_port())
        b.Connect(clip.get_output_port(), gain.get_input_port())
        b.Connect(u_star, out.get_input_port(0))
        b.Connect(gain.get_output_port(), out.get_input_port(1))
        return out.get_output_port()

    def _add_saturation_coupling(self, b, u_star):
        """u* + C (sat(u*) - u*), built from Drake primitives; returns its port."""
        pre = b.AddNamedSystem(
            "coupling_saturation",
            Saturation(min_value=self.actuation_lower, max_value=self.actuation_upper),
        )
        clipped = b.AddNamedSystem("clipped_part", Adder(2, 2))
        neg = b.AddNamedSystem("negate_command", Gain(-1.0, 2))
        gain = b.AddNamedSystem(
            "saturation_coupling", MatrixGain(self.control_law.coupling)
        )
        out = b.AddNamedSystem("coupled_command", Adder(2, 2))
        b.Connect(u_star, pre.get_input_port())
        b.Connect(u_star, neg.get_input_port())
        b.Connect(pre.get_output_port(), clipped.get_input_port(0))
        b.Connect(neg.get_output_port(), clipped.get_input_port(1))
        b.Connect(clipped.get_output_port(), gain.get_input_port())
        b.Connect(u_star, out.get_input_port(0))
        b.Connect(gain.get_output_port(), out.get_input_port(1))
        return out.get_output_port()


def AddBalanceController(
    builder: DiagramBuilder,
    plant,
    params: RobotParams,
    *,
    design: str | None = None,
    lqr_design: LqrDesign | None = None,
    actuation_limits: tuple[np.ndarray, np.ndarray] | None = None,
    desired_state=None,
    feedforward_actuation=None,
    state=None,
    actuation=None,
    prefix: str = "",
) -> BalanceController:
    """Add a :class:`BalanceController` to ``builder`` and wire it.

    By default the controller reads ``plant``'s ``state`` output and drives its
    ``actuation`` input. ``state`` / ``actuation`` override those ports (e.g. a
    noisy measurement, a delay line, a multibody adapter); ``desired_state`` and
    ``feedforward_actuation`` are output ports to track, zero when None (the
    zero sources are named ``{prefix}zero_<port>``). ``design``,
    ``lqr_design`` and ``actuation_limits`` are passed to the controller.
    ``plant`` may be None when both ``state`` and ``actuation`` are given.
    Returns the controller.
    """
    ctrl = builder.AddSystem(
        BalanceController(
            params, design=design, lqr_design=lqr_design, actuation_limits=actuation_limits
        )
    )
    state = plant.GetOutputPort("state") if state is None else state
    actuation = plant.GetInputPort("actuation") if actuation is None else actuation
    builder.Connect(state, ctrl.GetInputPort("state"))
    builder.Connect(ctrl.GetOutputPort("actuation"), actuation)
    for name, port, size in (
        ("desired_state", desired_state, 4),
        ("feedforward_actuation", feedforward_actuation, 2),
    ):
        if port is None:
            src = builder.AddNamedSystem(
                f"{prefix}zero_{name}", ConstantVectorSource(np.zeros(size))
            )
            port = src.get_output_port()
        builder.Connect(port, ctrl.GetInputPort(name))
    return ctrl
