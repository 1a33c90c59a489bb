"""Named design parameters of a :class:`jaxgear.Drivetrain` (or, by their dotted names, of
any :class:`jaxgear.GearTrain`): their table, getters and setters, and default bounds.

A *design parameter* is a scalar with a short name (the ``--set`` names of
:mod:`jaxgear.config` where one exists), a unit, a getter and a setter. Setters use
``eqx.tree_at`` and accept tracers, so an objective written as
``J(values) = f(set_params(system, values))`` can be differentiated with
``jax.grad``/``jax.jacfwd`` with respect to any of them:

========  ==========================================  =========  ============
name      meaning                                     unit       leaf
========  ==========================================  =========  ============
I1        motor + gear g1 inertia                     kg m^2     ``I1``
I23       countershaft inertia (g2 + g3)              kg m^2     ``I23``
I4        output gear inertia                         kg m^2     ``I4``
ze        ripple order Ze (real), w_e = Ze w1         --         ``motor.ze``
ripple    first-harmonic ripple ratio That            --         ``motor.ripple[0]``
ripple_phase  first-harmonic ripple phase gamma_1     rad        ``motor.ripple_phase[0]``
b1, b2    half backlash of mesh 1, 2                  m          ``half_backlash[j]``
alpha     Rayleigh mass-proportional damping          1/s        ``alpha``
beta      Rayleigh stiffness-proportional damping     s          ``beta``
k1, k2    mean mesh stiffness kbar_j                  N/m        ``meshes[j].kbar``
kt        output driveline stiffness (3-DOF only)     N m/rad    ``kt``
crown     crown scale s of the Table 3 family         --         all mesh excitations
========  ==========================================  =========  ============

Mesh stiffness: ``k1``/``k2`` change ``kbar_j`` only, as ``--set k1=...`` does; the
static-deflection series ``q_s(t)`` of the tables stays, so the NTI offset
``e = q_s - Fbar/kbar`` (Eq. 7) gains a constant (the mean deflection stays
``b + dbar``) and the mesh damper ``c_j = beta kbar_j`` follows kbar (Rayleigh).

The crown scale is :mod:`jaxgear.analysis.crown`; the tooth modifications through the
contact model, :mod:`jaxgear.analysis.contact_design`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete
from ..model.graph import GearTrain
from ..model.params import Drivetrain, validate
from ..model.coupled.train import CoupledTrain
from ..model.paths import get_value, set_value
from ..model.presets import INERTIAS
from .crown import crown_of, with_crown

# ---- named parameters ------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """A named scalar design parameter of a :class:`Drivetrain`.

    Attributes:
        name: short name (as in ``--set``).
        unit: SI unit ("-" if none).
        meaning: one line.
        positive: the value must be > 0 (physical).
        lower, upper: default design bounds as multiples of the paper's value
            (``relative = True``) or absolute values.
        relative: whether the bounds are relative to the value of the system given.
    """

    name: str
    unit: str
    meaning: str
    positive: bool = True
    lower: float = 0.5
    upper: float = 2.0
    relative: bool = True


PARAMETERS = {p.name: p for p in (
    Parameter("I1", "kg m^2", "motor + gear g1 inertia", lower=0.5, upper=2.0),
    Parameter("I23", "kg m^2", "countershaft inertia (g2 + g3)", lower=0.5, upper=2.0),
    Parameter("I4", "kg m^2", "output gear inertia", lower=0.5, upper=2.0),
    Parameter("ze", "-", "ripple order Ze (real): w_e = Ze w1", lower=4.0, upper=48.0,
              relative=False),
    Parameter("ripple", "-", "first-harmonic ripple ratio That = Ta/Tbar", positive=False,
              lower=0.0, upper=0.5, relative=False),
    Parameter("ripple_phase", "rad", "first-harmonic ripple phase gamma_1", positive=False,
              lower=-math.pi, upper=math.pi, relative=False),
    Parameter("b1", "m", "half backlash of mesh 1 (total 2 b1)"),
    Parameter("b2", "m", "half backlash of mesh 2"),
    Parameter("alpha", "1/s", "Rayleigh mass-proportional damping", positive=False),
    Parameter("beta", "s", "Rayleigh stiffness-proportional damping", positive=False),
    Parameter("k1", "N/m", "mean mesh stiffness kbar_1", lower=0.8, upper=1.25),
    Parameter("k2", "N/m", "mean mesh stiffness kbar_2", lower=0.8, upper=1.25),
    Parameter("kt", "N m/rad", "output driveline stiffness (3-DOF model only)"),
    Parameter("crown", "-", "crown scale s: 0 = train A, 1 = B, 2 = C (Table 3)", positive=False,
              lower=0.0, upper=2.0, relative=False),
)}

_LEAVES = {
    "I1": lambda s: s.I1,
    "I23": lambda s: s.I23,
    "I4": lambda s: s.I4,
    "ze": lambda s: s.motor.ze,
    "alpha": lambda s: s.alpha,
    "beta": lambda s: s.beta,
    "kt": lambda s: s.kt,
    "k1": lambda s: s.meshes[0].kbar,
    "k2": lambda s: s.meshes[1].kbar,
}


def _is_path(name) -> bool:
    """A dotted graph parameter name (``body.NAME.inertia``, ``mesh.NAME.kbar``, ...)."""
    return isinstance(name, str) and "." in name


def _graph(system) -> bool:
    """Whether ``system`` is a graph train (its parameters go by their graph names) or a
    coupled one (:mod:`jaxgear.model.coupled.paths` names, which :mod:`jaxgear.model.paths`
    hands over to)."""
    return isinstance(system, (GearTrain, CoupledTrain))


def _check_flat_name(name: str) -> None:
    """Refuse a dotted graph name on the paper's Drivetrain (it has its own short names):
    read, it fell through to the crown's value; set, it ended in a KeyError."""
    check_names([name])
    if _is_path(name):
        raise ParameterError(f"parameter {name!r}: a dotted name addresses a graph train (a --config"
                             f" file, jaxgear.GearTrain); the paper's built-in train takes"
                             f" {', '.join(PARAMETERS)}")


def check_names(names) -> list[str]:
    """``names`` as a list, each a known parameter; else :class:`ParameterError`.

    Dotted names of the graph model (:mod:`jaxgear.model.paths`) pass here and are
    checked against the train when they are read or set.
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = list(names)
    if not names:
        raise ParameterError("wrt is empty: name at least one parameter"
                             f" (known: {', '.join(PARAMETERS)}, or a dotted graph name)")
    for n in names:
        if n not in PARAMETERS and not _is_path(n):
            raise ParameterError(f"parameter {n!r} is unknown (known: {', '.join(PARAMETERS)},"
                                 " or a dotted graph name such as body.NAME.inertia)")
    if len(set(names)) != len(names):
        raise ParameterError(f"parameters {names}: a name is repeated")
    return names


def get_param(system: Drivetrain | GearTrain, name: str):
    """Value of the named parameter (SI units), a 0-d array (``crown``: a float)."""
    if _graph(system) and name != "crown":         # the graph's own names (dotted or short)
        return jnp.asarray(get_value(system, name), float)
    _check_flat_name(name)
    if name in _LEAVES:
        return jnp.asarray(_LEAVES[name](system), float)
    if name == "ripple":
        return jnp.asarray(system.motor.ripple[0], float)
    if name == "ripple_phase":
        return jnp.asarray(system.motor.ripple_phase[0], float)
    if name == "b1":
        return jnp.asarray(system.half_backlash[0], float)
    if name == "b2":
        return jnp.asarray(system.half_backlash[1], float)
    return jnp.asarray(crown_of(system), float)


def get_params(system: Drivetrain | GearTrain, names) -> dict:
    """{name: value} of the named parameters, NumPy ``float64`` scalars (SI units).

    A result, so NumPy (the package's convention for results): the values print, compare
    and serialise as plain numbers, and feed straight back into :func:`set_params`. The
    system must be concrete; inside ``jit``/``grad`` use :func:`get_param`, which returns
    a (traceable) 0-d JAX array.
    """
    return {n: np.float64(np.asarray(get_param(system, n))) for n in check_names(names)}


def set_param(system: Drivetrain | GearTrain, name: str, value) -> Drivetrain | GearTrain:
    """``system`` with the named parameter set to ``value`` (SI units); traceable.

    Concrete values are checked (positive where physical, the crown scale in [0, 2]);
    the error names the parameter.
    """
    if _graph(system) and name != "crown":         # the graph's own names (dotted or short)
        return set_value(system, name, value)
    _check_flat_name(name)
    p = PARAMETERS[name]
    v = _concrete(value)
    if v is not None:
        if v.shape != ():
            raise ParameterError(f"{name} = {v!r}: a design parameter is a scalar")
        if not np.isfinite(v) or (p.positive and not v > 0):
            raise ParameterError(f"{name} = {float(v)!r} {p.unit}: must be finite"
                                 + (" and positive" if p.positive else ""))
        if name in ("ripple", "alpha", "beta") and v < 0:
            raise ParameterError(f"{name} = {float(v)!r} {p.unit}: must be non-negative")
    value = jnp.asarray(value, float)
    if name in _LEAVES:
        return eqx.tree_at(_LEAVES[name], system, value)
    if name == "ripple":
        return eqx.tree_at(lambda s: s.motor.ripple, system, system.motor.ripple.at[0].set(value))
    if name == "ripple_phase":
        return eqx.tree_at(lambda s: s.motor.ripple_phase, system,
                           system.motor.ripple_phase.at[0].set(value))
    if name in ("b1", "b2"):
        j = int(name[1]) - 1
        return eqx.tree_at(lambda s: s.half_backlash, system, system.half_backlash.at[j].set(value))
    return with_crown(system, value)


def set_params(system: Drivetrain | GearTrain, values: dict) -> Drivetrain | GearTrain:
    """``system`` with every ``{name: value}`` set (in the order given), then checked
    as a whole (:func:`jaxgear.validate`: the ranges of docs/model.md, "Validity
    ranges"; traced values are skipped, so this works inside ``jit``/``grad``)."""
    for n, v in values.items():
        system = set_param(system, n, v)
    return validate(system)


def bounds(system: Drivetrain | GearTrain, name: str) -> tuple[float, float]:
    """Default design bounds (lo, hi) of a parameter, SI units.

    Relative parameters are bounded by multiples of their value in ``system``
    (inertias 0.5-2x, mesh stiffness 0.8-1.25x, ...); ``ze`` by [4, 48] (the paper's
    motors: Ze = 8 to 48), ``ripple`` by [0, 0.5], ``ripple_phase`` by [-pi, pi],
    ``crown`` by [0, 2].
    """
    check_names([name])
    p = PARAMETERS.get(name, Parameter(name, "", "graph parameter"))
    if not p.relative:
        return (p.lower, p.upper)
    v = float(np.asarray(get_param(system, name)))
    return (p.lower * v, p.upper * v)


def reflected_inertia(system: Drivetrain, I1=None, I23=None, I4=None):
    """Inertia reflected to the motor shaft, ``I1 + I23 (r1/r2)^2 + I4 (r1 r3/(r2 r4))^2`` (kg m^2).

    The rotating inertia the motor accelerates with the vehicle; the inertia budget
    of :mod:`notebooks/03_inertia_optimisation`. Arguments override the system's.
    """
    r1, r2, r3, r4 = system.radii
    i1 = system.I1 if I1 is None else I1
    i23 = system.I23 if I23 is None else I23
    i4 = system.I4 if I4 is None else I4
    return i1 + i23 * (r1 / r2) ** 2 + i4 * (r1 * r3 / (r2 * r4)) ** 2


#: The paper's inertias (kg m^2), Sec. 2.2, for reference in bounds and budgets.
PAPER_INERTIAS = dict(INERTIAS)
