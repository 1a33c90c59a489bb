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
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import _traced
from .excitation import mean_torque, mesh_angles, mesh_signals_from, motor_torque_from, ripple_angles
from .forcelaw import AbstractBacklash, ExactBacklash, SmoothBacklash, mesh_force
from .graph import GearTrain, as_train
from .linear_form import LinearForm, StaticSystem, apply_q, linear_form, reported, solve_static_anywhere, static_system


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


class Prepared(NamedTuple):
    """A train and its :class:`LinearForm`, built once: what :func:`prepare` returns, and
    accepted back by it (and by the integrator's blocks), so that a caller that needs the
    form itself hands it down instead of having it built again."""

    train: GearTrain
    form: LinearForm


def prepare(model: GearTrainModel, system) -> Prepared:
    """(train, linear form) of a system (a :class:`GearTrain` or the paper's Drivetrain);
    a :class:`Prepared` is returned as it is."""
    if isinstance(system, Prepared):
        return system
    train = as_train(system)
    return Prepared(train, linear_form(train, model.grounded))


#: n by the structure of (model, system): n depends on the bodies, meshes and shafts (the
#: static part of the pytree), never on the numbers.
_COUNTS: dict = {}


def coordinate_count(model: GearTrainModel, system) -> int:
    """Number of integrated coordinates n; the state has 2 n entries.

    Computed once per structure of (model, system) and remembered: inside a traced
    function the numbers are tracers, and building the linear form again only to read
    its size added the whole form to every trace that asked for n.
    """
    key = jax.tree_util.tree_structure((model, system))
    try:
        n = _COUNTS.get(key)
    except (TypeError, ValueError):         # an unhashable static field: no memory
        return prepare(model, system)[1].n
    if n is None:
        n = jax.eval_shape(lambda s: prepare(model, s)[1], system).n
        if len(_COUNTS) < 1024:
            _COUNTS[key] = n
    return n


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


def _direct(family, rates, angles):
    return jnp.cos(angles), jnp.sin(angles)


def _excitation(model: GearTrainModel, train, t, w1, trig, t_angles=None, loads=None) -> Excitation:
    """The excitation at time(s) t from ``trig(family, rates, angles) -> (cos, sin)``: the
    one place where the series of Eqs. (1), (3), (6), (7) become the model's inputs.
    ``family`` is the mesh index j, or -1 for the motor's ripple; the angles are taken at
    ``t_angles`` (default t) and ``trig`` carries them to t. ``loads``: the train's
    :meth:`~jaxgear.model.graph.GearTrain.excitation_loads` (N) when the caller has them."""
    ta = t if t_angles is None else t_angles
    fbar = train.excitation_loads() if loads is None else loads
    out = []
    for j, mesh in enumerate(train.meshes):
        kw, arg = mesh_angles(mesh.excitation, ta, train.mesh_orders[j] * w1, mesh.phase)
        c, s = trig(j, kw, arg)
        sig = mesh_signals_from(mesh.excitation, c, s, kw)
        k, e, e_rate = model.stiffness.stiffness_and_excitation(sig, mesh.excitation.kbar, fbar[j])
        out.append((k, e + sig.eps, e_rate + sig.eps_rate, sig.eps))
    k, off, off_rate, eps = (jnp.stack([jnp.broadcast_to(o[i], jnp.shape(t)) for o in out], axis=-1)
                             for i in range(4))
    rate, arg = ripple_angles(train.motor, ta, w1)
    return Excitation(stiffness=k, offset=off, offset_rate=off_rate, eps=eps,
                      torque=motor_torque_from(train.motor, t, trig(-1, rate, arg)[1]))


def excitation(model: GearTrainModel, system, t, w1, loads=None) -> Excitation:
    """The time-dependent inputs at time t (s) and nominal motor speed w1 (rad/s).

    ``loads``: the mesh forces (N) the series hold at, ``as_train(system).excitation_loads()``,
    computed once by a caller that evaluates the excitation inside a loop (they depend on the
    train only; for a graph train they are a third of the excitation's operations).
    """
    return _excitation(model, as_train(system), t, w1, _direct, loads=loads)


class StepRotations(eqx.Module):
    """Angle-addition tables for a grid of instants ``t0 + i dt``, i = 0..P-1.

    Every angle of the excitation grows linearly in time, ``a(t) = r t + a0``, so
    ``cos a(t0 + i dt) = cos a(t0) cos(r i dt) - sin a(t0) sin(r i dt)`` (and the same for
    the sine). The rotations ``cos/sin(r i dt)`` depend on the rates r and the spacing dt
    only, not on t0: built once, they serve every block of a fixed-step integration, and
    each block needs the cosines and sines at its first instant only.

    Attributes:
        offsets: i dt (s), shape (P,).
        mesh: per mesh, (cos, sin) of k wm i dt, shape (P, K_j) each.
        ripple: (cos, sin) of k Ze w1 i dt, shape (P, R) each.
    """

    offsets: jnp.ndarray
    mesh: tuple
    ripple: tuple


def step_rotations(model: GearTrainModel, system, w1, dt, count: int) -> StepRotations:
    """The :class:`StepRotations` of ``count`` instants ``dt`` (s) apart at motor speed w1 (rad/s)."""
    train = as_train(system)
    offsets = jnp.arange(count) * dt

    def rot(rates):
        a = offsets[:, None] * rates[None, :]
        return jnp.cos(a), jnp.sin(a)

    mesh = tuple(rot(mesh_angles(m.excitation, 0.0, train.mesh_orders[j] * w1)[0])
                 for j, m in enumerate(train.meshes))
    return StepRotations(offsets=offsets, mesh=mesh, ripple=rot(ripple_angles(train.motor, 0.0, w1)[0]))


def start_trig(model: GearTrainModel, system, t0, w1) -> tuple:
    """(cos, sin) of every angle of the excitation at time(s) t0 (s): one pair per mesh,
    harmonics last, then the ripple's; t0 may carry leading axes (many blocks at once)."""
    train = as_train(system)
    t0 = jnp.asarray(t0, float)[..., None]
    pairs = [mesh_angles(m.excitation, t0, train.mesh_orders[j] * w1, m.phase)[1]
             for j, m in enumerate(train.meshes)]
    pairs.append(ripple_angles(train.motor, t0, w1)[1])
    return tuple((jnp.cos(a), jnp.sin(a)) for a in pairs)


def excitation_steps(model: GearTrainModel, system, t0, w1, rotations: StepRotations,
                     start=None, loads=None) -> Excitation:
    """:func:`excitation` at the instants ``t0 + rotations.offsets`` (s), leading axis P.

    The same values to rounding (``tests/test_excitation.py``), with the cosines and sines
    taken at t0 only and carried to the other instants by angle addition
    (:class:`StepRotations`). Mean torque schedules (a reversal, a ramp) are evaluated at
    each instant, so every motor works.

    ``start``: :func:`start_trig` at t0, when the caller has computed it beforehand for
    many blocks at once. Inside a loop body this matters: XLA fuses a cosine into each
    product that uses it and so evaluates it once per instant instead of once per block
    (measured: 3.7 us per 40-step block of the paper's train, against 0.5 us). ``loads``: as
    for :func:`excitation`, computed once by the caller of a loop.
    """
    train = as_train(system)
    start = start_trig(model, train, t0, w1) if start is None else start

    def trig(family, rates, angles):
        cr, sr = rotations.mesh[family] if family >= 0 else rotations.ripple
        c0, s0 = start[family]
        return c0 * cr - s0 * sr, s0 * cr + c0 * sr

    return _excitation(model, train, t0 + rotations.offsets, w1, trig, t_angles=t0, loads=loads)


class ExcitationTable(eqx.Module):
    """The excitation tabulated over shaft angle, for steps tied to the input-shaft angle.

    With a constant mean motor torque every excitation is a function of the shaft angle
    theta = w1 t alone, the same at every speed, except the rates, which are w1 times
    their derivative in theta. The table holds :func:`excitation` at unit speed (w1 =
    1 rad/s, so t = theta) at ``theta_i = i dtheta``; :meth:`lookup` takes a run of
    consecutive instants and scales ``offset_rate`` by w1.

    Attributes:
        values: :class:`Excitation` at the tabulated angles, leading axis L.
        dtheta: angle between entries (rad), static.
        period: entries per period of the excitation (static): indices are taken modulo it.
    """

    values: Excitation
    dtheta: float = eqx.field(static=True)
    period: int = eqx.field(static=True)

    def lookup(self, start, count: int, w1) -> Excitation:
        """The excitation at entries ``start .. start + count - 1`` (taken modulo
        ``period``; ``count`` at most ``L - period + 1``) at motor speed w1 (rad/s)."""
        i = jnp.mod(start, self.period)
        ex = jax.tree_util.tree_map(lambda a: jax.lax.dynamic_slice_in_dim(a, i, count), self.values)
        return eqx.tree_at(lambda e: e.offset_rate, ex, ex.offset_rate * w1)


def excitation_table(model: GearTrainModel, system, dtheta: float, period: int, extra: int,
                     build_block: int = 128) -> ExcitationTable:
    """:class:`ExcitationTable` of ``period + extra`` entries ``dtheta`` (rad) apart, where
    ``period`` entries make one period of every excitation and the ``extra`` ones repeat
    its start, so that a lookup of up to ``extra + 1`` entries never wraps.

    The caller guarantees a constant mean motor torque and the period. Built
    ``build_block`` entries at a time by angle addition (:func:`excitation_steps`).
    """
    train = as_train(system)
    count = int(period) + int(extra)
    n_blocks = -(-count // build_block)
    rotations = step_rotations(model, train, 1.0, dtheta, build_block)
    starts_t = jnp.arange(n_blocks) * (build_block * dtheta)
    starts = start_trig(model, train, starts_t, 1.0)

    def one(_, xs):
        t0, st = xs
        return None, excitation_steps(model, train, t0, 1.0, rotations, st)

    _, ex = jax.lax.scan(one, None, (starts_t, starts))
    values = jax.tree_util.tree_map(lambda a: a.reshape((-1,) + a.shape[2:])[:count], ex)
    return ExcitationTable(values=values, dtheta=float(dtheta), period=int(period))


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
        h = model.backlash.contact(rel, b)
        force = mesh_force(model.backlash, rel, zd - exc.offset_rate, exc.stiffness, form.mesh_c, b,
                           model.damping_in_backlash)
        return MeshState(force=force, contact=h, relative=rel)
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
    if form.modal_k is not None:               # a coupled train's structure on its modes
        acc = acc - form.modal_k @ x - form.modal_c @ v
    if form.gyro is not None:                  # a coupled train's spinning shafts
        acc = acc - form.spin * (form.gyro @ v)
    if form.damping is not None:               # a coupled train's bearing dampers
        acc = acc - form.damping @ v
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
    """Reported coordinates: mesh deflections q_j (m) then shaft twists (rad) (a coupled
    train: then its bearing forces, N, :func:`jaxgear.model.linear_form.reported`)."""
    z = reported(form, y[..., :form.n], y[..., form.n:])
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
    return _static_state(model, *prepare(model, system))


def _static_state(model: GearTrainModel, train: GearTrain, form: LinearForm):
    """:func:`static_equilibrium` of a prepared train and its form (built once by the caller).
    The linear systems are built by one compiled program and, for a concrete train, solved
    by NumPy (a fresh process lowers no JAX linear algebra for it)."""
    _, x = solve_static_anywhere(_static_system(model, train, form))
    if _traced(x):
        return jnp.concatenate([x, jnp.zeros_like(x)])
    return jax.device_put(np.concatenate([np.asarray(x), np.zeros(x.shape)]))   # no program compiled


@eqx.filter_jit
def _static_system(model: GearTrainModel, train: GearTrain, form: LinearForm) -> StaticSystem:
    """The :class:`StaticSystem` of the static equilibrium at the mean torque at t = 0, every
    mesh on the flank that carries it (offsets ``s b_j + dbar_j - L_j / kbar_j``)."""
    torque = mean_torque(train.motor, 0.0)
    side = jnp.where(torque >= 0, 1.0, -1.0)
    o_mesh = side * train.half_backlash + train.dbar - train.excitation_loads() / train.kbar
    o = jnp.concatenate([o_mesh, jnp.zeros(form.shaft_k.shape[0])])
    return static_system(train, model.grounded, torque, o, form)


__all__ = [
    "AbstractStiffness", "TimeVaryingStiffness", "MeanStiffness", "GearTrainModel",
    "make_model", "Prepared", "prepare", "coordinate_count", "Excitation", "excitation", "MeshState",
    "excitation_steps", "step_rotations", "StepRotations", "start_trig",
    "ExcitationTable", "excitation_table",
    "mesh_forces", "mesh_state", "dynamics", "vector_field", "coordinates", "static_equilibrium",
    "static_coordinates",
    "AbstractBacklash", "ExactBacklash", "SmoothBacklash",
]


def static_coordinates(model: GearTrainModel, system):
    """Reported coordinates (mesh deflections m, shaft twists rad) of :func:`static_equilibrium`."""
    return static_coordinates_of(model, *prepare(model, system))


def static_coordinates_of(model: GearTrainModel, train: GearTrain, form: LinearForm):
    """:func:`static_coordinates` of a prepared train and its form."""
    return reported(form, _static_state(model, train, form)[:form.n])
