"""Hostile input everywhere: every robot-file field, every CLI flag, the public builders
and the URDF get negative, zero, NaN, infinite, huge, wrong-type and wrong-shape values,
duplicate keys and malformed files.

For each case the property is the same: either a clear error of the project's
hierarchy (:class:`DrakeLippfmError`) that names the field or flag and says what is
allowed, or a correct verdict (a value inside its range) — never another exception,
a traceback, a hang (each case runs under a time limit), a NaN or a wrong class.
Seeded; the whole file runs in well under a minute on two shared cores.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import random
import re
import signal

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.builders.balance import MakeBalanceDiagram, simulate_balance
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.cli import main
from drake_lippfm.exceptions import (
    DrakeLippfmError,
    ModelFileError,
    ParameterError,
)
from drake_lippfm.model.capture import (
    capture_omega,
    flywheel_dcm_margin_upper,
    theta_dot_from_dcm,
)
from drake_lippfm.model.params import (
    FootParams,
    HipParams,
    RobotParams,
    load_params,
)
from drake_lippfm.model.push import Push
from drake_lippfm.model.ranges import (
    FIELD_RANGES,
    MAX_STOP_FREQUENCY,
    stop_frequency,
)
from drake_lippfm.multibody.biped import AddBipedPlant, check_biped_matches
from drake_lippfm.multibody.config import BipedConfig
from drake_lippfm.systems.controller import design_balance_controller
from drake_lippfm.systems.plant import LippfmPlant

SEED = 20261216
#: Wall-time limit of one case [s] (a hang fails the case instead of the suite).
CASE_SECONDS = 20.0


class Hang(Exception):
    """A case ran past :data:`CASE_SECONDS`."""


@contextlib.contextmanager
def time_limit(seconds: float = CASE_SECONDS):
    def on_alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


# Every field on its own line, so a test can replace one value.
BASE = """\
name: fuzz
m: 20.0
h: 0.45
Ip: 5.0
M: 50.0
H: 0.95
Iw: 8.0
g: 9.81
foot:
  toe: 0.2
  heel: 0.1
  inner: 0.05
  outer: 0.08
hip:
  torque_limit: 100.0
  angle_limit: 0.5
  stop_stiffness: 20000.0
  stop_damping: 0.5
push_height: 0.95
fall_angle: 0.5
controller:
  design: four_state
  Q: [[2500.0, 0, 0, 0], [0, 100.0, 0, 0], [0, 0, 4.0, 0], [0, 0, 0, 0.04]]
  R: [[2.7777777777777778e-4, 0], [0, 4.4444444444444447e-5]]
  Q_short_side: []
stepping:
  trigger: capture
  capture_region: flywheel
  saturation_time: 0.05
  kp: 1.0
  kd: 0.0
  swing_time: 0.3
  max_step_length: 0.6
  max_step_width: 0.4
  min_step_width: 0.1
  update_period: 0.005
  max_steps: 4
  capture_horizon: 0.2
  abort_swing: true
  dcm_edge_ankle: true
"""

HOSTILE_SCALARS = [
    "-1.0",
    "0",
    "0.0",
    ".nan",
    ".inf",
    "-.inf",
    "1.0e308",
    "-1.0e308",
    "1e-320",
    "abc",
    "true",
    "[1, 2]",
    "{a: 1}",
    "null",
    "1:20",
    "yes",
    "010",
    "''",
    "99999999999999999999",
]


def with_value(key: str, value: str, text: str = BASE) -> str:
    """``text`` with the line of dotted ``key`` set to ``value``."""
    leaf = key.split(".")[-1]
    pattern = re.compile(rf"^(\s*){re.escape(leaf)}:.*$", re.M)
    assert pattern.search(text), key
    return pattern.sub(lambda m: f"{m.group(1)}{leaf}: {value}", text, count=1)


def names_one_of(msg: str, names) -> bool:
    """``msg`` (its file paths removed) contains one of ``names`` as a whole word."""
    msg = re.sub(r"/\S+", "<path>", msg)
    return any(re.search(rf"(?<![\w.-]){re.escape(n)}(?![\w-])", msg) for n in names)


def assert_clear_error(e: BaseException, names: tuple[str, ...]) -> None:
    """``e`` is the project's error, on one line of text, naming one of ``names``."""
    assert isinstance(e, DrakeLippfmError), f"{type(e).__name__}: {e}"
    msg = str(e)
    assert names_one_of(msg, names), f"{names} not in {msg!r}"
    if isinstance(e, ParameterError):
        assert "allowed" in msg and e.allowed
    assert "Traceback" not in msg


def load_text(tmp_path, text: str, name: str = "robot.yaml") -> RobotParams:
    path = tmp_path / name
    path.write_text(text)
    with time_limit(5.0):
        return load_params(path)


SCALAR_FIELDS = [f for f in FIELD_RANGES] + [
    "name",
    "stepping.max_steps",
    "stepping.abort_swing",
    "stepping.dcm_edge_ankle",
    "stepping.trigger",
    "stepping.capture_region",
    "controller.design",
]


@pytest.mark.parametrize("field", SCALAR_FIELDS)
def test_every_field_refuses_hostile_values_by_name(tmp_path, field):
    """Each robot-file field given each hostile value either loads as a robot whose
    value lies in the field's stated range, or raises the project's error naming the
    field (ParameterError with the range, ModelFileError with the file)."""
    for value in HOSTILE_SCALARS:
        text = with_value(field, value)
        try:
            p = load_text(tmp_path, text)
        except Hang:
            pytest.fail(f"{field}: {value} hangs")
        except Exception as e:  # noqa: BLE001 - the property under test
            leaf = field.split(".")[-1]
            assert_clear_error(e, (field, leaf))
            continue
        got = p
        for part in field.split("."):
            got = getattr(got, part)
        if field == "push_height" and math.isnan(got):  # documented: "at the flywheel, H"
            assert p.effective_push_height == p.H
            continue
        if field in FIELD_RANGES:
            assert FIELD_RANGES[field].contains(got), (field, value, got)
        assert not (isinstance(got, float) and math.isnan(got)), (field, value)


@pytest.mark.parametrize(
    "value",
    [
        "[[1]]",
        "[[.nan, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
        "[[1e13, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
        "[[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
        "[[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
        "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
        "[[[1]]]",
        "abc",
        "[1, 2, 3, 4]",
        "[[a, b], [c, d]]",
    ],
)
def test_weight_matrices_refuse_bad_shapes_and_entries(tmp_path, value):
    """Q and R get wrong shapes, NaN, huge, asymmetric, indefinite and non-numeric
    entries: each is an error naming controller.Q / controller.R."""
    for key in ("Q", "R"):
        with pytest.raises(DrakeLippfmError) as e:
            load_text(tmp_path, with_value(f"controller.{key}", value))
        assert_clear_error(e.value, (f"controller.{key}", f"'{key}'", key))


MALFORMED = {
    "duplicate key": BASE + "m: 30.0\n",
    "nested duplicate": BASE.replace("  toe: 0.2\n", "  toe: 0.2\n  toe: 0.3\n"),
    "tab indent": BASE.replace("  toe: 0.2", "\ttoe: 0.2"),
    "NUL byte": BASE.replace("m: 20.0", "m: 20.0\x00"),
    "python tag": BASE.replace("m: 20.0", "m: !!python/object/apply:os.getcwd []"),
    "custom tag": BASE.replace("m: 20.0", "m: !mass 20.0"),
    "sexagesimal": BASE.replace("m: 20.0", "m: 1:20"),
    "yes boolean": BASE.replace("abort_swing: true", "abort_swing: yes"),
    "octal": BASE.replace("max_steps: 4", "max_steps: 010"),
    "unclosed bracket": BASE.replace("Q_short_side: []", "Q_short_side: [[1, 2"),
    "two documents": BASE + "---\nm: 1\n",
    "a list": "- 1\n- 2\n",
    "a scalar": "hello\n",
    "empty": "",
    "unknown key": BASE + "flywheel_mass: 3\n",
    "recursive alias": BASE + "base: &b [*b]\n",
    "aliased unknown key": BASE + "base: &b {toe: 1}\n",
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_yaml_is_a_model_file_error_with_file(tmp_path, case):
    """Duplicate keys, YAML 1.1 surprises, tags, syntax errors, wrong top levels and
    unknown keys are ModelFileErrors naming the file (and the line where there is one)."""
    with pytest.raises(ModelFileError) as e:
        load_text(tmp_path, MALFORMED[case])
    assert "robot.yaml" in str(e.value)
    if case in ("duplicate key", "nested duplicate", "tab indent", "NUL byte", "sexagesimal"):
        assert e.value.line is not None and f"line {e.value.line}" in str(e.value)


def test_not_utf8_and_directories_are_model_file_errors(tmp_path):
    """Binary bytes and a folder given as a robot file are ModelFileErrors."""
    (tmp_path / "bin.yaml").write_bytes(b"m: \xff\xfe\n")
    with pytest.raises(ModelFileError, match="UTF-8"):
        load_params(tmp_path / "bin.yaml")
    with pytest.raises(ModelFileError):
        load_params(tmp_path)


# ----- robots inside the ranges give correct verdicts -----


def random_robot(rng: random.Random) -> RobotParams:
    """A robot drawn inside every range (log-uniform), repaired to meet the joint
    bounds; bizarre on purpose (from 0.1 kg to a tonne, feet up to 1 m)."""

    def logu(lo, hi):
        return math.exp(rng.uniform(math.log(lo), math.log(hi)))

    while True:
        m, big_m = logu(0.05, 500.0), logu(0.05, 500.0)
        H = logu(0.05, 4.0)
        h = H * rng.uniform(0.0, 1.0)
        Ip = m * h**2 * rng.uniform(1.0, 3.0)
        tau = logu(0.1, 5000.0)
        lim = rng.uniform(0.05, 1.5)
        gamma = big_m * H**2 + Ip
        Iw = logu(1e-3, 300.0)
        k_hi = MAX_STOP_FREQUENCY**2 * gamma * Iw / (gamma + Iw)
        k_lo = tau / lim
        if k_lo >= k_hi:
            continue
        k = logu(k_lo, k_hi)
        assert stop_frequency(gamma, Iw, k) <= MAX_STOP_FREQUENCY * (1 + 1e-9)
        try:
            return RobotParams(
                name="random",
                m=m,
                h=h,
                Ip=Ip,
                M=big_m,
                H=H,
                Iw=Iw,
                g=rng.choice([1.62, 3.71, 9.81, 24.8]),
                foot=FootParams(*(logu(0.01, 0.5) for _ in range(4))),
                hip=HipParams(tau, lim, k, rng.uniform(0.0, 2.0)),
                fall_angle=rng.uniform(0.2, 1.2),
            ).validate()
        except ParameterError:
            continue


def _fuzz_robots(count: int = 6) -> list[RobotParams]:
    """The seeded random robots of the verdict test, in their draw order."""
    rng = random.Random(SEED)
    return [random_robot(rng) for _ in range(count)]


@pytest.mark.parametrize("half", [0, 1])
def test_robots_inside_the_ranges_get_correct_verdicts(half):
    """Seeded random robots anywhere inside the ranges, in Drake's Simulator: upright at
    rest is an equilibrium (verdict "recovered", final state exactly zero), and a start
    whose capture DCM is twice past the foot plus the largest hip margin any hip torque
    could give (Pratt's bound with unlimited torque) falls — each under the time limit
    (the calibration of the derived weights under six times that: ~6 s of CPU quiet,
    49 s seen at a load of 15 on 2 cores), no NaN. A robot whose LQR weights cannot be
    designed must say so with the project's error; at
    least two of each half's three robots (four of the six) get verdicts. (Two halves
    so that the two test workers share the calibrations.)"""
    verdicts = []
    for p in _fuzz_robots()[3 * half : 3 * half + 3]:
        omega = capture_omega(p)
        try:
            # the weights derived from the robot: a bounded calibration (a fixed grid of
            # candidates, at most max_steps RK4 steps each), given a longer limit
            with time_limit(6.0 * CASE_SECONDS):
                design_balance_controller(p)
            with time_limit():
                rest = simulate_balance(p, [0.0, 0.0], 0.5)
                beyond = 2.0 * (p.foot.toe + flywheel_dcm_margin_upper(p))
                rate = float(theta_dot_from_dcm(p, beyond))
                fall = simulate_balance(p, [0.0, rate], min(30.0, 12.0 / omega))
        except Hang:
            pytest.fail(f"hang for {p}")
        except DrakeLippfmError as e:
            assert_clear_error(e, ("controller", "Q", "R", "LQR"))
            continue
        assert rest.verdict == "recovered" and np.all(rest.final_state == 0.0), p
        assert fall.verdict == "fell", (p, fall.final_state)
        for r in (rest, fall):
            assert np.all(np.isfinite(r.logs["state"])), p
        verdicts.append(fall.verdict)
    assert len(verdicts) >= 2


# ----- the public builders -----


@pytest.mark.parametrize(
    "kwargs,names",
    [
        (dict(initial_state=[[0.1, 0.0], [0.0, 0.0]]), ("initial_state",)),
        (dict(initial_state="0.1,0"), ("initial_state",)),
        (dict(initial_state=[0.1, math.nan]), ("initial_state",)),
        (dict(initial_state=[0.1, 0.0, 0.0]), ("initial_state",)),
        (dict(initial_state=[1.0, 0.0]), ("initial_state", "fall_angle")),
        (dict(duration="3"), ("duration",)),
        (dict(duration=math.nan), ("duration",)),
        (dict(duration=-1.0), ("duration",)),
        (dict(duration=True), ("duration",)),
        (dict(push=(100.0, 0.1)), ("push",)),
        (dict(push="100,0.1"), ("push",)),
        (dict(push_args=(True, 0.1)), ("push.force",)),
        (dict(push_args=(100.0, "0.1")), ("push.duration",)),
        (dict(push_args=(1e308, 0.1)), ("push.force",)),
        (dict(push_args=(100.0, 0.1, 5.0)), ("push.start",)),  # after the end
        (dict(push_args=(math.inf, 0.1)), ("push.force",)),
        (dict(design="optimal"), ("design",)),
    ],
)
def test_builders_refuse_bad_arguments_by_name(default_params, kwargs, names):
    """simulate_balance and simulate_push_recovery refuse nested, textual, NaN and
    wrong-length states, non-numeric and unbounded durations, tuple pushes, boolean
    forces and pushes after the end — each with a ParameterError naming the argument."""
    args = dict(initial_state=[0.05, 0.0], duration=1.0)
    args.update(kwargs)
    with pytest.raises(DrakeLippfmError) as e, time_limit():
        if "push_args" in args:
            args["push"] = Push(*args.pop("push_args"))
        x0 = args.pop("initial_state")
        simulate_balance(default_params, x0, args.pop("duration"), **args)
    assert_clear_error(e.value, names)
    if "design" in kwargs or "initial_state" in kwargs:
        return
    with pytest.raises(DrakeLippfmError) as e, time_limit():
        args = dict(duration=1.0, push=None)
        args.update({k: v for k, v in kwargs.items() if k != "push_args"})
        if "push_args" in kwargs:
            args["push"] = Push(*kwargs["push_args"])
        simulate_push_recovery(default_params, **args)
    assert_clear_error(e.value, names)


def test_systems_refuse_what_is_not_a_robot(default_params):
    """The plant and the balance diagram take a RobotParams (not a dict or a path) and a
    known design: the project's errors, not TypeError/AttributeError."""
    for bad in ({"m": 1.0}, "default", None):
        with pytest.raises(DrakeLippfmError):
            LippfmPlant(bad)
    with pytest.raises(DrakeLippfmError, match="design"):
        MakeBalanceDiagram(default_params, design="nope")
    with pytest.raises(DrakeLippfmError, match="foot"):
        RobotParams(m=1.0, h=0.1, Ip=1.0, M=1.0, H=1.0, Iw=1.0, foot={"toe": 1}).validate()


# ----- URDF -----

URDF_BAD = {
    "negative torso mass": ('<mass value="50.0"/>', '<mass value="-50.0"/>'),
    "zero torso mass": ('<mass value="50.0"/>', '<mass value="0"/>'),
    "NaN torso mass": ('<mass value="50.0"/>', '<mass value="nan"/>'),
    "triangle inequality": (
        '<inertia ixx="8.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="8.0"/>',
        '<inertia ixx="1.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="1.0"/>',
    ),
    "negative moment": (
        '<inertia ixx="8.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="8.0"/>',
        '<inertia ixx="-8.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="8.0"/>',
    ),
    "not XML": ("<robot", "robot<<"),
    "no torso": ('<link name="torso">', '<link name="chest">'),
}


@pytest.fixture(scope="module")
def urdf_text():
    from drake_lippfm.model.params import models_dir

    return (models_dir() / "biped.urdf").read_text()


@pytest.mark.parametrize("case", sorted(URDF_BAD))
def test_malformed_urdf_is_a_model_file_error(tmp_path, urdf_text, case):
    """A URDF with a negative, zero or NaN mass, inertias that violate the triangle
    inequality or are negative, broken XML, or a missing link is a ModelFileError
    naming the file (Drake's warnings are errors: it would substitute placeholders)."""
    old, new = URDF_BAD[case]
    assert old in urdf_text
    path = tmp_path / "bad.urdf"
    path.write_text(urdf_text.replace(old, new, 1))
    with pytest.raises(ModelFileError) as e, time_limit():
        AddBipedPlant(DiagramBuilder(), BipedConfig(model_url=str(path)))
    assert "bad.urdf" in str(e.value)


def test_urdf_that_is_another_robot_is_refused_naming_both_values(
    tmp_path, urdf_text, default_params
):
    """A 500 kg torso in the URDF where the YAML says 50 kg is a ParameterError naming
    M and both values; the explicit override (model_match_tolerance: inf) lets it run."""
    path = tmp_path / "heavy.urdf"
    path.write_text(urdf_text.replace('<mass value="50.0"/>', '<mass value="500.0"/>', 1))
    biped = AddBipedPlant(DiagramBuilder(), BipedConfig(model_url=str(path)))
    with pytest.raises(ParameterError) as e:
        check_biped_matches(biped, default_params)
    assert e.value.field == "M" and "500" in str(e.value) and "50.0" in str(e.value)
    check_biped_matches(biped, default_params, math.inf)
    # The shipped URDF is the shipped robot; the point-mass robot is not it.
    shipped = AddBipedPlant(DiagramBuilder())
    check_biped_matches(shipped, default_params)
    with pytest.raises(ParameterError, match="URDF"):
        check_biped_matches(shipped, load_params("point_mass_flywheel"))


# ----- the command line -----


def run_cli(argv: list[str], seconds: float = CASE_SECONDS) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), time_limit(seconds):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse: usage errors
            code = e.code
    return code, out.getvalue(), err.getvalue()


def _no_nan(text: str):
    def refuse(c):
        raise AssertionError(f"{c} in the JSON output")

    return json.loads(text, parse_constant=refuse)


INT = ["-1", "0", "nan", "1e308", "abc", "", "99999999999999999999", "2.5"]
FLOAT = ["-1", "0", "nan", "inf", "-inf", "1e308", "abc", ""]
PAIR = ["1", "1,2,3", "2,1", "nan,1", "a,b", "1,inf"]
PUSH = ["100", "100,0", "100,-1", "nan,0.1", "100,0.1,-1", "100,0.1,1e9", "1e308,0.1", "a,b"]

# (command, base flags that keep a successful run tiny, {flag: hostile values}).
CLI_CASES = [
    (
        "simulate",
        ["--duration", "0.2"],
        {
            "--duration": FLOAT + ["1e9"],
            "--initial-state": ["", "a,b", "1,2,3", "nan,0", "0.9,0", "1e308,0"],
            "--push": PUSH,
            "--design": ["optimal", ""],
        },
    ),
    (
        "push-map",
        ["--grid", "3", "--duration", "0.2", "--workers", "1"],
        {
            "--grid": INT + ["100000"],
            "--duration": FLOAT + ["1e9"],
            "--workers": INT + ["1000"],
            "--x-range": PAIR,
            "--y-range": PAIR,
            "--push-height": FLOAT,
            "--kind": ["nope"],
        },
    ),
    (
        "roa",
        ["--iterations", "0", "--samples", "1", "--grid", "3", "--no-drake-roa"],
        {
            "--taylor-order": ["-1", "0", "4", "7", "99", "nan", "abc"],
            "--iterations": ["-1", "1000", "abc"],
            "--multiplier-degree": ["-2", "3", "6"],
            "--samples": ["-1", "0", "1e308", "99999999"],
            "--grid": ["-1", "0", "2", "100000"],
            "--workers": ["-1", "0", "1000"],
            "--reach-depth": ["-2", "11", "abc"],
            "--reach-time-step": ["-1", "0", "nan", "inf", "1"],
        },
    ),
    (
        "robustness",
        ["--samples", "1", "--workers", "1"],
        {
            "--samples": ["-1", "0", "abc", "99999999"],
            "--seed": ["-1", "abc"],
            "--push-range": ["-1", "0", "nan", "inf", "1e308"],
            "--workers": ["-1", "0", "1000"],
            "--controller": ["nope"],
        },
    ),
    (
        "animate",
        ["--duration", "0.3", "--push", "100,0.05,0.1"],
        {
            "--duration": ["-1", "0", "nan", "inf", "1e9", "abc"],
            "--push": PUSH,
            "--fps": ["-1", "0", "nan", "inf", "1e9"],
            "--config": ["/nonexistent.yaml"],
        },
    ),
]

# Values that are valid (the run must succeed and write its outputs).
VALID = {
    ("simulate", "--push"): ["-200,0.1", "-200,0.1,0.05"],
    ("simulate", "--initial-state"): ["-0.1,0", "0.05,-0.2,0.01,0"],
    ("simulate", "--duration"): ["1e-9"],
    ("push-map", "--x-range"): ["-0.1,0.1"],
}


def _check_failure(code, err, flag, value=""):
    assert code == 2, (code, err)
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and "Traceback" not in err, err
    # argparse prints usage + error; the commands print exactly one line.
    assert lines[-1].startswith("drake-lippfm"), err
    leaf = flag.lstrip("-")
    names = (flag, leaf, leaf.replace("-", "_"), "push.", "fall_angle", "initial_state")
    if value.startswith("/"):  # a file named by its path
        names = (*names, value)
    assert any(n in lines[-1] for n in names), (flag, lines[-1])


@pytest.mark.parametrize("command,base,flags", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_every_flag_fails_fast_by_name_or_runs(tmp_path, command, base, flags):
    """Each flag of each subcommand with each hostile value exits 2 with one line
    naming the flag before any heavy work (under the time limit) and writes nothing,
    or — for values inside the flag's range (``--push-height 0``, the VALID ones) —
    exits 0, writes its outputs and prints JSON without NaN."""
    for flag, values in flags.items():
        for i, value in enumerate(values):
            out = tmp_path / f"{flag.strip('-')}{i}"
            argv = [command, *base, flag, value, "--out", str(out), "--json"]
            try:
                code, stdout, err = run_cli(argv)
            except Hang:
                pytest.fail(f"{argv} hangs")
            if code == 0:  # a value inside the flag's range: a complete, NaN-free result
                assert _no_nan(stdout) and any(out.iterdir()), argv
                assert not any(p.name.startswith(".partial") for p in out.iterdir())
                continue
            _check_failure(code, err, flag, value)
            assert not out.exists() or not any(out.iterdir()), argv
        for value in VALID.get((command, flag), []):
            out = tmp_path / "valid"
            code, stdout, err = run_cli([command, *base, flag, value, "--out", str(out), "--json"])
            assert code == 0, (flag, value, err)
            summary = _no_nan(stdout)
            assert summary and any(out.iterdir())
            assert not any(p.name.startswith(".partial") for p in out.iterdir())


def _subcommands() -> dict[str, set[str]]:
    """Every registered subcommand and its option strings (read from the parser)."""
    from drake_lippfm.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return {name: set(p._option_string_actions) for name, p in sub.choices.items()}


SUBCOMMANDS = _subcommands()


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_every_subcommand_refuses_unknown_flags_and_bad_paths(tmp_path, command):
    """Every subcommand (read from the parser, so new ones are covered): an unknown
    flag is a usage error (exit 2); where it has --out, --params or --dir, a path it
    cannot use is refused at once with exit 2 and one line naming the path."""
    code, _, err = run_cli([command, "--no-such-flag"], seconds=10.0)
    assert code == 2 and "no-such-flag" in err and "Traceback" not in err
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    options = SUBCOMMANDS[command]
    cases = []
    if "--out" in options:
        cases += [("--out", str(afile / "sub")), ("--out", "/proc/drake-lippfm-out")]
    if "--params" in options:
        cases += [("--params", str(tmp_path / "nope.yaml"))]
    if "--dir" in options:
        cases += [("--dir", str(tmp_path / "nope")), ("--dir", str(afile))]
    for flag, value in cases:
        argv = [command, flag, value]
        if flag != "--out" and "--out" in options:
            argv += ["--out", str(tmp_path / "o")]
        code, _, err = run_cli(argv, seconds=15.0)
        assert code == 2, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert value in err or flag in err or "nope" in err, (argv, err)


@pytest.mark.parametrize("command", ["simulate", "push-map", "roa", "robustness", "animate"])
def test_unusable_params_and_out_fail_before_work(tmp_path, command):
    """A missing, empty, malformed or duplicate-key robot file, and an --out that is an
    existing file, lies under a file or in /proc, exit 2 at once naming the path."""
    dup = tmp_path / "dup.yaml"
    dup.write_text(BASE + "m: 30.0\n")
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    for flag, value in (
        ("--params", str(dup)),
        ("--params", str(empty)),
        ("--params", str(tmp_path / "nope.yaml")),
        ("--params", str(tmp_path)),
        ("--out", str(afile)),
        ("--out", str(afile / "sub")),
        ("--out", "/proc/drake-lippfm-out"),
    ):
        argv = [command, flag, value]
        if flag == "--params":
            argv += ["--out", str(tmp_path / "o")]
        code, _, err = run_cli(argv, seconds=10.0)
        assert code == 2, (argv, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert value in err or flag in err, (argv, err)


def test_robot_name_cannot_escape_the_output_folder(tmp_path):
    """A robot name with '/' (it becomes part of output file names) is refused."""
    bad = tmp_path / "slash.yaml"
    bad.write_text(with_value("name", "../../escape"))
    code, _, err = run_cli(["push-map", "--params", str(bad), "--out", str(tmp_path / "o")])
    assert code == 2 and "name" in err and not (tmp_path.parent / "escape").exists()


def test_nan_is_never_a_class(tmp_path):
    """A robot whose pushes would overflow (push height 1e308) is refused, and every
    cell of a tiny valid push map is one of the map's classes, never from a NaN state."""
    path = tmp_path / "ph.yaml"
    path.write_text(with_value("push_height", "1.0e308"))
    code, _, err = run_cli(["push-map", "--kind", "push", "--params", str(path)])
    assert code == 2 and "push_height" in err
    out = tmp_path / "pm"
    code, stdout, err = run_cli(
        ["push-map", "--kind", "push", "--grid", "3", "--duration", "0.5", "--workers", "1",
         "--out", str(out), "--json"]
    )
    assert code == 0, err
    summary = _no_nan(stdout)
    assert sum(summary["counts"].values()) == 9
    data = _no_nan((out / "push_map_default_push.json").read_text())
    assert data


@pytest.mark.parametrize(
    "text,fragment",
    [
        ("robot: default\nrobot: point_mass_flywheel\n", "duplicate key 'robot'"),
        ("duration: 1:20\n", "base-60"),
        ("initial_state: [0.1, abc]\n", "initial_state"),
        ("pushes: [{force: 100, duration: 0.1}, 3]\n", "pushes"),
        ("push_map: {grid: 2.5}\n", "push_map.grid"),
    ],
)
def test_scenario_files_are_read_strictly(tmp_path, text, fragment):
    """A scenario file (--scenario) is read like a robot file: duplicate keys, YAML 1.1
    surprises and values of the wrong kind exit 2 with one line naming the key."""
    path = tmp_path / "s.yaml"
    path.write_text(text)
    code, _, err = run_cli(["simulate", "--scenario", str(path), "--out", str(tmp_path / "o")])
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err
