"""Former home of the orbit solvers, kept so that old imports work: one orbit (Newton) is now
:mod:`jaxgear.analysis.periodic.orbit`, pseudo-arclength continuation and bifurcations
:mod:`jaxgear.analysis.periodic.continuation`, the compiled pieces
:mod:`jaxgear.analysis.periodic.compiled`. ``march`` is
:func:`jaxgear.analysis.periodic.orbit.march_periods`."""

from .periodic.compiled import _from_state, _linearise, _one_period, _rms, _state  # noqa: F401
from .periodic.continuation import (BIFURCATION_KINDS, LIMIT, MU_RESOLVED, Bifurcation,  # noqa: F401
                                    OrbitBranch, _Curve, _detect, _is_ns, _point, _refine, _tests,
                                    continue_orbits, default_scale, switch_branch)
from .periodic.orbit import Orbit, _march_states, _names, _sorted_multipliers, periodic_orbit  # noqa: F401
from .periodic.orbit import march_periods as march

__all__ = ["Orbit", "OrbitBranch", "Bifurcation", "periodic_orbit", "continue_orbits", "switch_branch", "march",
           "default_scale", "BIFURCATION_KINDS", "LIMIT"]
