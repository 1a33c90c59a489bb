"""The gear mesh in three dimensions: the line of action and the deflection row
(docs/coupled.md, section 3).

For a mesh between a driver gear 1 on a shaft at ``O1`` and a driven gear 2 at ``O2``
(both axes along z), with ``e_c`` the unit vector from ``O1`` to ``O2`` (the line of
centres, at the **position angle** ``psi`` from x) and ``e_p = z x e_c``:

* the driver turns in the sense ``s = +1`` (counter-clockwise seen from +z) or ``-1``;
  its tooth pushes the driven gear along the transverse line of action
  ``n = s cos(alpha_t) e_p + sin(alpha_t) e_c`` (the tangential part in the driver's
  direction of motion, the radial part separating the gears);
* the line of action touches the driver's base circle at ``O1 + r_b1 t`` and the driven
  gear's at ``O2 - r_b2 t``, with ``t = s (n_y, -n_x)``;
* the helix adds an axial part: the force on the driven gear is ``F a`` with
  ``a = n + h tan(beta_b) z``, ``h = -s`` for a right-hand driver, ``+s`` for a left-hand one
  (a right-hand tooth line advances along +z as it turns counter-clockwise).

``F`` is the transverse mesh force of the torsional model (paper Eq. 5: ``F = k (q - e)``)
and the mesh deflection is its conjugate,

    q = a . (Delta_1 - Delta_2),   Delta_i = u_i + theta_i x d_i,   d_1 = r_b1 t, d_2 = -r_b2 t,

the approach of the two contact points along ``a`` (u_i: the gear node's translation,
theta_i = (tx, ty, phi) its rotation). Its rotation part is ``s (r_b1 phi_1 + r_b2 phi_2)``:
in each gear's own direction of motion ``r_b1 theta_1 - r_b2 theta_2``, the paper's Eq. (5).
The force on the driven gear is ``F a`` at ``O2 + d_2``, on the driver ``-F a`` at
``O1 + d_1``: transverse ``F``, axial ``F tan(beta_b)`` and the tilting moment of the axial
part about each gear's centre, ``F tan(beta_b) r_b``.

**Internal meshes.** When one of the two is a ring (internal teeth, the pinion inside it,
both turning in the same sense), the pitch point lies outside the segment ``O1 O2`` and
the line of action touches both base circles on the same side. With ``P`` the pitch point
seen from the driver's centre along ``eps e_c`` (``eps = -1`` when the driven gear is the
ring, ``+1`` otherwise), ``u_r = eps e_c`` the driver's outward radius there and
``u_t = s eps e_p`` its direction of motion,

    n = cos(alpha_t) u_t + sigma sin(alpha_t) u_r,     sigma = -1 for a ring driver, else +1,

(the radial part points into an external gear and out of a ring: the separating force),
``t = s (n_y, -n_x)`` as before, and the driven gear's contact offset ``d_2 = s_2 / s t``
(``-t`` external, ``+t`` internal, s_2 its sense). The helix term is unchanged: an internal
pair has one hand, and each external gear's thrust in its own frame does not depend on
what it meshes with. The rotation part of ``q`` is then ``s (r_b1 phi_1 - r_b2 phi_2)``,
again the torsional ``r_b1 theta_1 - r_b2 theta_2`` in each gear's direction of motion.
"""

from __future__ import annotations

import jax.numpy as jnp


def line_of_action(position_1, position_2, pressure_angle, helix_angle, hand: str, sense, ring: int = 0):
    """(a, d_1, d_2): the mesh direction ``a`` (3,), and the contact offsets from each
    gear's centre without their base radii (``t`` and ``-t`` for an external mesh, ``t``
    and ``t`` for an internal one, (3,)), see the module docstring.

    Args:
        position_1, position_2: (x, y) of the driver's and the driven gear's axes (m).
        pressure_angle: alpha_t (rad). helix_angle: beta_b (rad). hand: "right"/"left".
        sense: s, +1 or -1 (static), the driver's sense of rotation about +z.
        ring: 0 for an external mesh, 1 when the driver is a ring, 2 when the driven gear
            is (static).
    """
    c = jnp.asarray(position_2) - jnp.asarray(position_1)
    e_c = c / jnp.linalg.norm(c)
    e_p = jnp.stack([-e_c[1], e_c[0]])
    eps = -1.0 if ring == 2 else 1.0
    sigma = -1.0 if ring == 1 else 1.0
    n = sense * eps * jnp.cos(pressure_angle) * e_p + sigma * eps * jnp.sin(pressure_angle) * e_c
    t = sense * jnp.stack([n[1], -n[0]])
    h = -sense if hand == "right" else sense
    a = jnp.concatenate([n, jnp.atleast_1d(h * jnp.tan(helix_angle))])
    t3 = jnp.concatenate([t, jnp.zeros(1)])
    return a, t3, (t3 if ring else -t3)


def mesh_row(a, d_1, d_2, r_1, r_2):
    """The deflection row over the two gear nodes' (x, y, z, tx, ty, phi), each (6,):
    ``q = row_1 . u_node1 + row_2 . u_node2`` (m per m or rad)."""
    arm_1 = jnp.cross(r_1 * d_1, a)
    arm_2 = jnp.cross(r_2 * d_2, a)
    return jnp.concatenate([a, arm_1]), -jnp.concatenate([a, arm_2])
