"""The matrices of the equations of motion of any :class:`GearTrain` (docs/model.md 3).

With body rotations ``phi`` (rad), mesh deflections and shaft twists are linear
functionals ``z = R phi`` (rows of :meth:`GearTrain.rows`), and the forces act back
through the transpose:

    J phi'' = e_m Te(t) - e_l T_load - R^T lambda - alpha J phi',
    lambda  = [F_1 .. F_m, tau_1 .. tau_s]   (mesh forces N, shaft torques N m).

The integrated coordinates are ``x = T phi`` with T a set of independent rows of R
(for trees, every row: the mesh deflections and shaft twists themselves, the paper's
``q1, q2[, xi]``); the other rows follow as ``z = Q x`` with ``Q = R T^+``. The
drive-mode model (``grounded = False``) drops the shafts to ground and puts the
balanced mean output torque ``T_load`` on the load body; its rigid rotation is then the
null space of T and does not appear in x. Both models keep the supports (shafts to
``"housing"``): they hold bodies whose nominal speed is zero, so their rows vanish on the
rigid rotation and leave it free. In x:

    x'' = b_m Te(t) - b_l T_load - A_R lambda(Q x, Q x', t) - alpha x',
    b_m = T J^-1 e_m,  b_l = T J^-1 e_l,  A_R = T J^-1 R^T.

For the paper's train T = R = B of its Eq. (5) and Q = I.

``train`` below is a :class:`jaxgear.model.graph.GearTrain`; this module reads its rows,
inertias and stiffnesses and does not import the graph module, which builds on it
(:meth:`GearTrain.mean_mesh_forces` solves the statics here).
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _traced


class LinearForm(eqx.Module):
    """Matrices of one train and load model, built once per integration (SI units).

    Attributes:
        n: number of integrated coordinates (static).
        n_mesh: number of meshes (static).
        identity_q: True when ``Q = I`` (static).
        q: Q, shape (meshes + shafts, n).
        a_r: A_R, shape (n, meshes + shafts).
        b_motor: b_m, shape (n,).
        load: b_l T_load (constant acceleration of the balanced load), shape (n,).
        shaft_k, shaft_c: shaft stiffness (N m/rad) and damping (N m s/rad).
        mesh_c: mesh dampers c_j = beta kbar_j (N s/m).
        half_backlash: b_j (m).
        alpha: Rayleigh alpha (1/s).
        gyro: None for a torsional train; for a coupled one the gyroscopic matrix in its
            modal coordinates per rad/s of motor speed, ``Phi^T G Phi`` (skew), which the
            vector field applies as ``- spin gyro x'`` (:mod:`jaxgear.model.coupled.form`).
        spin: the motor speed (rad/s) the gyroscopic term is taken at: set by the
            integrator for each speed (:func:`with_spin`); NaN until then, so that a path
            that never sets it cannot return a silently wrong answer.
        feed_force, feed_torque, feed_const: None for a torsional train; for a coupled one
            the quasi-static part of the reported rows that its left-out modes carry:
            ``z = Q x + feed_force F + feed_torque Te + feed_const`` with the mesh forces F
            (N) and the motor torque Te (N m) (:func:`reported_rows`;
            :mod:`jaxgear.model.coupled.form`).
        modal_k, modal_c: None for a torsional train; for a coupled one the structure's
            springs (1/s^2) and dampers (1/s) on the modal coordinates, (n, n), applied
            as ``- modal_k x - modal_c x'``: ``Phi^T K_s Phi``, diagonal at the train itself
            and dense in its derivative (:func:`jaxgear.model.coupled.form.modal_stiffness`).
        out_rows: None, or rows reported after ``Q x`` that carry no force (a coupled
            train's bearing forces, N per unit x), shape (r, n).
        damping: None, or a dense damping matrix on the coordinates (1/s), applied as
            ``- damping x'`` (a coupled train's bearing dampers, ``Phi^T C_b Phi``).
        out_rate_rows: None, or the reported rows' part per unit x' (a coupled train's
            bearing damper forces, N s per unit x), shape (r, n).
    """

    n: int = eqx.field(static=True)
    n_mesh: int = eqx.field(static=True)
    identity_q: bool = eqx.field(static=True)
    q: jnp.ndarray
    a_r: jnp.ndarray
    t_rows: jnp.ndarray
    inertia: jnp.ndarray
    b_motor: jnp.ndarray
    load: jnp.ndarray
    shaft_k: jnp.ndarray
    shaft_c: jnp.ndarray
    mesh_c: jnp.ndarray
    half_backlash: jnp.ndarray
    alpha: jnp.ndarray
    gyro: jnp.ndarray | None = None
    spin: jnp.ndarray | float = float("nan")
    feed_force: jnp.ndarray | None = None
    feed_torque: jnp.ndarray | None = None
    feed_const: jnp.ndarray | None = None
    modal_k: jnp.ndarray | None = None
    modal_c: jnp.ndarray | None = None
    out_rows: jnp.ndarray | None = None
    damping: jnp.ndarray | None = None
    out_rate_rows: jnp.ndarray | None = None


def reported(form: LinearForm, x, v=None):
    """The reported rows of coordinates ``x`` (..., n) with rates ``v`` (default none):
    ``Q x``, then a coupled train's :attr:`LinearForm.out_rows` ``x`` (plus
    ``out_rate_rows v``, its bearing dampers), before :func:`reported_rows` adds their
    feedthrough."""
    z = apply_q(form, x)
    if form.out_rows is None:
        return z
    out = jnp.sum(form.out_rows * x[..., None, :], axis=-1)
    if form.out_rate_rows is not None and v is not None:
        out = out + jnp.sum(form.out_rate_rows * v[..., None, :], axis=-1)
    return jnp.concatenate([z, out], axis=-1)


def reported_rows(form: LinearForm, z, force, torque):
    """The reported rows ``z = Q x`` with a coupled form's quasi-static feedthrough of the
    mesh forces ``force`` (N, (..., meshes)) and the motor torque ``torque`` (N m, (...,))
    added; a torsional form's rows are returned as they are."""
    if form.feed_force is None:
        return z
    return z + force @ form.feed_force.T + torque[..., None] * form.feed_torque + form.feed_const


def with_spin(form: LinearForm, w1) -> LinearForm:
    """``form`` with its gyroscopic term taken at motor speed ``w1`` (rad/s); a torsional
    form (no gyroscopic term) is returned as it is."""
    if form.gyro is None:
        return form
    return eqx.tree_at(lambda f: f.spin, form, jnp.asarray(w1, float))


def _rows_for(train, grounded: bool):
    if grounded:
        if not train.has_ground_shaft():
            raise ParameterError(f"{train.name}: the general model needs a shaft to ground"
                                 " that carries the load; this train has a [load] body only"
                                 " (use the drive-mode model, nti or ntv)")
        return train.structure.rows_grounded
    if train.load_body is None:
        raise ParameterError(f"{train.name}: the drive-mode model (nti, ntv) needs a [load] body;"
                             " this train's load is carried by a shaft to ground (use 3dof)")
    return train.structure.rows_free


def linear_form(train, grounded: bool) -> LinearForm:
    """The :class:`LinearForm` of ``train``: general model (shafts to ground carry the
    load) when ``grounded``, else the drive-mode model (balanced load, paper Eqs. 6-7).
    A coupled train gives its modal form (its ``modal_form``,
    :func:`jaxgear.model.coupled.form.coupled_form`), asked of the train so that this
    module, which the coupled form builds on, does not import it."""
    modal = getattr(train, "modal_form", None)
    if modal is not None:
        return modal(grounded)
    _rows_for(train, grounded)                  # refuse a missing load body or shaft here, by name
    return _torsional_form(train, grounded)


@eqx.filter_jit
def _torsional_form(train, grounded: bool) -> LinearForm:
    """:func:`linear_form` of a torsional train: one compiled program (a fresh process loads
    it from the compilation cache instead of dispatching some twenty small operations)."""
    sel = _rows_for(train, grounded)
    r = train.rows(grounded)
    n_r = r.shape[0]
    identity = tuple(sel) == tuple(range(n_r))
    t = r if identity else r[jnp.asarray(sel)]
    q = jnp.eye(n_r) if identity else r @ jnp.linalg.pinv(t)
    j = train.inertias()
    tj = t / j[None, :]
    names = train.body_names
    b_motor = tj[:, names.index(train.motor_body)]
    if grounded:
        load = jnp.zeros(t.shape[0])
    else:
        load = tj[:, names.index(train.load_body)] * train.output_torque()
    return LinearForm(n=t.shape[0], n_mesh=len(train.meshes), identity_q=identity, q=q,
                      a_r=tj @ r.T, t_rows=t, inertia=j, b_motor=b_motor, load=load,
                      shaft_k=train.shaft_stiffness(grounded), shaft_c=train.shaft_damping(grounded),
                      mesh_c=train.beta * train.kbar,
                      half_backlash=train.half_backlash, alpha=jnp.asarray(train.alpha, float))


def apply_q(form: LinearForm, x):
    """z = Q x: mesh deflections (without the unloaded TE) and shaft twists."""
    if form.identity_q:
        return x
    return jnp.sum(form.q * x[..., None, :], axis=-1)


def stiffness_diagonal(train, grounded: bool):
    """[kbar_1..kbar_m, k_shaft...] (N/m, N m/rad), the mean stiffness of every row."""
    return jnp.concatenate([train.kbar, train.shaft_stiffness(grounded)])


def mass_matrices(train, grounded: bool, form: LinearForm | None = None):
    """(form, A, K) in x: inverse mass ``A = T J^-1 T^T`` and mean stiffness
    ``K = Q^T diag(k) Q``; ``form`` is built here unless the caller has it."""
    form = linear_form(train, grounded) if form is None else form
    a = form.t_rows / form.inertia[None, :] @ form.t_rows.T
    k = stiffness_diagonal(train, grounded)
    kx = form.q.T @ (k[:, None] * form.q)
    if form.modal_k is not None:                    # a coupled train's modal springs
        kx = kx + form.modal_k
    return form, a, kx


def static_forces(train, grounded: bool, torque, offsets=None, form: LinearForm | None = None):
    """Static row forces lambda (mesh forces N, shaft torques N m) and coordinates x.

    Solves ``A Q^T lambda = b_m T - b_l T_load`` with ``lambda = diag(k) (Q x - o)``
    for the row offsets ``o`` (m; default 0), all meshes in contact with mean stiffness.
    Returns lambda, shape (meshes + shafts,); with ``offsets`` given, (lambda, x).
    ``form``: the train's :func:`linear_form`, if the caller has built it.
    """
    if not isinstance(torque, jax.Array):
        torque = np.asarray(torque, dtype=np.float64)      # traced, not a static float: one program
    lam, x = solve_static_anywhere(_static_system(train, grounded, torque, offsets, form))
    return lam if offsets is None else (lam, x)


class StaticSystem(NamedTuple):
    """The two linear systems of :func:`static_forces` before they are solved:
    ``A p = rhs`` (p = Q^T lambda) and ``Kx x = p + Q^T diag(k) o``."""

    a: jnp.ndarray
    rhs: jnp.ndarray
    kx: jnp.ndarray
    k: jnp.ndarray
    o: jnp.ndarray
    q: jnp.ndarray


def static_system(train, grounded: bool, torque, offsets=None, form: LinearForm | None = None) -> StaticSystem:
    """The :class:`StaticSystem` of :func:`static_forces` (arguments as there)."""
    form, a, kx = mass_matrices(train, grounded, form)
    scale = torque / train.motor.torque
    k = stiffness_diagonal(train, grounded)
    o = jnp.zeros(k.shape[0]) if offsets is None else offsets
    return StaticSystem(a, form.b_motor * torque - form.load * scale, kx, k, o, form.q)


_static_system = eqx.filter_jit(static_system)    # one compiled program, with no linear algebra


def solve_static_anywhere(s: StaticSystem):
    """(lambda, x) of a :class:`StaticSystem` as JAX arrays: by ``jax.numpy`` under a
    transformation, else by NumPy (whose LAPACK needs no compiled program: JAX's first
    lowering of a solve costs a fresh process 0.2 s, loading SciPy's LAPACK)."""
    if _traced(s):
        return solve_static(s)
    lam, x = solve_static(StaticSystem(*(np.asarray(v, dtype=np.float64) for v in s)), np)
    return jax.device_put(lam), jax.device_put(x)            # device_put: no program compiled


def solve_static(s: StaticSystem, xp=jnp):
    """(lambda, x) of a :class:`StaticSystem`, with the array namespace ``xp`` (NumPy for a
    concrete system: no JAX linear-algebra program to lower and load)."""
    p = xp.linalg.solve(s.a, s.rhs)                        # Q^T lambda
    x = xp.linalg.solve(s.kx, p + s.q.T @ (s.k * s.o))
    return s.k * (s.q @ x - s.o), x
