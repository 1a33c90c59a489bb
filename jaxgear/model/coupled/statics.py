"""The static deflection of a coupled train under a mean motor torque, every mesh in
drive-flank contact at its mean stiffness (docs/coupled.md, section 5).

``K u = f`` with ``f`` the motor torque on the motor body and the balanced output torque
on the load body (:meth:`CoupledTrain.torque_vector`). The rigid-body motions (the free
rotation of the drive-mode model; an axial motion that no bearing holds) carry no load,
since ``f`` is balanced; ``u`` is the solution orthogonal to them (``Phi_r^T M u = 0``):
the rigid motions ``Phi_r`` (mass-normalised, below 1 Hz, found shift-inverted) are
deflated, ``(K + c M Phi_r Phi_r^T M) u = f``, which leaves the elastic solution unchanged.
"""

from __future__ import annotations

import jax.numpy as jnp


def static_displacement(train, torque, min_hz: float = 1.0):
    """u (m, rad), shape (n_dof,): the static state at motor ``torque`` (N m)."""
    m, k, _, _ = train.matrices()
    f = train.torque_vector(torque)
    sigma = (2 * jnp.pi * min_hz) ** 2
    chol = jnp.linalg.cholesky(m)
    x = jnp.linalg.solve(k + sigma * m, chol)
    mu, y = jnp.linalg.eigh((chol.T @ x + (chol.T @ x).T) / 2)
    rigid = jnp.linalg.solve(chol.T, y) * (1.0 / mu - sigma < sigma)[None, :]
    scale = jnp.median(jnp.diag(k) / jnp.diag(m))
    mr = m @ rigid
    return jnp.linalg.solve(k + scale * mr @ mr.T, f)


def static_mesh_forces(train, torque):
    """Transverse mesh forces ``kbar_j v_j . u`` (N) at motor ``torque`` (N m)."""
    return train.kbar * (train.mesh_rows() @ static_displacement(train, torque))
