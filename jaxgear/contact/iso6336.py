"""ISO 6336-1:2006 method B mean mesh stiffness: a cross-check for the contact model."""

from __future__ import annotations

import jax.numpy as jnp

from .geometry import GearPair


def iso6336_mesh_stiffness(pair: GearPair) -> float:
    """Mean mesh stiffness ``c_gamma_alpha b`` (N/m) of ISO 6336-1:2006 method B.

    ``c'_th = 1 / q'`` with ``q' = C1 + C2/zn1 + C3/zn2`` (x = 0), ``c' = c'_th C_M C_R
    C_B cos(beta)`` with C_M = 0.8, C_R = 1 (solid blanks), C_B for the Table 1
    dedendum (1.2 m_n) and the normal pressure angle, ``c_gamma_alpha = c' (0.75
    eps_alpha + 0.25)``; an internal pair takes ``zn2 = inf`` (the standard's rule for
    internal gears). The tooth stiffness constants are in N/(mm um) in the
    standard; this returns SI. A cross-check for the contact model, not used by it.
    """
    beta = pair.helix_angle_rad
    at = pair.pressure_angle_rad
    an = jnp.arctan(jnp.tan(at) * jnp.cos(beta))
    bb = pair.base_helix_angle
    zn = pair.teeth / (jnp.cos(bb) ** 2 * jnp.cos(beta))
    q = 0.04723 + 0.15551 / zn[0] + (0.0 if pair.internal else 0.25791 / zn[1])  # internal: zn2 = inf
    mn = pair.module_m * jnp.cos(beta)
    hfp = (pair.reference_radii[0] - pair.root_radius_m[0]) / mn
    cb = (1 + 0.5 * (1.2 - hfp)) * (1 - 0.02 * (20.0 - jnp.degrees(an)))
    c1 = (1 / q) * 0.8 * 1.0 * cb * jnp.cos(beta)      # N/(mm um)
    cg = c1 * (0.75 * pair.transverse_contact_ratio + 0.25)
    return cg * 1e9 * pair.face_width_m               # N/(mm um) * mm -> N/m


__all__ = ["iso6336_mesh_stiffness"]
