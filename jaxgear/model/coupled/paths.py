"""Names of a coupled train's parameters, for ``--set NAME=VALUE`` and for gradients
(docs/coupled.md, section 6): every name is ``table.element.field`` as in the file.

==============================================  =================================================
name                                            what it sets (SI units)
==============================================  =================================================
``bearing.B.kxx`` (``kyy kxy kyx kzz ktilt``    a stiffness term of bearing B (N/m, N m/rad);
``ktorsion``, and ``c...`` for damping)         ``ktilt`` sets both tilts
``bearing.B.kradial``                           kxx and kyy together (N/m)
``rotor.R.outer_diameter`` (``.E``)             every element's outer diameter, or element E's (m)
``rotor.R.inner_diameter`` (``.E``)             the same, inner (m)
``rotor.R.length.E``                            element E's length (m): the stations after it move
``gear.G.mass`` (``polar diametral``),          a body's mass (kg) or inertia (kg m^2)
``disc.D.mass`` ...
``mesh.M.kbar`` (and the other excitation keys  a mesh's excitation entry; ``half_backlash`` (m)
as ``mesh.M.delta.K``), ``mesh.M.half_backlash``
``material.X.density`` (``young shear``)        a material's constant (kg/m^3, Pa)
``torque``, ``ripple``, ``ze``                  the motor's mean torque (N m), first ripple ratio,
(``motor.``... too)                             ripple order
``damping.alpha``, ``damping.beta``             Rayleigh damping (1/s, s)
==============================================  =================================================
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from ..._errors import ParameterError
from ..._text import did_you_mean
from .parts import BEARING_TERMS, Disc, Gear

_MOTOR = {"torque": "torque", "ripple": "ripple", "ze": "ze"}
_BODY_FIELDS = ("mass", "polar", "diametral")
_EXCITATION = ("kbar", "kappa", "phi", "dbar", "delta", "psi", "upsilon", "theta", "load")


def coupled_names(train) -> list[str]:
    """Every settable name of ``train`` (the module table)."""
    out = ["torque", "ripple", "ze", "damping.alpha", "damping.beta"]
    for b in train.bearings:
        out += [f"bearing.{b.name}.k{t}" for t in BEARING_TERMS] + [f"bearing.{b.name}.kradial"]
        out += [f"bearing.{b.name}.c{t}" for t in BEARING_TERMS]
    for r in train.rotors:
        n = r.n_nodes - 1
        out += [f"rotor.{r.name}.outer_diameter", f"rotor.{r.name}.inner_diameter"]
        out += [f"rotor.{r.name}.{f}.{e}" for f in ("outer_diameter", "inner_diameter", "length") for e in range(n)]
    for b in train.bodies:
        kind = "gear" if isinstance(b, Gear) else "disc"
        out += [f"{kind}.{b.name}.{f}" for f in _BODY_FIELDS]
    for m in train.meshes:
        out += [f"mesh.{m.name}.{f}" for f in ("kbar", "dbar", "half_backlash", "load")]
    mats = {mt.name for r in train.rotors for mt in r.materials()}
    out += [f"material.{n}.{f}" for n in sorted(mats) for f in ("density", "young", "shear")]
    return out


def _unknown(train, name):
    hint = did_you_mean(name, coupled_names(train))
    return ParameterError(f"--set {name}: no such parameter of the coupled train {train.name!r}"
                          " (names: bearing.B.kxx, rotor.R.outer_diameter, gear.G.polar, mesh.M.kbar,"
                          " ...; docs/coupled.md)" + (f"; {hint}" if hint else ""))


def _index(parts, name, size, train):
    if len(parts) == 3:
        return None
    try:
        e = int(parts[3])
    except ValueError:
        raise _unknown(train, name) from None
    if not 0 <= e < size:
        raise ParameterError(f"--set {name}: element {e} does not exist (elements 0 to {size - 1})")
    return e


def set_coupled(train, name: str, value):
    """``train`` with parameter ``name`` (module table) set to ``value``. Works under
    ``jax.grad`` (value traced); the checks of building run when the values are concrete."""
    parts = name.split(".")
    short = name[len("motor."):] if name.startswith("motor.") else name
    if short in _MOTOR:
        if short == "ripple":
            return eqx.tree_at(lambda t: t.motor.ripple, train, train.motor.ripple.at[0].set(value))
        return eqx.tree_at(lambda t: getattr(t.motor, _MOTOR[short]), train, jnp.asarray(value, float))
    if parts[0] == "damping" and len(parts) == 2 and parts[1] in ("alpha", "beta"):
        return eqx.tree_at(lambda t: getattr(t, parts[1]), train, jnp.asarray(value, float))
    if len(parts) < 3:
        raise _unknown(train, name)
    table, element, field = parts[0], parts[1], parts[2]
    if table == "bearing":
        i = [b.name for b in train.bearings].index(element) if element in [b.name for b in train.bearings] else None
        if i is None or len(parts) != 3:
            raise _unknown(train, name)
        letter, term = field[0], field[1:]
        if letter not in "kc" or term not in (*BEARING_TERMS, "radial"):
            raise _unknown(train, name)
        attr = "stiffness" if letter == "k" else "damping"
        cells = [(0, 0), (1, 1)] if term == "radial" else (
            list(BEARING_TERMS[term][0]) if isinstance(BEARING_TERMS[term][0][0], tuple) else [BEARING_TERMS[term][0]])
        mat = getattr(train.bearings[i], attr)
        for c in cells:
            mat = mat.at[c].set(value)
        return eqx.tree_at(lambda t: getattr(t.bearings[i], attr), train, mat)
    if table == "rotor":
        names = [r.name for r in train.rotors]
        if element not in names:
            raise _unknown(train, name)
        i = names.index(element)
        r = train.rotors[i]
        n_el = r.n_nodes - 1
        if field in ("outer_diameter", "inner_diameter"):
            e = _index(parts, name, n_el, train)
            arr = getattr(r, field)
            arr = jnp.full_like(arr, value) if e is None else arr.at[e].set(value)
            return eqx.tree_at(lambda t: getattr(t.rotors[i], field), train, arr)
        if field == "length" and len(parts) == 4:
            e = _index(parts, name, n_el, train)
            delta = value - (r.stations[e + 1] - r.stations[e])
            st = r.stations + jnp.where(jnp.arange(r.n_nodes) > e, delta, 0.0)
            return eqx.tree_at(lambda t: t.rotors[i].stations, train, st)
        raise _unknown(train, name)
    if table in ("gear", "disc"):
        kind = Gear if table == "gear" else Disc
        idx = [j for j, b in enumerate(train.bodies) if b.name == element and isinstance(b, kind)]
        if not idx or field not in _BODY_FIELDS or len(parts) != 3:
            raise _unknown(train, name)
        return eqx.tree_at(lambda t: getattr(t.bodies[idx[0]], field), train, jnp.asarray(value, float))
    if table == "mesh":
        idx = [j for j, m in enumerate(train.meshes) if m.name == element]
        if not idx:
            raise _unknown(train, name)
        j = idx[0]
        if field == "half_backlash" and len(parts) == 3:
            return eqx.tree_at(lambda t: t.meshes[j].half_backlash, train, jnp.asarray(value, float))
        if field in _EXCITATION:
            ex = train.meshes[j].excitation
            cur = getattr(ex, field)
            if getattr(cur, "ndim", 0) == 0:
                if len(parts) != 3:
                    raise _unknown(train, name)
                new = jnp.asarray(value, float)
            else:
                e = _index(parts, name, cur.shape[0], train)
                if e is None:
                    raise ParameterError(f"--set {name}: give the harmonic, {name}.K (K from 0)")
                new = cur.at[e].set(value)
            return eqx.tree_at(lambda t: getattr(t.meshes[j].excitation, field), train, new)
        raise _unknown(train, name)
    if table == "material" and len(parts) == 3 and field in ("density", "young", "shear"):
        hits = [(i, e) for i, r in enumerate(train.rotors) for e, mt in enumerate(r.materials()) if mt.name == element]
        if not hits:
            raise _unknown(train, name)
        out = train
        for i, r in enumerate(train.rotors):
            if isinstance(r.material, (tuple, list)):
                for e, mt in enumerate(r.material):
                    if mt.name == element:
                        out = eqx.tree_at(lambda t: getattr(t.rotors[i].material[e], field), out,
                                          jnp.asarray(value, float))
            elif r.material.name == element:
                out = eqx.tree_at(lambda t: getattr(t.rotors[i].material, field), out, jnp.asarray(value, float))
        return out
    raise _unknown(train, name)


def get_coupled(train, name: str):
    """The value of parameter ``name`` (module table): a JAX scalar."""
    parts = name.split(".")
    if parts[0] == "bearing" and len(parts) == 3:
        b = {x.name: x for x in train.bearings}.get(parts[1])
        if b is not None and parts[2][0] in "kc":
            term = parts[2][1:]
            mat = b.stiffness if parts[2][0] == "k" else b.damping
            if term == "radial":
                return mat[0, 0]
            if term in BEARING_TERMS:
                c = BEARING_TERMS[term][0]
                return mat[c[0]] if isinstance(c[0], tuple) else mat[c]
    if parts[0] == "rotor" and len(parts) >= 3:
        r = {x.name: x for x in train.rotors}.get(parts[1])
        if r is not None and parts[2] in ("outer_diameter", "inner_diameter"):
            arr = getattr(r, parts[2])
            return arr[0] if len(parts) == 3 else arr[int(parts[3])]
        if r is not None and parts[2] == "length" and len(parts) == 4:
            e = int(parts[3])
            return r.stations[e + 1] - r.stations[e]
    if parts[0] in ("gear", "disc") and len(parts) == 3:
        b = {x.name: x for x in train.bodies}.get(parts[1])
        if b is not None and parts[2] in _BODY_FIELDS:
            return getattr(b, parts[2])
    short = name[len("motor."):] if name.startswith("motor.") else name
    if short in _MOTOR:
        v = getattr(train.motor, _MOTOR[short])
        return v[0] if short == "ripple" else v
    raise _unknown(train, name)


def coupled_unit(name: str) -> str:
    """The SI unit of a coupled parameter name (:mod:`jaxgear.model.coupled.paths`; "-" for
    the ripple ratio, the ripple order and a stiffness harmonic's ratio)."""
    parts = name.split(".")
    table, field = parts[0], (parts[2] if len(parts) > 2 else "")
    if table == "bearing":
        rot = field[1:] in ("tilt", "torsion")
        return {"k": "N m/rad" if rot else "N/m", "c": "N m s/rad" if rot else "N s/m"}.get(field[:1], "N/m")
    if table == "rotor":
        return "m"
    if table == "material":
        return "kg/m^3" if field == "density" else "Pa"
    if table == "mesh":
        return {"kbar": "N/m", "load": "N", "kappa": "-", "phi": "rad", "psi": "rad", "theta": "rad"}.get(field, "m")
    if table in ("gear", "disc"):
        return "kg" if field == "mass" else "kg m^2"
    return {"torque": "N m", "motor.torque": "N m", "damping.alpha": "1/s", "damping.beta": "s"}.get(name, "-")


def coupled_check(name: str) -> str:
    """The range a value of ``name`` must lie in, as the torsional names' (``"positive"``,
    ``"nonnegative"`` or ``"finite"``): what building the train checks, for the checks of a
    design study's bounds (:mod:`jaxgear.study.variables`)."""
    parts = name.split(".")
    table, field = parts[0], (parts[2] if len(parts) > 2 else "")
    if table == "bearing":
        return "nonnegative" if field[1:] in ("xx", "yy", "zz", "tilt", "torsion", "radial") else "finite"
    if table == "rotor":
        return "nonnegative" if field == "inner_diameter" else "positive"
    if table in ("material", "gear", "disc"):
        return "positive"
    if table == "mesh":
        return {"kbar": "positive", "half_backlash": "nonnegative"}.get(field, "finite")
    short = name[len("motor."):] if name.startswith("motor.") else name
    return {"ripple": "nonnegative", "ze": "positive", "damping.alpha": "nonnegative",
            "damping.beta": "nonnegative"}.get(short, "finite")
