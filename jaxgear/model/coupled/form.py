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
backlash), ``A_R = Q^T`` (unit modal masses), and the structure on its modes,
``- K_r x - beta K_r x'`` with ``K_r = Phi^T K_s Phi`` (:attr:`LinearForm.modal_k`,
``modal_c``): ``diag(w_s^2)`` at the train itself, written dense so that its derivative
in a design parameter is whole (:func:`modal_stiffness`). The reported rows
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

from functools import partial

import jax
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


def _group_tangent(w2, phi, k, dk, dm, split, inner=0):
    """The tangent (dw2, dphi) of the M-normalised modes ``phi`` (w2 ascending) of
    ``K phi = w^2 M phi`` for (dK, dM), with the modes in two groups, the kept ``[:split]``
    and the rest ``[split:]``, of which only each group's *subspace* is a smooth function
    of (K, M): ``dphi = phi C``.

    - A kept mode i moves out of its group by Nelson's formula, ``C_Di = (w2_i I -
      D^T K D)^-1 D^T r_i`` with ``r_i = (dK - w2_i dM) phi_i`` over the left-out modes D,
      written with ``D^T K D`` rather than their own frequencies (shift-inverted, the
      highest are rounding, and their vectors mixtures of one another; only their span
      is accurate). The gap is that of the split and never vanishes there.
    - A left-out mode moves into the kept group by M-orthogonality: ``C_KD = -C_DK^T -
      H_KD`` (``H = phi^T dM phi``).
    - Within a group, ``C = -H / 2``: its basis moves with the metric and is not rotated
      (a gauge, to which every user of the modes here is invariant, or which
      :func:`canonical_gauge` fixes again). The eigenvectors themselves have no derivative
      where a frequency is repeated (the x and y pairs of isotropic bearings, the shafts'
      free rotations at 0 Hz), which is why ``jnp.linalg.eigh``'s rule (``1 / (w2_i -
      w2_j)`` for every pair) gives NaN here.

    ``inner`` splits the kept group in two, ``[:inner]`` and ``[inner:split]`` (a block's
    free motions at 0 Hz and its elastic modes), moved into each other by the formula of
    two simple modes, ``C_ji = (G_ji - w2_i H_ji) / (w2_i - w2_j)`` (their gap is the
    lowest elastic frequency).

    ``C + C^T = -H``: M-orthonormality holds to first order. ``dw2_i = phi_i^T r_i`` holds
    for a simple kept mode; the left-out modes' dw2 is not formed (zero)."""
    h = phi.T @ dm @ phi
    h = (h + h.T) / 2
    pk, pd = phi[:, :split], phi[:, split:]
    wk = w2[:split]
    r = dk @ pk - (dm @ pk) * wk[None, :]                  # (n, K)
    dw2 = jnp.concatenate([jnp.sum(pk * r, axis=0), jnp.zeros(w2.shape[0] - split)])
    ckk = -0.5 * h[:split, :split]
    if inner:
        sub = jnp.arange(split) >= inner
        cross = sub[:, None] != sub[None, :]
        g = pk.T @ dk @ pk
        g = (g + g.T) / 2
        gap = wk[None, :] - wk[:, None]                   # [j, i] = w2_i - w2_j
        ckk = jnp.where(cross, (g - wk[None, :] * h[:split, :split]) / jnp.where(cross, gap, 1.0), ckk)
    if pd.shape[1] == 0:
        return dw2, pk @ ckk
    kd = pd.T @ k @ pd
    kd = (kd + kd.T) / 2
    eye = jnp.eye(kd.shape[0])
    cdk = jax.vmap(lambda w, b: jnp.linalg.solve(w * eye - kd, b), in_axes=(0, 1), out_axes=1)(wk, pd.T @ r)
    ckd = -cdk.T - h[:split, split:]
    cdd = -0.5 * h[split:, split:]
    return dw2, jnp.concatenate([pk @ ckk + pd @ cdk, pk @ ckd + pd @ cdd], axis=1)


@partial(jax.custom_jvp, nondiff_argnums=(2, 3, 4))
def structure_modes(m, k, sigma, split, inner=0):
    """(w^2 (n,), phi (n, n)): every mode of ``K phi = w^2 M phi`` (M-normalised,
    ascending; shift-inverted about ``sigma`` rad^2/s^2, so that the low modes are
    accurate), differentiable as two groups of modes, ``[:split]`` and ``[split:]``
    (:func:`_group_tangent`): the kept modes and those left out; ``inner`` splits the kept
    ones into the free motions and the elastic modes."""
    return _shift_inverted(m, k, sigma)


@structure_modes.defjvp
def _structure_modes_jvp(sigma, split, inner, primals, tangents):
    m, k = primals
    dm, dk = tangents
    w2, phi = structure_modes(m, k, sigma, split, inner)
    return (w2, phi), _group_tangent(w2, phi, k, dk, dm, split, inner)


@partial(jax.custom_jvp, nondiff_argnums=(1,))
def ritz_modes(a, split):
    """(w^2, y): ``jnp.linalg.eigh`` of the symmetric ``a`` (ascending), differentiable as
    two groups, ``[:split]`` and ``[split:]`` (:func:`_group_tangent` with M = I)."""
    return jnp.linalg.eigh(a)


@ritz_modes.defjvp
def _ritz_modes_jvp(split, primals, tangents):
    (a,), (da,) = primals, tangents
    w2, y = ritz_modes(a, split)
    return (w2, y), _group_tangent(w2, y, a, da, jnp.zeros_like(da), split)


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


def _sym(a):
    return (a + a.T) / 2


def modal_basis(train, residual: bool = False, grounded: bool = False):
    """(w_s^2 (n,), Phi (n_dof, n)): the modal coordinates of the module docstring, the
    zero-frequency cluster first. JAX throughout, and differentiable in the train (the kept
    subspace's derivative: :func:`structure_modes`; repeated frequencies have none of their
    own). With ``residual``, also the residual flexibility of the structure modes left out,
    ``R = sum_dropped phi phi^T / w^2`` (n_dof, n_dof), formed as ``D (D^T K_s D)^-1 D^T``
    over the left-out modes D (the same at the primal, and independent of the basis D is
    given in). ``grounded``: the general model's coordinates, where the driveline holds the
    free rotation, so that it is kept (the structure's modes are the same).

    Where the train knows the blocks its structure falls apart into
    (:attr:`CoupledTrain.blocks`: each shaft's planes, its axial motion, its torsion), each
    block's modes are taken on their own and the elastic ones ordered by block, then by
    frequency: a design parameter that moves two blocks' modes past each other leaves the
    coordinates in their places (ordered by frequency alone, they swapped, and a
    continuation in that parameter stalled there). Their signs are fixed by a reference
    vector (:func:`canonical_gauge`); within a block no frequency repeats."""
    m, ks, k = structure_stiffness(train, grounded)
    if not train.blocks:
        return _whole_basis(train, residual, grounded, m, ks, k)
    rigid_count = train.grounded_counts[0] if grounded else train.rigid_count
    n = m.shape[0]
    sigma = (2 * jnp.pi * 1.0) ** 2
    zero, elastic, w2e = [], [], []
    res = jnp.zeros((n, n))
    for dofs, kept, free in train.blocks:
        idx = np.asarray(dofs)
        kb = ks[np.ix_(idx, idx)]
        _, psi = structure_modes(m[np.ix_(idx, idx)], kb, sigma, kept, free)
        zero.append(jnp.zeros((n, free)).at[idx].set(psi[:, :free]))
        elastic.append(jnp.zeros((n, kept - free)).at[idx].set(psi[:, free:kept]))
        w2e.append(jnp.diag(_sym(psi[:, free:kept].T @ kb @ psi[:, free:kept])))
        drop = psi[:, kept:]
        if residual and drop.shape[1]:
            res = res.at[np.ix_(idx, idx)].set(drop @ jnp.linalg.solve(_sym(drop.T @ kb @ drop), drop.T))
    z = jnp.concatenate(zero, axis=1)                     # the structure's free motions (free_count)
    if rigid_count:
        # the whole train's rigid motions (with its meshes) lie among them: the complement,
        # by a projector and a penalty on what it removes (an SVD's complement has no JVP)
        _, rig = structure_modes(m, k, sigma, rigid_count)
        c = z.T @ (m @ rig[:, :rigid_count])
        p = jnp.eye(z.shape[1]) - c @ jnp.linalg.solve(c.T @ c, c.T)
        _, y = ritz_modes(jnp.eye(z.shape[1]) - p, z.shape[1] - rigid_count)
        z = z @ y[:, :z.shape[1] - rigid_count]
    e = jnp.concatenate(elastic, axis=1)
    phi = canonical_gauge(jnp.concatenate([jnp.zeros(z.shape[1]), *w2e]), jnp.concatenate([z, e], axis=1), m,
                          zeros=z.shape[1], pairs=False)
    w2 = jnp.concatenate([jnp.zeros(z.shape[1]), *w2e])
    if residual:
        return jnp.clip(w2, 0.0, None), phi, res
    return jnp.clip(w2, 0.0, None), phi


def _whole_basis(train, residual, grounded, m, ks, k):
    """:func:`modal_basis` of the whole structure at once, its modes ordered by frequency (a
    train whose blocks are not known: its numbers were traced when it was built)."""
    rigid_count = train.grounded_counts[0] if grounded else train.rigid_count
    s = train.structure_count
    sigma = (2 * jnp.pi * 1.0) ** 2
    _, psi_all = structure_modes(m, ks, sigma, s)
    psi = psi_all[:, :s]
    drop = psi_all[:, s:]
    res = drop @ jnp.linalg.solve(_sym(drop.T @ ks @ drop), drop.T)
    dk = _sym(psi.T @ ks @ psi)                            # diag(w_s^2) at the primal
    if rigid_count:
        _, rig = structure_modes(m, k, sigma, rigid_count)
        c = psi.T @ (m @ rig[:, :rigid_count])             # (s, g)
        # the complement of the rigid motions within the kept modes: their projector P,
        # and a penalty above every kept frequency on what P removes, so that eigh
        # returns the complement first (an SVD's full complement has no derivative)
        p = jnp.eye(s) - c @ jnp.linalg.solve(c.T @ c, c.T)
        big = jax.lax.stop_gradient(2.0 * jnp.max(jnp.abs(jnp.diag(dk))) + 1.0)
        w2, y = ritz_modes(_sym(p @ dk @ p) + big * (jnp.eye(s) - p), s - rigid_count)
        w2, y = w2[:s - rigid_count], y[:, :s - rigid_count]
    else:
        w2, y = ritz_modes(dk, s)
    phi = canonical_gauge(w2, psi @ y, m, zeros=train.free_count - rigid_count)
    if residual:
        return jnp.clip(w2, 0.0, None), phi, res
    return jnp.clip(w2, 0.0, None), phi


def modal_stiffness(train, phi, grounded: bool = False):
    """``Phi^T K_s Phi`` (n, n; 1/s^2): the structure's stiffness on the modal coordinates,
    dense. At the train itself it is ``diag(w_s^2)`` to rounding, and the rounding of the
    zero-frequency cluster (its first ``free_count - rigid`` rows and columns, 0 to 1e-6
    rad^2/s^2) is taken out of the value but not of the derivative. The derivative in a
    design parameter is dense, and it must be: the basis of the kept modes moves as a
    whole (:func:`structure_modes`), so a parameter that splits a repeated pair (an
    anisotropic bearing) or moves the metric (a shaft's diameter) couples coordinates
    that were uncoupled."""
    _, ks, _ = structure_stiffness(train, grounded)
    kr = _sym(phi.T @ ks @ phi)
    rigid_count = train.grounded_counts[0] if grounded else train.rigid_count
    zeros = train.free_count - rigid_count
    keep = jnp.arange(kr.shape[0]) >= zeros
    return kr - jax.lax.stop_gradient(jnp.where(keep[:, None] & keep[None, :], 0.0, kr))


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


def canonical_gauge(w2, phi, m, zeros: int = 0, pairs: bool = True):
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
        rest = canonical_gauge(w2[zeros:], phi[:, zeros:], m, pairs=pairs) if phi.shape[1] > zeros else phi[:, zeros:]
        return jnp.concatenate([_zero_gauge(phi[:, :zeros], m), rest], axis=1)
    n_dof, s = phi.shape
    if s < 2 or not pairs:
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
    _, phi, res = modal_basis(train, residual=True, grounded=grounded)
    kr = modal_stiffness(train, phi, grounded)             # dense, for its derivative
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
                      feed_const=feed_const, modal_k=kr, modal_c=train.beta * kr,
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


