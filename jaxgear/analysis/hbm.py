"""Former home of harmonic balance, kept so that old imports work: the harmonic sets and
:class:`HarmonicBalance` are now :mod:`jaxgear.analysis.periodic.harmonic`, the torus balance
:mod:`jaxgear.analysis.periodic.torus`, the Newton solve :mod:`jaxgear.analysis.periodic.newton`,
the convergence in the harmonic set :mod:`jaxgear.analysis.periodic.convergence`. ``march`` is
:func:`jaxgear.analysis.periodic.harmonic.march_with_rms`."""

from .periodic.compiled import _jacobian as _linearise  # noqa: F401
from .periodic.compiled import _residual  # noqa: F401
from .periodic.convergence import DEFAULT_LEVELS, HarmonicConvergence, harmonic_convergence, transfer  # noqa: F401
from .periodic.harmonic import (DEFAULT_ORDER, DEFAULT_RIPPLE_HARMONICS, LENGTH_SCALE,  # noqa: F401
                                HarmonicBalance, _march, _reference_frequency, _silent, base_indices,
                                check_harmonics, combination_harmonics, default_samples, harmonic_balance)
from .periodic.harmonic import march_with_rms as march
from .periodic.newton import HBMInfo, solve_hbm  # noqa: F401
from .periodic.torus import (TorusBalance, _canonical, check_lattice, combination_lattice,  # noqa: F401
                             source_orders, torus_balance)

__all__ = ["LENGTH_SCALE", "base_indices", "combination_harmonics", "check_harmonics",
           "default_samples", "HarmonicBalance", "harmonic_balance", "march", "HBMInfo",
           "solve_hbm", "transfer", "HarmonicConvergence", "harmonic_convergence", "DEFAULT_LEVELS",
           "source_orders", "combination_lattice", "check_lattice", "TorusBalance", "torus_balance"]
