"""Why the derived weights miss the one-step target on small, symmetric feet: one linear law
cannot serve both the recovery from upright and the recovery after a touchdown.

For each robot (default: the family's worst one-step robots) the script compares two
controllers, side by side:

* ``derived``: the weights derived from the robot (:mod:`drake_lippfm.model.controller_weights`);
* ``dcm``: the same rule with the theta_a weight moved onto the capture DCM c·x
  (:func:`drake_lippfm.model.capture.capture_dcm`): Q = diag(0, 1/theta_w², 1/theta_a_dot²,
  1/theta_w_dot²) + c cᵀ/(0.4 e)² (e the longer foot edge), no short-side term. A state on
  the stable manifold (a large lean with the DCM on the ankle, as after a touchdown) then
  costs little, and the hip is not swung to its opposite stop.

Printed: without a step, the largest theta_a_dot(0) from upright recovered (Drake
Simulator, bisection) as a fraction of the LP limit, forward and backward; with one step,
the largest 0.1 s push recovered with at most one step as a fraction of Koolen's 1-step
bound plus the hip margin (the fast sweep on a grid of 121 forces, 0.5-1.1 of the bound).

Run: ``PYTHONPATH=. nice -n 10 python benchmarks/one_step_tradeoff.py [--robots 39 5 37 8]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from drake_lippfm.analysis.capture_lp import numerical_capture_limit
from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
from drake_lippfm.model import capture
from drake_lippfm.model.controller_weights import bryson_weights, robot_scales
from drake_lippfm.model.robot_family import robot_family
from drake_lippfm.systems.controller import derived_weights

DCM_SCALE = 0.4  # acceptable capture DCM, as a fraction of the longer foot edge


def with_weights(params, q, r, qs=()):
    c = dataclasses.replace(
        params.controller, Q=np.asarray(q).tolist(), R=np.asarray(r).tolist(),
        Q_short_side=[list(map(float, row)) for row in qs],
    )  # fmt: skip
    return params.replace(controller=c)


def dcm_weighted(params):
    """The ``dcm`` controller of the module docstring, with the derived s_w."""
    w = derived_weights(params)
    q, r, _, _ = bryson_weights(params, w.theta_w_scale)
    row = np.array([float(capture.capture_dcm(params, *e)) for e in np.eye(4)])
    q[0, 0] = 0.0
    q = q + np.outer(row, row) / (DCM_SCALE * robot_scales(params)["long_edge"]) ** 2
    return with_weights(params, q, r)


def zero_step(params):
    out = {}
    for d in ("forward", "backward"):
        lp = numerical_capture_limit(params, "hip", direction=d).theta_a_dot
        rec = largest_recovered_theta_a_dot(
            params, direction=d, tolerance=2e-3 * abs(lp), stop_tolerance=0.02
        )
        out[d] = rec.theta_a_dot / lp
    return out


def one_step(params, duration=0.1):
    st = params.stepping
    bound = capture.n_step_dcm_bound(
        params, 1, st.swing_time, st.max_step_length, with_flywheel=True
    )
    force = float(capture.push_capture_force(params, duration, bound))
    fr = np.linspace(0.5, 1.1, 121)
    r = fast_push_recovery(
        params, np.zeros((len(fr), 4)), push_force=fr * force, push_duration=duration,
        duration=4.0, max_workers=1,
    )  # fmt: skip
    ok = ~r.fell & (r.steps <= 1)
    i = len(ok) if ok.all() else int(np.argmin(ok))
    return float(fr[i - 1]) if i > 0 else 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", type=int, default=[39, 5, 37, 8])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    family = robot_family(max(args.robots) + 1, args.seed)
    print(f"{'robot':<14}{'controller':<10}{'no step fwd':>12}{'bwd':>8}{'1 step':>8}{'s':>5}")
    for i in args.robots:
        p = family[i]
        w = derived_weights(p)
        for name, pp in (
            ("derived", with_weights(p, w.Q, w.R, w.Q_short_side)),
            ("dcm", dcm_weighted(p)),
        ):
            t0 = time.perf_counter()
            z = zero_step(pp)
            f = one_step(pp)
            print(
                f"{p.name:<14}{name:<10}{100 * z['forward']:>11.1f}%{100 * z['backward']:>7.1f}%"
                f"{100 * f:>7.1f}%{time.perf_counter() - t0:>5.0f}"
            )


if __name__ == "__main__":
    main()
