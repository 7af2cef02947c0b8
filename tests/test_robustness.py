"""Monte-Carlo robustness: seeded reproducibility and the model errors it applies."""

import numpy as np
import pytest
from pydrake.common import RandomGenerator

from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.robustness import (
    PERTURBED_FIELDS,
    draw_sample,
    run_robustness,
)
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import load_params
from drake_lippfm.model.scenario import (
    Imperfections,
    RobustnessOptions,
    Scenario,
)

PARAMS = load_params("default")


def test_same_seed_gives_bit_identical_results_any_split():
    """Same seed → identical samples and figures, serially and on a 2-process pool
    (the per-sample seeds do not depend on the split); another seed differs."""
    a = run_robustness(PARAMS, 6, 7, executor=SerialExecutor())
    b = run_robustness(PARAMS, 6, 7, max_workers=2)
    assert a.samples == b.samples
    assert a.summary() == b.summary()
    c = run_robustness(PARAMS, 6, 8, executor=SerialExecutor())
    assert [s.push_force for s in c.samples] != [s.push_force for s in a.samples]


def test_draw_sample_errors_within_range():
    """Every perturbed field is scaled by a factor in 1 ± parameter_error, others untouched."""
    opts = RobustnessOptions(parameter_error=0.2)
    gen = RandomGenerator(3)
    for _ in range(20):
        p, factors, force = draw_sample(PARAMS, opts, gen)
        assert set(factors) == set(PERTURBED_FIELDS)
        for k, f in factors.items():
            assert 0.8 <= f <= 1.2
            assert getattr(p, k) == pytest.approx(getattr(PARAMS, k) * f)
        assert p.foot == PARAMS.foot and p.hip == PARAMS.hip
        assert abs(force) <= opts.push_range


def test_zero_step_region_and_survival_logic():
    """Small pushes are inside the nominal 0-step region and, with no errors, noise,
    delay or torque loss, the Monte-Carlo robot is the nominal one: it survives
    exactly the pushes the nominal robot survives."""
    ideal = RobustnessOptions(
        parameter_error=0.0,
        noise_std=(0.0, 0.0, 0.0, 0.0),
        delay=0.0,
        torque_limit_scale=1.0,
        push_range=900.0,
    )
    r = run_robustness(PARAMS, 8, 2, ideal, executor=SerialExecutor())
    assert [s.survived for s in r.samples] == [s.in_nominal_zero_step for s in r.samples]
    assert 0 < r.zero_step_count < 8
    assert r.zero_step_survival == 1.0


def test_bad_options_raise():
    """Invalid settings raise ParameterError naming the field."""
    with pytest.raises(ParameterError, match="delay"):
        RobustnessOptions(delay=0.0105).validate()
    with pytest.raises(ParameterError, match="samples"):
        run_robustness(PARAMS, 0, 1)
    with pytest.raises(ParameterError, match="torque_limit_scale"):
        RobustnessOptions(torque_limit_scale=1.5).validate()
    assert np.isfinite(RobustnessOptions().validate().delay)


def test_nominal_capacity_brackets_zero_step_region():
    """The bisected capacity agrees with the per-sample nominal verdicts: pushes
    inside the capacity interval are in the 0-step region and those outside are not
    (up to the 1 N bisection tolerance)."""
    r = run_robustness(PARAMS, 6, 5, RobustnessOptions(push_range=900.0), executor=SerialExecutor())
    back, fwd = r.capacity
    assert back < 0.0 < fwd
    for s in r.samples:
        if back + 1.0 < s.push_force < fwd - 1.0:
            assert s.in_nominal_zero_step
        elif s.push_force < back - 1.0 or s.push_force > fwd + 1.0:
            assert not s.in_nominal_zero_step


def test_cli_robustness_json_reproducible(tmp_path, capsys):
    """`drake-lippfm robustness --json` prints the same summary for the same seed
    and writes its figure."""
    import json

    from drake_lippfm.cli import main

    outs = []
    for k in range(2):
        argv = ["robustness", "--samples", "3", "--seed", "4", "--workers", "1"]
        argv += ["--json", "--out", str(tmp_path / str(k))]
        assert main(argv) == 0
        outs.append(json.loads(capsys.readouterr().out))
        assert (tmp_path / str(k) / "robustness.png").is_file()
    outs[0].pop("figure")
    outs[1].pop("figure")
    assert outs[0] == outs[1] and outs[0]["samples"] == 3


STEP_OPTS = RobustnessOptions(push_range=1400.0)


def test_stepping_same_seed_bit_identical_serial_vs_pool():
    """The 1-step study (stepping diagram with all errors) is seeded: same seed →
    identical samples and summary serially and on a 2-process pool."""
    a = run_robustness(PARAMS, 3, 11, STEP_OPTS, executor=SerialExecutor(), controller="stepping")
    b = run_robustness(PARAMS, 3, 11, STEP_OPTS, max_workers=2, controller="stepping")
    assert a.samples == b.samples
    assert a.summary() == b.summary()
    assert all(s.nominal_steps is not None for s in a.samples)
    assert a.summary()["one_step_region"]["pushes_inside"] == a.one_step_count


def test_stepping_without_errors_is_the_nominal_stepping_robot():
    """With no errors, zero noise, no delay and true limits, the Monte-Carlo stepping
    diagram (RandomSimulation, insertion points wired) survives exactly the pushes
    the nominal simulate_push_recovery survives; the 1-step region excludes the
    0-step region."""
    ideal = RobustnessOptions(
        parameter_error=0.0,
        noise_std=(0.0, 0.0, 0.0, 0.0),
        delay=0.0,
        torque_limit_scale=1.0,
        push_range=1600.0,
    )
    r = run_robustness(PARAMS, 5, 0, ideal, executor=SerialExecutor(), controller="stepping")
    assert [s.survived for s in r.samples] == [s.nominal_steps >= 0 for s in r.samples]
    # seed 0 draws 0-step, 1-step and unrecoverable pushes
    assert r.zero_step_count > 0 and r.one_step_count > 0
    assert any(not s.survived for s in r.samples)
    for s in r.samples:
        assert not (s.in_nominal_one_step and s.in_nominal_zero_step)
        if s.in_nominal_one_step:
            assert s.nominal_steps == 1


def test_stepping_diagram_insertion_points():
    """MakeSteppingDiagram is unchanged by default and inserts the noise, the delay
    and the true actuator limits only when asked; bad values raise ParameterError."""
    from drake_lippfm.builders.stepping import MakeSteppingDiagram

    def names(h):
        return {s.get_name() for s in h.diagram.GetSystems()}

    plain = names(MakeSteppingDiagram(PARAMS))
    assert not {n for n in plain if "delay" in n or "noise" in n or "actuator_limits" in n}
    heavy = PARAMS.replace(m=PARAMS.m * 1.2)
    errors = Imperfections(noise_std=[0.001] * 4, actuation_delay=0.01, actuator_limit_scale=0.9)
    h = MakeSteppingDiagram(PARAMS, Scenario(imperfections=errors), plant_params=heavy)
    assert {
        "sagittal_measurement_noise",
        "sagittal_actuation_delay",
        "sagittal_actuator_limits",
    } <= names(h)
    assert h.plant_plane_params["sagittal"].m == heavy.m
    assert h.plane_params["sagittal"].m == PARAMS.m
    ctx = h.plants["sagittal"].CreateDefaultContext()
    assert h.plants["sagittal"].GetConstants(ctx).m == pytest.approx(heavy.m)
    with pytest.raises(ParameterError, match="delay"):
        MakeSteppingDiagram(PARAMS, Scenario(imperfections=Imperfections(actuation_delay=0.0105)))
    with pytest.raises(ParameterError, match="actuator_limit_scale"):
        MakeSteppingDiagram(PARAMS, Scenario(imperfections=Imperfections(actuator_limit_scale=1.5)))
    with pytest.raises(ParameterError, match="controller"):
        run_robustness(PARAMS, 1, 0, controller="walking")
