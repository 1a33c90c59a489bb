"""Dotted parameter names on a :class:`GearTrain`: read, set and list any scalar leaf.

Scheme (SI units; ``NAME`` is the name of a body, shaft or mesh as written in the
train, dots allowed, e.g. the planet ``stage.p0``):

=====================================  =========  =============================================
name                                   unit       leaf
=====================================  =========  =============================================
``body.NAME.inertia``                  kg m^2     polar inertia about the axis
``body.NAME.mass``                     kg         mass (a planet's orbit adds ``m r_c^2``)
``shaft.NAME.stiffness``               N m/rad    torsional stiffness
``shaft.NAME.damping``                 N m s/rad  damper (reads ``beta * stiffness`` when unset)
``mesh.NAME.kbar``                     N/m        mean mesh stiffness
``mesh.NAME.dbar``                     m          mean loaded static deflection
``mesh.NAME.half_backlash``            m          half of the total backlash, b
``mesh.NAME.phase``                    --         mesh phase, fraction of a mesh period
``mesh.NAME.load``                     N          force at which the series hold (reads the
                                                  static mesh force when unset)
``mesh.NAME.base_radius_m.1`` / ``.2`` m          base radius of the driver / driven gear
``mesh.NAME.carrier_radius_m``         m          planet meshes only
``mesh.NAME.pressure_angle_rad``       rad        planet meshes only
``mesh.NAME.kappa.K``                  N/m        stiffness harmonic K (K = 1, 2, ...)
``mesh.NAME.phi.K``                    rad        its phase
``mesh.NAME.delta.K`` / ``psi.K``      m / rad    static-deflection harmonic K, phase
``mesh.NAME.upsilon.K`` / ``theta.K``  m / rad    unloaded-TE harmonic K, phase
``motor.torque``                       N m        mean drive torque
``motor.ripple.K``                     --         ripple ratio of harmonic K
``motor.ripple_phase.K``               rad        ripple phase of harmonic K
``motor.ripple``, ``motor.ripple_phase``          aliases of harmonic 1 (``.1``)
``motor.ze``                           --         ripple order Ze
``motor.regen_torque``                 N m        mean torque after t_star
``motor.t_star``                       s          reversal instant (inf: none)
``motor.ramp``                         s          reversal ramp time (0: step)
``damping.alpha``                      1/s        Rayleigh mass-proportional damping
``damping.beta``                       s          Rayleigh stiffness-proportional damping
=====================================  =========  =============================================

Harmonic indices start at 1 (``kappa.1`` is the first harmonic, the first entry of
the array). Only the harmonics the train has are names.

Short names (the ``--set`` names of the paper's Drivetrain) resolve to dotted names
wherever their target exists: ``I1``, ``I23``, ``I4`` -> ``body.g1/g23/g4.inertia``;
``b1``, ``b2`` -> ``mesh.m1/m2.half_backlash``; ``k1``, ``k2`` -> ``mesh.mN.kbar``;
``d1``, ``d2`` -> ``mesh.mN.dbar``; ``kt`` -> ``shaft.driveline.stiffness``; and on
every train ``torque``, ``ripple`` (harmonic 1), ``ripple_phase``, ``ze``,
``regen_torque``, ``t_star``, ``ramp``, ``alpha``, ``beta``.

:func:`set_value` goes through ``eqx.tree_at`` and accepts JAX tracers (so
``jax.grad(lambda v: f(set_value(train, name, v)))`` works). A concrete value gets
the checks of building: its own sign/finiteness check naming the dotted name, then
:func:`jaxgear.model.validation.validate` of the whole new train, which re-runs the
``__check_init__`` of every part (cross-field checks and physical ranges: harmonics
below the mean, planet geometry, ripple in [0, 1], motor torque within the band the
mesh tables hold for, docs/model.md "Validity ranges"), so an earlier ``eqx.tree_at``
edit that broke a range is refused too. Unknown names raise :class:`ParameterError`
with the closest known names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, check_finite, check_nonnegative, check_positive
from .._text import did_you_mean
from .coupled.paths import coupled_check, coupled_names, coupled_unit, get_coupled, set_coupled
from .coupled.train import CoupledTrain
from .graph import GearTrain, as_train
from .validation import validate

#: Short names that name a part of the paper's train (resolve where the part exists).
PAPER_SHORT_NAMES = {
    "I1": "body.g1.inertia",
    "I23": "body.g23.inertia",
    "I4": "body.g4.inertia",
    "b1": "mesh.m1.half_backlash",
    "b2": "mesh.m2.half_backlash",
    "k1": "mesh.m1.kbar",
    "k2": "mesh.m2.kbar",
    "d1": "mesh.m1.dbar",
    "d2": "mesh.m2.dbar",
    "kt": "shaft.driveline.stiffness",
}
#: Short names valid on every train.
GENERAL_SHORT_NAMES = {
    "torque": "motor.torque",
    "ripple": "motor.ripple.1",
    "ripple_phase": "motor.ripple_phase.1",
    "ze": "motor.ze",
    "regen_torque": "motor.regen_torque",
    "t_star": "motor.t_star",
    "ramp": "motor.ramp",
    "alpha": "damping.alpha",
    "beta": "damping.beta",
}
SHORT_NAMES = {**PAPER_SHORT_NAMES, **GENERAL_SHORT_NAMES}

_MESH_SERIES = (
    ("kappa", "N/m", "stiffness harmonic", "positive_or_zero"),
    ("phi", "rad", "stiffness harmonic phase", "finite"),
    ("delta", "m", "static-deflection harmonic", "positive_or_zero"),
    ("psi", "rad", "static-deflection harmonic phase", "finite"),
    ("upsilon", "m", "unloaded-TE harmonic", "positive_or_zero"),
    ("theta", "rad", "unloaded-TE harmonic phase", "finite"),
)


@dataclass(frozen=True)
class _Path:
    unit: str
    meaning: str
    where: Callable            # train -> the leaf (for eqx.tree_at)
    index: int | None          # entry of an array leaf, or None for a scalar leaf
    check: str                 # "positive", "nonnegative", "finite"
    owner: Callable            # train -> the part that holds it (validate re-checks all parts)
    read: Callable | None = None  # train -> value, for leaves that may be None
    alias_of: str | None = None


def _ordinal(k: int) -> str:
    return {1: "first", 2: "second", 3: "third"}.get(k, f"{k}th")


def _paths(train: GearTrain) -> dict:
    """Every dotted name of ``train`` -> :class:`_Path` (in a stable order)."""
    out: dict[str, _Path] = {}
    for i, b in enumerate(train.bodies):
        own = lambda t, i=i: t.bodies[i]  # noqa: E731
        out[f"body.{b.name}.inertia"] = _Path("kg m^2", f"inertia of body {b.name}",
                                              lambda t, i=i: t.bodies[i].inertia, None, "positive", own)
        out[f"body.{b.name}.mass"] = _Path("kg", f"mass of body {b.name} (planets: orbit inertia)",
                                           lambda t, i=i: t.bodies[i].mass, None, "nonnegative", own)
    for i, s in enumerate(train.shafts):
        own = lambda t, i=i: t.shafts[i]  # noqa: E731
        out[f"shaft.{s.name}.stiffness"] = _Path("N m/rad", f"torsional stiffness of shaft {s.name}",
                                                 lambda t, i=i: t.shafts[i].stiffness, None, "positive",
                                                 own)
        out[f"shaft.{s.name}.damping"] = _Path(
            "N m s/rad", f"damping of shaft {s.name} (default beta * stiffness)",
            lambda t, i=i: t.shafts[i].damping, None, "nonnegative", own,
            read=lambda t, i=i: (t.beta * t.shafts[i].stiffness if t.shafts[i].damping is None
                                 else t.shafts[i].damping))
    for j, m in enumerate(train.meshes):
        p = f"mesh.{m.name}"
        own = lambda t, j=j: t.meshes[j]  # noqa: E731
        exc = lambda t, j=j: t.meshes[j].excitation  # noqa: E731
        out[f"{p}.kbar"] = _Path("N/m", f"mean mesh stiffness of {m.name}",
                                 lambda t, j=j: t.meshes[j].excitation.kbar, None, "positive", exc)
        out[f"{p}.dbar"] = _Path("m", f"mean loaded static deflection of {m.name}",
                                 lambda t, j=j: t.meshes[j].excitation.dbar, None, "positive", exc)
        out[f"{p}.half_backlash"] = _Path("m", f"half backlash of {m.name}",
                                          lambda t, j=j: t.meshes[j].half_backlash, None, "positive", own)
        out[f"{p}.phase"] = _Path("mesh periods", f"mesh phase of {m.name}",
                                  lambda t, j=j: t.meshes[j].phase, None, "finite", own)
        out[f"{p}.load"] = _Path(
            "N", f"mesh force at which the series of {m.name} hold (default: static force)",
            lambda t, j=j: t.meshes[j].excitation.load, None, "positive", exc,
            read=lambda t, j=j: t.excitation_loads()[j])
        for k, which in ((1, "driver"), (2, "driven")):
            out[f"{p}.base_radius_m.{k}"] = _Path("m", f"base radius of the {which} gear of {m.name}",
                                                  lambda t, j=j: t.meshes[j].base_radius, k - 1,
                                                  "positive", own)
        if m.carrier is not None:
            out[f"{p}.carrier_radius_m"] = _Path("m", f"planet-centre radius of {m.name}",
                                                 lambda t, j=j: t.meshes[j].carrier_radius, None,
                                                 "positive", own)
            out[f"{p}.pressure_angle_rad"] = _Path("rad", f"operating pressure angle of {m.name}",
                                                   lambda t, j=j: t.meshes[j].pressure_angle, None,
                                                   "finite", own)
        for field, unit, meaning, check in _MESH_SERIES:
            n = int(np.shape(getattr(m.excitation, field))[0]) if np.ndim(getattr(m.excitation, field)) else 0
            for k in range(1, n + 1):
                out[f"{p}.{field}.{k}"] = _Path(
                    unit, f"{_ordinal(k)} {meaning} of {m.name}",
                    lambda t, j=j, field=field: getattr(t.meshes[j].excitation, field), k - 1,
                    "nonnegative" if check == "positive_or_zero" else "finite", exc)
    mot = lambda t: t.motor  # noqa: E731
    out["motor.torque"] = _Path("N m", "mean drive torque", lambda t: t.motor.torque, None, "finite", mot)
    for field, unit, meaning, check in (("ripple", "-", "ripple ratio Ta/Tbar", "nonnegative"),
                                        ("ripple_phase", "rad", "ripple phase", "finite")):
        n = int(np.shape(getattr(train.motor, field))[0])
        for k in range(1, n + 1):
            out[f"motor.{field}.{k}"] = _Path(unit, f"{_ordinal(k)}-harmonic {meaning}",
                                              lambda t, field=field: getattr(t.motor, field), k - 1,
                                              check, mot)
        if n:
            out[f"motor.{field}"] = _Path(unit, f"first-harmonic {meaning} (= motor.{field}.1)",
                                          lambda t, field=field: getattr(t.motor, field), 0, check, mot,
                                          alias_of=f"motor.{field}.1")
    out["motor.ze"] = _Path("-", "ripple order Ze", lambda t: t.motor.ze, None, "positive", mot)
    out["motor.regen_torque"] = _Path("N m", "mean torque after t_star", lambda t: t.motor.regen_torque,
                                      None, "finite", mot)
    out["motor.t_star"] = _Path("s", "torque reversal instant (inf: none)", lambda t: t.motor.t_star,
                                None, "any", mot)
    out["motor.ramp"] = _Path("s", "reversal ramp time (0: step)", lambda t: t.motor.ramp, None,
                              "nonnegative", mot)
    whole = lambda t: t  # noqa: E731
    out["damping.alpha"] = _Path("1/s", "Rayleigh mass-proportional damping", lambda t: t.alpha, None,
                                 "nonnegative", whole)
    out["damping.beta"] = _Path("s", "Rayleigh stiffness-proportional damping", lambda t: t.beta, None,
                                "nonnegative", whole)
    return out


def parameter_names(train) -> dict:
    """Every dotted name of ``train`` -> ``(unit, meaning)``, in a stable order (a coupled
    train's: :func:`jaxgear.model.coupled.paths.coupled_names`, meaning "")."""
    if _coupled(train):
        return {n: (coupled_unit(n), "") for n in coupled_names(train)}
    return {n: (p.unit, p.meaning) for n, p in _paths(as_train(train)).items()}


def parameter_range(train, name: str) -> tuple[str, str]:
    """(unit, range) of parameter ``name`` on ``train``: the range its values must lie in,
    ``"positive"``, ``"nonnegative"`` or ``"finite"`` (what building the train checks)."""
    if _coupled(train):
        resolve_name(train, name)
        return coupled_unit(name), coupled_check(name)
    _, p = _lookup(_paths(as_train(train)), name)
    return p.unit, p.check


def short_names(train) -> dict:
    """The short names that resolve on ``train`` -> their dotted names."""
    names = _paths(as_train(train))
    return {s: d for s, d in SHORT_NAMES.items() if d in names}


def _coupled(train) -> bool:
    """Whether ``train`` is a coupled train, whose names are
    :mod:`jaxgear.model.coupled.paths`' (these functions hand it over)."""
    return isinstance(train, CoupledTrain)


def resolve_name(train, name: str) -> str:
    """The dotted name that ``name`` (dotted or short) stands for on ``train``."""
    if _coupled(train):
        get_coupled(train, name)                   # an unknown name is refused, with a did-you-mean
        return name
    return _lookup(_paths(as_train(train)), name)[0]


def _lookup(paths: dict, name: str):
    if not isinstance(name, str):
        raise ParameterError(f"parameter name {name!r}: must be a string")
    if name in paths:
        return name, paths[name]
    if name in SHORT_NAMES:
        target = SHORT_NAMES[name]
        if target in paths:
            return target, paths[target]
        raise ParameterError(f"parameter {name!r} is the short name of {target}, which this train"
                             " lacks; use a dotted name (`jaxgear config --names` lists them)")
    candidates = list(paths) + [s for s, d in SHORT_NAMES.items() if d in paths]
    head = name.split(".")[0]
    same_head = [c for c in candidates if c.split(".")[0] == head][:8]
    hint = did_you_mean(name, candidates, n=5, otherwise=same_head)
    hint = f"; {hint}" if hint else ""
    raise ParameterError(f"unknown parameter {name!r}{hint} (`jaxgear config --names` lists the"
                         " names of a train)")


def get_value(train, name: str):
    """The value of parameter ``name`` (dotted or short) of ``train``, in SI units.

    Unset optional leaves read as what the model uses: ``shaft.X.damping`` as
    ``beta * stiffness``, ``mesh.X.load`` as the static mesh force. A coupled train's
    names are :mod:`jaxgear.model.coupled.paths`'.
    """
    if _coupled(train):
        return get_coupled(train, name)
    train = as_train(train)
    _, p = _lookup(_paths(train), name)
    if p.read is not None:
        return p.read(train)
    leaf = p.where(train)
    return leaf if p.index is None else jnp.asarray(leaf)[p.index]


def set_value(train, name: str, value) -> GearTrain:
    """``train`` with parameter ``name`` (dotted or short) set to ``value`` (SI units).

    Uses ``eqx.tree_at``: ``value`` may be a JAX tracer (then it is not checked, as
    in building under ``jit``/``grad``). A concrete value must be a number and passes
    the same checks as building the train (:func:`jaxgear.model.validation.validate` of
    the whole result, physical ranges included); a :class:`ParameterError` names the
    parameter and the value. A Drivetrain is converted to its graph first; a coupled
    train takes :func:`jaxgear.model.coupled.paths.set_coupled`.
    """
    if _coupled(train):
        return validate(set_coupled(train, name, value))
    train = as_train(train)
    dotted, p = _lookup(_paths(train), name)
    arr = _concrete(value)
    if arr is not None:
        if arr.ndim != 0:
            raise ParameterError(f"{dotted} = {value!r}: must be a single number ({p.unit})")
        value = float(arr)
        unit = "" if p.unit in ("-", "") else p.unit
        if p.check == "positive":
            check_positive(dotted, value, unit)
        elif p.check == "nonnegative":
            check_nonnegative(dotted, value, unit)
        elif p.check == "finite":
            check_finite(dotted, value, unit)
    if p.index is None:
        if arr is not None:
            # a 0-d array, not a Python float: under jit a float leaf is static, so every
            # new value would compile the model again (a loop over designs compiled per design)
            value = jnp.asarray(value, dtype=float)
        new = eqx.tree_at(p.where, train, value, is_leaf=lambda x: x is None)
    else:
        old = jnp.asarray(p.where(train), dtype=float)
        new = eqx.tree_at(p.where, train, old.at[p.index].set(value))
    if arr is not None:
        try:
            validate(new)
        except ParameterError as err:
            if names_field(str(err), dotted):
                raise
            raise ParameterError(f"{dotted} = {value!r} {p.unit}: {err}") from None
    return new


def names_field(message: str, dotted: str) -> bool:
    """True when ``message`` starts with ``dotted`` or its field (``motor.ripple`` for
    ``motor.ripple.1``): the error already names what was set."""
    stem = dotted.rsplit(".", 1)[0] if dotted.rsplit(".", 1)[-1].isdigit() else dotted
    return message.startswith(dotted) or message.startswith(stem + " ") or message.startswith(stem + "[")


def set_values(train, values: dict) -> GearTrain:
    """``train`` with every ``name: value`` of ``values`` set, in order (:func:`set_value`)."""
    train = as_train(train)
    for name, value in values.items():
        train = set_value(train, name, value)
    return train


def describe_names(train) -> str:
    """A table of the dotted names of ``train`` with units and meanings (for ``--names``)."""
    lines = [f"  {n:34s} [{u}] {m}" for n, (u, m) in parameter_names(train).items()]
    sn = short_names(train)
    if sn:
        lines.append("Short names on this train: " + ", ".join(f"{s} = {d}" for s, d in sn.items()))
    return "\n".join(lines)


__all__ = ["parameter_names", "parameter_range", "short_names", "resolve_name", "get_value", "set_value", "set_values",
           "describe_names", "names_field", "SHORT_NAMES", "PAPER_SHORT_NAMES", "GENERAL_SHORT_NAMES"]
