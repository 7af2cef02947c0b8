"""The reach tubes' Hermite defect bound: it bounds the sampled defect of its
curve, and the curve stays within its stated distance of the chord
(tests/test_reach.py compares whole certificates with and without it)."""

import numpy as np
import pytest

from drake_lippfm.analysis.reach import ReachOptions, _Tubes
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import load_params
from drake_lippfm.systems.controller import design_balance_controller

PARAMS = load_params("default")
LQR = design_balance_controller(PARAMS).without_short_side()
def _hermite_case(terminal, h, m=3000, seed=1):
    """Random states (theta_w and both rates too) one RK4 step h apart, with the
    kernel's Hermite bound, the chord's end defects and the Hermite curve sampled
    at 201 points in the step: (bound, chord defect, sampled sup of the Hermite
    defect, sampled sup of its distance to the chord, the stated distance w)."""
    rng = np.random.default_rng(seed)
    x = np.vstack(
        [
            rng.uniform(-0.45, 0.45, m),
            rng.uniform(-0.4, 0.4, m),
            rng.uniform(-3.0, 3.0, m),
            rng.uniform(-4.0, 4.0, m),
        ]
    )
    lanes = _Tubes(PARAMS, LQR, terminal, ReachOptions(time_step=h)).lanes(m)
    f = closed_loop_rhs(PARAMS, LQR.K)
    R, K = lanes.R, lanes.K
    y1 = rk4_step(f, x, h)
    f0, f1 = f(x), f(y1)
    v = (y1 - x) / h
    d0, d1 = f0 - v, f1 - v
    n0, n1 = np.linalg.norm(R @ d0, axis=0), np.linalg.norm(R @ d1, axis=0)
    w = 0.25 * h * np.maximum(n0, n1)
    bound = lanes._hermite_defect(x, y1, f0, f1, -K @ x, -K @ y1, w, m).copy()
    alpha, beta = -d0 / h, (d0 + d1) / h**2
    sup_defect, sup_dev = np.zeros(m), np.zeros(m)
    for s in np.linspace(0.0, h, 201):
        g = s * (s - h)
        dev = g * (alpha + beta * s)
        slope = v + (2 * s - h) * (alpha + beta * s) + g * beta
        defect = f(x + s * v + dev) - slope
        sup_defect = np.maximum(sup_defect, np.linalg.norm(R @ defect, axis=0))
        sup_dev = np.maximum(sup_dev, np.linalg.norm(R @ dev, axis=0))
    return bound, 0.5 * (n0 + n1), sup_defect, sup_dev, w


@pytest.mark.parametrize("h", [1e-3, 5e-3])
def test_hermite_bound_covers_the_sampled_defect(saturated_certificate, h):
    """On 3000 random steps (all four states random, so linear, saturated and
    switching torques occur), the kernel's Hermite bound is at least the
    defect f(y_H(s)) - y_H'(s) of the Hermite curve sampled at 201 points of
    the step wherever it is finite, and not vacuous (some sample reaches 5 %
    of it); it is infinite on the steps whose torque may switch (some, not
    most); it is far below the chord's end defects (O(h³) against O(h)); the
    curve stays within the stated w of the chord, which is nearly attained."""
    bound, chord, sup_defect, sup_dev, w = _hermite_case(saturated_certificate, h)
    fin = np.isfinite(bound)
    assert 0.8 < fin.mean() < 1.0
    ratio = sup_defect[fin] / bound[fin]
    assert np.all(ratio <= 1.0)
    assert ratio.max() > 0.05
    assert np.median(bound[fin] / chord[fin]) < 1e-3 * (h / 1e-3)
    assert np.all(sup_dev <= w * (1 + 1e-12))
    assert np.max(sup_dev / w) > 0.99
