"""Worked gear-train files in graph form (TOML, SI units), for ``--config``.

=========================  ==============================================================
name                       what it is
=========================  ==============================================================
single-stage               one mesh (the paper's gears 1-2): pinion -> wheel; a [load]
                           body for the drive-mode model and a shaft to ground for the
                           general model
two-stage                  the paper's train A at 200 N m (``jaxgear config --train A``)
three-stage                an EV three-stage reduction, 23/61, 19/67, 21/59
planetary                  sun input, ring held, carrier output, 3 planets (24/21/66)
compliant-countershaft     the paper's train with g2 and g3 joined by a torsional shaft
planetary-ring-support     the planetary example with its ring a body on a torsional
                           support of 1e7 N m/rad to the housing
two-shaft-rotor            coupled form (docs/coupled.md): two shafts of Timoshenko elements
                           on four bearings, a 25/73 spur pair at mid-span (the ROSS
                           reference model)
paper-on-bearings          coupled form: the paper's train A on compliant shafts and
                           six bearings (the geometry documented in its header)
=========================  ==============================================================

``jaxgear config --example NAME`` prints one; :func:`example_toml` returns its text and
:func:`example_train` builds it.
"""

from __future__ import annotations

from importlib import resources

from .._errors import ParameterError
from ..io.config_files import parse_config

_NAMES = ("single-stage", "two-stage", "three-stage", "planetary", "compliant-countershaft",
          "planetary-ring-support", "two-shaft-rotor", "paper-on-bearings")


def example_names() -> tuple[str, ...]:
    """Names of the worked example files."""
    return _NAMES


def example_toml(name: str) -> str:
    """The TOML text of example ``name`` (see :func:`example_names`)."""
    if name not in _NAMES:
        raise ParameterError(f"example {name!r}: choose one of {', '.join(_NAMES)}")
    return resources.files(__name__).joinpath(f"{name}.toml").read_text(encoding="utf-8")


def example_train(name: str):
    """Example ``name`` built as a :class:`jaxgear.model.graph.GearTrain` (a
    :class:`jaxgear.model.coupled.CoupledTrain` for the coupled form)."""
    return parse_config(example_toml(name), f"example {name!r}")


__all__ = ["example_names", "example_toml", "example_train"]
