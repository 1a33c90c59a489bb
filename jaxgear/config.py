"""Drivetrain configuration files (TOML) and named parameter overrides.

Two file forms, both SI units throughout:

* the **paper's form** (tables ``[inertia]``, ``[gears]``, ``[backlash]``, ``[mesh1]``,
  ...): a :class:`jaxgear.Drivetrain`; :func:`system_to_dict` / :func:`to_toml` write
  it, :func:`system_from_dict` reads it;
* the **graph form** (``[[body]]``, ``[[mesh]]``, ``[[shaft]]``, ``[[planetary]]``,
  ``[motor]``, ``[load]``, ``[damping]``): a :class:`jaxgear.model.graph.GearTrain`;
  :func:`graph_to_toml` writes it, :func:`graph_from_dict` reads it (see
  :data:`GRAPH_SCHEMA` for every key, and ``jaxgear/examples/`` for worked files). A
  ``[[mesh]]`` may carry a ``[mesh.tooth]`` table (:data:`TOOTH_KEYS`): its tooth
  geometry and micro-geometry for the tooth contact model.

:func:`read_config` reads either (a file with any of ``[[body]]``, ``[[mesh]]``,
``[[shaft]]``, ``[[planetary]]`` is a graph). :func:`apply_overrides` changes parameters
by short name (``I1=0.015``) or, on graphs, by dotted name (``body.g1.inertia=0.015``,
:mod:`jaxgear.model.paths`). Every path rejects unknown or missing keys and bad values
with an error naming the key (and, in graph files, the table); what every path builds
is checked by :func:`jaxgear.model.params.validate`, which holds the physical ranges
(docs/model.md, "Validity ranges"): one validation for files, ``--set``, options and
the Python API.

The code lives in :mod:`jaxgear.io` (:mod:`~jaxgear.io.paper_toml`,
:mod:`~jaxgear.io.graph_schema`, :mod:`~jaxgear.io.graph_toml`,
:mod:`~jaxgear.io.graph_writer`, :mod:`~jaxgear.io.config_files`,
:mod:`~jaxgear.io.overrides`) and the modal calibration in
:mod:`jaxgear.model.calibration`; this module re-exports its names under their old path
(``from jaxgear.config import apply_overrides``).
"""

from .io.config_files import config_from_dict, graph_as_paper, parse_config, read_config  # noqa: F401
from .io.graph_schema import ARRAYS_OF_TABLES as _ARRAYS_OF_TABLES  # noqa: F401
from .io.graph_schema import EXCITATION_KEYS as _EXC_KEYS  # noqa: F401
from .io.graph_schema import GRAPH_REQUIRED as _GRAPH_REQUIRED  # noqa: F401
from .io.graph_schema import GRAPH_SCHEMA, TOOTH_KEYS  # noqa: F401
from .io.graph_schema import SINGLE_TABLES as _SINGLE_TABLES  # noqa: F401
from .io.graph_schema import TOOTH_NONNEGATIVE as _TOOTH_NONNEGATIVE  # noqa: F401
from .io.graph_schema import TOOTH_REQUIRED as _TOOTH_REQUIRED  # noqa: F401
from .io.graph_schema import TOOTH_SHAPES as _TOOTH_SHAPES  # noqa: F401
from .io.graph_toml import graph_from_dict, is_graph_dict  # noqa: F401
from .io.graph_writer import graph_to_toml, paper_graph_toml  # noqa: F401
from .io.overrides import SHORT_NAMES, apply_overrides, describe_names, describe_short_names  # noqa: F401
from .io.overrides import parse_assignment as _parse_assignment  # noqa: F401
from .io.paper_toml import (MESH_KEYS, OPTIONAL_KEYS, SCHEMA, SOURCE_KEYS, check_source,  # noqa: F401
                            system_from_dict, system_to_dict, to_toml)
from .io.toml_values import float_text as _float_text  # noqa: F401
from .io.toml_values import toml_value as _toml_value  # noqa: F401
from .model.calibration import MIN_FD_HZ, with_ground_shaft_frequency  # noqa: F401
