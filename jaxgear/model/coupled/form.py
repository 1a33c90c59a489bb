"""The coupled model in the torsional model's form: modal coordinates, so that every
analysis built on :class:`jaxgear.model.linear_form.LinearForm` (the RK4 sweeps, the
static state, the orbits) runs on a coupled train with the same vector field
(docs/coupled.md, section 8).

Coordinates: the modes of the **structure without its meshes** (shafts, bodies,
bearings: ``K_s phi = w^2 M phi``), mass-normalised, the lowest ones below
``modal_cutoff_hz``. They include each shaft's free rotation (w = 0), so a mesh's
deflection, backlash included, is carried exactly by the shafts turning against each
other, as the torsional model carries it. The rigid-body motions of the whole train (the
free rotation of the drive-mode model, an axial motion that nothing holds) are taken out
of that set (the complement that is M-orthogonal to them), and the rest is
re-diagonalised (Rayleigh-Ritz) into ``Phi``: ``u = Phi x``, ``Phi^T M Phi = I``,
``Phi^T K_s Phi = diag(w_s^2)``. The vector field of :mod:`jaxgear.model.equations`,

    x'' = b_m Te(t) - b_l T_load - A_R lambda - alpha x',

then holds with the mesh rows ``Q = V Phi`` and their forces (Eq. 4: nonlinear,
backlash), ``A_R = Q^T`` (unit modal masses), and the structure mode by mode,
``- w_s^2 x - beta w_s^2 x'`` (:attr:`LinearForm.modal_k`, ``modal_c``). The reported rows
after the meshes are

    3 B rows          each bearing's (x, y, z) spring force (K_b Phi)_d (N)
                      (:attr:`LinearForm.out_rows`: measured, not acting), with the
                      quasi-static part that the
                      left-out modes carry (mode acceleration): ``K_b R f(t)``, with the
                      residual flexibility ``R = sum_dropped phi phi^T / w^2`` and the loads
                      on the structure ``f = -V^T F + e_m Te + e_l T`` (mesh forces F)

``b_m = Phi^T e_m``, ``b_l T_load = -Phi^T e_l T``, and
the gyroscopic term ``- w1 Phi^T G Phi x'`` at the motor speed w1 of each step
(:attr:`LinearForm.gyro`, set per speed by the integrator).
The bearings' dampers act through ``- Phi^T C_b Phi x'`` (:attr:`LinearForm.damping`,
dense: they couple the modes) and add ``C_b Phi x'`` to the bearing rows
(:attr:`LinearForm.out_rate_rows`); the left-out modes' quasi-static part is that of
their springs only (its rate through the dampers is neglected). With every mesh in contact at kbar
this is ``M u'' + C u' + K u = f`` (``C = alpha M + beta K + C_b``) restricted to the kept
modes. The structure's modes above the cutoff are left out (their response is
taken as zero); :func:`jaxgear.analysis.windows.choose_windows` raises the RK4 steps per
revolution until the highest frequency of the reduced model is stable at the lowest
speed of a sweep.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ..._errors import _traced
from ..linear_form import LinearForm


def _shift_inverted(m, k, sigma):
    """(w^2 ascending, vectors M-normalised) of K phi = w^2 M phi, shift-inverted."""
    chol = jnp.linalg.cholesky(m)
    x = jnp.linalg.solve(k + sigma * m, chol)
    mu, y = jnp.linalg.eigh((chol.T @ x + (chol.T @ x).T) / 2)
    mu, y = mu[::-1], y[:, ::-1]                           # largest mu: lowest w
    return 1.0 / mu - sigma, jnp.linalg.solve(chol.T, y)


def structure_stiffness(train, grounded: bool = False):
    """(M, K_s, K): mass, the structure's stiffness without the meshes (and without the
    driveline), and the whole stiffness with them (the driveline in the general model)."""
    m, k, _, _ = train.matrices(grounded)
    v = train.mesh_rows()
    ks = k - v.T @ (train.kbar[:, None] * v)
    if grounded:
        r = train.driveline_row()
        ks = ks - train.shaft_stiffness(True)[0] * jnp.outer(r, r)
    return m, ks, k


def modal_basis(train, residual: bool = False, grounded: bool = False):
    """(w_s^2 (n,), Phi (n_dof, n)): the modal coordinates of the module docstring,
    ascending. JAX throughout. With ``residual``, also the residual flexibility of the
    structure modes left out, ``R = sum_dropped phi phi^T / w^2`` (n_dof, n_dof).
    ``grounded``: the general model's coordinates, where the driveline holds the free
    rotation, so that it is kept (the structure's modes are the same)."""
    m, ks, k = structure_stiffness(train, grounded)
    rigid_count = train.grounded_counts[0] if grounded else train.rigid_count
    sigma = (2 * jnp.pi * 1.0) ** 2
    ws2, psi_all = _shift_inverted(m, ks, sigma)
    psi = psi_all[:, :train.structure_count]
    drop = psi_all[:, train.structure_count:]
    res = (drop / jnp.clip(ws2[train.structure_count:], 1e-300, None)[None, :]) @ drop.T
    _, rig = _shift_inverted(m, k, sigma)
    rig = rig[:, :rigid_count]
    if rigid_count:
        c = psi.T @ (m @ rig)                              # (s, g)
        u, _, _ = jnp.linalg.svd(c, full_matrices=True)
        basis = psi @ u[:, rigid_count:]
    else:
        basis = psi
    w2, y = jnp.linalg.eigh((basis.T @ ks @ basis + (basis.T @ ks @ basis).T) / 2)
    phi = canonical_gauge(w2, basis @ y, m, zeros=train.free_count - rigid_count)
    if residual:
        return jnp.clip(w2, 0.0, None), phi, res
    return jnp.clip(w2, 0.0, None), phi


#: Relative gap under which two neighbouring modes count as one repeated frequency
#: (:func:`canonical_gauge`): isotropic bearings give x and y pairs equal to rounding.
REPEATED = 1e-7


def _zero_gauge(z, m):
    """The zero-frequency modes ``z`` (n_dof, c; M-orthonormal) in a basis fixed by the train:
    the shafts' rotations against each other (and any other free motion of the structure
    that the whole train holds), a cluster whose eigenvalues are rounding (0 to 1e-6
    rad^2/s^2), so that an eigensolver returns any rotation of it. The coefficients of c
    fixed reference vectors ``M g_j`` on the cluster, ``C = z^T M G`` (c, c), are factored
    ``C = Q R`` with R's diagonal positive; ``z Q`` does not depend on the rotation the
    solver chose (``z Q0`` gives ``Q0^T C``, whose factor is ``Q0^T Q``)."""
    c = z.shape[1]
    k = jnp.arange(z.shape[0])
    g = jnp.stack([jnp.cos(0.37 * (j + 1) * k + 0.1 * j) for j in range(c)], axis=1)
    q, r = jnp.linalg.qr(z.T @ (m @ g))
    return z @ (q * jnp.where(jnp.diag(r) < 0, -1.0, 1.0)[None, :])


def canonical_gauge(w2, phi, m, zeros: int = 0):
    """``phi`` (n_dof, s; M-orthonormal, ascending ``w2``) in a gauge fixed by the train alone.

    The first ``zeros`` columns, the zero-frequency cluster (the shafts' relative
    rotations: static, counted when the train is built), are fixed by :func:`_zero_gauge`;
    the rules below apply to the rest.

    An eigensolver returns each mode up to its sign, and a repeated frequency (the x and y
    whirl pair of an isotropic bearing, the free rotations at 0 Hz) up to a rotation within
    its pair, and which one it returns depends on the rounding of its input: two compiled
    programs (or one compiled and one eager) can hand back different bases of the same
    modes. Every response is the same in either, but a state vector is not: a state from
    one program read by another would be wrong. So the signs are fixed by a reference
    vector ``r1 = M g`` (g a fixed ramp over the DOFs; ``r1 . phi_k >= 0``), and each pair
    closer than :data:`REPEATED` (relative, floored at (2 pi 1 Hz)^2) is rotated so that
    its first mode holds the pair's whole projection on r1, its second a positive
    projection on a second reference ``r2``. In a run of three or more repeated modes only
    its first pair is rotated (not canonical; none arise from isotropic bearings). All
    pairs at once, vectorised: a loop over them made the compiled programs that build the
    form several times slower to compile."""
    if zeros:
        rest = canonical_gauge(w2[zeros:], phi[:, zeros:], m) if phi.shape[1] > zeros else phi[:, zeros:]
        return jnp.concatenate([_zero_gauge(phi[:, :zeros], m), rest], axis=1)
    n_dof, s = phi.shape
    if s < 2:
        return phi * jnp.where(m @ jnp.linspace(1.0, 2.0, n_dof) @ phi < 0, -1.0, 1.0)[None, :]
    r1 = m @ jnp.linspace(1.0, 2.0, n_dof)
    r2 = m @ jnp.cos(0.7 * jnp.arange(n_dof))
    phi = phi * jnp.where(r1 @ phi < 0, -1.0, 1.0)[None, :]
    floor = (2 * jnp.pi) ** 2
    repeated = jnp.abs(w2[1:] - w2[:-1]) <= REPEATED * jnp.maximum(jnp.abs(w2[:-1]), floor)   # pair (i, i+1)
    start = repeated & ~jnp.concatenate([jnp.zeros(1, bool), repeated[:-1]])                  # a run's first pair
    a, b = phi[:, :-1], phi[:, 1:]
    th = jnp.arctan2(r1 @ b, r1 @ a)
    a2 = jnp.cos(th)[None, :] * a + jnp.sin(th)[None, :] * b
    b2 = -jnp.sin(th)[None, :] * a + jnp.cos(th)[None, :] * b
    b2 = b2 * jnp.where(r2 @ b2 < 0, -1.0, 1.0)[None, :]
    first = jnp.concatenate([start, jnp.zeros(1, bool)])           # column i is a pair's first
    second = jnp.concatenate([jnp.zeros(1, bool), start])          # column i is a pair's second
    a2 = jnp.concatenate([a2, phi[:, -1:]], axis=1)
    b2 = jnp.concatenate([phi[:, :1], b2], axis=1)
    return jnp.where(first[None, :], a2, jnp.where(second[None, :], b2, phi))


def coupled_form(train, grounded: bool) -> LinearForm:
    """The :class:`LinearForm` of a coupled train (module docstring): the drive-mode models
    (balanced load on the [load] body), or with ``grounded`` the general model, whose
    driveline spring to the vehicle (:attr:`CoupledTrain.driveline_stiffness`) is a row
    after the meshes as the torsional model's shafts are."""
    if grounded and train.driveline_stiffness is None:
        train.shaft_stiffness(True)                        # raises, naming what to give
    damped = any(_traced(b.damping) or np.any(np.asarray(b.damping) != 0) for b in train.bearings)
    w2, phi, res = modal_basis(train, residual=True, grounded=grounded)
    vfull = train.mesh_rows()
    rows = jnp.concatenate([vfull, train.driveline_row()[None, :]]) if grounded else vfull
    v = rows @ phi                                         # (rows, n)
    n = phi.shape[1]
    m_count = vfull.shape[0]
    out, out_rate, sense = [], [], []
    for b in train.bearings:
        o = train.node_offset(b.rotor, b.node)
        out.append(b.stiffness[:3, :] @ phi[o:o + 6, :])
        out_rate.append(b.damping[:3, :] @ phi[o:o + 6, :])
        sense.append(jnp.zeros((3, train.n_dof)).at[:, o:o + 6].set(b.stiffness[:3, :]))
    # the bearing rows' quasi-static part from the left-out modes (mode acceleration):
    # K_b R f with f = -V^T F + e_m Te + e_l T (the loads on the structure; the general
    # model's driveline torque on the load body is left out of it)
    e_m, e_l = _unit_loads(train)
    if grounded:
        e_l = jnp.zeros_like(e_l)                          # the driveline carries the load
    kb_r = jnp.concatenate(sense, axis=0) @ res             # (3 B, n_dof)
    top = jnp.zeros((rows.shape[0],))
    feed_force = jnp.concatenate([jnp.zeros((rows.shape[0], m_count)), -(kb_r @ vfull.T)], axis=0)
    feed_torque = jnp.concatenate([top, kb_r @ e_m])
    feed_const = jnp.concatenate([top, (kb_r @ e_l) * train.motor.torque])
    kbar = train.kbar
    _, _, _, g = train.matrices()
    shaft_k = train.shaft_stiffness(grounded)
    return LinearForm(n=n, n_mesh=m_count, identity_q=False, q=v, a_r=v.T, t_rows=jnp.eye(n),
                      inertia=jnp.ones(n), b_motor=phi.T @ e_m, load=-(phi.T @ e_l) * train.motor.torque,
                      shaft_k=shaft_k, shaft_c=train.beta * shaft_k, mesh_c=train.beta * kbar,
                      half_backlash=train.half_backlash, alpha=jnp.asarray(train.alpha, float),
                      gyro=phi.T @ g @ phi, feed_force=feed_force, feed_torque=feed_torque,
                      feed_const=feed_const, modal_k=w2, modal_c=train.beta * w2,
                      out_rows=jnp.concatenate(out, axis=0),
                      damping=phi.T @ train.bearing_matrices()[1] @ phi if damped else None,
                      out_rate_rows=jnp.concatenate(out_rate, axis=0) if damped else None)


def _unit_loads(train):
    """(e_m, e_l): the motor's unit torque on the motor body's rotation (about +z in its
    sense of motion) and the balanced output torque per N m of motor torque on the load
    body (against its motion), each (n_dof,)."""
    n = train.n_dof
    mb = train.body(train.motor_body)
    e_m = jnp.zeros(n).at[train.node_offset(mb.rotor, mb.node) + 5].set(train.speed_ratio(mb.rotor))
    e_l = jnp.zeros(n)
    if train.load_body is not None:
        lb = train.body(train.load_body)
        e_l = e_l.at[train.node_offset(lb.rotor, lb.node) + 5].set(-1.0 / train.speed_ratio(lb.rotor))
    return e_m, e_l


