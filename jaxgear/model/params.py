"""Parameters of a two-stage countershaft drivetrain, as pytrees in SI units: the names
this module held, re-exported from the modules that hold them now.

* :mod:`jaxgear.model.ranges`: the validity ranges (``LOAD_BAND``, ``KBAR_RANGE``, ...)
  and :func:`check_tooth_ratio`;
* :mod:`jaxgear.model.leaves`: numbers as array leaves (``_leaf``, ``_as_array``);
* :mod:`jaxgear.model.mesh_excitation`: :class:`MeshExcitation` (Eqs. 3b-3d);
* :mod:`jaxgear.model.motor`: :class:`Motor` (Eqs. 1, 10), :func:`paper_ripple_map`,
  :func:`check_motor_loads`;
* :mod:`jaxgear.model.drivetrain`: :class:`Drivetrain` (Fig. 1) and :func:`base_radius`;
* :mod:`jaxgear.model.validation`: :func:`validate`.

Units: m, N, N/m, N m, N m/rad, kg m^2, rad, s. See docs/model.md sections 1-7 and the
paper (Donmez & Kahraman 2024), Eqs. (1)-(5).
"""

from __future__ import annotations

from .._errors import ParameterError  # noqa: F401
from .drivetrain import Drivetrain, base_radius  # noqa: F401
from .leaves import _as_array, _leaf  # noqa: F401
from .mesh_excitation import MeshExcitation  # noqa: F401
from .motor import (Motor, _check_ripple_keeps_sign, _check_ripple_map, _load_free,  # noqa: F401
                    check_motor_loads, paper_ripple_map)
from .ranges import (BASE_RADIUS_WHY, HALF_BACKLASH_WHY, INERTIA_WHY, KBAR_RANGE, LOAD_BAND,  # noqa: F401
                     MAX_BASE_RADIUS_M, MAX_HALF_BACKLASH_M, MAX_SHAFT_STIFFNESS, MAX_STATIC_DEFLECTION_M,
                     MAX_TRANSMISSION_ERROR_M, MIN_INERTIA_KGM2, RIPPLE_RANGE, SHAFT_STIFFNESS_WHY,
                     TOOTH_RATIO_TOLERANCE, _check_same_length, check_tooth_ratio)
from .rational import rational_gcd as _rational_gcd  # noqa: F401
from .validation import _validate, validate  # noqa: F401
