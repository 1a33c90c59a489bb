"""Design sensitivity: objectives over the steady-state response and their exact derivatives.

The pieces, one concept each:

* :mod:`jaxgear.analysis.objectives`: the objectives (:func:`make_objective`,
  :class:`Objective`), the smooth steady response they reduce (:func:`steady_response`)
  and why their choices make the derivatives right;
* :mod:`jaxgear.analysis.objective_starts`: where each run starts (:class:`Starts`);
* :mod:`jaxgear.analysis.derivatives`: values, gradients, central differences,
  elasticities (:func:`evaluate_objective`, :func:`value_and_gradient`, ...);
* :mod:`jaxgear.analysis.profiles`: sensitivity profiles along the speed axis and their
  checks (:func:`sensitivity_profile`, :func:`check_profile`).

This module imports them all back, so ``from jaxgear.analysis import sensitivity as sens``
and every name it held before (``evaluate`` and ``separation`` included, the former names
of :func:`evaluate_objective` and :func:`leaves_drive_flank`) keep working.
"""

from __future__ import annotations

from .objective_starts import BRANCHES, Starts, starts_from_equilibrium, starts_from_sweep  # noqa: F401
from .objectives import (FORCE_TEMPERATURE, gradient_model, GRADIENT_STEPS_PER_CYCLE,  # noqa: F401
                         GRADIENT_WIDTH, gradient_windows, make_objective, Objective,
                         OBJECTIVES, PEAK_EXPONENT, _phase_referenced, power_mean, Response,
                         _run, steady_response)
from .derivatives import (_apply, _central_differences, _check_finite,  # noqa: F401
                          check_finite_difference_steps, elasticities, evaluate,
                          evaluate_objective, exact_is_smooth, FD_ABSOLUTE, FD_MODIFICATION_M,
                          finite_difference_steps, finite_differences, _get, _names, _response,
                          response, _value, _value_and_grad_forward, _value_and_grad_reverse,
                          value_and_gradient, _values_batch)
from .profiles import (check_profile, leaves_drive_flank, _profile, profile_finite_differences,  # noqa: F401
                       _rms_batch, sensitivity_profile, separation)

__all__ = [
    "GRADIENT_WIDTH", "GRADIENT_STEPS_PER_CYCLE", "FORCE_TEMPERATURE", "PEAK_EXPONENT", "OBJECTIVES",
    "gradient_model", "gradient_windows", "Starts", "starts_from_equilibrium", "starts_from_sweep",
    "Response", "steady_response", "power_mean", "Objective", "make_objective", "evaluate", "response",
    "value_and_gradient", "exact_is_smooth", "finite_difference_steps", "finite_differences",
    "elasticities", "sensitivity_profile", "profile_finite_differences", "BRANCHES", "separation",
    "check_profile", "evaluate_objective", "leaves_drive_flank",
]
