"""The paper's file form: tables ``[inertia]``, ``[gears]``, ``[backlash]``, ``[damping]``,
``[driveline]``, ``[motor]``, ``[mesh1]``, ``[mesh2]`` (and ``[source]``), SI units.

It holds one :class:`jaxgear.Drivetrain` (the paper's two-stage train, Tables 1-4):
:func:`system_to_dict` / :func:`to_toml` write it, :func:`system_from_dict` reads it
(:data:`SCHEMA` lists every key with its unit). Unknown or missing keys and values of
the wrong kind are refused with an error naming ``table.key``; the physical ranges are
:func:`jaxgear.model.params.validate`'s.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError
from ..model.params import Drivetrain, MeshExcitation, Motor
from ..model.presets import DAMPING, TRAINS, available_tables
from .toml_values import toml_value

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


def system_to_dict(system: Drivetrain, source: dict | None = None) -> dict:
    """The configuration dict of ``system`` (SI units, plain Python values)."""
    f = lambda x: float(np.asarray(x))  # noqa: E731
    lst = lambda x: [float(v) for v in np.asarray(x).ravel()]  # noqa: E731
    m = system.motor
    d = {
        "inertia": {"I1": f(system.I1), "I23": f(system.I23), "I4": f(system.I4)},
        "gears": {"teeth": list(system.teeth), "base_radius_m": lst(system.radii)},
        "backlash": {"b1": f(np.asarray(system.half_backlash)[0]), "b2": f(np.asarray(system.half_backlash)[1])},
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
            lines.append(f"{key} = {toml_value(value)}{note}")
        lines.append("")
    return "\n".join(lines)


__all__ = ["MESH_KEYS", "OPTIONAL_KEYS", "SCHEMA", "SOURCE_KEYS", "check_source", "system_from_dict",
           "system_to_dict", "to_toml"]
