"""Equations of motion: one vector field for the 3-DOF (Eq. 5), NTV (Eq. 6) and NTI (Eq. 7) models.

The models differ in two things only, and each is a sibling implementation of one
interface: the mesh stiffness (:class:`TimeVaryingStiffness` for NTV and the general
model, :class:`MeanStiffness` for NTI) and the coordinates (``dof = 2``: q1, q2 with
the balanced output torque as a load; ``dof = 3``: q1, q2, xi with the driveline
spring kt, ct). The backlash force law is a third, independent choice.

Vector field, in the model coordinates x (MODEL.md 3):

    phi''  = J^-1 ( [Te(t), 0, -T_load] - B^T [F1, F2(, kt xi + ct xi')] )
    x''    = B phi'' - alpha (x' + eps') - eps''
    F_j    = k_j(t) g_j(q_j - e_j) + c_j h_j (q_j' - e_j'),   c_j = beta kbar_j

with T_load = Tout (2-DOF) or 0 (3-DOF, where the spring carries the load).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp

from ._excitation import (
    mesh_frequencies,
    mesh_stiffness,
    motor_torque,
    static_deflection,
    unloaded_te,
    with_rates,
)
from ._forcelaw import AbstractBacklash, ExactBacklash, SmoothBacklash
from ._mechanics import coordinate_matrix
from ._params import Drivetrain


class AbstractStiffness(eqx.Module):
    """Interface: the mesh stiffness k_j(t) and the displacement excitation e_j(t)."""

    @abc.abstractmethod
    def stiffness_and_excitation(self, mesh, t, wm, fbar):
        """(k(t) N/m, e(t) m) of one mesh at the static mesh force ``fbar`` (N)."""


class TimeVaryingStiffness(AbstractStiffness):
    """NTV: ``k(t)`` of Eq. (3b) and ``e(t) = q_s(t) - Fbar / k(t)`` (Eq. 6)."""

    def stiffness_and_excitation(self, mesh, t, wm, fbar):
        k = mesh_stiffness(mesh, t, wm)
        return k, static_deflection(mesh, t, wm) - fbar / k


class MeanStiffness(AbstractStiffness):
    """NTI: ``k = kbar`` and ``e(t) = q_s(t) - Fbar / kbar`` (Eq. 7)."""

    def stiffness_and_excitation(self, mesh, t, wm, fbar):
        k = jnp.asarray(mesh.kbar, float)
        return k, static_deflection(mesh, t, wm) - fbar / k


class GearTrainModel(eqx.Module):
    """A choice of coordinates, mesh stiffness and backlash law.

    Attributes:
        dof: 2 (drive-mode model, Eqs. 6-7) or 3 (general model, Eq. 5).
        stiffness: :class:`TimeVaryingStiffness` or :class:`MeanStiffness`.
        backlash: :class:`ExactBacklash` or :class:`SmoothBacklash`.
        damping_in_backlash: if True the mesh damper acts inside the backlash too
            (``h = 1`` always); by default it acts only in contact.
        name: "nti", "ntv" or "3dof" (for reports).
    """

    dof: int = eqx.field(static=True)
    stiffness: AbstractStiffness
    backlash: AbstractBacklash
    damping_in_backlash: bool = eqx.field(static=True, default=False)
    name: str = eqx.field(static=True, default="")

    def __check_init__(self):
        if self.dof not in (2, 3):
            raise ValueError(f"dof = {self.dof}: the model has 2 or 3 degrees of freedom")


MODEL_NAMES = ("nti", "ntv", "3dof")
BACKLASH_NAMES = ("exact", "smooth")


def make_model(name: str = "nti", backlash: str = "exact", *, width: float | None = None,
               damping_in_backlash: bool = False, stiffness: str | None = None) -> GearTrainModel:
    """Build one of the paper's models by name.

    Args:
        name: "nti" (Eq. 7), "ntv" (Eq. 6) or "3dof" (Eq. 5, time-varying stiffness).
        backlash: "exact" or "smooth".
        width: smoothing width (m) of the smoothed law; default 0.25 um.
        damping_in_backlash: mesh damping also inside the backlash zone.
        stiffness: override the stiffness: "tv" (time-varying) or "mean".
    """
    if name not in MODEL_NAMES:
        raise ValueError(f"model = {name!r}: choose one of {', '.join(MODEL_NAMES)}")
    if backlash == "exact":
        if width is not None:
            raise ValueError("width applies to the smooth backlash only")
        law = ExactBacklash()
    elif backlash == "smooth":
        law = SmoothBacklash() if width is None else SmoothBacklash(width=width)
    else:
        raise ValueError(f"backlash = {backlash!r}: choose one of {', '.join(BACKLASH_NAMES)}")
    if stiffness is None:
        stiffness = "mean" if name == "nti" else "tv"
    if stiffness not in ("tv", "mean"):
        raise ValueError(f"stiffness = {stiffness!r}: choose 'tv' or 'mean'")
    stiff = TimeVaryingStiffness() if stiffness == "tv" else MeanStiffness()
    return GearTrainModel(dof=3 if name == "3dof" else 2, stiffness=stiff, backlash=law,
                          damping_in_backlash=damping_in_backlash, name=name)


class MeshState(eqx.Module):
    """Mesh quantities at one instant (SI): forces, contact indicators, excitations."""

    force: jnp.ndarray          # F_j (N), shape (2,)
    contact: jnp.ndarray        # h_j in [0, 1]
    relative: jnp.ndarray       # q_j - e_j (m)
    stiffness: jnp.ndarray      # k_j(t) (N/m)
    eps_rate: jnp.ndarray       # eps_j'(t) (m/s)
    eps_accel: jnp.ndarray      # eps_j''(t) (m/s^2)


def mesh_state(model: GearTrainModel, system: Drivetrain, t, q, qd, w1) -> MeshState:
    """Mesh forces of Eq. (4) at time t (s) for deflections q (m), rates qd (m/s)."""
    wm = mesh_frequencies(system, w1)
    fbar = system.mean_mesh_forces()
    ks, es, rates, eps_r, eps_a = [], [], [], [], []
    for j, mesh in enumerate(system.meshes):
        k = model.stiffness.stiffness_and_excitation(mesh, t, wm[j], fbar[j])[0]
        e, e_rate, _ = with_rates(
            lambda tt, m=mesh, j=j: model.stiffness.stiffness_and_excitation(m, tt, wm[j], fbar[j])[1],
            t,
        )
        _, er, ea = with_rates(lambda tt, m=mesh, j=j: unloaded_te(m, tt, wm[j]), t)
        ks.append(k)
        es.append(e)
        rates.append(e_rate)
        eps_r.append(er)
        eps_a.append(ea)
    k = jnp.stack(ks)
    e = jnp.stack(es)
    b = system.half_backlash
    rel = q - e
    g = model.backlash.gap(rel, b)
    h = model.backlash.contact(rel, b)
    h_damp = jnp.ones_like(h) if model.damping_in_backlash else h
    c = system.beta * system.kbar
    force = k * g + c * h_damp * (qd - jnp.stack(rates))
    return MeshState(force=force, contact=h, relative=rel, stiffness=k,
                     eps_rate=jnp.stack(eps_r), eps_accel=jnp.stack(eps_a))


def vector_field(t, y, args):
    """Right-hand side y' of the first-order system y = (x, x') (Eqs. 5-7).

    Args:
        t: time (s).
        y: state, shape (2 dof,): deflections (m[, rad]) then their rates.
        args: (model, system, w1) with w1 the nominal input speed (rad/s).
    """
    model, system, w1 = args
    n = model.dof
    x, v = y[:n], y[n:]
    ms = mesh_state(model, system, t, x[:2], v[:2], w1)
    te = motor_torque(system.motor, t, w1)
    zero = jnp.zeros_like(te)
    if n == 3:
        spring = system.kt * x[2] + system.beta * system.kt * v[2]
        gen = jnp.concatenate([ms.force, spring[None]])
        torques = jnp.stack([te, zero, zero])
        eps_r = jnp.concatenate([ms.eps_rate, zero[None]])
        eps_a = jnp.concatenate([ms.eps_accel, zero[None]])
    else:
        gen = ms.force
        torques = jnp.stack([te, zero, -system.output_torque()])
        eps_r, eps_a = ms.eps_rate, ms.eps_accel
    bmat = coordinate_matrix(system, n)
    phi_dd = (torques - bmat.T @ gen) / system.inertias
    acc = bmat @ phi_dd - system.alpha * (v + eps_r) - eps_a
    return jnp.concatenate([v, acc])


def static_equilibrium(model: GearTrainModel, system: Drivetrain):
    """Static equilibrium on the drive flank at the mean drive torque.

    ``q_j = b_j + dbar_j`` (both meshes loaded, the tables' deflection), ``xi =
    Tout / kt``, all rates zero. Returns the state y, shape (2 dof,).
    """
    q = system.half_backlash + system.dbar
    if model.dof == 3:
        q = jnp.concatenate([q, (system.output_torque() / system.kt)[None]])
    return jnp.concatenate([q, jnp.zeros_like(q)])


__all__ = [
    "AbstractStiffness", "TimeVaryingStiffness", "MeanStiffness", "GearTrainModel",
    "make_model", "MeshState", "mesh_state", "vector_field", "static_equilibrium",
    "AbstractBacklash", "ExactBacklash", "SmoothBacklash",
]
