"""Shared fixtures: the two shipped robots, and a quick saturated-loop certificate."""

import fcntl
import os
import pickle

import pytest

from drake_lippfm import load_params

SHIPPED = ("default", "point_mass_flywheel")

#: The heaviest test files and their CPU time on a 2-core machine [s] (the CPU of each
#: test process and its waited-for children around each test, summed per file; one
#: whole run at a load of 7, so only their ratios mean anything; the browser file
#: at its wall time, which its Chromium run's waiting makes longer than its CPU).
#: Only the order of the run depends on these numbers, never a check: a stale entry
#: costs balance, nothing else. test_walking.py and test_readme.py sit near the end of
#: the usual order, where their 3-6 s walks and 12 s main job would end the run.
HEAVY_FILES = {
    "test_walking_lp.py": 31.0,
    "test_fuzz.py": 28.5,
    "test_robustness.py": 17.5,
    "test_controller_weights.py": 16.5,
    "test_walking_contact_bb.py": 17.0,
    "test_walking_sweep.py": 16.5,
    "test_push_map.py": 16.0,
    "test_biped3d_walking.py": 14.0,
    "test_readme.py": 12.5,
    "test_replay_browser.py": 12.0,
    "test_multibody_walking.py": 11.5,
    "test_walking.py": 9.0,
    "test_walking_stop.py": 14.0,
}
#: Fixtures computed once per run (:func:`computed_once_per_run`) and the CPU time of
#: the fixture and the files whose tests use it [s]: those files run in one process,
#: which computes it while the other works on something else.
SHARED_FIXTURES = {"saturated_certificate": 29.0}


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """Tell the test processes how pytest-xdist hands out the tests."""
    node.workerinput["drake_lippfm_dist"] = node.config.getoption("dist")


@pytest.hookimpl(trylast=True)  # after deselection
def pytest_collection_modifyitems(config, items):
    """Under ``--dist worksteal`` with N processes, process k starts on the k-th of N
    contiguous shares of the collection and an idle process steals from the end of the
    longest queue. So the files of :data:`HEAVY_FILES`, and those sharing a fixture of
    :data:`SHARED_FIXTURES` as one block, go to the heads of the shares (heaviest
    first, each to the share with the least heavy work so far) and every
    other test follows in its usual order: the long tests start at once and the end of
    the run, where the processes even out, holds only short ones."""
    worker = getattr(config, "workerinput", {})
    shares = int(worker.get("workercount", 1))
    if worker.get("drake_lippfm_dist") != "worksteal" or shares < 2:
        return
    groups = {}
    for fixture, seconds in SHARED_FIXTURES.items():
        users = {it.path.name for it in items if fixture in it.fixturenames}
        if users:
            groups[tuple(sorted(users))] = seconds
    grouped = {name for group in groups for name in group}
    groups.update({(name,): s for name, s in HEAVY_FILES.items() if name not in grouped})
    group_of = {name: group for group in groups for name in group}
    heads: list[list] = [[] for _ in range(shares)]
    load = [0.0] * shares
    for group in sorted(groups, key=groups.get, reverse=True):
        tests = [it for it in items if group_of.get(it.path.name) == group]
        if tests:
            k = load.index(min(load))
            heads[k] += tests
            load[k] += groups[group]
    rest = [it for it in items if it.path.name not in group_of]
    # pytest-xdist's first hand-out: share k gets (what is left) // (shares left).
    order, left = [], len(items)
    for k in range(shares):
        size = left // (shares - k)
        left -= size
        fill = size - len(heads[k])
        if fill < 0:  # a heavy share longer than its hand-out: keep the usual order
            return
        order += heads[k] + rest[:fill]
        rest = rest[fill:]
    items[:] = order


@pytest.fixture(scope="session")
def default_params():
    return load_params("default")


@pytest.fixture(scope="session", params=SHIPPED)
def shipped_params(request):
    return load_params(request.param)


def _run_folder(tmp_path_factory):
    """The base temporary folder of this run: a pytest-xdist worker works in a
    ``popen-gwN`` folder inside it, a single process in the folder itself (whose
    parent holds the folders of earlier runs)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session", autouse=True)
def weights_cache_of_this_run(tmp_path_factory):
    """The calibrated-weights disk cache in a folder of this test run, shared by its
    test processes (and the CLI subprocesses they start), so that no result comes
    from an earlier run or from the user's own cache: every calibration the suite
    needs is computed at least once in every run."""
    root = _run_folder(tmp_path_factory) / "weights_cache"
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
    root = _run_folder(tmp_path_factory)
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
    # A refused level probe stops at 30 Clarabel iterations instead of 20-190 (a
    # certified one takes 12-15 here): the same certificate, P, level and history
    # bit for bit, in ~2/3 of the CPU.
    opts = RoaOptions(iterations=3, bisection_steps=6, probe_iterations=30)
    return certify_saturated_loop(params, lqr, opts)


@pytest.fixture(scope="session")
def once_per_run(tmp_path_factory):
    """:func:`computed_once_per_run` bound to this run: ``once_per_run(name, compute)``."""
    return lambda name, compute: computed_once_per_run(tmp_path_factory, name, compute)


def worker_index() -> int:
    """This pytest-xdist worker's number (0 without xdist)."""
    return int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)


@pytest.fixture(scope="session")
def saturated_certificate(tmp_path_factory):
    """The saturation-aware SOS certificate of the default robot's plain LQR loop,
    with few alternation steps (shared by the ROA and reach tests: ~20 s CPU, once
    per run however many test processes ask for it)."""
    return computed_once_per_run(tmp_path_factory, "saturated_certificate", _saturated_certificate)
