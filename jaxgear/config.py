"""Drivetrain configuration files (TOML) and named parameter overrides.

A configuration is a plain dict with one table per part of the model, every value in
SI units; :func:`to_toml` / :func:`from_toml` write and read it, and
:func:`apply_overrides` changes parameters by short name (``I1=0.015``). Every path
goes through :func:`system_from_dict`, which rejects unknown or missing keys and bad
values with an error naming the key.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from ._errors import ParameterError
from .model.params import Drivetrain, MeshExcitation, Motor
from .model.presets import with_driveline_frequency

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
OPTIONAL_KEYS = {("mesh1", "load"), ("mesh2", "load")}
SCHEMA["mesh1"] = MESH_KEYS
SCHEMA["mesh2"] = MESH_KEYS
SOURCE_KEYS = {"train", "torque_nm", "damping", "fd_hz", "note"}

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
            bad = set(d[table]) - SOURCE_KEYS
            if bad:
                raise ParameterError(f"unknown key source.{sorted(bad)[0]} (known: {sorted(SOURCE_KEYS)})")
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
    if not isinstance(teeth, list) or not all(isinstance(z, int) and not isinstance(z, bool) for z in teeth):
        raise ParameterError(f"gears.teeth = {teeth!r}: must be a list of four integers")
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
        ramp=num("motor", "ramp"))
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
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if math.isnan(v):
            return "nan"
        return repr(v)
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


def read_config(path) -> Drivetrain:
    """Read and validate a TOML configuration file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise ParameterError(f"config file {str(p)!r}: {err.strerror}") from None
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"config file {str(p)!r} is not valid TOML: {err}") from None
    return system_from_dict(d)


def apply_overrides(system: Drivetrain, assignments) -> Drivetrain:
    """``system`` with ``NAME=VALUE`` assignments applied (names: :data:`SHORT_NAMES`)."""
    if not assignments:
        return system
    d = system_to_dict(system)
    fd = None
    for item in assignments:
        if "=" not in item:
            raise ParameterError(f"--set {item!r}: write NAME=VALUE")
        name, text = (s.strip() for s in item.split("=", 1))
        if name not in SHORT_NAMES:
            raise ParameterError(f"--set {item!r}: unknown parameter {name!r} "
                                 f"(known: {', '.join(SHORT_NAMES)})")
        try:
            value = float(text)
        except ValueError:
            raise ParameterError(f"--set {item!r}: {text!r} is not a number") from None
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
        out = with_driveline_frequency(out, fd)
    return out


def describe_short_names() -> str:
    """A table of the ``--set`` names, their units and meanings."""
    return "\n".join(f"  {n:13s} [{u}] {m}" for n, (_, _, _, u, m) in SHORT_NAMES.items())
