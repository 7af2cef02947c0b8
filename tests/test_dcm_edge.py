"""The DCM-edge ankle rule: the pure function by hand, the Drake system and the
fast sweep against each other and against the DcmEstimator, its effect on a
one-step recovery in Drake's Simulator, and that balance-only results do not
see it."""

import dataclasses

import numpy as np
import pytest

from drake_lippfm import ParameterError, load_params
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator


def _edge(params, on):
    return params.replace(stepping=dataclasses.replace(params.stepping, dcm_edge_ankle=on))


def test_rule_by_hand_at_the_edges_floats_and_arrays():
    """Foot edges at +0.2 m (toe) and -0.1 m (heel), limits (-120, 60) N·m: past
    the toe the toe limit, past the heel the heel limit, on an edge or inside
    the controller's torque; arrays give element-wise the float answers and a
    float gives a float."""
    kw = dict(toe=0.2, heel=0.1, tau_a_limits=(-120.0, 60.0))
    cases = [  # (tau_a, zeta, expected)
        (30.0, 0.2000001, -120.0),  # just past the toe: CoP on the toe
        (30.0, 0.2, 30.0),  # on the toe edge: unchanged
        (-50.0, 0.05, -50.0),  # inside: unchanged
        (-50.0, -0.1, -50.0),  # on the heel edge: unchanged
        (-50.0, -0.1000001, 60.0),  # just past the heel: CoP on the heel
        (10.0, 3.0, -120.0),
        (10.0, -3.0, 60.0),
    ]
    for ta, z, want in cases:
        got = dcm_edge_ankle_torque(ta, z, **kw)
        assert isinstance(got, float) and got == want, (ta, z, got)
    ta, z, want = (np.array(c) for c in zip(*cases, strict=True))
    np.testing.assert_array_equal(dcm_edge_ankle_torque(ta, z, **kw), want)
    # a scalar torque broadcast over an array of DCMs
    np.testing.assert_array_equal(
        dcm_edge_ankle_torque(5.0, np.array([0.3, 0.0, -0.3]), **kw), [-120.0, 5.0, 60.0]
    )


def test_system_matches_estimator_dcm_and_pure_function(default_params):
    """DcmEdgeAnkle's output, on states with the DCM past the toe, past the heel
    and inside, is [rule(tau_a, zeta), tau_w] with zeta the DcmEstimator's
    (rigid omega, momentum angle) on the same state: the toe limit -Fz·toe, the
    heel limit Fz·heel, or the input torque."""
    p = default_params
    edge = DcmEdgeAnkle(p)
    est = DcmEstimator(p, DcmOptions(lever="com", omega_model="rigid", angle="momentum"))
    ctx, ectx = edge.CreateDefaultContext(), est.CreateDefaultContext()
    lo, hi = p.tau_a_limits
    seen = set()
    u = np.array([12.5, -40.0])
    for x in ([0.1, 0.05, 0.8, 0.0], [-0.1, -0.02, -0.5, 0.3], [0.01, 0.0, 0.0, 0.0]):
        for c, port in ((ctx, edge), (ectx, est)):
            port.GetInputPort("state").FixValue(c, x)
            port.GetInputPort("actuation").FixValue(c, u)
        zeta = est.GetOutputPort("dcm").Eval(ectx)[0]
        out = edge.GetOutputPort("actuation").Eval(ctx)
        want = lo if zeta > p.foot.toe else (hi if zeta < -p.foot.heel else u[0])
        seen.add(want)
        assert out[0] == want and out[1] == u[1]
        assert edge.dcm(edge.GetConstants(ctx), np.asarray(x)) == pytest.approx(zeta, abs=1e-14)
    assert seen == {lo, hi, u[0]}  # all three branches exercised


def test_stepping_diagram_and_fast_sweep_apply_the_same_torques(default_params):
    """On 40 random states (seed 5, many with the DCM past an edge) the torques
    the stepping diagram's plant receives (evaluated in the Drake diagram: the
    separate plant's ``actuation`` input, the fused loop's ``applied_actuation``
    output) equal the fast sweep's applied torques to 1e-9 N·m; with
    the rule off they are the BalanceController's saturated command, and the
    two settings differ exactly where the DCM is past an edge."""
    from drake_lippfm.analysis.fast_sweep import _FastModel

    rng = np.random.default_rng(5)
    xs = rng.uniform([-0.3, -0.4, -1.5, -2.0], [0.3, 0.4, 1.5, 2.0], (40, 4))
    applied = {}
    for on, fused in ((True, True), (True, False), (False, True), (False, False)):
        p = _edge(default_params, on)
        h = MakeSteppingDiagram(p, fused=fused)
        assert ("sagittal" in h.dcm_edge_ankles) == on
        ctx = h.diagram.CreateDefaultContext()
        plant = h.plants["sagittal"]
        port = (
            plant.GetOutputPort("applied_actuation") if fused else plant.GetInputPort("actuation")
        )
        rows = []
        for x in xs:
            h.set_initial_state(ctx, "sagittal", x)
            rows.append(port.Eval(plant.GetMyContextFromRoot(ctx)))
        drake = np.array(rows)
        fast = np.array(_FastModel.build(p).applied(list(xs.T))).T
        np.testing.assert_allclose(drake, fast, atol=1e-9, rtol=0)
        applied[on] = drake
    model = _FastModel.build(default_params)
    zeta, _ = model.dcm(list(xs.T))
    past = (zeta > default_params.foot.toe) | (zeta < -default_params.foot.heel)
    assert 5 <= past.sum() <= 35
    differ = np.abs(applied[True][:, 0] - applied[False][:, 0]) > 1e-9
    assert np.all(differ <= past)  # only past an edge
    np.testing.assert_array_equal(applied[True][:, 1], applied[False][:, 1])  # hip untouched


def test_one_step_recovery_at_95_percent_needs_the_rule(default_params):
    """A 0.2 s push at 95 % of Koolen's 1-step + hip bound (Drake Simulator,
    shipped settings): with the DCM-edge rule one step recovers the robot;
    without it (the CoP goes to the heel after the touchdown) a second step
    follows or it falls."""
    from drake_lippfm.model import capture as cp

    p = default_params
    st = p.stepping
    assert st.dcm_edge_ankle
    bound = cp.n_step_dcm_bound(p, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    push = Push(0.95 * float(cp.push_capture_force(p, 0.2, bound)), 0.2)
    on = simulate_push_recovery(p, push=push, duration=4.0)
    off = simulate_push_recovery(_edge(p, False), push=push, duration=4.0)
    assert on.verdict == "recovered" and len(on.steps) == 1
    assert off.fell or len(off.steps) > 1


def test_balance_only_results_do_not_see_the_rule(default_params):
    """The rule is stepping-only: simulate_balance gives bit-identical logs with
    stepping.dcm_edge_ankle on and off for a saturating push, and the balance
    LQR (gain, short-side term) the ROA certificates use is the same."""
    from drake_lippfm.builders.balance import simulate_balance
    from drake_lippfm.systems.controller import design_balance_controller

    runs = []
    for on in (True, False):
        p = _edge(default_params, on)
        runs.append(simulate_balance(p, [0.0, 0.0], 2.0, push=Push(500.0, 0.15)))
        lqr = design_balance_controller(p)
        runs[-1].gain = (lqr.K, lqr.short_side_gain)
    a, b = runs
    assert a.saturated_time["any"] > 0.0  # the push saturates (the rule could act)
    np.testing.assert_array_equal(a.times, b.times)
    for name in a.logs:
        np.testing.assert_array_equal(a.logs[name], b.logs[name])
    np.testing.assert_array_equal(a.gain[0], b.gain[0])
    np.testing.assert_array_equal(a.gain[1], b.gain[1])


def test_setting_is_validated_and_shipped_on():
    """stepping.dcm_edge_ankle must be a bool (ParameterError naming the field);
    both shipped robots switch it on."""
    for name in ("default", "point_mass_flywheel"):
        assert load_params(name).stepping.dcm_edge_ankle is True
    p = load_params("default")
    with pytest.raises(ParameterError, match="stepping.dcm_edge_ankle"):
        p.replace(stepping=dataclasses.replace(p.stepping, dcm_edge_ankle=1)).validate()


def test_two_plane_diagram_has_one_rule_per_plane(default_params):
    """With two planes each plane gets its own rule with its own foot edges: the
    lateral one uses the inner/outer edges of the stance frame."""
    h = MakeSteppingDiagram(
        default_params, Scenario(planes=["sagittal", "lateral"]), fused=False
    )
    assert set(h.dcm_edge_ankles) == {"sagittal", "lateral"}
    lat = h.dcm_edge_ankles["lateral"]
    ctx = lat.CreateDefaultContext()
    f = default_params.foot
    fz = default_params.vertical_force
    for x, want in (([0.2, 0.0, 1.0, 0.0], -fz * f.inner), ([-0.2, 0.0, -1.0, 0.0], fz * f.outer)):
        lat.GetInputPort("state").FixValue(ctx, x)
        lat.GetInputPort("actuation").FixValue(ctx, [0.0, 0.0])
        assert lat.GetOutputPort("actuation").Eval(ctx)[0] == pytest.approx(want, rel=1e-12)
