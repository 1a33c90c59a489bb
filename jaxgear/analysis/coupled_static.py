"""The static state of a coupled train under its mean torque: deflections, mesh forces
and the forces at every bearing (docs/coupled.md, section 5).

Every mesh in drive-flank contact at its mean stiffness: ``K u = f``, with ``f`` the motor
torque on the motor body and the balanced output torque on the load body
(:meth:`CoupledTrain.torque_vector`). The rigid-body motions (the free rotation of the
drive-mode model; an axial motion that no bearing holds) carry no load, since ``f`` is
balanced; ``u`` is the solution orthogonal to them (``Phi_r^T M u = 0``): the rigid motions
``Phi_r`` (mass-normalised modes below ``min_hz``, found shift-inverted as
:func:`jaxgear.analysis.coupled_modes.coupled_modes` finds them) are deflated,
``(K + c M Phi_r Phi_r^T M) u = f``, which leaves the elastic solution unchanged.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from ..model.coupled.train import N_DOF, CoupledTrain


class CoupledStatic(eqx.Module):
    """The static state.

    Attributes:
        u: node displacements and rotations (m, rad), shape (n_dof,).
        mesh_force: transverse mesh force of each mesh along its line of action,
            ``kbar_j v_j . u`` (N), shape (meshes,).
        bearing_force: the load each bearing puts on the housing, ``K_b u_node`` over
            (x, y, z, tx, ty, phi) (N, N m), shape (bearings, 6).
        bearings: bearing names (static).
    """

    u: jnp.ndarray
    mesh_force: jnp.ndarray
    bearing_force: jnp.ndarray
    bearings: tuple = eqx.field(static=True)


def coupled_static(train: CoupledTrain, torque=None, min_hz: float = 1.0) -> CoupledStatic:
    """The static state of ``train`` at motor ``torque`` (N m; default the motor's mean)."""
    torque = train.motor.torque if torque is None else torque
    m, k, _, _ = train.matrices()
    f = train.torque_vector(torque)
    sigma = (2 * jnp.pi * min_hz) ** 2
    chol = jnp.linalg.cholesky(m)
    x = jnp.linalg.solve(k + sigma * m, chol)
    mu, y = jnp.linalg.eigh((chol.T @ x + (chol.T @ x).T) / 2)
    rigid = jnp.linalg.solve(chol.T, y) * (1.0 / mu - sigma < sigma)[None, :]
    # deflate the rigid-body motions (mass-normalised columns, zero elsewhere): a stiffness
    # in their directions only, at a typical elastic w^2, leaves the balanced load's
    # solution unchanged and makes the solve regular
    scale = jnp.median(jnp.diag(k) / jnp.diag(m))
    mr = m @ rigid
    u = jnp.linalg.solve(k + scale * mr @ mr.T, f)
    q = train.mesh_rows() @ u
    forces = []
    for b in train.bearings:
        o = train.node_offset(b.rotor, b.node)
        forces.append(b.stiffness @ u[o:o + N_DOF])
    return CoupledStatic(u=u, mesh_force=train.kbar() * q, bearing_force=jnp.stack(forces),
                         bearings=tuple(b.name for b in train.bearings))
