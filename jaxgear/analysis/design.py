"""Design parameterisations of a :class:`jaxgear.Drivetrain`: named parameters and the
crown-scale family of tooth modifications.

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

Crown scale (paper Table 3, Tables 2 and 4 at 200 N m): trains A, B and C are one
family per mesh, profile and lead crowns of 0, 1x and 2x (5/5 um on mesh 1, 7/7 um on
mesh 2). :func:`crown_meshes` interpolates their excitations with the quadratic
Lagrange polynomials through s = 0 (A), 1 (B), 2 (C):

    kbar(s) = sum_i L_i(s) kbar_i,   dbar(s) = sum_i L_i(s) dbar_i,
    c_k(s)  = sum_i L_i(s) a_ik exp(j p_ik)     for every Fourier term (kappa/phi,
                                                delta/psi, upsilon/theta),
    L_0 = (s-1)(s-2)/2,  L_1 = s(2-s),  L_2 = s(s-1)/2,

then ``a_k = |c_k|``, ``p_k = arg c_k``. The excitation (Eq. 3) depends on
``a cos p`` and ``a sin p`` only, i.e. on Re c and Im c, which are quadratic
polynomials in s: the family is smooth in s and exact at A, B, C. The polar form
needs care where ``c = 0``: train A's unloaded TE is zero, so every upsilon term
vanishes at s = 0, where |c| and arg c have no derivative. The upsilon terms are
therefore written ``c(s) = s d(s)``, ``d(s) = (2 - s) c_B + (s - 1) c_C / 2``, and
stored as the amplitude ``s |d(s)|`` with phase ``arg d(s)``: both differentiable on
[0, 2], since ``min |d|`` there is 0.0074 um (mesh 2, third harmonic). No other term
reaches zero on [0, 2]; the closest is mesh 1 delta_1 (0.0003 um at s = 1.86, against
0.05-0.2 um at A, B, C), where its phase turns quickly but ``a cos p``, ``a sin p``
and their derivatives stay those of the polynomials (checked in the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete
from ..model.params import Drivetrain, MeshExcitation
from ..model.presets import EXCITATION_TABLES, INERTIAS, N_PER_UM, UM

#: Torque (N m) at which the paper tabulates all three trains (Tables 2 and 4).
CROWN_TORQUE = 200.0
#: Crown-scale range: s = 0 (train A), 1 (B), 2 (C).
CROWN_RANGE = (0.0, 2.0)
#: Profile and lead crown (um) per unit of s, per mesh (Table 3).
CROWN_PER_UNIT_UM = (5.0, 7.0)


# ---- the crown-scale family ------------------------------------------------------
def lagrange_weights(s):
    """(L_0, L_1, L_2)(s) of the quadratic through s = 0, 1, 2; shape (3,) + shape(s)."""
    s = jnp.asarray(s, float)
    return jnp.stack([(s - 1.0) * (s - 2.0) / 2.0, s * (2.0 - s), s * (s - 1.0) / 2.0])


def _table_arrays(mesh: int, key: str):
    """(3, K) or (3,) array of Table 2/4 entry ``key`` for trains A, B, C (table units)."""
    return np.array([np.asarray(EXCITATION_TABLES[(t, CROWN_TORQUE)][mesh][key], float)
                     for t in ("A", "B", "C")])


def _complex_table(mesh: int, amp: str, phase: str):
    a = _table_arrays(mesh, amp)
    p = _table_arrays(mesh, phase)
    return a * np.cos(p), a * np.sin(p)          # (3, K) real and imaginary parts


def _polar(re, im):
    """(|c|, arg c) of c = re + j im; the amplitude has a zero-safe derivative."""
    r2 = re * re + im * im
    safe = jnp.where(r2 > 0, r2, 1.0)
    return jnp.where(r2 > 0, jnp.sqrt(safe), 0.0), jnp.arctan2(im, jnp.where(r2 > 0, re, 1.0))


def crown_coefficients(s, mesh: int):
    """Interpolated Fourier terms of mesh ``mesh`` (0 or 1) at crown scale ``s``.

    Returns a dict in table units (N/um, um, rad): kbar, dbar, and (amplitude,
    phase) pairs kappa/phi, delta/psi, upsilon/theta, each of shape (3,). The
    upsilon amplitude is signed-safe at s = 0 (see the module docstring).
    """
    w = lagrange_weights(s)
    out = {"kbar": w @ jnp.asarray(_table_arrays(mesh, "kbar")),
           "dbar": w @ jnp.asarray(_table_arrays(mesh, "dbar"))}
    for amp, phase in (("kappa", "phi"), ("delta", "psi")):
        re, im = _complex_table(mesh, amp, phase)
        out[amp], out[phase] = _polar(w @ jnp.asarray(re), w @ jnp.asarray(im))
    re, im = _complex_table(mesh, "upsilon", "theta")
    if np.any(re[0]) or np.any(im[0]):
        raise AssertionError("train A's unloaded TE is expected to be zero")
    s = jnp.asarray(s, float)
    d_re = (2.0 - s) * jnp.asarray(re[1]) + (s - 1.0) / 2.0 * jnp.asarray(re[2])
    d_im = (2.0 - s) * jnp.asarray(im[1]) + (s - 1.0) / 2.0 * jnp.asarray(im[2])
    a, p = _polar(d_re, d_im)
    out["upsilon"], out["theta"] = s * a, p
    return out


def crown_meshes(s) -> tuple:
    """(mesh 1, mesh 2) :class:`MeshExcitation` at crown scale s (SI units), Tables 2-4.

    Exact at s = 0, 1, 2 (trains A, B, C at 200 N m); differentiable in s.
    """
    meshes = []
    for j in range(2):
        c = crown_coefficients(s, j)
        meshes.append(MeshExcitation(
            kbar=c["kbar"] * N_PER_UM, kappa=c["kappa"] * N_PER_UM, phi=c["phi"],
            dbar=c["dbar"] * UM, delta=c["delta"] * UM, psi=c["psi"],
            upsilon=c["upsilon"] * UM, theta=c["theta"], name=f"mesh{j + 1}"))
    return tuple(meshes)


def with_crown(system: Drivetrain, s) -> Drivetrain:
    """``system`` with both mesh excitations replaced by the crown family at s."""
    _check_crown_torque(system)
    sc = _concrete(s)
    if sc is not None and not (CROWN_RANGE[0] <= float(sc) <= CROWN_RANGE[1]):
        raise ParameterError(f"crown = {float(sc)!r}: the crown scale must lie in [0, 2]"
                             " (0 = train A, 1 = B, 2 = C)")
    return eqx.tree_at(lambda t: t.meshes, system, crown_meshes(s))


def crown_of(system: Drivetrain) -> float:
    """The crown scale s whose family member equals ``system``'s meshes.

    The family's (kbar, dbar, a cos p, a sin p) are quadratic polynomials in s, so the
    squared distance to the system's is a quartic: its minimum on [0, 2] is found
    exactly (numpy, no tracing). Raises :class:`ParameterError` when the meshes are
    not on the family (an entry off by more than 1e-9 of its scale: 100 N/um for
    kbar, 10 um for dbar, 10 N/um and 0.1 um for the harmonics).
    """
    _check_crown_torque(system)
    target = np.asarray(_mesh_vector(system.meshes), float)
    coef, scale = _family_polynomials()                  # (3, n): c0 + c1 s + c2 s^2
    r = (coef - np.stack([target, 0 * target, 0 * target])) / scale
    quartic = np.zeros(5)                                # sum of (r0 + r1 s + r2 s^2)^2
    for i in range(3):
        for j in range(3):
            quartic[i + j] += float(np.sum(r[i] * r[j]))
    deriv = np.polynomial.polynomial.polyder(quartic)
    cands = [0.0, 2.0] + [float(x.real) for x in np.polynomial.polynomial.polyroots(deriv)
                          if abs(x.imag) < 1e-9 and 0.0 <= x.real <= 2.0]
    resid = [np.max(np.abs(r[0] + c * r[1] + c * c * r[2])) for c in cands]
    k = int(np.argmin(resid))
    if resid[k] > 1e-9:
        raise ParameterError("crown: the meshes of this system are not on the Table 3 crown family"
                             " (trains A-C at 200 N m); set crown first with with_crown()")
    s = cands[k]
    return float(round(s)) if abs(s - round(s)) < 1e-9 else s


def _family_polynomials():
    """Power-basis coefficients (3, n) in s of the family's :func:`_mesh_vector`, and its scale."""
    # L0 = 1 - 1.5 s + 0.5 s^2, L1 = 2 s - s^2, L2 = -0.5 s + 0.5 s^2
    lag = np.array([[1.0, 0.0, 0.0], [-1.5, 2.0, -0.5], [0.5, -1.0, 0.5]])   # rows: power 0, 1, 2
    parts = []
    for j in range(2):
        parts.append(_table_arrays(j, "kbar")[:, None] * N_PER_UM)
        parts.append(_table_arrays(j, "dbar")[:, None] * UM)
        for amp, ph in (("kappa", "phi"), ("delta", "psi"), ("upsilon", "theta")):
            re, im = _complex_table(j, amp, ph)
            u = N_PER_UM if amp == "kappa" else UM
            parts += [re * u, im * u]
    values = np.concatenate(parts, axis=1)              # (3 trains, n)
    return lag @ values, np.asarray(_scale_vector())


def _mesh_vector(meshes):
    parts = []
    for m in meshes:
        parts += [jnp.atleast_1d(m.kbar), jnp.atleast_1d(m.dbar)]
        for a, p in ((m.kappa, m.phi), (m.delta, m.psi), (m.upsilon, m.theta)):
            parts += [a * jnp.cos(p), a * jnp.sin(p)]
    return jnp.concatenate(parts)


def _scale_vector():
    parts = []
    for j in range(2):
        parts += [np.full(1, 1e8), np.full(1, 1e-5)]
        parts += [np.full(3, 1e7)] * 2 + [np.full(3, 1e-7)] * 4
    return np.concatenate(parts)


def _check_crown_torque(system):
    t = _concrete(system.motor.torque)
    if t is not None and float(t) != CROWN_TORQUE:
        raise ParameterError(f"crown: motor.torque = {float(t)!r} N m; the crown family (Tables 2-4)"
                             f" is tabulated at {CROWN_TORQUE:g} N m only")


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


def _graph(system):
    from ..model.graph import GearTrain

    return isinstance(system, GearTrain)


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


def get_param(system: Drivetrain, name: str):
    """Value of the named parameter (SI units), a 0-d array (``crown``: a float)."""
    if _graph(system) and name != "crown":         # the graph's own names (dotted or short)
        from ..model.paths import get_value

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


def get_params(system: Drivetrain, names) -> dict:
    """{name: value} of the named parameters, NumPy ``float64`` scalars (SI units).

    A result, so NumPy (the package's convention for results): the values print, compare
    and serialise as plain numbers, and feed straight back into :func:`set_params`. The
    system must be concrete; inside ``jit``/``grad`` use :func:`get_param`, which returns
    a (traceable) 0-d JAX array.
    """
    return {n: np.float64(np.asarray(get_param(system, n))) for n in check_names(names)}


def set_param(system: Drivetrain, name: str, value) -> Drivetrain:
    """``system`` with the named parameter set to ``value`` (SI units); traceable.

    Concrete values are checked (positive where physical, the crown scale in [0, 2]);
    the error names the parameter.
    """
    if _graph(system) and name != "crown":         # the graph's own names (dotted or short)
        from ..model.paths import set_value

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


def set_params(system: Drivetrain, values: dict) -> Drivetrain:
    """``system`` with every ``{name: value}`` set (in the order given), then checked
    as a whole (:func:`jaxgear.validate`: the ranges of docs/model.md, "Validity
    ranges"; traced values are skipped, so this works inside ``jit``/``grad``)."""
    from ..model.params import validate

    for n, v in values.items():
        system = set_param(system, n, v)
    return validate(system)


def bounds(system: Drivetrain, name: str) -> tuple[float, float]:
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


# ---- tooth modifications through the contact model ---------------------------------
#: Tooth-modification parameters of :class:`ContactDesign` (m): name -> (field, mesh index).
CONTACT_PARAMETERS = {f"{short}{j + 1}": (field, j) for j in range(2) for short, field in (
    ("profile_crown", "profile_crown_m"), ("lead_crown", "lead_crown_m"), ("tip_relief", "tip_relief_m"))}
#: Table names that the contact model overrides, so a ContactDesign refuses them.
_CONTACT_OVERRIDES = ("k1", "k2", "crown")


class ContactDesign(eqx.Module):
    """Design map in which both meshes' excitations come from the tooth contact model.

    The physical counterpart of the crown scale: the names of :data:`CONTACT_PARAMETERS`
    (``profile_crown1``, ``lead_crown2``, ``tip_relief1``, ..., in m, the pair's combined
    modification of mesh 1 or 2) and every name of :data:`PARAMETERS` but k1, k2 and
    crown (which the contact model sets). ``apply`` sets the named values and then
    recomputes both meshes with :func:`jaxgear.with_ltca_excitations` at the system's
    drive torque, so an objective of ``apply(system, values)`` is differentiable from
    the micro-geometry through the load sharing and the dynamics.

    Attributes:
        modifications: (mesh 1, mesh 2) :class:`jaxgear.Modifications`, the nominal design.
        definition: the contact model's split of the loaded TE ("tangent", default, or
            "secant").
        pairs: (mesh 1, mesh 2) :class:`jaxgear.GearPair`; default Table 1's (built here,
            outside any trace, so that their static line counts are known).
        face: the face model, :class:`jaxgear.CoupledSlices` (default) or
            :class:`jaxgear.IndependentSlices`.
    """

    modifications: tuple
    pairs: tuple
    face: object
    definition: str = eqx.field(static=True)

    def __init__(self, modifications, definition: str = "tangent", pairs=None, face=None):
        from ..contact.face import AbstractFace, CoupledSlices
        from ..contact.ltca import DEFINITIONS, paper_gear_pair

        if definition not in DEFINITIONS:
            raise ParameterError(f"definition = {definition!r}: choose {' or '.join(DEFINITIONS)}")
        face = CoupledSlices() if face is None else face
        if not isinstance(face, AbstractFace):
            raise ParameterError(f"face = {face!r}: give CoupledSlices() or IndependentSlices()")
        self.modifications = tuple(modifications)
        self.pairs = (paper_gear_pair(1), paper_gear_pair(2)) if pairs is None else tuple(pairs)
        self.face = face
        self.definition = definition

    def check(self, names) -> list[str]:
        """``names`` as a list of known, unrepeated names; else :class:`ParameterError`."""
        if isinstance(names, str):
            names = [n.strip() for n in names.split(",") if n.strip()]
        names = list(names)
        table = [n for n in names if n not in CONTACT_PARAMETERS]
        bad = [n for n in table if n in _CONTACT_OVERRIDES]
        if bad:
            raise ParameterError(f"{bad[0]}: with the excitations from the tooth contact model it is"
                                 f" not a free parameter; use {', '.join(CONTACT_PARAMETERS)}")
        unknown = [n for n in table if n not in PARAMETERS]
        if unknown:
            known = [n for n in PARAMETERS if n not in _CONTACT_OVERRIDES] + list(CONTACT_PARAMETERS)
            raise ParameterError(f"parameter {unknown[0]!r} is unknown (known with the contact model:"
                                 f" {', '.join(known)})")
        if not names:
            check_names(names)
        if len(set(names)) != len(names):
            raise ParameterError(f"parameters {names}: a name is repeated")
        return names

    def get(self, system: Drivetrain, name: str):
        """Value of ``name`` (SI units)."""
        if name in CONTACT_PARAMETERS:
            field, j = CONTACT_PARAMETERS[name]
            return jnp.asarray(getattr(self.modifications[j], field), float)
        return get_param(system, self.check([name])[0])

    def apply(self, system: Drivetrain, values: dict) -> Drivetrain:
        """``system`` with ``values`` set and both meshes from the contact model."""
        from ..contact.ltca import with_ltca_excitations

        mods = list(self.modifications)
        table = {}
        for n, v in values.items():
            if n not in CONTACT_PARAMETERS:
                table[n] = v
                continue
            field, j = CONTACT_PARAMETERS[n]
            c = _concrete(v)
            if c is not None and not (np.all(np.isfinite(c)) and np.all(c >= 0)):
                raise ParameterError(f"{n} = {float(c)!r} m: a modification must be finite and >= 0")
            mods[j] = eqx.tree_at(lambda m, f=field: getattr(m, f), mods[j], jnp.asarray(v, float))
        if table:
            self.check(list(table))
            system = set_params(system, table)
        return with_ltca_excitations(system, tuple(mods), pairs=self.pairs, definition=self.definition,
                                     face=self.face)


#: Modification fields a graph mesh's tooth table offers as parameters (m):
#: ``mesh.NAME.profile_crown_m`` and so on (:class:`GraphContactDesign`).
MODIFICATION_FIELDS = ("profile_crown_m", "lead_crown_m", "tip_relief_m")
#: Fields of a graph mesh's excitation, which the contact model sets.
_EXCITATION_FIELDS = ("kbar", "kappa", "phi", "dbar", "delta", "psi", "upsilon", "theta")


def mesh_modification(name: str):
    """``(mesh, field)`` of a dotted modification name ``mesh.NAME.FIELD`` (FIELD in
    :data:`MODIFICATION_FIELDS`; NAME may hold dots), else None."""
    if not isinstance(name, str) or not name.startswith("mesh.") or name.count(".") < 2:
        return None
    mesh, field = name[len("mesh."):].rsplit(".", 1)
    return (mesh, field) if field in MODIFICATION_FIELDS else None


def is_modification(name: str) -> bool:
    """Whether ``name`` is a tooth modification of the contact model (m, >= 0): a
    :data:`CONTACT_PARAMETERS` name or a graph mesh's ``mesh.NAME.lead_crown_m`` etc."""
    return name in CONTACT_PARAMETERS or mesh_modification(name) is not None


class GraphContactDesign(eqx.Module):
    """:class:`ContactDesign` for a graph train: every mesh from the contact model.

    Parameters: each mesh's modifications by dotted name, ``mesh.NAME.profile_crown_m``,
    ``mesh.NAME.lead_crown_m``, ``mesh.NAME.tip_relief_m`` (m, the pair's combined
    modification), and every dotted graph name (``body.NAME.inertia``, ``ze``, ...) but
    the meshes' excitations (``mesh.NAME.kbar``, ...), which the contact model sets.
    ``apply`` sets the values and recomputes every mesh with
    :func:`jaxgear.with_ltca_excitations` at the train's drive torque.

    Attributes:
        modifications: {mesh name: :class:`jaxgear.Modifications`}, the nominal design
            (every mesh of the train).
        pairs: {mesh name: :class:`jaxgear.GearPair`} (calibrated or not), every mesh.
        face, definition: as :class:`ContactDesign`.
    """

    modifications: dict
    pairs: dict
    face: object
    definition: str = eqx.field(static=True)

    def __init__(self, modifications: dict, pairs: dict, definition: str = "tangent", face=None):
        from ..contact.face import AbstractFace, CoupledSlices
        from ..contact.ltca import DEFINITIONS

        if definition not in DEFINITIONS:
            raise ParameterError(f"definition = {definition!r}: choose {' or '.join(DEFINITIONS)}")
        face = CoupledSlices() if face is None else face
        if not isinstance(face, AbstractFace):
            raise ParameterError(f"face = {face!r}: give CoupledSlices() or IndependentSlices()")
        if set(modifications) != set(pairs):
            raise ParameterError(f"modifications for {sorted(modifications)} but pairs for {sorted(pairs)}:"
                                 " give both for every mesh")
        self.modifications = dict(modifications)
        self.pairs = dict(pairs)
        self.face = face
        self.definition = definition

    def check(self, names) -> list[str]:
        """``names`` as a list of known, unrepeated names; else :class:`ParameterError`."""
        names = check_names(names)
        for n in names:
            mod = mesh_modification(n)
            if mod is not None:
                if mod[0] not in self.pairs:
                    raise ParameterError(f"{n}: no mesh {mod[0]!r} (meshes: {', '.join(self.pairs)})")
                continue
            if n.startswith("mesh.") and n.rsplit(".", 1)[-1] in _EXCITATION_FIELDS:
                raise ParameterError(f"{n}: with the excitations from the tooth contact model it is not a"
                                     " free parameter; use mesh.NAME." + ", mesh.NAME.".join(MODIFICATION_FIELDS))
        return names

    def get(self, system, name: str):
        """Value of ``name`` (SI units)."""
        mod = mesh_modification(name)
        if mod is not None:
            self.check([name])
            return jnp.asarray(getattr(self.modifications[mod[0]], mod[1]), float)
        return get_param(system, self.check([name])[0])

    def apply(self, system, values: dict):
        """``system`` with ``values`` set and every mesh from the contact model."""
        from ..contact.ltca import with_ltca_excitations

        mods = dict(self.modifications)
        table = {}
        for n, v in values.items():
            mod = mesh_modification(n)
            if mod is None:
                table[n] = v
                continue
            c = _concrete(v)
            if c is not None and not (np.all(np.isfinite(c)) and np.all(c >= 0)):
                raise ParameterError(f"{n} = {float(c)!r} m: a modification must be finite and >= 0")
            mesh, field = mod
            mods[mesh] = eqx.tree_at(lambda m, f=field: getattr(m, f), mods[mesh], jnp.asarray(v, float))
        if table:
            self.check(list(table))
            system = set_params(system, table)
        return with_ltca_excitations(system, mods, pairs=self.pairs, definition=self.definition,
                                     face=self.face)


#: The paper's inertias (kg m^2), Sec. 2.2, for reference in bounds and budgets.
PAPER_INERTIAS = dict(INERTIAS)

__all__ = [
    "PARAMETERS", "Parameter", "check_names", "get_param", "get_params", "set_param", "set_params",
    "bounds", "crown_meshes", "crown_coefficients", "with_crown", "crown_of", "lagrange_weights",
    "reflected_inertia", "CROWN_RANGE", "CROWN_TORQUE", "ContactDesign", "CONTACT_PARAMETERS",
    "GraphContactDesign", "MODIFICATION_FIELDS", "mesh_modification", "is_modification",
]
