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

from ..model.excitation import mesh_frequencies, mesh_signals, motor_torque
from ..model.forcelaw import AbstractBacklash, ExactBacklash, SmoothBacklash
from ..model.params import Drivetrain


class AbstractStiffness(eqx.Module):
    """Interface: the mesh stiffness k_j(t) and the displacement excitation e_j(t)."""

    @abc.abstractmethod
    def stiffness_and_excitation(self, signals, kbar, fbar):
        """(k N/m, e m, e' m/s) of one mesh from its :class:`MeshSignals` at load ``fbar`` (N)."""


class TimeVaryingStiffness(AbstractStiffness):
    """NTV: ``k(t)`` of Eq. (3b) and ``e(t) = q_s(t) - Fbar / k(t)`` (Eq. 6)."""

    def stiffness_and_excitation(self, signals, kbar, fbar):
        k = signals.k
        return k, signals.qs - fbar / k, signals.qs_rate + fbar * signals.k_rate / k ** 2


class MeanStiffness(AbstractStiffness):
    """NTI: ``k = kbar`` and ``e(t) = q_s(t) - Fbar / kbar`` (Eq. 7)."""

    def stiffness_and_excitation(self, signals, kbar, fbar):
        k = jnp.asarray(kbar, float)
        return k, signals.qs - fbar / k, signals.qs_rate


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


class Excitation(eqx.Module):
    """Everything in the equations of motion that depends on time only (SI units).

    Splitting it from the state lets a fixed-step integrator evaluate it for all
    stage times at once (vectorised) before stepping; the equations stay written once.

    Attributes:
        stiffness: k_j(t) (N/m), shape (2,).
        e: displacement excitation e_j(t) (m), Eqs. (6)-(7).
        e_rate: e_j'(t) (m/s).
        eps_rate, eps_accel: unloaded TE rate (m/s) and acceleration (m/s^2).
        torque: motor torque Te(t) (N m), Eqs. (1), (10).
    """

    stiffness: jnp.ndarray
    e: jnp.ndarray
    e_rate: jnp.ndarray
    eps_rate: jnp.ndarray
    eps_accel: jnp.ndarray
    torque: jnp.ndarray


def excitation(model: GearTrainModel, system: Drivetrain, t, w1) -> Excitation:
    """The time-dependent inputs at time t (s) and nominal input speed w1 (rad/s)."""
    wm = mesh_frequencies(system, w1)
    fbar = system.excitation_loads()
    out = []
    for j, mesh in enumerate(system.meshes):
        sig = mesh_signals(mesh, t, wm[j])
        k, e, e_rate = model.stiffness.stiffness_and_excitation(sig, mesh.kbar, fbar[j])
        out.append((k, e, e_rate, sig.eps_rate, sig.eps_accel))
    k, e, e_rate, eps_r, eps_a = (jnp.stack([o[i] for o in out]) for i in range(5))
    return Excitation(stiffness=k, e=e, e_rate=e_rate, eps_rate=eps_r, eps_accel=eps_a,
                      torque=motor_torque(system.motor, t, w1))


class MeshState(eqx.Module):
    """Mesh quantities at one instant (SI): forces, contact indicators, relative deflection."""

    force: jnp.ndarray          # F_j (N), shape (2,)
    contact: jnp.ndarray        # h_j in [0, 1]
    relative: jnp.ndarray       # q_j - e_j (m)


def mesh_forces(model: GearTrainModel, system: Drivetrain, q, qd, exc: Excitation) -> MeshState:
    """Mesh forces of Eq. (4), ``F = k g(q - e) + c h (q' - e')``, for q (m), qd (m/s)."""
    b = system.half_backlash
    rel = q - exc.e
    g = model.backlash.gap(rel, b)
    h = model.backlash.contact(rel, b)
    h_damp = jnp.ones_like(h) if model.damping_in_backlash else h
    c = system.beta * system.kbar
    force = exc.stiffness * g + c * h_damp * (qd - exc.e_rate)
    return MeshState(force=force, contact=h, relative=rel)


def mesh_state(model: GearTrainModel, system: Drivetrain, t, q, qd, w1) -> MeshState:
    """Mesh forces at time t (s): :func:`mesh_forces` with the excitation at t."""
    return mesh_forces(model, system, q, qd, excitation(model, system, t, w1))


def dynamics(model: GearTrainModel, system: Drivetrain, y, exc: Excitation):
    """State derivative y' for state y = (x, x') under the excitation ``exc`` (Eqs. 5-7).

    Written component by component (no small matrix products) so that XLA fuses it
    into a few kernels; it is the matrix form of the module docstring.
    """
    n = model.dof
    x, v = y[:n], y[n:]
    ms = mesh_forces(model, system, x[:2], v[:2], exc)
    f1, f2 = ms.force[0], ms.force[1]
    r1, r2, r3, r4 = system.radii[0], system.radii[1], system.radii[2], system.radii[3]
    if n == 3:
        load = system.kt * x[2] + system.beta * system.kt * v[2]   # driveline spring on g4
    else:
        load = system.output_torque()                              # balanced output torque
    p1 = (exc.torque - r1 * f1) / system.I1                        # phi_1''
    p23 = (r2 * f1 - r3 * f2) / system.I23                         # phi_23''
    p4 = (r4 * f2 - load) / system.I4                              # phi_4''
    a = system.alpha
    acc = [r1 * p1 - r2 * p23 - a * (v[0] + exc.eps_rate[0]) - exc.eps_accel[0],
           r3 * p23 - r4 * p4 - a * (v[1] + exc.eps_rate[1]) - exc.eps_accel[1]]
    if n == 3:
        acc.append(p4 - a * v[2])
    return jnp.concatenate([v, jnp.stack(acc)])


def vector_field(t, y, args):
    """Right-hand side y' of the first-order system y = (x, x') (Eqs. 5-7).

    Args:
        t: time (s).
        y: state, shape (2 dof,): deflections (m[, rad]) then their rates.
        args: (model, system, w1) with w1 the nominal input speed (rad/s).
    """
    model, system, w1 = args
    return dynamics(model, system, y, excitation(model, system, t, w1))


def static_equilibrium(model: GearTrainModel, system: Drivetrain):
    """Static equilibrium at the mean motor torque at t = 0, on the flank that carries it.

    ``q_j = s b_j + (dbar_j - L_j / kbar_j) + Fbar_j / kbar_j`` with s = sign of the
    torque, L_j the load of the mesh series and Fbar_j of MODEL.md 4 (negative in
    regen); at the tables' own torque this is ``q_j = b_j + dbar_j``. ``xi = Tout / kt``;
    all rates zero. Returns the state y, shape (2 dof,).
    """
    from ..model.excitation import mean_torque

    torque = mean_torque(system.motor, 0.0)
    side = jnp.where(torque >= 0, 1.0, -1.0)
    fbar = system.mean_mesh_forces(torque)
    q = side * system.half_backlash + system.dbar + (fbar - system.excitation_loads()) / system.kbar
    if model.dof == 3:
        q = jnp.concatenate([q, (system.output_torque(torque) / system.kt)[None]])
    return jnp.concatenate([q, jnp.zeros_like(q)])


__all__ = [
    "AbstractStiffness", "TimeVaryingStiffness", "MeanStiffness", "GearTrainModel",
    "make_model", "Excitation", "excitation", "MeshState", "mesh_forces", "mesh_state",
    "dynamics", "vector_field", "static_equilibrium",
    "AbstractBacklash", "ExactBacklash", "SmoothBacklash",
]
