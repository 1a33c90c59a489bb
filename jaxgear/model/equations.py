"""Equations of motion: one vector field for every gear train (paper Eqs. 5-7).

The models differ in three independent choices, each a sibling implementation of one
interface or a static flag: the mesh stiffness (:class:`TimeVaryingStiffness` for NTV
and the general model, :class:`MeanStiffness` for NTI), the load (``grounded``: the
shafts to ground carry it, the general model of Eq. 5; otherwise the balanced mean
output torque on the load body, the drive-mode model of Eqs. 6-7) and the backlash
force law.

Vector field, in the coordinates ``x = T phi`` of :mod:`jaxgear.model.linear_form`
(for the paper's train, ``x = (q1, q2[, xi]) + eps``):

    x''  = b_m Te(t) - b_l T_load - A_R [F; tau] - alpha x'
    F_j  = k_j(t) g_j(q_j - e_j) + c_j h_j (q_j' - e_j'),   c_j = beta kbar_j      (Eq. 4)
    q_j  = (Q x)_j - eps_j(t),   tau_i = k_i (Q x)_i + c_i (Q x')_i

with the unloaded transmission error eps_j and ``e_j = q_sj - Fbar_j / k_j`` (Eqs. 6-7).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp

from .excitation import mean_torque, mesh_signals, motor_torque
from .forcelaw import AbstractBacklash, ExactBacklash, SmoothBacklash
from .graph import GearTrain, as_train
from .linear_form import LinearForm, apply_q, linear_form, static_forces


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
    """A choice of load model, mesh stiffness and backlash law.

    Attributes:
        grounded: True for the general model (Eq. 5): shafts to ground carry the load
            (the paper's 3-DOF model). False for the drive-mode model (Eqs. 6-7): the
            load body takes the balanced mean output torque, shafts to ground dropped.
        stiffness: :class:`TimeVaryingStiffness` or :class:`MeanStiffness`.
        backlash: :class:`ExactBacklash` or :class:`SmoothBacklash`.
        damping_in_backlash: if True the mesh damper acts inside the backlash too
            (``h = 1`` always); by default it acts only in contact.
        name: "nti", "ntv" or "3dof" (for reports).
    """

    grounded: bool = eqx.field(static=True)
    stiffness: AbstractStiffness
    backlash: AbstractBacklash
    damping_in_backlash: bool = eqx.field(static=True, default=False)
    name: str = eqx.field(static=True, default="")


MODEL_NAMES = ("nti", "ntv", "3dof")
BACKLASH_NAMES = ("exact", "smooth")


def make_model(name: str = "nti", backlash: str = "exact", *, width: float | None = None,
               damping_in_backlash: bool = False, stiffness: str | None = None) -> GearTrainModel:
    """Build one of the paper's models by name.

    Args:
        name: "nti" (Eq. 7), "ntv" (Eq. 6): drive-mode model with mean or time-varying
            stiffness; "3dof" (Eq. 5): the general model (shafts to ground carry the
            load), time-varying stiffness.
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
    return GearTrainModel(grounded=name == "3dof", stiffness=stiff, backlash=law,
                          damping_in_backlash=damping_in_backlash, name=name)


def prepare(model: GearTrainModel, system) -> tuple[GearTrain, LinearForm]:
    """(train, linear form) of a system (a :class:`GearTrain` or the paper's Drivetrain)."""
    train = as_train(system)
    return train, linear_form(train, model.grounded)


def coordinate_count(model: GearTrainModel, system) -> int:
    """Number of integrated coordinates n; the state has 2 n entries."""
    return prepare(model, system)[1].n


class Excitation(eqx.Module):
    """Everything in the equations of motion that depends on time only (SI units).

    Splitting it from the state lets a fixed-step integrator evaluate it for all
    stage times at once (vectorised) before stepping; the equations stay written once.

    Attributes:
        stiffness: k_j(t) (N/m), one per mesh.
        offset: e_j(t) + eps_j(t) (m): subtracted from (Q x)_j in the force law.
        offset_rate: its rate (m/s).
        eps: unloaded TE eps_j(t) (m), for the reported deflections q_j.
        torque: motor torque Te(t) (N m), Eqs. (1), (10).
    """

    stiffness: jnp.ndarray
    offset: jnp.ndarray
    offset_rate: jnp.ndarray
    eps: jnp.ndarray
    torque: jnp.ndarray


def excitation(model: GearTrainModel, system, t, w1) -> Excitation:
    """The time-dependent inputs at time t (s) and nominal motor speed w1 (rad/s)."""
    train = as_train(system)
    fbar = train.excitation_loads()
    out = []
    for j, mesh in enumerate(train.meshes):
        sig = mesh_signals(mesh.excitation, t, train.mesh_orders[j] * w1, mesh.phase)
        k, e, e_rate = model.stiffness.stiffness_and_excitation(sig, mesh.excitation.kbar, fbar[j])
        out.append((k, e + sig.eps, e_rate + sig.eps_rate, sig.eps))
    k, off, off_rate, eps = (jnp.stack([o[i] for o in out]) for i in range(4))
    return Excitation(stiffness=k, offset=off, offset_rate=off_rate, eps=eps,
                      torque=motor_torque(train.motor, t, w1))


class MeshState(eqx.Module):
    """Mesh quantities at one instant (SI): forces, contact indicators, relative deflection."""

    force: jnp.ndarray          # F_j (N), one per mesh
    contact: jnp.ndarray        # h_j in [0, 1]
    relative: jnp.ndarray       # q_j - e_j (m)


def _form(model, system):
    return system if isinstance(system, LinearForm) else prepare(model, system)[1]


def mesh_forces(model: GearTrainModel, form, y, exc: Excitation, side=None) -> MeshState:
    """Mesh forces of Eq. (4), ``F = k g(q - e) + c h (q' - e')``, for the state y (SI).

    ``side`` (exact law only): hold every mesh on a given branch of the law (+1 drive flank,
    0 backlash, -1 coast flank) instead of the one its deflection is on; the event-located
    steps of :mod:`jaxgear.analysis.shooting` use it to end a step at a contact change.
    """
    form = _form(model, form)
    n, m = form.n, form.n_mesh
    z, zd = apply_q(form, y[:n])[:m], apply_q(form, y[n:])[:m]
    b = form.half_backlash
    rel = z - exc.offset
    if side is None:
        g = model.backlash.gap(rel, b)
        h = model.backlash.contact(rel, b)
    else:
        g = model.backlash.gap_on(rel, b, side)
        h = model.backlash.contact_on(side)
    h_damp = jnp.ones_like(h) if model.damping_in_backlash else h
    force = exc.stiffness * g + form.mesh_c * h_damp * (zd - exc.offset_rate)
    return MeshState(force=force, contact=h, relative=rel)


def dynamics(model: GearTrainModel, form, y, exc: Excitation, side=None):
    """State derivative y' for state y = (x, x') under the excitation ``exc`` (Eqs. 5-7).

    ``form`` is the train's :class:`LinearForm` (or the train itself). The small
    matrix products are written as broadcast sums, which XLA fuses into a few kernels.
    ``side``: see :func:`mesh_forces`.
    """
    form = _form(model, form)
    n, m = form.n, form.n_mesh
    x, v = y[:n], y[n:]
    ms = mesh_forces(model, form, y, exc, side)
    if form.shaft_k.shape[0]:
        z, zd = apply_q(form, x)[m:], apply_q(form, v)[m:]
        lam = jnp.concatenate([ms.force, form.shaft_k * z + form.shaft_c * zd])
    else:
        lam = ms.force
    acc = form.b_motor * exc.torque - form.load - jnp.sum(form.a_r * lam[None, :], axis=1) \
        - form.alpha * v
    return jnp.concatenate([v, acc])


def vector_field(t, y, args):
    """Right-hand side y' of the first-order system y = (x, x') (Eqs. 5-7).

    Args:
        t: time (s).
        y: state, shape (2 n,): coordinates (m[, rad]) then their rates.
        args: (model, system, w1) with w1 the nominal motor speed (rad/s).
    """
    model, system, w1 = args
    train, form = prepare(model, system)
    return dynamics(model, form, y, excitation(model, train, t, w1))


def coordinates(form: LinearForm, y, exc: Excitation):
    """Reported coordinates: mesh deflections q_j (m) then shaft twists (rad)."""
    z = apply_q(form, y[..., :form.n])
    return z.at[..., :form.n_mesh].add(-exc.eps)


def mesh_state(model: GearTrainModel, system, t, y, w1) -> MeshState:
    """Mesh forces at time t (s) for the state y: :func:`mesh_forces` with the excitation at t."""
    train, form = prepare(model, system)
    return mesh_forces(model, form, y, excitation(model, train, t, w1))


def static_equilibrium(model: GearTrainModel, system):
    """Static equilibrium at the mean motor torque at t = 0, on the flank that carries it.

    Every mesh sits at ``q_j = s b_j + (dbar_j - L_j / kbar_j) + F_j / kbar_j`` with s the
    sign of the torque, L_j the load of the mesh series and F_j the static mesh force
    (negative in regen); at the tables' own torque this is ``q_j = b_j + dbar_j``.
    Shafts twist by their static torque over their stiffness. All rates zero.
    Returns the state y, shape (2 n,).
    """
    train, form = prepare(model, system)
    torque = mean_torque(train.motor, 0.0)
    side = jnp.where(torque >= 0, 1.0, -1.0)
    o_mesh = side * train.half_backlash + train.dbar - train.excitation_loads() / train.kbar
    o = jnp.concatenate([o_mesh, jnp.zeros(form.shaft_k.shape[0])])
    _, x = static_forces(train, model.grounded, torque, o)
    return jnp.concatenate([x, jnp.zeros_like(x)])


__all__ = [
    "AbstractStiffness", "TimeVaryingStiffness", "MeanStiffness", "GearTrainModel",
    "make_model", "prepare", "coordinate_count", "Excitation", "excitation", "MeshState",
    "mesh_forces", "mesh_state", "dynamics", "vector_field", "coordinates", "static_equilibrium",
    "static_coordinates",
    "AbstractBacklash", "ExactBacklash", "SmoothBacklash",
]


def static_coordinates(model: GearTrainModel, system):
    """Reported coordinates (mesh deflections m, shaft twists rad) of :func:`static_equilibrium`."""
    _, form = prepare(model, system)
    return apply_q(form, static_equilibrium(model, system)[:form.n])
