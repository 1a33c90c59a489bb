"""The static state of a coupled train under its mean torque: deflections, mesh forces
and the forces at every bearing (docs/coupled.md, section 5); the solve is
:func:`jaxgear.model.coupled.statics.static_displacement`.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from ..model.coupled.statics import static_displacement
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
    u = static_displacement(train, torque, min_hz)
    q = train.mesh_rows() @ u
    forces = []
    for b in train.bearings:
        o = train.node_offset(b.rotor, b.node)
        forces.append(b.stiffness @ u[o:o + N_DOF])
    return CoupledStatic(u=u, mesh_force=train.kbar * q, bearing_force=jnp.stack(forces),
                         bearings=tuple(b.name for b in train.bearings))
