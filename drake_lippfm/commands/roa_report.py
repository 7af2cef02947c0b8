"""The `roa` command's report: certificates, their checks and figures."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from drake_lippfm.analysis.certificate_check import check_certificate
from drake_lippfm.analysis.reach import ReachOptions
from drake_lippfm.analysis.recoverable import grid_area, recoverable_grid
from drake_lippfm.analysis.roa import compute_regions_of_attraction
from drake_lippfm.analysis.roa_types import RoaOptions
from drake_lippfm.model.params import RobotParams
from drake_lippfm.plotting.roa import plot_certificates, plot_certificates_on_push_map
from drake_lippfm.systems.controller import design_balance_controller

__all__ = [
    "roa_report",
]


def roa_report(
    params: RobotParams,
    options: RoaOptions | None = None,
    *,
    samples: int = 1000,
    seed: int = 0,
    grid: int = 161,
    drake: bool = True,
    reach: ReachOptions | None = None,
    figure_path=None,
    push_map_figure_path=None,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    reach_progress: Callable[[int], None] | None = None,
) -> dict:
    """Certificates, their Simulator checks (``samples`` each) and tightness
    against a ``grid``×``grid`` simulated map; a JSON-ready dict (and a figure).

    Saturated certificates are checked on the real saturated loop over the
    plane |theta_a| <= fall_angle, |theta_a_dot| <= 3 rad/s; the surrogate ones
    on the unsaturated loop with true sin over |theta_a| <= pi/2, |theta_a_dot| <= 8.
    ``push_map_figure_path`` also draws the saturated certificates over the
    stepping controller's initial-state push-recovery map. ``reach`` (None:
    skipped) adds the reach certificate (:func:`certify_reach`), checked like
    the others (its samples all lie in the plane). ``progress`` counts the
    alternation steps, the reach certificate's first-level boxes (unless
    ``reach_progress`` is given) and the checked samples (see
    :func:`compute_regions_of_attraction`). The ``grid`` map also chooses the
    reach boxes to split when it is the reach's prune grid (the defaults).
    """
    lqr = design_balance_controller(params, design="four_state").without_short_side()
    ta = np.linspace(-params.fall_angle, params.fall_angle, grid)
    td = np.linspace(-3.0, 3.0, grid)
    rec = recoverable_grid(params, ta, td, lqr=lqr)
    # The same map chooses the reach certificate's boxes to split when its grids
    # are the reach's prune grids (the defaults: 161 points over the same plane).
    shared = None
    if reach is not None and reach.theta_range is None and reach.prune_grid == grid:
        if tuple(reach.rate_range) == (-3.0, 3.0):
            shared = (ta, td, rec)
    result = compute_regions_of_attraction(
        params,
        options,
        lqr=lqr,
        drake=drake,
        reach=reach,
        executor=executor,
        max_workers=max_workers,
        progress=progress,
        reach_progress=reach_progress,
        recovery_map=shared,
    )
    areas = {True: grid_area(ta, td, rec)}
    if drake:
        ta_u = np.linspace(-math.pi / 2, math.pi / 2, grid)
        td_u = np.linspace(-8.0, 8.0, grid)
        areas[False] = grid_area(
            ta_u, td_u, recoverable_grid(params, ta_u, td_u, lqr=lqr, saturated=False)
        )
    checks = {}
    for name, cert in result.certificates.items():
        checks[name] = check_certificate(
            cert,
            params,
            lqr,
            samples=samples,
            seed=seed,
            recoverable_area=areas[cert.saturated],
            executor=executor,
            max_workers=max_workers,
            progress=progress,
        )
    sat = [c for c in result.certificates.values() if c.saturated]
    if figure_path is not None:
        plot_certificates(
            sat, ta, td, rec, figure_path, title=f"{params.name}: saturated-loop certificates"
        )
    if push_map_figure_path is not None:
        from drake_lippfm.analysis.push_map import initial_state_map

        pm = initial_state_map(
            params,
            grid,
            theta_range=(-params.fall_angle, params.fall_angle),
            rate_range=(-3.0, 3.0),
            executor=executor,
            max_workers=max_workers,
        )
        plot_certificates_on_push_map(
            sat[::-1],
            pm,
            push_map_figure_path,
            title=f"{params.name}: saturated-loop certificates over the push-recovery map",
        )
    out = {
        "robot": params.name,
        "taylor_order": result.options.taylor_order,
        "samples_per_certificate": samples,
        "seed": seed,
        "certificates": {
            k: {**result.certificates[k].summary(), **checks[k].summary()} for k in checks
        },
        "recoverable_area": {"saturated": areas[True], "unsaturated": areas.get(False)},
        "saturation_gain": result.saturation_gain,
    }
    if "reach" in result.certificates:
        out["reach_gain"] = result.reach_gain
    if drake:
        out["candidate_gain"] = result.candidate_gain
    return out
