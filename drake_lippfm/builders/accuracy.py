"""The runners' integration accuracy, set where Drake reads it.

Drake's ``Simulator`` integrates with an error-controlled RK3 whose *target
accuracy* is an integrator setting (default 1e-4); the context's
``SetAccuracy`` alone does not change it (it is what the witness functions,
such as the fall verdict's, localise their crossings to). Every runner of the
package calls :func:`configure_accuracy`, which sets both, so the documented
``accuracy`` is the one the integrator works to:

* :data:`~drake_lippfm.model.accuracy.DEFAULT_ACCURACY` = 1e-4 (the
  default of ``Scenario.accuracy``) is the integrator's own default, i.e. the
  accuracy every published result of the package was computed with; a
  pushed 3 s balance run is then within ~3e-7 rad of a 1e-12 reference at the
  end (tests/test_accuracy.py bounds the whole trajectory by 10·accuracy).
* A smaller value costs steps (about 1.9× per decade for the balance diagram)
  and brings the trajectory closer to the reference.
* ``maximum_step_size`` caps the step: the runners pass
  :func:`push_step_limit`, twice the shortest push's duration. RK3's stages are
  at most half a step apart, so no step can pass over a push without sampling
  it (pushes of 0.05 s or more leave Drake's default 0.1 s cap unchanged).
"""

from __future__ import annotations

import math

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.accuracy import DEFAULT_ACCURACY, check_accuracy

__all__ = [
    "DEFAULT_ACCURACY",
    "check_accuracy",
    "configure_accuracy",
    "push_step_limit",
]

def configure_accuracy(simulator, accuracy: float, *, maximum_step_size: float | None = None):
    """Make ``simulator`` integrate to ``accuracy``; return the simulator.

    Sets the integrator's target accuracy and the context's accuracy (witness
    localisation), and, if given, lowers the integrator's maximum step size to
    ``maximum_step_size`` [s]. Call it before ``Initialize``/``AdvanceTo``.
    """
    accuracy = check_accuracy(accuracy)
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(accuracy)
    if maximum_step_size is not None:
        if not (0.0 < maximum_step_size < math.inf):
            raise ParameterError("maximum_step_size", maximum_step_size, "a finite value > 0 [s]")
        integrator.set_maximum_step_size(
            min(integrator.get_maximum_step_size(), float(maximum_step_size))
        )
    simulator.get_mutable_context().SetAccuracy(accuracy)
    return simulator


def push_step_limit(pushes) -> float | None:
    """Twice the shortest ``duration`` [s] among ``pushes`` (None when there are none):
    the largest RK3 step that still samples every push."""
    durations = [float(p.duration) for p in pushes or ()]
    return 2.0 * min(durations) if durations else None
