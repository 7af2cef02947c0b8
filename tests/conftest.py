"""Shared fixtures: the two shipped robots, and a quick saturated-loop certificate."""

import pytest

from drake_lippfm import load_params

SHIPPED = ("default", "point_mass_flywheel")


@pytest.fixture(scope="session")
def default_params():
    return load_params("default")


@pytest.fixture(scope="session", params=SHIPPED)
def shipped_params(request):
    return load_params(request.param)


@pytest.fixture(scope="session")
def saturated_certificate():
    """The saturation-aware SOS certificate of the default robot's plain LQR loop,
    with few alternation steps (shared by the ROA and reach tests: ~10 s)."""
    from drake_lippfm.analysis.roa_types import RoaOptions
    from drake_lippfm.analysis.sos import certify_saturated_loop
    from drake_lippfm.systems.controller import design_balance_controller

    params = load_params("default")
    lqr = design_balance_controller(params).without_short_side()
    return certify_saturated_loop(params, lqr, RoaOptions(iterations=3, bisection_steps=6))
