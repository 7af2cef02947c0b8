"""Shared fixtures: the two shipped robots, and a quick saturated-loop certificate."""

import fcntl
import os
import pickle

import pytest

from drake_lippfm import load_params

SHIPPED = ("default", "point_mass_flywheel")


@pytest.fixture(scope="session")
def default_params():
    return load_params("default")


@pytest.fixture(scope="session", params=SHIPPED)
def shipped_params(request):
    return load_params(request.param)


@pytest.fixture(scope="session", autouse=True)
def weights_cache_of_this_run(tmp_path_factory):
    """The calibrated-weights disk cache in a folder of this test run, shared by its
    test processes (and the CLI subprocesses they start), so that no result comes
    from an earlier run or from the user's own cache: every calibration the suite
    needs is computed at least once in every run."""
    root = tmp_path_factory.getbasetemp().parent / "weights_cache"
    old = os.environ.get("DRAKE_LIPPFM_CACHE_DIR")
    os.environ["DRAKE_LIPPFM_CACHE_DIR"] = str(root)
    yield root
    if old is None:
        os.environ.pop("DRAKE_LIPPFM_CACHE_DIR", None)
    else:
        os.environ["DRAKE_LIPPFM_CACHE_DIR"] = old


def computed_once_per_run(tmp_path_factory, name: str, compute):
    """``compute()``'s result, computed by the first test process that asks and
    read from a pickle by the others (pytest-xdist's workers share the base
    temporary folder of one run; a file lock orders them). A fresh run computes
    it again."""
    root = tmp_path_factory.getbasetemp().parent
    path = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.is_file():
            return pickle.loads(path.read_bytes())
        value = compute()
        path.write_bytes(pickle.dumps(value))
        return value


def _saturated_certificate():
    from drake_lippfm.analysis.roa_types import RoaOptions
    from drake_lippfm.analysis.sos import certify_saturated_loop
    from drake_lippfm.systems.controller import design_balance_controller

    params = load_params("default")
    lqr = design_balance_controller(params).without_short_side()
    return certify_saturated_loop(params, lqr, RoaOptions(iterations=3, bisection_steps=6))


@pytest.fixture(scope="session")
def saturated_certificate(tmp_path_factory):
    """The saturation-aware SOS certificate of the default robot's plain LQR loop,
    with few alternation steps (shared by the ROA and reach tests: ~20 s CPU, once
    per run however many test processes ask for it)."""
    return computed_once_per_run(tmp_path_factory, "saturated_certificate", _saturated_certificate)
