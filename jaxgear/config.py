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
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._errors import ParameterError, _traced, check_nonnegative, check_positive
from .model.graph import GROUND, Body, GearTrain, Mesh, Shaft, paper_graph
from .model.params import Drivetrain, MeshExcitation, Motor, validate

#: Schema: table -> key -> (unit, comment).  Lists are per harmonic (mesh tables,
#: ripple) or per gear (teeth, radii).
SCHEMA = {
    "inertia": {
        "I1": ("kg m^2", "motor + gear g1"),
        "I23": ("kg m^2", "countershaft, gears g2 + g3"),
        "I4": ("kg m^2", "output gear g4"),
    },
    "gears": {
        "teeth": ("", "Z1..Z4"),
        "base_radius_m": ("m", "r1..r4"),
    },
    "backlash": {
        "b1": ("m", "half backlash of mesh 1 (total 2 b1)"),
        "b2": ("m", "half backlash of mesh 2"),
    },
    "damping": {
        "alpha": ("1/s", "Rayleigh mass-proportional"),
        "beta": ("s", "Rayleigh stiffness-proportional; c_j = beta kbar_j, ct = beta kt"),
    },
    "driveline": {"kt": ("N m/rad", "output driveline stiffness")},
    "motor": {
        "torque": ("N m", "mean drive torque Tbar_d"),
        "ripple": ("", "ripple ratios Ta_k / Tbar per harmonic"),
        "ripple_phase": ("rad", "ripple phases gamma_k"),
        "ze": ("", "ripple order Ze (real)"),
        "regen_torque": ("N m", "mean torque after t_star"),
        "t_star": ("s", "torque reversal instant (inf: none)"),
        "ramp": ("s", "reversal ramp time (0: step)"),
        "ripple_map_torque": ("N m", "ripple map: |T| breakpoints, ascending (optional)"),
        "ripple_map_ratio": ("", "ripple map: first-harmonic Ta/Tbar at those |T| (optional)"),
    },
}
MESH_KEYS = {
    "kbar": ("N/m", "mean mesh stiffness"),
    "kappa": ("N/m", "stiffness harmonics"),
    "phi": ("rad", "stiffness phases"),
    "dbar": ("m", "mean static deflection"),
    "delta": ("m", "static deflection harmonics"),
    "psi": ("rad", "static deflection phases"),
    "upsilon": ("m", "unloaded TE harmonics"),
    "theta": ("rad", "unloaded TE phases"),
    "load": ("N", "static mesh force at which the series hold (optional)"),
}
OPTIONAL_KEYS = {("mesh1", "load"), ("mesh2", "load"),
                 ("motor", "ripple_map_torque"), ("motor", "ripple_map_ratio")}
SCHEMA["mesh1"] = MESH_KEYS
SCHEMA["mesh2"] = MESH_KEYS
SOURCE_KEYS = {"train", "torque_nm", "damping", "fd_hz", "note"}


def check_source(source) -> None:
    """Refuse a ``[source]`` table that does not describe the paper's tables.

    ``[source]`` records where a file's parameters came from (``jaxgear config``
    writes it); nothing else reads it, so a wrong value there would pass silently.
    ``train`` must be one of the paper's trains (A, B, C), ``torque_nm`` (N m) a
    torque the paper tabulates for it (70 or 200 for A, 200 for B and C),
    ``damping`` a damping set of :data:`jaxgear.model.presets.DAMPING`, ``fd_hz`` a
    positive frequency (Hz), ``note`` a string. Errors name ``source.KEY`` and the value.
    """
    from .model.presets import DAMPING, TRAINS, available_tables

    if not isinstance(source, dict):
        raise ParameterError("[source] must be a table")
    bad = set(source) - SOURCE_KEYS
    if bad:
        raise ParameterError(f"unknown key source.{sorted(bad)[0]} in [source] (known: {sorted(SOURCE_KEYS)})")
    train = source.get("train")
    if "train" in source and not (isinstance(train, str) and train in TRAINS):
        raise ParameterError(f"source.train = {train!r}: not one of the paper's trains"
                             f" ({', '.join(TRAINS)})")
    if "torque_nm" in source:
        tq = source["torque_nm"]
        if isinstance(tq, bool) or not isinstance(tq, (int, float)) or not math.isfinite(tq):
            raise ParameterError(f"source.torque_nm = {tq!r}: must be a number (N m)")
        have = [q for t, q in available_tables() if train is None or t == train]
        if float(tq) not in have:
            raise ParameterError(f"source.torque_nm = {tq!r} N m: the paper tabulates"
                                 + (f" train {train} at" if train is not None else "")
                                 + f" {' and '.join(f'{q:g}' for q in sorted(set(have)))} N m only")
    if "damping" in source and not (isinstance(source["damping"], str) and source["damping"] in DAMPING):
        raise ParameterError(f"source.damping = {source['damping']!r}: choose one of {sorted(DAMPING)}")
    if "fd_hz" in source:
        fd = source["fd_hz"]
        if isinstance(fd, bool) or not isinstance(fd, (int, float)) or not (math.isfinite(fd) and fd > 0):
            raise ParameterError(f"source.fd_hz = {fd!r} Hz: must be a positive number")
    if "note" in source and not isinstance(source["note"], str):
        raise ParameterError(f"source.note = {source['note']!r}: must be a string")

#: Short names for ``--set NAME=VALUE``: name -> (table, key, index or None, unit, meaning).
SHORT_NAMES = {
    "I1": ("inertia", "I1", None, "kg m^2", "motor + gear g1 inertia"),
    "I23": ("inertia", "I23", None, "kg m^2", "countershaft inertia"),
    "I4": ("inertia", "I4", None, "kg m^2", "output gear inertia"),
    "ze": ("motor", "ze", None, "-", "ripple order Ze"),
    "ripple": ("motor", "ripple", 0, "-", "first-harmonic ripple ratio That"),
    "ripple_phase": ("motor", "ripple_phase", 0, "rad", "first-harmonic ripple phase"),
    "torque": ("motor", "torque", None, "N m", "mean drive torque (excitation tables stay)"),
    "regen_torque": ("motor", "regen_torque", None, "N m", "mean torque after t_star"),
    "t_star": ("motor", "t_star", None, "s", "reversal instant"),
    "ramp": ("motor", "ramp", None, "s", "reversal ramp time"),
    "b1": ("backlash", "b1", None, "m", "half backlash, mesh 1"),
    "b2": ("backlash", "b2", None, "m", "half backlash, mesh 2"),
    "alpha": ("damping", "alpha", None, "1/s", "Rayleigh alpha"),
    "beta": ("damping", "beta", None, "s", "Rayleigh beta"),
    "kt": ("driveline", "kt", None, "N m/rad", "driveline stiffness"),
    "k1": ("mesh1", "kbar", None, "N/m", "mean mesh stiffness, mesh 1"),
    "k2": ("mesh2", "kbar", None, "N/m", "mean mesh stiffness, mesh 2"),
    "d1": ("mesh1", "dbar", None, "m", "mean static deflection, mesh 1"),
    "d2": ("mesh2", "dbar", None, "m", "mean static deflection, mesh 2"),
    "fd": (None, None, None, "Hz", "driveline mode frequency: sets kt"),
}


def system_to_dict(system: Drivetrain, source: dict | None = None) -> dict:
    """The configuration dict of ``system`` (SI units, plain Python values)."""
    f = lambda x: float(np.asarray(x))  # noqa: E731
    lst = lambda x: [float(v) for v in np.asarray(x).ravel()]  # noqa: E731
    m = system.motor
    d = {
        "inertia": {"I1": f(system.I1), "I23": f(system.I23), "I4": f(system.I4)},
        "gears": {"teeth": list(system.teeth), "base_radius_m": lst(system.radii)},
        "backlash": {"b1": f(system.half_backlash[0]), "b2": f(system.half_backlash[1])},
        "damping": {"alpha": f(system.alpha), "beta": f(system.beta)},
        "driveline": {"kt": f(system.kt)},
        "motor": {"torque": f(m.torque), "ripple": lst(m.ripple),
                  "ripple_phase": lst(m.ripple_phase), "ze": f(m.ze),
                  "regen_torque": f(m.regen_torque), "t_star": f(m.t_star), "ramp": f(m.ramp)},
    }
    for key in ("ripple_map_torque", "ripple_map_ratio"):
        if getattr(m, key) is not None:
            d["motor"][key] = lst(getattr(m, key))
    for j, mesh in enumerate(system.meshes, start=1):
        d[f"mesh{j}"] = {k: (f(getattr(mesh, k)) if k in ("kbar", "dbar", "load") else lst(getattr(mesh, k)))
                         for k in MESH_KEYS if not (k == "load" and mesh.load is None)}
    if source:
        d = {"source": dict(source), **d}
    return d


def system_from_dict(d: dict) -> Drivetrain:
    """Build and validate a :class:`Drivetrain` from a configuration dict."""
    if not isinstance(d, dict):
        raise ParameterError("configuration must be a table of tables")
    for table in d:
        if table == "source":
            check_source(d[table])
            continue
        if table not in SCHEMA:
            raise ParameterError(f"unknown table [{table}] (known: {', '.join(SCHEMA)})")
        if not isinstance(d[table], dict):
            raise ParameterError(f"[{table}] must be a table")
        for key in d[table]:
            if key not in SCHEMA[table]:
                raise ParameterError(
                    f"unknown key {table}.{key} (known in [{table}]: {', '.join(SCHEMA[table])})")
    for table, keys in SCHEMA.items():
        if table not in d:
            raise ParameterError(f"missing table [{table}]")
        for key in keys:
            if key not in d[table] and (table, key) not in OPTIONAL_KEYS:
                raise ParameterError(f"missing key {table}.{key}")

    def num(table, key):
        v = d[table][key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(f"{table}.{key} = {v!r}: must be a number")
        return float(v)

    def arr(table, key):
        v = d[table][key]
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise ParameterError(f"{table}.{key} = {v!r}: must be a list of numbers")
        return np.asarray(v, dtype=float)

    teeth = d["gears"]["teeth"]
    if (not isinstance(teeth, list) or len(teeth) != 4
            or not all(isinstance(z, int) and not isinstance(z, bool) for z in teeth)):
        raise ParameterError(f"gears.teeth = {teeth!r}: must be a list of four integers (Z1..Z4)")
    if np.shape(arr("gears", "base_radius_m")) != (4,):
        raise ParameterError(f"gears.base_radius_m = {d['gears']['base_radius_m']!r}: must be a list of"
                             " four base radii r1..r4 (m)")
    meshes = tuple(
        MeshExcitation(
            kbar=num(f"mesh{j}", "kbar"), kappa=arr(f"mesh{j}", "kappa"), phi=arr(f"mesh{j}", "phi"),
            dbar=num(f"mesh{j}", "dbar"), delta=arr(f"mesh{j}", "delta"), psi=arr(f"mesh{j}", "psi"),
            upsilon=arr(f"mesh{j}", "upsilon"), theta=arr(f"mesh{j}", "theta"),
            load=num(f"mesh{j}", "load") if "load" in d[f"mesh{j}"] else None, name=f"mesh{j}")
        for j in (1, 2)
    )
    motor = Motor(
        torque=num("motor", "torque"), ripple=arr("motor", "ripple"),
        ripple_phase=arr("motor", "ripple_phase"), ze=num("motor", "ze"),
        regen_torque=num("motor", "regen_torque"), t_star=num("motor", "t_star"),
        ramp=num("motor", "ramp"),
        ripple_map_torque=arr("motor", "ripple_map_torque") if "ripple_map_torque" in d["motor"] else None,
        ripple_map_ratio=arr("motor", "ripple_map_ratio") if "ripple_map_ratio" in d["motor"] else None)
    return Drivetrain(
        I1=num("inertia", "I1"), I23=num("inertia", "I23"), I4=num("inertia", "I4"),
        radii=arr("gears", "base_radius_m"),
        half_backlash=np.array([num("backlash", "b1"), num("backlash", "b2")]),
        meshes=meshes, motor=motor, kt=num("driveline", "kt"),
        alpha=num("damping", "alpha"), beta=num("damping", "beta"), teeth=teeth)


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _float_text(v)          # 15 significant digits where that is float noise only
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def to_toml(d: dict) -> str:
    """TOML text of a configuration dict, with the unit of every key as a comment."""
    lines = ["# jaxgear drivetrain configuration: SI units throughout.",
             "# Edit values and pass it back with --config FILE. Unknown keys are errors.", ""]
    for table, body in d.items():
        lines.append(f"[{table}]")
        schema = SCHEMA.get(table, {})
        for key, value in body.items():
            unit, meaning = schema.get(key, ("", ""))
            note = "  # " + ", ".join(x for x in (unit, meaning) if x) if (unit or meaning) else ""
            lines.append(f"{key} = {_toml_value(value)}{note}")
        lines.append("")
    return "\n".join(lines)


# ==== graph form ===========================================================================
#: Mesh excitation keys of a graph [[mesh]] or a [planetary.sun_mesh] / [planetary.ring_mesh]:
#: key -> (kind, unit, comment). kind: num, arr (list of numbers, per harmonic).
_EXC_KEYS = {
    "kbar": ("num", "N/m", "mean mesh stiffness"),
    "kappa": ("arr", "N/m", "stiffness harmonics"),
    "phi": ("arr", "rad", "stiffness phases"),
    "dbar": ("num", "m", "mean loaded static deflection"),
    "delta": ("arr", "m", "static deflection harmonics"),
    "psi": ("arr", "rad", "static deflection phases"),
    "upsilon": ("arr", "m", "unloaded TE harmonics"),
    "theta": ("arr", "rad", "unloaded TE phases"),
    "load": ("num", "N", "mesh force at which the series hold (default: static force at motor.torque)"),
}

#: Tooth table of a graph [[mesh]] (``[mesh.tooth]``, right after its [[mesh]] entry): the
#: geometry and material of :class:`jaxgear.contact.ltca.GearPair` (teeth: the mesh's
#: ``teeth``) and the micro-geometry of :class:`jaxgear.contact.ltca.Modifications`, for the
#: tooth contact model (:func:`jaxgear.contact.tooth_tables.mesh_pairs`). key -> (kind,
#: unit, comment); pairs follow the mesh's bodies: (pinion = driver, gear = driven), or
#: (ring, planet) on an internal mesh, where the ring's tip radius is its inner radius,
#: its root radius the outer one and its bore radius the outer radius of its rim.
TOOTH_KEYS = {
    "module_m": ("num", "m", "transverse module m_t"),
    "pressure_angle_rad": ("num", "rad", "transverse pressure angle alpha_t (reference circle)"),
    "helix_angle_rad": ("num", "rad", "helix angle beta (reference circle; 0: spur)"),
    "tip_radius_m": ("pair", "m", "tip radii r_a, pinion and gear"),
    "root_radius_m": ("pair", "m", "root radii r_f, pinion and gear"),
    "tooth_thickness_m": ("pair", "m", "transverse tooth thickness at the reference circle"),
    "face_width_m": ("num", "m", "common face width b"),
    "center_distance_m": ("num", "m", "operating centre distance a"),
    "bore_radius_m": ("pair", "m", "radii at which the gear bodies are held (default r_f / 2; a ring:"
                      " its rim's outer radius, default 1.5 r_f)"),
    "young_pa": ("num", "Pa", "Young's modulus, both gears (default 206e9)"),
    "poisson": ("num", "", "Poisson's ratio, both gears (default 0.3)"),
    "stiffness_scale": ("num", "", "calibration factor on the slice stiffness (default 1)"),
    "profile_crown_m": ("num", "m", "profile crown, pinion + gear"),
    "lead_crown_m": ("num", "m", "lead crown, pinion + gear"),
    "tip_relief_m": ("num", "m", "tip relief at each tip, pinion + gear"),
    "tip_relief_length_m": ("num", "m", "roll length of each relief zone (default: the single-pair zone)"),
    "tip_relief_shape": ("str", "", "'linear' or 'parabolic' (default 'linear')"),
}
_TOOTH_REQUIRED = ("module_m", "pressure_angle_rad", "helix_angle_rad", "tip_radius_m", "root_radius_m",
                   "tooth_thickness_m", "face_width_m", "center_distance_m", "profile_crown_m",
                   "lead_crown_m", "tip_relief_m")
_TOOTH_NONNEGATIVE = ("helix_angle_rad", "profile_crown_m", "lead_crown_m", "tip_relief_m")
_TOOTH_SHAPES = ("linear", "parabolic")

#: Graph-form schema: table -> key -> (kind, unit, comment). Kinds: str, num, arr (list of
#: numbers; a single number is a list of one), int, bool, bodies (two names), teeth (two
#: integers), pair (two numbers), table (a sub-table: _EXC_KEYS, or TOOTH_KEYS for tooth).
GRAPH_SCHEMA = {
    "body": {
        "name": ("str", "", ""),
        "inertia": ("num", "kg m^2", "polar inertia about the axis"),
        "mass": ("num", "kg", "mass; a planet's orbit adds mass r_c^2 to its carrier (default 0)"),
    },
    "mesh": {
        "name": ("str", "", ""),
        "bodies": ("bodies", "", "driver, driven (planet meshes: sun or ring, planet); 'ground' = held"),
        "teeth": ("teeth", "", "Z driver, Z driven"),
        "base_radius_m": ("pair", "m", "base radii, driver and driven"),
        "half_backlash": ("num", "m", "half of the total backlash along the line of action"),
        **_EXC_KEYS,
        "phase": ("num", "mesh periods", "mesh phase gamma (default 0)"),
        "carrier": ("str", "", "carrier body of a planet mesh ('ground' = held)"),
        "carrier_radius_m": ("num", "m", "planet-centre radius r_c (planet meshes)"),
        "pressure_angle_rad": ("num", "rad", "operating pressure angle (planet meshes)"),
        "internal": ("bool", "", "true for a ring (internal gear) mesh"),
        "tooth": ("table", "", "tooth geometry and micro-geometry for the contact model"
                  " ([mesh.tooth], TOOTH_KEYS; external meshes only)"),
    },
    "shaft": {
        "name": ("str", "", ""),
        "bodies": ("bodies", "", "the two bodies; the second may be 'ground'"),
        "stiffness": ("num", "N m/rad", "torsional stiffness"),
        "damping": ("num", "N m s/rad", "torsional damping (default beta * stiffness)"),
    },
    "planetary": {
        "name": ("str", "", "stage name: planets NAME.pN, meshes NAME.spN and NAME.rpN"),
        "sun": ("str", "", "sun body ('ground' = held)"),
        "ring": ("str", "", "ring body ('ground' = held)"),
        "carrier": ("str", "", "carrier body ('ground' = held)"),
        "planets": ("int", "", "number of planets"),
        "teeth_sun": ("int", "", "Zs"),
        "teeth_planet": ("int", "", "Zp"),
        "teeth_ring": ("int", "", "Zr = Zs + 2 Zp"),
        "module_m": ("num", "m", "transverse module"),
        "pressure_angle_rad": ("num", "rad", "transverse pressure angle"),
        "planet_inertia": ("num", "kg m^2", "inertia of one planet"),
        "planet_mass": ("num", "kg", "mass of one planet (default 0)"),
        "half_backlash": ("pair", "m", "half backlash of the sun-planet, ring-planet meshes"),
        "position_angles_deg": ("arr", "deg", "planet positions (default equally spaced)"),
        "ring_phase": ("num", "mesh periods", "ring-planet mesh phase relative to sun-planet (default 0)"),
        "sun_mesh": ("table", "", "excitation of each sun-planet mesh"),
        "ring_mesh": ("table", "", "excitation of each ring-planet mesh"),
        "sun_tooth": ("table", "", "tooth geometry of each sun-planet mesh for the contact model"
                      " ([planetary.sun_tooth], TOOTH_KEYS; pinion = sun, gear = planet; optional)"),
        "ring_tooth": ("table", "", "tooth geometry of each ring-planet mesh for the contact model"
                       " ([planetary.ring_tooth], TOOTH_KEYS; pairs [ring, planet], the ring's tip"
                       " radius its inner one; optional)"),
    },
    "motor": {
        "body": ("str", "", "body the motor drives"),
        "torque": ("num", "N m", "mean drive torque Tbar_d"),
        "ripple": ("arr", "", "ripple ratios Ta_k / Tbar per harmonic (default [0])"),
        "ripple_phase": ("arr", "rad", "ripple phases gamma_k (default 0)"),
        "ze": ("num", "", "ripple order Ze (real; default 12)"),
        "regen_torque": ("num", "N m", "mean torque after t_star (default torque)"),
        "t_star": ("num", "s", "torque reversal instant (inf: none; default inf)"),
        "ramp": ("num", "s", "reversal ramp time (0: step; default 0)"),
        "ripple_map_torque": ("arr", "N m", "ripple map: |T| breakpoints, ascending (optional)"),
        "ripple_map_ratio": ("arr", "", "ripple map: first-harmonic Ta/Tbar at those |T| (optional)"),
    },
    "load": {"body": ("str", "", "body that takes the balanced mean output torque (drive-mode model)")},
    "damping": {
        "alpha": ("num", "1/s", "Rayleigh mass-proportional"),
        "beta": ("num", "s", "Rayleigh stiffness-proportional; mesh c = beta kbar, shaft c = beta k"),
    },
}
_GRAPH_REQUIRED = {
    "body": ("name", "inertia"),
    "mesh": ("name", "bodies", "teeth", "base_radius_m", "half_backlash", "kbar", "dbar"),
    "shaft": ("name", "bodies", "stiffness"),
    "planetary": ("name", "sun", "ring", "carrier", "planets", "teeth_sun", "teeth_planet", "teeth_ring",
                  "module_m", "pressure_angle_rad", "planet_inertia", "half_backlash", "sun_mesh",
                  "ring_mesh"),
    "motor": ("body", "torque"),
    "load": ("body",),
    "damping": ("alpha", "beta"),
}
_ARRAYS_OF_TABLES = ("body", "mesh", "shaft", "planetary")
_SINGLE_TABLES = ("motor", "load", "damping", "source")
_MISSING = object()


def is_graph_dict(d: dict) -> bool:
    """True when the configuration dict is in graph form (any [[body]], [[mesh]], ...)."""
    return isinstance(d, dict) and any(k in d for k in _ARRAYS_OF_TABLES)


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
    required = _GRAPH_REQUIRED.get(kind, ()) if required is None else required
    for key in tbl:
        if key not in schema:
            close = difflib.get_close_matches(str(key), list(schema), n=1, cutoff=0.6)
            raise ParameterError(f"unknown key {prefix}.{key} in {where} (known keys of {where}: "
                                 f"{', '.join(schema)})" + (f"; did you mean {close[0]}?" if close else ""))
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
    _check_table(t, "mesh", f"[{tp}]", tp, schema=TOOTH_KEYS, required=_TOOTH_REQUIRED)
    out = []
    for key, (kind, unit, _) in TOOTH_KEYS.items():
        if key not in t:
            continue
        v = _value(t, key, kind, tp)
        name = f"{tp}.{key}"
        if kind == "str":
            if v not in _TOOTH_SHAPES:
                raise ParameterError(f"{name} = {v!r}: choose {' or '.join(repr(x) for x in _TOOTH_SHAPES)}")
            out.append((key, v))
            continue
        (check_nonnegative if key in _TOOTH_NONNEGATIVE else check_positive)(name, v, unit)
        if key == "poisson" and v >= 0.5:
            raise ParameterError(f"{name} = {v}: must be below 0.5")
        out.append((key, tuple(float(x) for x in v) if kind == "pair" else float(v)))
    return tuple(out)


def _named_entries(d: dict, kind: str):
    """(table, where, prefix) for each entry of the array of tables ``[[kind]]``."""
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
        _check_table(tbl, kind, where, prefix)
        out.append((tbl, where, prefix))
    return out


def _planetary(tbl: dict, where: str, prefix: str):
    try:
        from .model.planetary import planetary_stage
    except ImportError:
        raise ParameterError(f"{where}: [[planetary]] needs jaxgear.model.planetary, which this"
                             " installation lacks; write the planet meshes as [[mesh]] tables") from None
    for sub in ("sun_mesh", "ring_mesh"):
        _check_table(_value(tbl, sub, "table", prefix), "mesh", f"[{prefix}.{sub}]", f"{prefix}.{sub}",
                     schema=_EXC_KEYS, required=("kbar", "dbar"))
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
        elif key in _ARRAYS_OF_TABLES:
            continue
        elif key in _SINGLE_TABLES:
            if not isinstance(v, dict):
                raise ParameterError(f"[{key}] must be a table")
        else:
            known = ", ".join(f"[[{k}]]" for k in _ARRAYS_OF_TABLES) + ", " + ", ".join(
                f"[{k}]" for k in _SINGLE_TABLES)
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
    for tbl, where, prefix in _named_entries(d, "planetary"):
        b, m = _planetary(tbl, where, prefix)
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


def config_from_dict(d: dict):
    """A :class:`GearTrain` (graph form) or the paper's :class:`Drivetrain` from a dict,
    validated as a whole (:func:`jaxgear.model.params.validate`: physical ranges too)."""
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


# ---- graph writer ------------------------------------------------------------------------
def _float_text(v) -> str:
    """Text of ``v``: rounded to 15 significant digits where that moves it by at most one
    unit in the last place (float noise: 0.338e-3 / 2 -> 0.000169, not
    0.00016900000000000002), else the shortest text that reads back exactly."""
    v = float(np.asarray(v))
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if math.isnan(v):
        return "nan"
    short = float(f"{v:.15g}")
    if abs(short - v) <= math.ulp(v):
        return repr(short)
    return repr(v)


def _graph_value(v) -> str:
    if isinstance(v, (str, bool, int)) and not isinstance(v, np.generic):
        return _toml_value(v)
    if isinstance(v, (list, tuple)) and all(isinstance(x, (str, int)) and not isinstance(x, bool)
                                            for x in v):
        return _toml_value(list(v))
    a = np.asarray(v)
    if a.ndim == 0:
        return _float_text(a)
    return "[" + ", ".join(_float_text(x) for x in a.ravel()) + "]"


def _key_line(kind: str, key: str, value, schema=None) -> str:
    _, unit, meaning = (GRAPH_SCHEMA[kind] if schema is None else schema)[key]
    note = ", ".join(x for x in (unit, meaning) if x)
    return f"{key} = {_graph_value(value)}" + (f"  # {note}" if note else "")


def _excitation_lines(exc: MeshExcitation, kind="mesh", schema=None):
    lines = [_key_line(kind, "kbar", exc.kbar, schema), _key_line(kind, "kappa", exc.kappa, schema),
             _key_line(kind, "phi", exc.phi, schema), _key_line(kind, "dbar", exc.dbar, schema),
             _key_line(kind, "delta", exc.delta, schema), _key_line(kind, "psi", exc.psi, schema),
             _key_line(kind, "upsilon", exc.upsilon, schema), _key_line(kind, "theta", exc.theta, schema)]
    if exc.load is not None:
        lines.append(_key_line(kind, "load", exc.load, schema))
    return lines


def _tooth_line(key: str, value) -> str:
    """One ``[mesh.tooth]`` line; floats in full (shortest exact text), since the table
    is static: a round trip must give the same values bit for bit."""
    def text(v):
        if isinstance(v, str):
            return _toml_value(v)
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(text(x) for x in v) + "]"
        v = float(v)
        return _float_text(v) if not math.isfinite(v) else repr(v)

    _, unit, meaning = TOOTH_KEYS.get(key, ("", "", ""))
    note = ", ".join(x for x in (unit, meaning) if x)
    return f"{key} = {text(value)}" + (f"  # {note}" if note else "")


def graph_to_toml(train, source: dict | None = None, header: str | None = None) -> str:
    """TOML text of a :class:`GearTrain` (a Drivetrain is converted) in graph form.

    Every leaf is written (planetary stages as their bodies and meshes); a float is
    rounded to 15 significant digits where that only removes float noise (at most one
    unit in the last place), else written in full, so :func:`parse_config` of the
    text gives the same leaves (to 1e-15 relative). ``source`` becomes a ``[source]``
    table; ``header`` lines are written as comments at the top.
    """
    from .model.graph import as_train

    train = as_train(train)
    lines = []
    if header:
        lines += [f"# {h}".rstrip() for h in header.splitlines()]
    lines += ["# jaxgear gear train, graph form. SI units: kg m^2, kg, m, N/m, N m/rad, N m, rad, s.",
              "# Use it with --config FILE. Unknown keys are errors. --set takes dotted names",
              "# (body.NAME.inertia, mesh.NAME.kbar, ...): `jaxgear config --names --config FILE`.",
              "", f"name = {_toml_value(train.name)}", ""]
    if source:
        lines.append("[source]")
        lines += [f"{k} = {_graph_value(v)}" for k, v in source.items()]
        lines.append("")
    m = train.motor
    lines += ["[motor]", _key_line("motor", "body", train.motor_body),
              _key_line("motor", "torque", m.torque), _key_line("motor", "ripple", m.ripple),
              _key_line("motor", "ripple_phase", m.ripple_phase), _key_line("motor", "ze", m.ze),
              _key_line("motor", "regen_torque", m.regen_torque),
              _key_line("motor", "t_star", m.t_star), _key_line("motor", "ramp", m.ramp)]
    lines += [_key_line("motor", key, getattr(m, key))
              for key in ("ripple_map_torque", "ripple_map_ratio") if getattr(m, key) is not None]
    lines.append("")
    if train.load_body is not None:
        lines += ["[load]", _key_line("load", "body", train.load_body), ""]
    lines += ["[damping]", _key_line("damping", "alpha", train.alpha),
              _key_line("damping", "beta", train.beta), ""]
    for b in train.bodies:
        lines += ["[[body]]", _key_line("body", "name", b.name), _key_line("body", "inertia", b.inertia)]
        if float(np.asarray(b.mass)) != 0.0:
            lines.append(_key_line("body", "mass", b.mass))
        lines.append("")
    for me in train.meshes:
        lines += ["[[mesh]]", _key_line("mesh", "name", me.name),
                  _key_line("mesh", "bodies", list(me.bodies)), _key_line("mesh", "teeth", list(me.teeth)),
                  _key_line("mesh", "base_radius_m", me.base_radius),
                  _key_line("mesh", "half_backlash", me.half_backlash)]
        lines += _excitation_lines(me.excitation)
        if float(np.asarray(me.phase)) != 0.0:
            lines.append(_key_line("mesh", "phase", me.phase))
        if me.carrier is not None:
            lines += [_key_line("mesh", "carrier", me.carrier),
                      _key_line("mesh", "carrier_radius_m", me.carrier_radius),
                      _key_line("mesh", "pressure_angle_rad", me.pressure_angle),
                      _key_line("mesh", "internal", bool(me.internal))]
        if me.tooth is not None:
            lines += ["[mesh.tooth]"] + [_tooth_line(k, v) for k, v in me.tooth]
        lines.append("")
    for s in train.shafts:
        lines += ["[[shaft]]", _key_line("shaft", "name", s.name), _key_line("shaft", "bodies", list(s.bodies)),
                  _key_line("shaft", "stiffness", s.stiffness)]
        if s.damping is not None:
            lines.append(_key_line("shaft", "damping", s.damping))
        lines.append("")
    return "\n".join(lines)


def paper_graph_toml(train: str = "A", torque: float = 200.0, damping: str = "steady",
                     fd_hz: float | None = None) -> str:
    """The paper's train (Tables 1-4) in graph form: bodies g1, g23, g4, meshes m1, m2,
    shaft ``driveline`` to ground, motor on g1, load on g4."""
    from .model.presets import DRIVELINE_FREQUENCY_HZ, paper_train

    fd = DRIVELINE_FREQUENCY_HZ if fd_hz is None else fd_hz
    system = paper_train(train, torque, damping=damping, fd_hz=fd)
    source = {"train": str(train).upper(), "torque_nm": float(torque), "damping": damping, "fd_hz": float(fd)}
    return graph_to_toml(paper_graph(system), source)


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


# ---- overrides -----------------------------------------------------------------------------
def _parse_assignment(item: str):
    if not isinstance(item, str) or "=" not in item:
        raise ParameterError(f"--set {item!r}: write NAME=VALUE")
    name, text = (s.strip() for s in item.split("=", 1))
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"--set {item!r}: {text!r} is not a number") from None
    return name, value


def _paper_short_name(name: str):
    """The paper-form short name of a dotted name of the paper's graph, or None."""
    from .model.paths import SHORT_NAMES as DOTTED

    if name in SHORT_NAMES:
        return name
    inverse = {d: s for s, d in DOTTED.items() if s in SHORT_NAMES}
    inverse.update({"motor.ripple": "ripple", "motor.ripple_phase": "ripple_phase"})
    return inverse.get(name)


def apply_overrides(system, assignments):
    """``system`` with ``NAME=VALUE`` assignments applied, in order (SI units).

    The paper's Drivetrain takes the short names of :data:`SHORT_NAMES` (and the
    dotted names they stand for: ``body.g1.inertia`` = ``I1``); any other dotted name
    of its graph turns it into its :class:`GearTrain` first. A GearTrain takes dotted
    names and the short names that resolve on it (:mod:`jaxgear.model.paths`), plus
    ``fd`` (Hz): the stiffness of its one shaft to ground that puts the lowest mode
    of the general model at fd. Nothing changes unless every assignment is valid.

    The result is validated as a whole (:func:`jaxgear.model.params.validate`): the
    same checks and physical ranges as building it from a file or the API
    (docs/model.md, Validity ranges), with the same message: a command-line option
    (``--ripple X`` is ``ripple=X``), ``--set``, a file and a constructor all word one
    bad value alike, naming the field (``motor.torque = ... N m: ...``).
    """
    if not assignments:
        return system
    parsed = [(item, *_parse_assignment(item)) for item in assignments]
    if isinstance(system, Drivetrain):
        short = [_paper_short_name(name) for _, name, _ in parsed]
        if all(s is not None for s in short):
            _check_dotted_on_graph(system, parsed)
            return _apply_short(system, [(item, s, v) for (item, _, v), s in zip(parsed, short)])
        system = paper_graph(system)
    from .model.paths import set_value

    fd = None
    for item, name, value in parsed:
        if name == "fd":
            fd = (item, value)
            continue
        try:
            system = set_value(system, name, value)
        except ParameterError as err:
            raise _naming(item, system, name, err) from None
    if fd is not None:
        system = with_ground_shaft_frequency(system, fd[1])
    return validate(system)


def _naming(item: str, system, name: str, err: ParameterError) -> ParameterError:
    """``err`` as is when it starts with the parameter ``name`` stands for (as every
    route words it: CLI option, --set, file, API), else prefixed with ``--set 'item'``."""
    from .model.paths import names_field, resolve_name

    try:
        dotted = resolve_name(system, name)
    except ParameterError:
        dotted = None
    if dotted is not None and names_field(str(err), dotted):
        return err
    return ParameterError(f"--set {item!r}: {err}")


def _check_dotted_on_graph(system: Drivetrain, parsed) -> None:
    """Errors for dotted names on a Drivetrain name the dotted name the user wrote."""
    from .model.paths import set_value

    if all(name in SHORT_NAMES for _, name, _ in parsed):
        return
    train = paper_graph(system)
    for item, name, value in parsed:
        if name == "fd":
            continue
        try:
            train = set_value(train, name, value)
        except ParameterError as err:
            if name in SHORT_NAMES:
                return                      # the paper-form path words its own error
            raise _naming(item, train, name, err) from None


def _apply_short(system: Drivetrain, parsed) -> Drivetrain:
    d = system_to_dict(system)
    fd = None
    for item, name, value in parsed:
        table, key, index, unit, _ = SHORT_NAMES[name]
        if name == "fd":
            fd = value
            continue
        if index is None:
            d[table][key] = value
        else:
            d[table][key][index] = value
    out = system_from_dict(d)
    if fd is not None:
        # the graph's route, with its checks of fd: the same kt as with_driveline_frequency
        kt = with_ground_shaft_frequency(paper_graph(out), fd).shafts[0].stiffness
        out = eqx.tree_at(lambda s: s.kt, out, kt)
    return validate(out)


#: Lowest driveline mode frequency ``fd`` (Hz) taken (docs/model.md, "Validity ranges"):
#: a period of 1000 s is no drivetrain's, and far below it the stiffness underflows.
MIN_FD_HZ = 1e-3


def with_ground_shaft_frequency(train: GearTrain, fd_hz: float, *, iterations=60, rtol=1e-12) -> GearTrain:
    """``train`` with the stiffness of its one shaft to ground set so that the lowest
    mode of the general model is at ``fd_hz`` (Hz); fixed point ``k <- k (fd / f1)^2``."""
    from .model.mechanics import lowest_mode_stiffness, natural_frequencies_hz
    from .model.params import MAX_SHAFT_STIFFNESS
    from .model.paths import get_value, set_value

    if not np.isfinite(fd_hz) or fd_hz <= 0:
        raise ParameterError(f"fd = {fd_hz} Hz: must be finite and positive")
    grounds = [s for s in train.shafts if s.bodies[1] == GROUND]
    if len(grounds) != 1:
        raise ParameterError(f"fd = {fd_hz} Hz: needs exactly one shaft to ground, this train has"
                             f" {len(grounds)}; set shaft.NAME.stiffness instead")
    name = f"shaft.{grounds[0].name}.stiffness"
    # the highest the lowest mode reaches: with the stiffest shaft accepted (the gear modes
    # bound it); the fixed point below cannot reach fd beyond it
    top = float(np.asarray(natural_frequencies_hz(set_value(train, name, MAX_SHAFT_STIFFNESS), 3))[0])
    if not fd_hz < top:
        raise ParameterError(f"fd = {fd_hz!r} Hz: above {top:.6g} Hz, the lowest mode of the general"
                             f" model with {name} at its largest, {MAX_SHAFT_STIFFNESS:g} N m/rad (the"
                             " gear modes bound the driveline mode)")
    if fd_hz < MIN_FD_HZ:
        raise ParameterError(f"fd = {fd_hz!r} Hz: below {MIN_FD_HZ:g} Hz (a driveline mode of a period"
                             " over a quarter of an hour); is the unit Hz?")
    k = float(np.asarray(get_value(train, name)))
    try:
        new = lowest_mode_stiffness(lambda v: set_value(train, name, v), k, fd_hz,
                                    iterations=iterations, rtol=rtol)
    except (ZeroDivisionError, FloatingPointError, OverflowError, np.linalg.LinAlgError):
        new = None
    if new is None or not np.isfinite(new) or new <= 0:
        raise ParameterError(f"fd = {fd_hz!r} Hz: {name} did not converge; the lowest"
                             " mode may not be the driveline's")
    try:
        return set_value(train, name, new)
    except ParameterError as err:
        raise ParameterError(f"fd = {fd_hz!r} Hz: {err}") from None


def describe_short_names() -> str:
    """A table of the ``--set`` names, their units and meanings."""
    return "\n".join(f"  {n:13s} [{u}] {m}" for n, (_, _, _, u, m) in SHORT_NAMES.items())


def describe_names(system) -> str:
    """The ``--set`` names of ``system``: short names (Drivetrain) or dotted names (graph)."""
    from .model.paths import describe_names as dotted

    if isinstance(system, Drivetrain):
        return ("Short names (SI units):\n" + describe_short_names()
                + "\nDotted names of the same train in graph form:\n" + dotted(paper_graph(system)))
    text = "Dotted names (SI units):\n" + dotted(system)
    if sum(s.bodies[1] == GROUND for s in system.shafts) == 1:
        text += f"\n  {'fd':34s} [Hz] lowest general-model mode: sets the stiffness of the shaft to ground"
    return text
