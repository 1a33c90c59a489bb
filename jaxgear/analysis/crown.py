"""The crown-scale family of tooth modifications (paper Table 3): trains A, B and C as one
differentiable family of mesh excitations.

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

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete
from ..model.graph import PAPER_MESHES, GearTrain
from ..model.params import Drivetrain, MeshExcitation
from ..model.presets import EXCITATION_TABLES, N_PER_UM, UM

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


def with_crown(system: Drivetrain | GearTrain, s) -> Drivetrain | GearTrain:
    """``system`` with both mesh excitations replaced by the crown family at s.

    On a :class:`GearTrain` the train must have the paper's two meshes ``m1``, ``m2``
    (e.g. :func:`jaxgear.paper_graph` of a Drivetrain); their excitations are replaced,
    as on the Drivetrain.
    """
    if isinstance(system, GearTrain):
        _check_paper_meshes(system)
    _check_crown_torque(system)
    sc = _concrete(s)
    if sc is not None and not (CROWN_RANGE[0] <= float(sc) <= CROWN_RANGE[1]):
        raise ParameterError(f"crown = {float(sc)!r}: the crown scale must lie in [0, 2]"
                             " (0 = train A, 1 = B, 2 = C)")
    if isinstance(system, GearTrain):
        return eqx.tree_at(lambda t: tuple(m.excitation for m in t.meshes), system, crown_meshes(s))
    return eqx.tree_at(lambda t: t.meshes, system, crown_meshes(s))


def _check_paper_meshes(train: GearTrain) -> None:
    names = tuple(m.name for m in train.meshes)
    if names != PAPER_MESHES:
        raise ParameterError(f"crown: the crown family (Table 3) is the paper's two meshes"
                             f" {', '.join(PAPER_MESHES)}; {train.name} has meshes {', '.join(names)}")


def _excitations(system) -> tuple:
    """The mesh excitations (:class:`MeshExcitation`) of a Drivetrain or a GearTrain."""
    if isinstance(system, GearTrain):
        _check_paper_meshes(system)
        return tuple(m.excitation for m in system.meshes)
    return tuple(system.meshes)


def crown_of(system: Drivetrain | GearTrain) -> float:
    """The crown scale s whose family member equals ``system``'s meshes.

    The family's (kbar, dbar, a cos p, a sin p) are quadratic polynomials in s, so the
    squared distance to the system's is a quartic: its minimum on [0, 2] is found
    exactly (numpy, no tracing). Raises :class:`ParameterError` when the meshes are
    not on the family (an entry off by more than 1e-9 of its scale: 100 N/um for
    kbar, 10 um for dbar, 10 N/um and 0.1 um for the harmonics).
    """
    meshes = _excitations(system)
    _check_crown_torque(system)
    target = np.asarray(_mesh_vector(meshes), float)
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
