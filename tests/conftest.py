"""Shared fixtures: the two shipped robots, and a quick saturated-loop certificate."""

import fcntl
import os
import pickle

import pytest

from drake_lippfm import load_params

SHIPPED = ("default", "point_mass_flywheel")

#: The longest tests (tens of seconds each on 2 cores), longest first. They are moved
#: to the front of the run so that ``-n 2 --dist load`` hands them out alternately to
#: the two workers while the short ones fill in behind (a stale entry only costs
#: scheduling, never a check).
LONGEST_FIRST = (
    "test_walking_lp.py::test_simulated_walker_never_exceeds_relaxed_lp_limit",
    "test_reach.py::test_tube_contains_true_trajectories",
    "test_replay_browser.py::test_replay_renders_the_robot_and_plays[biped3d-walk]",
    "test_walking_sweep.py::test_fast_path_agrees_with_the_simulator",
    "test_fuzz.py::test_robots_inside_the_ranges_get_correct_verdicts[1]",
    "test_biped3d_walking.py::test_pushes_while_walking_have_verdicts",
    "test_controller_weights.py::test_a_short_heel_needs_the_loose_hip_torque_weight",
    "test_walking_lp.py::test_passes_only_tighten_the_bound",
    "test_fuzz.py::test_robots_inside_the_ranges_get_correct_verdicts[0]",
    "test_readme.py::test_main_job_writes_every_readme_image",
    "test_walk_map_cli.py::test_walk_map_json_and_files",
    "test_replay_browser.py::test_replay_renders_the_robot_and_plays[biped3d]",
    "test_biped3d_walking.py::test_walks_ten_steps_above_0_3_m_s_from_the_cli",
    "test_robustness.py::test_same_seed_gives_bit_identical_results_any_split",
    "test_replay_browser.py::test_replay_renders_the_robot_and_plays[planar]",
)


def pytest_collection_modifyitems(config, items):
    """Run :data:`LONGEST_FIRST` first, in its order; the rest keep theirs."""
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}

    def key(item):
        name = item.nodeid.split("/")[-1]
        return rank.get(name, len(rank))

    items.sort(key=key)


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
