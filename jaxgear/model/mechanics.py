"""Kinematic and linear matrices of the torsional model (MODEL.md 2-3, paper Eq. 5).

Coordinates: the 2-DOF drive-mode models use ``x = (q1, q2)``; the general model
uses ``x = (q1, q2, xi)``. Both are ``x = B phi`` of the vibratory rotations
``phi = (phi_1, phi_23, phi_4)`` less the unloaded transmission errors, with

    B = [[r1, -r2,   0],
         [ 0,  r3, -r4],
         [ 0,   0,   1]]       (the last row only in the 3-DOF model).
"""

from __future__ import annotations

import jax.numpy as jnp

from ..model.params import Drivetrain


def coordinate_matrix(system: Drivetrain, dof: int):
    """The matrix B mapping rotations (rad) to coordinates (m, m[, rad]); shape (dof, 3)."""
    r1, r2, r3, r4 = system.radii
    z = jnp.zeros_like(r1)
    rows = [jnp.stack([r1, -r2, z]), jnp.stack([z, r3, -r4])]
    if dof == 3:
        rows.append(jnp.stack([z, z, jnp.ones_like(r1)]))
    elif dof != 2:
        raise ValueError(f"dof = {dof}: the model has 2 or 3 degrees of freedom")
    return jnp.stack(rows)


def inverse_mass(system: Drivetrain, dof: int):
    """A = B J^-1 B^T, the inverse mass matrix in the model coordinates."""
    b = coordinate_matrix(system, dof)
    return (b / system.inertias[None, :]) @ b.T


def stiffness_matrix(system: Drivetrain, dof: int):
    """Mean stiffness K = diag(kbar_1, kbar_2[, kt]) (N/m, N/m[, N m/rad])."""
    k = [system.kbar[0], system.kbar[1]]
    if dof == 3:
        k.append(jnp.asarray(system.kt, float))
    return jnp.diag(jnp.stack(k))


def damping_matrix(system: Drivetrain, dof: int):
    """Rayleigh damping C = alpha M + beta K in the model coordinates (Eq. 5k)."""
    a = inverse_mass(system, dof)
    return system.alpha * jnp.linalg.inv(a) + system.beta * stiffness_matrix(system, dof)
