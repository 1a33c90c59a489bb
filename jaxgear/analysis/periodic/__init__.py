"""Periodic orbits of a gear train: the problem interface, its methods and the solvers on it.

Layers inside the package (each imports only from those above it):

* :mod:`.problem`: the interface :class:`AbstractPeriodicProblem` (everything the solvers
  ask of a method), the continuation parameter and the fundamental period;
* :mod:`.compiled` (the interface as compiled programs) and :mod:`.newton` (the one Newton
  corrector, :func:`~.newton.solve_hbm`);
* the methods: :mod:`.shooting` (multiple shooting on the sweep's RK4 map),
  :mod:`.harmonic` (harmonic balance), :mod:`.torus` (multi-frequency balance),
  :mod:`.convergence` (convergence in the harmonic set);
* the solvers on the interface: :mod:`.orbit` (one orbit), :mod:`.continuation`
  (branches and bifurcations), :mod:`.response` (every branch over a band),
  :mod:`.folds` (fold gradients and fold curves).

This module re-exports the interface module's names (what ``jaxgear.analysis.periodic``
held before it was a package); the rest is imported from its own module.
"""

from .problem import (EXCITATIONS, SPEED, AbstractPeriodicProblem, apply_parameter, as_arrays,
                      check_names, check_parameter, check_value, excitation_only, excited_orders,
                      period_revolutions, scale_excitation)

__all__ = ["SPEED", "check_names", "EXCITATIONS", "excitation_only", "scale_excitation", "excited_orders",
           "period_revolutions", "check_parameter", "apply_parameter", "AbstractPeriodicProblem",
           "check_value", "as_arrays"]
