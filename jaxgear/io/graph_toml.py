"""Reading the graph file form: a gear-train dict (TOML ``[[body]]``, ``[[mesh]]``,
``[[shaft]]``, ``[[planetary]]``, ``[motor]``, ``[load]``, ``[damping]``) to a
:class:`jaxgear.model.graph.GearTrain`.

Every key is checked against :data:`jaxgear.io.graph_schema.GRAPH_SCHEMA`: an unknown or
missing key, or a value of the wrong kind, is refused with an error naming the key and
its table (an unknown key with the closest known one); a ``[mesh.tooth]`` table is
checked against :data:`~jaxgear.io.graph_schema.TOOTH_KEYS`. The physical ranges are
:func:`jaxgear.model.params.validate`'s (:func:`jaxgear.io.config_files.config_from_dict`).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_nonnegative, check_positive
from .._text import did_you_mean
from ..model.graph import Body, GearTrain, Mesh, Shaft
from ..model.params import MeshExcitation, Motor
from ..model.planetary import planetary_stage
from .graph_schema import (ARRAYS_OF_TABLES, EXCITATION_KEYS, GRAPH_REQUIRED, GRAPH_SCHEMA, SINGLE_TABLES,
                           TOOTH_KEYS, TOOTH_NONNEGATIVE, TOOTH_REQUIRED, TOOTH_SHAPES)
from .paper_toml import check_source

#: A key's default when none is given: the key is required.
_MISSING = object()

def is_graph_dict(d: dict) -> bool:
    """True when the configuration dict is in graph form (any [[body]], [[mesh]], ...)."""
    return isinstance(d, dict) and any(k in d for k in ARRAYS_OF_TABLES)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_name(v) -> bool:
    """A name a message can print on one line: a string with a visible character and no
    control characters."""
    return isinstance(v, str) and bool(v.strip()) and v.isprintable()


def _value(tbl: dict, key: str, kind: str, prefix: str, default=_MISSING):
    """``tbl[key]`` checked to be of ``kind`` (errors name ``prefix.key``)."""
    if key not in tbl:
        if default is _MISSING:
            raise ParameterError(f"missing key {prefix}.{key}")
        return default
    v = tbl[key]
    full = f"{prefix}.{key}"
    if kind == "str":
        if not _is_name(v):
            raise ParameterError(f"{full} = {v!r}: must be a name (a non-empty string, no line breaks"
                                 " or other control characters)")
        return v
    if kind == "num":
        if not _is_number(v):
            raise ParameterError(f"{full} = {v!r}: must be a number")
        return float(v)
    if kind == "int":
        if not isinstance(v, int) or isinstance(v, bool):
            raise ParameterError(f"{full} = {v!r}: must be an integer")
        return v
    if kind == "bool":
        if not isinstance(v, bool):
            raise ParameterError(f"{full} = {v!r}: must be true or false")
        return v
    if kind == "arr":
        if _is_number(v):
            v = [v]
        if not isinstance(v, list) or not all(_is_number(x) for x in v):
            raise ParameterError(f"{full} = {v!r}: must be a list of numbers")
        return np.asarray(v, dtype=float)
    if kind == "pair":
        if not isinstance(v, list) or len(v) != 2 or not all(_is_number(x) for x in v):
            raise ParameterError(f"{full} = {v!r}: must be a list of two numbers")
        return np.asarray(v, dtype=float)
    if kind == "bodies":
        if not isinstance(v, list) or len(v) != 2 or not all(_is_name(x) for x in v):
            raise ParameterError(f"{full} = {v!r}: must be a list of two body names")
        return tuple(v)
    if kind == "teeth":
        if not isinstance(v, list) or len(v) != 2 or not all(
                isinstance(x, int) and not isinstance(x, bool) for x in v):
            raise ParameterError(f"{full} = {v!r}: must be a list of two integers")
        return tuple(v)
    if kind == "table":
        if not isinstance(v, dict):
            raise ParameterError(f"{full} must be a table ([{prefix}.{key}] after its [[...]] entry)")
        return v
    raise AssertionError(kind)


def _check_table(tbl, kind: str, where: str, prefix: str, schema=None, required=None):
    """Unknown and missing keys of one table (errors name the key and the table)."""
    if not isinstance(tbl, dict):
        raise ParameterError(f"{where} must be a table")
    schema = GRAPH_SCHEMA[kind] if schema is None else schema
    required = GRAPH_REQUIRED.get(kind, ()) if required is None else required
    for key in tbl:
        if key not in schema:
            hint = did_you_mean(key, schema)
            raise ParameterError(f"unknown key {prefix}.{key} in {where} (known keys of {where}: "
                                 f"{', '.join(schema)})" + (f"; {hint}" if hint else ""))
    for key in required:
        if key not in tbl:
            raise ParameterError(f"missing key {prefix}.{key} in {where}")


def _excitation(tbl: dict, prefix: str) -> MeshExcitation:
    def arr(key):
        return _value(tbl, key, "arr", prefix, None if key in ("upsilon", "theta") else np.zeros(0))

    return MeshExcitation(
        kbar=_value(tbl, "kbar", "num", prefix), kappa=arr("kappa"), phi=arr("phi"),
        dbar=_value(tbl, "dbar", "num", prefix), delta=arr("delta"), psi=arr("psi"),
        upsilon=arr("upsilon"), theta=arr("theta"), load=_value(tbl, "load", "num", prefix, None),
        name=prefix)


def _tooth(tbl: dict, prefix: str):
    """The ``[mesh.tooth]`` table of a [[mesh]] entry as (key, value) pairs in
    :data:`TOOTH_KEYS` order (floats, tuples of floats, strings), or None when absent."""
    t = _value(tbl, "tooth", "table", prefix, None)
    if t is None:
        return None
    return _tooth_values(t, f"{prefix}.tooth")


def _tooth_values(t, tp: str):
    """A tooth table (``[mesh.tooth]`` or ``[planetary.sun_tooth]``) checked against
    :data:`TOOTH_KEYS` as (key, value) pairs in that order; errors name ``tp.KEY``."""
    _check_table(t, "mesh", f"[{tp}]", tp, schema=TOOTH_KEYS, required=TOOTH_REQUIRED)
    out = []
    for key, (kind, unit, _) in TOOTH_KEYS.items():
        if key not in t:
            continue
        v = _value(t, key, kind, tp)
        name = f"{tp}.{key}"
        if kind == "str":
            if v not in TOOTH_SHAPES:
                raise ParameterError(f"{name} = {v!r}: choose {' or '.join(repr(x) for x in TOOTH_SHAPES)}")
            out.append((key, v))
            continue
        (check_nonnegative if key in TOOTH_NONNEGATIVE else check_positive)(name, v, unit)
        if key == "poisson" and v >= 0.5:
            raise ParameterError(f"{name} = {v}: must be below 0.5")
        out.append((key, tuple(float(x) for x in v) if kind == "pair" else float(v)))
    return tuple(out)


def _named_entries(d: dict, kind: str, schema=None, required=None):
    """(table, where, prefix) for each entry of the array of tables ``[[kind]]``, each
    checked against ``schema``/``required`` (default: the graph form's for ``kind``)."""
    items = d.get(kind, [])
    if not isinstance(items, list):
        raise ParameterError(f"{kind} = {items!r}: must be an array of tables: write [[{kind}]] for each"
                             f" {kind}" if not isinstance(items, dict) else
                             f"[{kind}] must be an array of tables: write [[{kind}]] for each {kind}")
    out = []
    for i, tbl in enumerate(items, start=1):
        if not isinstance(tbl, dict):
            raise ParameterError(f"[[{kind}]] entry {i} must be a table")
        if "name" not in tbl:
            raise ParameterError(f"missing key {kind}.name in [[{kind}]] entry {i}")
        name = _value(tbl, "name", "str", f"{kind}[{i}]")
        where, prefix = f"[[{kind}]] {name!r}", f"{kind}.{name}"
        _check_table(tbl, kind, where, prefix, schema, required)
        out.append((tbl, where, prefix))
    return out


def _planetary(tbl: dict, prefix: str):
    """(bodies, meshes) of one ``[[planetary]]`` stage (:func:`~jaxgear.model.planetary.planetary_stage`)."""
    for sub in ("sun_mesh", "ring_mesh"):
        _check_table(_value(tbl, sub, "table", prefix), "mesh", f"[{prefix}.{sub}]", f"{prefix}.{sub}",
                     schema=EXCITATION_KEYS, required=("kbar", "dbar"))
    teeth_tables = {}
    for key in ("sun_tooth", "ring_tooth"):
        t = _value(tbl, key, "table", prefix, None)
        teeth_tables[key] = None if t is None else _tooth_values(t, f"{prefix}.{key}")
    angles = _value(tbl, "position_angles_deg", "arr", prefix, None)
    return planetary_stage(
        _value(tbl, "name", "str", prefix),
        sun=_value(tbl, "sun", "str", prefix), ring=_value(tbl, "ring", "str", prefix),
        carrier=_value(tbl, "carrier", "str", prefix), planets=_value(tbl, "planets", "int", prefix),
        teeth_sun=_value(tbl, "teeth_sun", "int", prefix),
        teeth_planet=_value(tbl, "teeth_planet", "int", prefix),
        teeth_ring=_value(tbl, "teeth_ring", "int", prefix),
        module_m=_value(tbl, "module_m", "num", prefix),
        pressure_angle_rad=_value(tbl, "pressure_angle_rad", "num", prefix),
        planet_inertia=_value(tbl, "planet_inertia", "num", prefix),
        planet_mass=_value(tbl, "planet_mass", "num", prefix, 0.0),
        half_backlash=tuple(float(b) for b in _value(tbl, "half_backlash", "pair", prefix)),
        sun_mesh=_excitation(tbl["sun_mesh"], f"{prefix}.sun_mesh"),
        ring_mesh=_excitation(tbl["ring_mesh"], f"{prefix}.ring_mesh"),
        position_angles_rad=None if angles is None else tuple(float(a) for a in np.radians(angles)),
        ring_phase=_value(tbl, "ring_phase", "num", prefix, 0.0),
        **teeth_tables,
    )


def graph_from_dict(d: dict) -> GearTrain:
    """Build and validate a :class:`GearTrain` from a graph-form configuration dict."""
    if not isinstance(d, dict):
        raise ParameterError("configuration must be a table of tables")
    for key, v in d.items():
        if key == "name":
            if not isinstance(v, str) or not (v == "" or v.isprintable()):
                raise ParameterError(f"name = {v!r}: must be a string (no line breaks or other control"
                                     " characters)")
        elif key in ARRAYS_OF_TABLES:
            continue
        elif key in SINGLE_TABLES:
            if not isinstance(v, dict):
                raise ParameterError(f"[{key}] must be a table")
        else:
            known = ", ".join(f"[[{k}]]" for k in ARRAYS_OF_TABLES) + ", " + ", ".join(
                f"[{k}]" for k in SINGLE_TABLES)
            raise ParameterError(f"unknown table or key {key!r} at the top of a gear-train file"
                                 f" (known: name, {known})")
    if "source" in d:
        check_source(d["source"])
    for key in ("motor", "damping"):
        if key not in d:
            raise ParameterError(f"missing table [{key}]")
    for key in ("motor", "load", "damping"):
        if key in d:
            _check_table(d[key], key, f"[{key}]", key)

    bodies, meshes, shafts = [], [], []
    for tbl, _, prefix in _named_entries(d, "body"):
        bodies.append(Body(tbl["name"], _value(tbl, "inertia", "num", prefix),
                           _value(tbl, "mass", "num", prefix, 0.0)))
    for tbl, _, prefix in _named_entries(d, "mesh"):
        carrier = _value(tbl, "carrier", "str", prefix, None)
        if carrier is None:
            for key in ("carrier_radius_m", "pressure_angle_rad", "internal"):
                if key in tbl:
                    raise ParameterError(f"{prefix}.{key} needs {prefix}.carrier (a planet mesh)")
        else:
            for key in ("carrier_radius_m", "pressure_angle_rad"):
                _value(tbl, key, "num", prefix)          # required for planet meshes
        meshes.append(Mesh(
            tbl["name"], _value(tbl, "bodies", "bodies", prefix), _value(tbl, "teeth", "teeth", prefix),
            jnp.asarray(_value(tbl, "base_radius_m", "pair", prefix), dtype=float),
            _value(tbl, "half_backlash", "num", prefix), _excitation(tbl, prefix),
            carrier=carrier, carrier_radius=_value(tbl, "carrier_radius_m", "num", prefix, 0.0),
            pressure_angle=_value(tbl, "pressure_angle_rad", "num", prefix, 0.0),
            internal=_value(tbl, "internal", "bool", prefix, False),
            phase=_value(tbl, "phase", "num", prefix, 0.0), tooth=_tooth(tbl, prefix)))
    for tbl, _, prefix in _named_entries(d, "shaft"):
        shafts.append(Shaft(tbl["name"], _value(tbl, "bodies", "bodies", prefix),
                            _value(tbl, "stiffness", "num", prefix),
                            _value(tbl, "damping", "num", prefix, None)))
    for tbl, _, prefix in _named_entries(d, "planetary"):
        b, m = _planetary(tbl, prefix)
        bodies += list(b)
        meshes += list(m)

    mt = d["motor"]
    torque = _value(mt, "torque", "num", "motor")
    ripple = _value(mt, "ripple", "arr", "motor", np.zeros(1))
    motor = Motor(torque=torque, ripple=ripple,
                  ripple_phase=_value(mt, "ripple_phase", "arr", "motor", None),
                  ze=_value(mt, "ze", "num", "motor", 12.0),
                  regen_torque=_value(mt, "regen_torque", "num", "motor", None),
                  t_star=_value(mt, "t_star", "num", "motor", math.inf),
                  ramp=_value(mt, "ramp", "num", "motor", 0.0),
                  ripple_map_torque=_value(mt, "ripple_map_torque", "arr", "motor", None),
                  ripple_map_ratio=_value(mt, "ripple_map_ratio", "arr", "motor", None))
    load = _value(d["load"], "body", "str", "load") if "load" in d else None
    return GearTrain(bodies, meshes, shafts, motor, _value(mt, "body", "str", "motor"), load,
                     alpha=_value(d["damping"], "alpha", "num", "damping"),
                     beta=_value(d["damping"], "beta", "num", "damping"),
                     name=d.get("name", "gear train"))


__all__ = ["graph_from_dict", "is_graph_dict"]
