"""Reading the coupled file form: shafts of Timoshenko elements, gears and discs on their
nodes, bearings and meshes in three dimensions, to a
:class:`jaxgear.model.coupled.CoupledTrain` (docs/coupled.md, section 6).

A file with a ``[[rotor]]`` table is in this form. A top-level ``modal_cutoff_hz`` sets the
highest structure mode the time integration keeps (default 20 kHz,
:mod:`jaxgear.model.coupled.form`). Every key is checked against
:data:`ROTOR_SCHEMA` (an unknown key is refused with the closest known one), every value's
kind and every reference: a gear or bearing on a shaft that does not exist or on a node
off its shaft, a mesh of bodies that are not gears, a shaft with no bearing. SI units
throughout (m, kg, kg m^2, Pa, N/m, N m/rad, N s/m, rad, N m).
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .._text import did_you_mean
from ..model.coupled import Bearing, CoupledTrain, Disc, Gear, GearMesh, Material, ShaftLine
from ..model.coupled.parts import BEARING_TERMS
from ..model.coupled.train import DEFAULT_CUTOFF_HZ
from ..model.params import Motor
from .graph_schema import EXCITATION_KEYS
from .graph_toml import _check_table, _excitation, _named_entries, _value
from .paper_toml import check_source

_BODY = {"name": ("str", "", "unique name"), "rotor": ("str", "", "the shaft it sits on"),
         "node": ("int", "", "node index on that shaft (0 = first station)"),
         "mass": ("num", "kg", "mass"), "polar": ("num", "kg m^2", "polar inertia about the axis"),
         "diametral": ("num", "kg m^2", "inertia about a diameter")}

#: The tables of the coupled form: table -> key -> (kind, unit, meaning).
ROTOR_SCHEMA = {
    "material": {"name": ("str", "", "unique name"), "density": ("num", "kg/m^3", "density rho"),
                 "young": ("num", "Pa", "Young's modulus E"), "shear": ("num", "Pa", "shear modulus G")},
    "rotor": {"name": ("str", "", "unique name"),
              "stations_m": ("arr", "m", "node positions along the axis, ascending"),
              "outer_diameter_m": ("arr", "m", "outer diameter per element (one number: all)"),
              "inner_diameter_m": ("arr", "m", "inner diameter per element (default 0: solid)"),
              "material": ("names", "", "material name, or one per element"),
              "position_m": ("pair", "m", "(x, y) of the axis in the housing"),
              "z0_m": ("num", "m", "axial position of the first station's origin (default 0)")},
    "disc": dict(_BODY),
    "gear": {**_BODY, "teeth": ("int", "", "number of teeth"),
             "base_radius_m": ("num", "m", "base radius r_b (or give module_m and pressure_angle_rad)"),
             "module_m": ("num", "m", "transverse module: r_b = m Z cos(alpha_t) / 2"),
             "pressure_angle_rad": ("num", "rad", "transverse pressure angle for r_b from module_m"),
             "internal": ("bool", "", "true for a ring (internal teeth; default false)")},
    "bearing": {"name": ("str", "", "unique name"), "rotor": ("str", "", "the shaft it holds"),
                "node": ("int", "", "node index on that shaft"),
                **{f"k{t}": ("num", u, f"stiffness {t}") for t, (_, u) in BEARING_TERMS.items()},
                **{f"c{t}": ("num", u.replace("N/m", "N s/m").replace("N m/rad", "N m s/rad"), f"damping {t}")
                   for t, (_, u) in BEARING_TERMS.items()},
                "stiffness_matrix": ("matrix", "SI", "full 6 x 6 stiffness over (x, y, z, tx, ty, phi)"),
                "damping_matrix": ("matrix", "SI", "full 6 x 6 damping")},
    "mesh": {"name": ("str", "", "unique name"), "gears": ("bodies", "", "[driver, driven] gear names"),
             "half_backlash": ("num", "m", "half backlash b along the transverse line of action"),
             "pressure_angle_rad": ("num", "rad", "transverse operating pressure angle"),
             "helix_angle_rad": ("num", "rad", "base helix angle (0: spur)"),
             "hand": ("str", "", "hand of the driver's helix: right or left"),
             "phase": ("num", "", "mesh phase in mesh periods (planet meshes; default 0)"),
             **EXCITATION_KEYS},
    "motor": {"body": ("str", "", "gear or disc the motor drives"), "torque": ("num", "N m", "mean torque"),
              "ripple": ("arr", "", "ripple ratios per harmonic"), "ripple_phase": ("arr", "rad", "ripple phases"),
              "ze": ("num", "", "ripple order")},
    "load": {"body": ("str", "", "gear or disc that takes the balanced output torque"),
             "driveline_stiffness": ("num", "N m/rad", "the general model's driveline from the load body"
                                     " to the vehicle (transients; optional)")},
    "damping": {"alpha": ("num", "1/s", "Rayleigh mass-proportional"),
                "beta": ("num", "s", "Rayleigh stiffness-proportional (shafts and meshes)")},
}

_REQUIRED = {
    "material": ("name", "density", "young", "shear"),
    "rotor": ("name", "stations_m", "outer_diameter_m", "material", "position_m"),
    "disc": ("name", "rotor", "node", "mass", "polar", "diametral"),
    "gear": ("name", "rotor", "node", "mass", "polar", "diametral", "teeth"),
    "bearing": ("name", "rotor", "node"),
    "mesh": ("name", "gears", "pressure_angle_rad", "kbar", "dbar"),
    "motor": ("body", "torque"),
    "load": ("body",),
    "damping": (),
}
_ARRAYS = ("material", "rotor", "disc", "gear", "bearing", "mesh")
_SINGLE = ("motor", "load", "damping")


def is_rotor_dict(d: dict) -> bool:
    """True when the configuration dict is in the coupled form (it has [[rotor]])."""
    return isinstance(d, dict) and "rotor" in d


def _names(tbl, key, prefix):
    """A material name, or a list of them."""
    v = tbl.get(key)
    if isinstance(v, str):
        return v
    if isinstance(v, list) and v and all(isinstance(x, str) for x in v):
        return tuple(v)
    raise ParameterError(f"{prefix}.{key} = {v!r}: must be a material name or a list of names")


def _matrix(tbl, key, prefix):
    """A 6 x 6 matrix over (x, y, z, tx, ty, phi), or None when absent."""
    if key not in tbl:
        return None
    v = tbl[key]
    a = np.asarray(v, dtype=float) if isinstance(v, list) else None
    if a is None or a.shape != (6, 6):
        raise ParameterError(f"{prefix}.{key}: must be 6 rows of 6 numbers over (x, y, z, tx, ty, phi)")
    return a


def _entries(d, kind):
    """(table, prefix) for each entry of ``[[kind]]``, checked against :data:`ROTOR_SCHEMA`."""
    return [(tbl, prefix) for tbl, _, prefix in
            _named_entries(d, kind, schema=ROTOR_SCHEMA[kind], required=_REQUIRED[kind])]


def _per_element(v, n_el, prefix, key):
    v = np.atleast_1d(np.asarray(v, dtype=float))
    if v.size == 1:
        return np.full(n_el, v[0])
    if v.size != n_el:
        raise ParameterError(f"{prefix}.{key} has {v.size} values: need one per element ({n_el}) or one for all")
    return v


def rotor_from_dict(d: dict) -> CoupledTrain:
    """Build and validate a :class:`CoupledTrain` from a coupled-form configuration dict."""
    if not isinstance(d, dict):
        raise ParameterError("configuration must be a table of tables")
    for key, v in d.items():
        if key in ("name", "source", "modal_cutoff_hz") or key in _ARRAYS:
            continue
        if key in _SINGLE:
            if not isinstance(v, dict):
                raise ParameterError(f"[{key}] must be a table")
            _check_table(v, key, f"[{key}]", key, schema=ROTOR_SCHEMA[key], required=_REQUIRED[key])
            continue
        known = ", ".join([f"[[{k}]]" for k in _ARRAYS] + [f"[{k}]" for k in _SINGLE])
        hint = did_you_mean(key, list(_ARRAYS) + list(_SINGLE))
        raise ParameterError(f"unknown table or key {key!r} at the top of a coupled gear-train file"
                             f" (known: name, source, modal_cutoff_hz, {known})" + (f"; {hint}" if hint else ""))
    if "source" in d:
        check_source(d["source"])
    if "motor" not in d:
        raise ParameterError("missing table [motor] (body = the gear or disc the motor drives, torque in N m)")

    materials = {}
    for tbl, p in _entries(d, "material"):
        materials[tbl["name"]] = Material(tbl["name"], _value(tbl, "density", "num", p),
                                          _value(tbl, "young", "num", p), _value(tbl, "shear", "num", p))
    rotors = []
    for tbl, p in _entries(d, "rotor"):
        st = _value(tbl, "stations_m", "arr", p)
        n_el = max(st.size - 1, 1)
        names = _names(tbl, "material", p)
        names = (names,) * n_el if isinstance(names, str) else names
        for m in names:
            if m not in materials:
                hint = did_you_mean(m, list(materials))
                raise ParameterError(f"{p}.material = {m!r}: no [[material]] of that name (materials:"
                                     f" {', '.join(materials) or 'none'})" + (f"; {hint}" if hint else ""))
        if len(names) != n_el:
            raise ParameterError(f"{p}.material has {len(names)} names: need one or one per element ({n_el})")
        mats = tuple(materials[m] for m in names)
        rotors.append(ShaftLine(
            tbl["name"], st, _per_element(_value(tbl, "outer_diameter_m", "arr", p), n_el, p, "outer_diameter_m"),
            _per_element(_value(tbl, "inner_diameter_m", "arr", p, np.zeros(1)), n_el, p, "inner_diameter_m"),
            mats[0] if len(set(names)) == 1 else mats, _value(tbl, "position_m", "pair", p),
            _value(tbl, "z0_m", "num", p, 0.0)))
    bodies = []
    for tbl, p in _entries(d, "disc"):
        bodies.append(Disc(tbl["name"], _value(tbl, "rotor", "str", p), _value(tbl, "node", "int", p),
                           _value(tbl, "mass", "num", p), _value(tbl, "polar", "num", p),
                           _value(tbl, "diametral", "num", p)))
    for tbl, p in _entries(d, "gear"):
        teeth = _value(tbl, "teeth", "int", p)
        rb = _value(tbl, "base_radius_m", "num", p, None)
        if rb is None:
            if "module_m" not in tbl or "pressure_angle_rad" not in tbl:
                raise ParameterError(f"{p}: give base_radius_m, or module_m and pressure_angle_rad")
            rb = _value(tbl, "module_m", "num", p) * teeth * np.cos(_value(tbl, "pressure_angle_rad", "num", p)) / 2
        elif "module_m" in tbl:
            raise ParameterError(f"{p}: give base_radius_m or module_m, not both")
        bodies.append(Gear(tbl["name"], _value(tbl, "rotor", "str", p), _value(tbl, "node", "int", p),
                           _value(tbl, "mass", "num", p), _value(tbl, "polar", "num", p),
                           _value(tbl, "diametral", "num", p), teeth, rb,
                           _value(tbl, "internal", "bool", p, False)))
    bearings = []
    for tbl, p in _entries(d, "bearing"):
        terms = {t: _value(tbl, f"k{t}", "num", p) for t in BEARING_TERMS if f"k{t}" in tbl}
        damp = {t: _value(tbl, f"c{t}", "num", p) for t in BEARING_TERMS if f"c{t}" in tbl}
        rotor, node = _value(tbl, "rotor", "str", p), _value(tbl, "node", "int", p)
        full_k = _matrix(tbl, "stiffness_matrix", p)
        full_c = _matrix(tbl, "damping_matrix", p)
        if full_k is not None and terms or full_c is not None and damp:
            raise ParameterError(f"{p}: give the terms (kxx, ...) or the full matrix, not both")
        if full_k is None and not terms:
            raise ParameterError(f"{p}: no stiffness given (kxx, kyy, kzz, ktilt, ... in N/m and N m/rad,"
                                 " or stiffness_matrix)")
        b = Bearing.from_terms(tbl["name"], rotor, node, terms, damp)
        if full_k is not None or full_c is not None:
            b = Bearing(tbl["name"], rotor, node, b.stiffness if full_k is None else full_k,
                        b.damping if full_c is None else full_c)
        bearings.append(b)
    meshes = []
    for tbl, p in _entries(d, "mesh"):
        meshes.append(GearMesh(tbl["name"], _value(tbl, "gears", "bodies", p), _excitation(tbl, p),
                               _value(tbl, "half_backlash", "num", p, 0.0),
                               _value(tbl, "pressure_angle_rad", "num", p),
                               _value(tbl, "helix_angle_rad", "num", p, 0.0),
                               _value(tbl, "hand", "str", p, "right"),
                               _value(tbl, "phase", "num", p, 0.0)))
    mt = d["motor"]
    motor = Motor(torque=_value(mt, "torque", "num", "motor"),
                  ripple=_value(mt, "ripple", "arr", "motor", np.zeros(1)),
                  ripple_phase=_value(mt, "ripple_phase", "arr", "motor", None),
                  ze=_value(mt, "ze", "num", "motor", 12.0))
    damping = d.get("damping", {})
    train = CoupledTrain(rotors, bodies, bearings, meshes, motor, _value(mt, "body", "str", "motor"),
                         _value(d["load"], "body", "str", "load") if "load" in d else None,
                         alpha=_value(damping, "alpha", "num", "damping", 0.0),
                         beta=_value(damping, "beta", "num", "damping", 0.0),
                         name=d.get("name", "coupled gear train"),
                         driveline_stiffness=(_value(d["load"], "driveline_stiffness", "num", "load", None)
                                              if "load" in d else None),
                         modal_cutoff_hz=_value(d, "modal_cutoff_hz", "num", "top level", DEFAULT_CUTOFF_HZ))
    _check_centres(train)
    return train


def _check_centres(train: CoupledTrain):
    """Each mesh's centre distance (the shafts' positions) against its gears:
    ``(r_b1 + r_b2) / cos(alpha_t)`` within 0.1 %, ``|r_b1 - r_b2| / cos(alpha_t)`` for an
    internal mesh (a ring, which must be the larger)."""
    for m in train.meshes:
        g1, g2 = (train.body(n) for n in m.gears)
        c = float(np.linalg.norm(np.asarray(train.rotor(g2.rotor).position) - np.asarray(train.rotor(g1.rotor).position)))
        internal = g1.internal or g2.internal
        rb1, rb2 = float(g1.base_radius), float(g2.base_radius)
        want = (abs(rb1 - rb2) if internal else rb1 + rb2) / np.cos(float(m.pressure_angle))
        if internal and (rb1 > rb2) != g1.internal:
            ring, pinion = (g1, g2) if g1.internal else (g2, g1)
            raise ParameterError(f"mesh.{m.name}: the ring {ring.name!r} has base radius {float(ring.base_radius):.6g} m,"
                                 f" below that of the gear inside it {pinion.name!r} ({float(pinion.base_radius):.6g} m)")
        if abs(c - want) > 1e-3 * want:
            form = "|r_b1 - r_b2| / cos(alpha_t) (internal)" if internal else "(r_b1 + r_b2) / cos(alpha_t)"
            raise ParameterError(f"mesh.{m.name}: the shafts {g1.rotor!r} and {g2.rotor!r} are {c:.6g} m apart,"
                                 f" but the gears need {form} = {want:.6g} m"
                                 " (check rotor.position_m, the base radii and pressure_angle_rad)")


__all__ = ["ROTOR_SCHEMA", "is_rotor_dict", "rotor_from_dict"]
