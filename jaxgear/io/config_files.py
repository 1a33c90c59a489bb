"""Drivetrain files of either form: which form a file is, reading one, and the paper's
train that a graph is.

A file with any of ``[[body]]``, ``[[mesh]]``, ``[[shaft]]``, ``[[planetary]]`` is in
graph form (:mod:`jaxgear.io.graph_toml`: a :class:`~jaxgear.model.graph.GearTrain`),
else in the paper's form (:mod:`jaxgear.io.paper_toml`: a :class:`~jaxgear.Drivetrain`).
:func:`read_config` and :func:`parse_config` read either and validate the result as a
whole (:func:`jaxgear.model.params.validate`: the physical ranges of docs/model.md,
"Validity ranges"). :func:`graph_as_paper` turns a graph that is the paper's train back
into its Drivetrain.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _traced
from ..model.graph import GROUND, GearTrain
from ..model.params import Drivetrain, validate
from .graph_toml import graph_from_dict, is_graph_dict
from .paper_toml import system_from_dict
from .rotor_toml import is_rotor_dict, rotor_from_dict


def config_from_dict(d: dict):
    """A :class:`GearTrain` (graph form), a :class:`~jaxgear.model.coupled.CoupledTrain`
    (coupled form: a file with ``[[rotor]]``, :mod:`jaxgear.io.rotor_toml`) or the paper's
    :class:`Drivetrain` from a dict, validated as a whole
    (:func:`jaxgear.model.params.validate`: physical ranges too)."""
    if is_rotor_dict(d):
        return validate(rotor_from_dict(d))
    return validate(graph_from_dict(d) if is_graph_dict(d) else system_from_dict(d))


#: What a file needs, for the message on a file without drivetrain tables.
_NEEDS = ("a gear train needs [motor], [damping], [[body]] and [[mesh]] or [[shaft]] tables"
          " (`jaxgear config --example single-stage` writes one), the paper's form [inertia],"
          " [gears], [backlash], [damping], [driveline], [motor], [mesh1], [mesh2]"
          " (`jaxgear config --format paper`)")


def parse_config(text: str, where: str = "configuration"):
    """Read TOML text (either form): a :class:`GearTrain` or a :class:`Drivetrain`."""
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{where} is not valid TOML: {err}") from None
    if not set(d) - {"name", "source"}:
        what = "is empty" if not d else f"holds only {', '.join(sorted(d))}"
        raise ParameterError(f"{where} {what}: no drivetrain; {_NEEDS}")
    return config_from_dict(d)


def read_config(path):
    """Read and validate a TOML configuration file: a :class:`GearTrain` when the file is
    in graph form (``[[body]]``, ``[[mesh]]``, ... tables), else the paper's
    :class:`Drivetrain`."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise ParameterError(f"config file {str(p)!r}: {err.strerror}") from None
    return parse_config(text, f"config file {str(p)!r}")


def graph_as_paper(train):
    """The paper's :class:`Drivetrain` that ``train`` is, or None when it is not one.

    A GearTrain is the paper's when it has exactly the bodies g1, g23, g4 (no masses),
    meshes m1 = (g1, g23) and m2 = (g23, g4) (fixed axes, phase 0), one shaft
    ``driveline`` = (g4, ground) with Rayleigh damping, the motor on g1 and the load on
    g4: the inverse of :func:`jaxgear.model.graph.paper_graph`, leaf for leaf.
    """
    if isinstance(train, Drivetrain):
        return train
    if not isinstance(train, GearTrain):
        return None
    if _traced([[m.phase for m in train.meshes], [b.mass for b in train.bodies]]):
        return None           # under jit: not a concrete file-built train
    try:
        ok = (train.body_names == ("g1", "g23", "g4") and train.mesh_names == ("m1", "m2")
              and train.shaft_names == ("driveline",) and train.motor_body == "g1"
              and train.load_body == "g4"
              and tuple(m.bodies for m in train.meshes) == (("g1", "g23"), ("g23", "g4"))
              and train.shafts[0].bodies == ("g4", GROUND) and train.shafts[0].damping is None
              and all(m.carrier is None and float(np.asarray(m.phase)) == 0.0 for m in train.meshes)
              and all(float(np.asarray(b.mass)) == 0.0 for b in train.bodies))
    except Exception:       # a value that is not a number: not the paper's train
        return None
    if not ok:
        return None
    m1, m2 = train.meshes
    g1, g23, g4 = train.bodies
    return Drivetrain(I1=g1.inertia, I23=g23.inertia, I4=g4.inertia,
                      radii=jnp.concatenate([jnp.asarray(m1.base_radius, float),
                                             jnp.asarray(m2.base_radius, float)]),
                      half_backlash=jnp.stack([jnp.asarray(m1.half_backlash, float),
                                               jnp.asarray(m2.half_backlash, float)]),
                      meshes=(m1.excitation, m2.excitation), motor=train.motor,
                      kt=train.shafts[0].stiffness, alpha=train.alpha, beta=train.beta,
                      teeth=m1.teeth + m2.teeth)


__all__ = ["config_from_dict", "graph_as_paper", "parse_config", "read_config"]
