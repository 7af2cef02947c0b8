"""How much of the simulated recoverable set can *any* quadratic certificate cover?

A quadratic Lyapunov certificate ``xᵀPx <= rho`` is an ellipse centred at rest in
the (theta_a, theta_a_dot) slice. Ignoring every SOS / decrease condition, the
best such ellipse is the largest centred ellipse that contains no
non-recoverable grid cell. Its scale is fixed by its shape (the nearest
non-recoverable cell touches it), so a dense search over the two shape
parameters (axis angle, aspect ratio) estimates the largest area. The result is
the geometric ceiling of the tightness that a quadratic certificate can reach
(an estimate from a grid search, not a proof).

Run: PYTHONPATH=. python benchmarks/roa_ellipse_bound.py [--grid 161]
"""

import argparse
import math
import time

import numpy as np

from drake_lippfm.analysis.recoverable import grid_area, recoverable_grid
from drake_lippfm.model.params import load_params
from drake_lippfm.systems.controller import design_balance_controller


def largest_centred_ellipse(points: np.ndarray, angles: int = 360, aspects: int = 240):
    """(area, S) of the largest ellipse ``{y : yᵀ S y <= 1}`` with no row of
    ``points`` (n, 2) strictly inside, over an angle × aspect-ratio grid."""
    best_area, best_S = 0.0, None
    log_ratio = np.linspace(-8.0, 8.0, aspects)  # log(b²/a²) of the axis scales
    for ang in np.linspace(0.0, math.pi, angles, endpoint=False):
        c, s = math.cos(ang), math.sin(ang)
        u = points @ np.array([c, s])  # coordinate along the first axis
        v = points @ np.array([-s, c])
        # S = diag(1, r) in the rotated frame (det S = r before scaling).
        r = np.exp(log_ratio)[:, None]
        q = np.min(u[None, :] ** 2 + r * v[None, :] ** 2, axis=1)  # scale: S/q
        area = math.pi * q / np.sqrt(r[:, 0])
        k = int(np.argmax(area))
        if area[k] > best_area:
            R = np.array([[c, -s], [s, c]])
            best_area = float(area[k])
            best_S = R @ np.diag([1.0, float(r[k, 0])]) @ R.T / q[k]
    return best_area, best_S


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=161)
    args = ap.parse_args()
    params = load_params("default")
    lqr = design_balance_controller(params)
    t0 = time.perf_counter()
    ta = np.linspace(-params.fall_angle, params.fall_angle, args.grid)
    td = np.linspace(-3.0, 3.0, args.grid)
    rec = recoverable_grid(params, ta, td, lqr=lqr)
    area = grid_area(ta, td, rec)
    TA, TD = np.meshgrid(ta, td, indexing="ij")
    bad = np.c_[TA[~rec], TD[~rec]]
    best, S = largest_centred_ellipse(bad)
    E = np.linalg.inv(S)
    print(f"robot {params.name}, {args.grid}x{args.grid} grid, {time.perf_counter() - t0:.1f} s")
    print(f"simulated recoverable area (saturated loop): {area:.4f} rad²/s")
    print(f"largest centred ellipse avoiding non-recoverable cells: {best:.4f} rad²/s")
    print(f"  = {100 * best / area:.1f} % of the recoverable area (ceiling for any quadratic V)")
    ext_a, ext_d = math.sqrt(E[0, 0]), math.sqrt(E[1, 1])
    print(f"  extents: theta_a {ext_a:.3f} rad, theta_a_dot {ext_d:.3f} rad/s")


if __name__ == "__main__":
    main()
