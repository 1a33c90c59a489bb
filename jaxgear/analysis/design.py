"""Design parameterisations of a train: the named parameters
(:mod:`jaxgear.analysis.parameters`), the crown-scale family of tooth modifications
(:mod:`jaxgear.analysis.crown`) and the tooth modifications through the contact model
(:mod:`jaxgear.analysis.contact_design`), all imported back here, where they were defined
before (``from jaxgear.analysis.design import get_params, set_params`` and the rest keep
working).
"""

from __future__ import annotations

from .contact_design import (_CONTACT_OVERRIDES, _EXCITATION_FIELDS, CONTACT_PARAMETERS,  # noqa: F401
                             MODIFICATION_FIELDS, ContactDesign, GraphContactDesign, is_modification,
                             mesh_modification)
from .crown import (CROWN_PER_UNIT_UM, CROWN_RANGE, CROWN_TORQUE, _check_crown_torque,  # noqa: F401
                    _complex_table, _family_polynomials, _mesh_vector, _polar, _scale_vector,
                    _table_arrays, crown_coefficients, crown_meshes, crown_of, lagrange_weights,
                    with_crown)
from .parameters import (_LEAVES, PAPER_INERTIAS, PARAMETERS, Parameter, _check_flat_name,  # noqa: F401
                         _graph, _is_path, bounds, check_names, get_param, get_params,
                         reflected_inertia, set_param, set_params)

__all__ = [
    "PARAMETERS", "Parameter", "check_names", "get_param", "get_params", "set_param", "set_params",
    "bounds", "crown_meshes", "crown_coefficients", "with_crown", "crown_of", "lagrange_weights",
    "reflected_inertia", "CROWN_RANGE", "CROWN_TORQUE", "ContactDesign", "CONTACT_PARAMETERS",
    "GraphContactDesign", "MODIFICATION_FIELDS", "mesh_modification", "is_modification",
]
