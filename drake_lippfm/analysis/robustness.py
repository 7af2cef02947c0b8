"""Monte-Carlo robustness of the balance controller to a real robot's errors.

Each sample is one Drake ``RandomSimulation``: the controller is designed on
the nominal robot; ``make_simulator(generator)`` draws, from Drake's
``RandomGenerator``,

* the plant's masses (m, M), inertias (Ip, Iw) and heights (h, H), each scaled
  by an independent factor uniform in ``1 ± parameter_error``;
* a push: a rectangular horizontal force of ``push_duration`` at the flywheel,
  magnitude uniform in ``[-push_range, push_range]`` [N];

and builds ::

    nominal BalanceController ─ DiscreteTimeDelay ─ actuator Saturation ─ perturbed LippfmPlant
        ▲ state + RandomSource(Gaussian)·noise_std ─────────────────────────────┘ (state)

The measurement noise is Drake's ``RandomSource`` (Gaussian, held for
``noise_period``; seeded by the Simulator's context randomisation), the
actuation delay a ``DiscreteTimeDelay`` of ``delay / delay_step`` steps (a pure
transport delay, sampled at ``delay_step``), and the actuators clip at
``torque_limit_scale`` × the limits the controller believes. The output is 1
if the ``FallDetector`` never fires within ``duration``.

Whether a push lies in the **nominal 0-step region** is decided by simulating
the nominal robot (no errors, noise or delay) with the same push and the
same controller (:func:`drake_lippfm.builders.balance.simulate_balance`): the
push is in the region if the nominal robot does not fall without stepping.

With ``controller="stepping"`` each sample is instead the stepping diagram
(:func:`drake_lippfm.builders.stepping.MakeSteppingDiagram`: BalanceController,
DcmEstimator and SwingFootAdjuster on the nominal robot, the plant drawn as
above, the same noise, delay and weaker actuators through its insertion
points). A push is in the **nominal 1-step region** when the nominal robot with
the stepping controller and no errors survives it with at most one step
(:func:`drake_lippfm.builders.stepping.simulate_push_recovery`) but not without a
step (``simulate_balance`` falls).

Sample ``i`` uses ``RandomGenerator(seed_i)`` with ``seed_i`` from numpy's
``SeedSequence(seed).spawn`` — so results are bit-identical for a seed, and do
not depend on how samples are split over workers. Drake's
``MonteCarloSimulation`` runs Python systems serially and has no parallelism
argument in Python; the samples are instead spread with
:func:`drake_lippfm.analysis.executors.map_chunks` (a process pool by default,
or a Dask cluster).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pickle
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import RandomSimulation, Simulator

from drake_lippfm.analysis.executors import map_chunks
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.builders.balance import MakeBalanceDiagram, simulate_balance
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import (
    Imperfections,
    RobustnessOptions,
    Scenario,
)
from drake_lippfm.systems.controller import design_balance_controller

__all__ = [
    "CONTROLLERS",
    "PERTURBED_FIELDS",
    "RobustnessResult",
    "RobustnessSample",
    "draw_sample",
    "nominal_push_capacity",
    "run_robustness",
]

#: Robot fields scaled by the parameter errors (masses, inertias, heights).
PERTURBED_FIELDS = ("m", "M", "Ip", "Iw", "h", "H")


#: Controllers of :func:`run_robustness`.
CONTROLLERS = ("balance", "stepping")


@dataclass(frozen=True)
class RobustnessSample:
    """One drawn sample: the plant's scale factors and the push.

    ``nominal_steps`` is the number of steps the nominal stepping robot takes
    for this push (-1 if it falls; None unless ``controller="stepping"``).
    """

    seed: int
    factors: dict
    push_force: float
    in_nominal_zero_step: bool = False
    survived: bool = False
    nominal_steps: int | None = None

    @property
    def in_nominal_one_step(self) -> bool:
        """In the nominal 1-step region: recovered with at most one step, not without."""
        return (
            not self.in_nominal_zero_step
            and self.nominal_steps is not None
            and 0 <= self.nominal_steps <= 1
        )


#: The capacities this process has bisected, by robot (its pickle) and bisection settings.
_CAPACITIES: dict[tuple, tuple[float, float]] = {}


def nominal_push_capacity(
    params: RobotParams, opts: RobustnessOptions, tolerance: float = 1.0
) -> tuple[float, float]:
    """(backward, forward) largest push [N] of ``opts.push_duration`` the nominal
    robot survives without stepping, by bisection on simulate_balance (to
    ``tolerance`` [N]; the survivable set of a rectangular push is an interval).
    It depends only on the robot, ``opts.duration``, ``opts.push_duration``,
    ``opts.push_range`` (the bracket) and ``tolerance``: bisected once per process
    for each (Monte-Carlo runs of the same robot with other seeds or errors share it)."""
    key = (
        pickle.dumps(params),
        float(opts.duration),
        float(opts.push_duration),
        float(opts.push_range),
        float(tolerance),
    )
    if key not in _CAPACITIES:
        if len(_CAPACITIES) >= 16:
            _CAPACITIES.pop(next(iter(_CAPACITIES)))
        _CAPACITIES[key] = _bisect_capacity(params, opts, tolerance)
    return _CAPACITIES[key]


def _bisect_capacity(params, opts, tolerance):
    out = []
    for sign in (-1.0, 1.0):
        lo, hi = 0.0, 4.0 * opts.push_range
        while hi - lo > tolerance:
            mid = 0.5 * (lo + hi)
            r = simulate_balance(
                params, np.zeros(4), opts.duration, push=Push(sign * mid, opts.push_duration)
            )
            lo, hi = (lo, mid) if r.fell else (mid, hi)
        out.append(sign * lo)
    return out[0], out[1]


@dataclass
class RobustnessResult:
    """Outcome of :func:`run_robustness`.

    ``capacity`` is :func:`nominal_push_capacity` (backward, forward) [N].
    """

    seed: int
    options: RobustnessOptions
    samples: list[RobustnessSample]
    capacity: tuple[float, float] = (math.nan, math.nan)
    controller: str = "balance"

    def survival_within(self, fraction: float) -> tuple[int, float]:
        """(count, survived fraction) of pushes within ``fraction`` × the nominal capacity."""
        back, fwd = self.capacity
        sel = [s for s in self.samples if fraction * back <= s.push_force <= fraction * fwd]
        return len(sel), (sum(s.survived for s in sel) / len(sel) if sel else math.nan)

    @property
    def zero_step_count(self) -> int:
        return sum(s.in_nominal_zero_step for s in self.samples)

    @property
    def zero_step_survival(self) -> float:
        """Fraction survived among pushes inside the nominal 0-step region (NaN if none)."""
        inside = [s for s in self.samples if s.in_nominal_zero_step]
        return sum(s.survived for s in inside) / len(inside) if inside else math.nan

    @property
    def one_step_count(self) -> int:
        return sum(s.in_nominal_one_step for s in self.samples)

    @property
    def one_step_survival(self) -> float:
        """Fraction survived among pushes inside the nominal 1-step region (NaN if none)."""
        inside = [s for s in self.samples if s.in_nominal_one_step]
        return sum(s.survived for s in inside) / len(inside) if inside else math.nan

    def summary(self) -> dict:
        o = self.options
        if self.controller == "stepping":
            one_step = {
                "definition": "pushes the nominal robot with the stepping controller "
                "(no errors/noise/delay) survives with at most one step, but not without "
                "a step",
                "pushes_inside": self.one_step_count,
                "survived_fraction": self.one_step_survival,
            }
        else:
            one_step = {
                "status": "not run: the balance controller cannot step; "
                "use run_robustness(..., controller='stepping')"
            }
        return {
            "seed": self.seed,
            "samples": len(self.samples),
            "controller": self.controller,
            "zero_step_region": {
                "definition": "pushes the nominal robot survives without stepping "
                "(simulated, same controller, no errors/noise/delay)",
                "pushes_inside": self.zero_step_count,
                "survived_fraction": self.zero_step_survival,
            },
            "nominal_capacity_N": {"backward": self.capacity[0], "forward": self.capacity[1]},
            "within_capacity_scaled_by_torque_limit_scale": dict(
                zip(
                    ("pushes", "survived_fraction"),
                    self.survival_within(o.torque_limit_scale),
                    strict=True,
                )
            ),
            "one_step_region": one_step,
            "all_pushes_survived_fraction": sum(s.survived for s in self.samples)
            / max(1, len(self.samples)),
            "scenario": {
                "parameter_error": o.parameter_error,
                "perturbed_fields": list(PERTURBED_FIELDS),
                "noise_std": list(o.noise_std),
                "delay_s": o.delay,
                "torque_limit_scale": o.torque_limit_scale,
                "push_range_N": o.push_range,
                "push_duration_s": o.push_duration,
            },
        }


def draw_sample(params: RobotParams, opts: RobustnessOptions, generator: RandomGenerator):
    """(perturbed params, factors, push force) drawn from ``generator``."""
    rng = np.random.default_rng(generator())
    e = opts.parameter_error
    while True:  # only physical robots: Ip (about the ankle) >= m·h², see RobotParams.validate
        factors = {k: float(rng.uniform(1.0 - e, 1.0 + e)) for k in PERTURBED_FIELDS}
        values = {k: getattr(params, k) * f for k, f in factors.items()}
        ip, m, h = (values.get(k, getattr(params, k)) for k in ("Ip", "m", "h"))
        if ip >= m * h**2:
            break
    perturbed = params.replace(**values)
    force = float(rng.uniform(-opts.push_range, opts.push_range))
    return perturbed, factors, force


def _make_simulator(generator, params, lqr, opts: RobustnessOptions, record: dict):
    perturbed, factors, force = draw_sample(params, opts, generator)
    record.update(factors=factors, force=force)
    # The controller believes the nominal robot and its limits.
    handles = MakeBalanceDiagram(
        params,
        _imperfect_scenario(opts),
        push=Push(force, opts.push_duration),
        plant_params=perturbed,
        lqr_design=lqr,
    )
    sim = Simulator(handles.diagram)
    configure_accuracy(sim, BALANCE_ACCURACY, maximum_step_size=2.0 * opts.push_duration)
    return sim


#: Integrator accuracy of the balance samples.
BALANCE_ACCURACY = DEFAULT_ACCURACY


#: Integrator accuracy of the stepping samples (that of simulate_push_recovery).
STEPPING_ACCURACY = DEFAULT_ACCURACY


def _imperfect_scenario(opts: RobustnessOptions) -> Scenario:
    """The scenario of one robustness sample: the errors of ``opts``, one log sample."""
    return Scenario(
        log_period=opts.duration,
        imperfections=Imperfections(
            noise_std=list(opts.noise_std),
            noise_period=opts.noise_period,
            actuation_delay=opts.delay,
            delay_step=opts.delay_step,
            actuator_limit_scale=opts.torque_limit_scale,
        ),
    )


def _make_stepping_simulator(generator, params, lqr, opts: RobustnessOptions, record: dict):
    del lqr  # the stepping diagram designs its own (nominal) controller
    perturbed, factors, force = draw_sample(params, opts, generator)
    record.update(factors=factors, force=force)
    handles = MakeSteppingDiagram(
        params,
        _imperfect_scenario(opts),
        push=Push(force, opts.push_duration),
        plant_params=perturbed,
    )
    sim = Simulator(handles.diagram)
    configure_accuracy(sim, STEPPING_ACCURACY, maximum_step_size=2.0 * opts.push_duration)
    return sim


def _run_chunk(seeds, params, lqr, opts: RobustnessOptions, controller: str = "balance"):
    out = []
    build = _make_stepping_simulator if controller == "stepping" else _make_simulator
    for s in seeds:
        record: dict = {}

        def make(generator, record=record):
            return build(generator, params, lqr, opts, record)

        def output(system, context):
            # RandomSimulation calls AdvanceTo itself; a fall ends it early.
            del system
            return 1.0 if context.get_time() >= opts.duration - 1e-12 else 0.0

        value = RandomSimulation(make, output, opts.duration, RandomGenerator(int(s)))
        push = Push(record["force"], opts.push_duration)
        nominal = simulate_balance(params, np.zeros(4), opts.duration, push=push)
        steps = None
        if controller == "stepping":
            # log_period 0: every touchdown is logged, so the step count is exact
            r = simulate_push_recovery(
                params,
                push=push,
                duration=opts.duration,
                scenario=Scenario(accuracy=STEPPING_ACCURACY),
            )
            steps = -1 if r.fell else len(r.steps)
        out.append(
            RobustnessSample(
                int(s),
                record["factors"],
                record["force"],
                in_nominal_zero_step=not nominal.fell,
                survived=bool(value > 0.5),
                nominal_steps=steps,
            )
        )
    return out


def run_robustness(
    params: RobotParams,
    samples: int | None = None,
    seed: int | None = None,
    options: RobustnessOptions | None = None,
    *,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    controller: str | None = None,
) -> RobustnessResult:
    """Run ``samples`` seeded Monte-Carlo pushes (see the module docstring).

    ``samples``, ``seed`` and ``controller`` override those of ``options``
    (:class:`~drake_lippfm.model.scenario.RobustnessOptions`).
    ``controller``: ``"balance"`` (ankle + hip, no stepping; the 0-step
    region) or ``"stepping"`` (the stepping diagram; also the 1-step region).
    """
    opts = RobustnessOptions() if options is None else options
    changes = {"samples": samples, "seed": seed, "controller": controller}
    opts = dataclasses.replace(opts, **{k: v for k, v in changes.items() if v is not None})
    opts.validate()
    samples, seed, controller = opts.samples, opts.seed, opts.controller
    params.validate()
    lqr = design_balance_controller(params)
    seeds = [
        int(ss.generate_state(1, dtype=np.uint32)[0])
        for ss in np.random.SeedSequence(seed).spawn(samples)
    ]
    fn = functools.partial(_run_chunk, params=params, lqr=lqr, opts=opts, controller=controller)
    out = map_chunks(fn, seeds, executor=executor, max_workers=max_workers, progress=progress)
    return RobustnessResult(
        seed, dataclasses.replace(opts), out, nominal_push_capacity(params, opts), controller
    )
