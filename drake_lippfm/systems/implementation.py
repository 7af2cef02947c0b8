"""Which implementation of the LIPPFM systems a diagram uses: C++-evaluated or Python.

The shipped diagrams use the ``"symbolic"`` systems (Drake's C++
``SymbolicVectorSystem`` evaluating the expressions of
:mod:`drake_lippfm.model`, see :mod:`~drake_lippfm.systems.symbolic_form`);
``"python"`` builds the readable Python ``LeafSystem``s instead (the
reference: constants as numeric parameters of the context, every scalar type
by ``TemplateSystem``). The two give the same trajectories to round-off
(tests/test_symbolic_systems.py). The helpers add one system to a builder
under ``name`` and return it.

What each diagram uses, and why (``benchmarks/realtime.py``, ratios of one
run; the measured table and the costs behind it are in docs/performance.md):

* balance (``MakeBalanceDiagram``): without imperfections, one
  :class:`~drake_lippfm.systems.symbolic_balance_loop.SymbolicBalanceLoop`
  (plant, law and DCM as one ``SymbolicVectorSystem``; every subsystem in the
  derivative loop costs ~0.4 µs per evaluation, and the controller's nine
  primitives cost more than the plant's expression), its fall verdict located
  in the per-step state log after the run (no Python per step). About 4.5× the
  all-Python diagram. With imperfections (noise, delay, weaker actuators
  between plant and controller) the separate symbolic plant, controller
  primitives and DCM estimator, with the Python fall witness: about 2×.
* stepping (``MakeSteppingDiagram``): without imperfections, per plane one
  :class:`~drake_lippfm.systems.symbolic_stepping_loop.SymbolicSteppingLoop`
  (plant, law, DCM, DCM-edge rule, push and landing readout as one
  ``SymbolicVectorSystem``) and one
  :class:`~drake_lippfm.systems.symbolic_swing_foot_adjuster.SymbolicSwingFootAdjuster`
  (the adjuster's tick and the support switch, ``StepLaw.tick`` on symbolic
  variables, held by a ``ZeroOrderHold``), the fall verdict located in the
  log: no Python per step, about 7–8× the all-Python diagram. With
  imperfections the separate symbolic plants (support switch as a held
  offset), DCM estimators, DCM-edge rules and stance-frame push with the
  Python adjuster and fall witness: about 1.3×.
* planar multibody: the DCM estimator and the actuation adapter have symbolic
  forms (with a discrete placeholder state, see
  :func:`~drake_lippfm.systems.symbolic_form.symbolic_function`); the
  MultibodyPlant's discrete step dominates, so about 1.1×.
* Soundness and Monte-Carlo runs (``analysis.recoverable``,
  ``analysis.robustness``) build their diagrams per sample; a built symbolic
  diagram can instead be swept over robots with ``SetRobotParams`` (its robot
  constants are numeric parameters of the context).
"""

from __future__ import annotations

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.stance_frame_force import StanceFrameForce
from drake_lippfm.systems.symbolic_dcm_edge_ankle import SymbolicDcmEdgeAnkle
from drake_lippfm.systems.symbolic_dcm_estimator import SymbolicDcmEstimator
from drake_lippfm.systems.symbolic_plant import LippfmSymbolicPlant
from drake_lippfm.systems.symbolic_stance_frame_force import SymbolicStanceFrameForce

__all__ = [
    "IMPLEMENTATIONS",
    "AddDcmEdgeAnkle",
    "AddDcmEstimator",
    "AddLippfmPlant",
    "AddStanceFrameForce",
    "check_implementation",
]

#: ``"symbolic"`` (C++-evaluated, the default of the shipped diagrams) or ``"python"``.
IMPLEMENTATIONS = ("symbolic", "python")


def check_implementation(implementation: str) -> str:
    if implementation not in IMPLEMENTATIONS:
        raise ParameterError("implementation", implementation, f"one of {list(IMPLEMENTATIONS)}")
    return implementation


def AddLippfmPlant(
    builder,
    name: str,
    params: RobotParams,
    implementation: str = "symbolic",
    *,
    hip_stop: bool = True,
    touchdown_period: float | None = None,
    external_force: str = "optional",
):
    """Add a LIPPFM plant. ``external_force`` is the symbolic plant's input mode
    (:data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES`): pass
    ``"connected"`` when a time-varying source will drive it."""
    if check_implementation(implementation) == "python":
        system = LippfmPlant(params, hip_stop=hip_stop, touchdown_period=touchdown_period)
    else:
        system = LippfmSymbolicPlant(
            params,
            hip_stop=hip_stop,
            touchdown_period=touchdown_period,
            external_force=external_force,
        )
    return builder.AddNamedSystem(name, system)


def AddDcmEstimator(
    builder,
    name: str,
    params: RobotParams,
    options: DcmOptions,
    implementation: str = "symbolic",
    *,
    hip_stop: bool = True,
    time_period: float = 0.0,
):
    """Add a DCM estimator for ``options`` (``hip_stop``: in its zeta_dot;
    ``time_period``: the symbolic one's, > 0 in a discrete diagram)."""
    if check_implementation(implementation) == "python":
        system = DcmEstimator(params, options, hip_stop=hip_stop)
    else:
        system = SymbolicDcmEstimator(params, options, hip_stop=hip_stop, time_period=time_period)
    return builder.AddNamedSystem(name, system)


def AddDcmEdgeAnkle(
    builder,
    name: str,
    params: RobotParams,
    options: DcmOptions,
    implementation: str = "symbolic",
):
    """Add the DCM-edge ankle rule for ``options`` (linear is not used by the rule)."""
    if check_implementation(implementation) == "python":
        system = DcmEdgeAnkle(params, options)
    else:
        system = SymbolicDcmEdgeAnkle(params, options)
    return builder.AddNamedSystem(name, system)


def AddStanceFrameForce(
    builder,
    name: str,
    size: int,
    implementation: str = "symbolic",
    *,
    world_force: str = "optional",
):
    """Add the world-to-stance-frame push for ``size`` planes (``world_force``:
    the symbolic system's input mode)."""
    if check_implementation(implementation) == "python":
        system = StanceFrameForce(size)
    else:
        system = SymbolicStanceFrameForce(size, world_force=world_force)
    return builder.AddNamedSystem(name, system)
