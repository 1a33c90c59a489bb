"""Tooth compliance by potential energy: :class:`PotentialEnergyTooth`.

Each slice of a contact line is a thin spur gear of the transverse profile. Its tooth
compliance per unit face width at contact radius ``r`` is the potential-energy model of
Yang & Lin (1987) as extended by Tian (2004), beam bending, shear (factor 1.2) and axial
compression of the non-uniform involute tooth with a straight flank below the base
circle, plus the fillet-foundation (gear body) term of Sainsot, Velex & Duverger (2004);
a ring tooth of an internal pair after Chen & Shao (2013). References: the module
docstring of :mod:`jaxgear.contact.ltca`.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .geometry import GearPair

#: Sainsot et al. (2004), Table 1: coefficients (A, B, C, D, E, F) of L*, M*, P*, Q*
#: in X = A / theta_f^2 + B h_f^2 + C h_f / theta_f + D / theta_f + E h_f + F.
_SAINSOT = np.array([
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
])


def _involute(a):
    return jnp.tan(a) - a


class PotentialEnergyTooth(eqx.Module):
    """Tooth compliance by potential energy (Yang & Lin 1987, Tian 2004, Sainsot et al. 2004).

    Attributes:
        plane_strain: use E / (1 - nu^2) for bending, compression and the foundation
            (wide teeth); False uses E (plane stress, as Yang & Lin).
        foundation: include the fillet-foundation (gear body) term of Sainsot et al.
        nodes: Gauss-Legendre nodes along the tooth height (static).
    """

    plane_strain: bool = eqx.field(static=True, default=True)
    foundation: bool = eqx.field(static=True, default=True)
    nodes: int = eqx.field(static=True, default=24)

    def compliance(self, pair: GearPair, gear: int, rc):
        """Compliance per unit face width (m^2/N) of tooth ``gear`` (0, 1) at contact radius rc (m).

        The deflection along the transverse line of action per transverse force per
        unit face width: bending, shear, axial compression (beam energy integrals from
        the root circle to the contact point) plus the fillet foundation.

        Gear 1 of an internal pair is a ring tooth (after Chen & Shao 2013): it hangs
        inwards from its root circle (r_f > r_a) and thickens towards it, its half-angle
        at radius r being ``s / (2 r_p) - inv(alpha_t) + inv(alpha_r)`` (external:
        ``s / (2 r_p) + inv(alpha_t) - inv(alpha_r)``); the load at the contact point
        makes the angle ``alpha_r + theta`` with the centre-line normal (external:
        ``alpha_r - theta``) and its radial part compresses the tooth towards the root.
        The involute runs from the tip to the root (an internal tip circle lies outside
        the base circle). Its fillet foundation is Sainsot's formula for the external
        body of equal depth below the root (``h_f = r_f / (2 r_f - r_rim)``), an
        approximation: the ring rim's own bending (Chen & Shao's rim deformation) is not
        modelled.
        """
        ring = gear == 1 and pair.internal
        sg = -1.0 if ring else 1.0                        # the flank's side of the involute
        e, nu = pair.young_pa, pair.poisson
        eb = e / (1 - nu ** 2) if self.plane_strain else e
        gmod = e / (2 * (1 + nu))
        rb = pair.base_radii[gear]
        rp = pair.reference_radii[gear]
        rf = pair.root_radius_m[gear]
        a2 = pair.tooth_thickness_m[gear] / (2 * rp) + sg * _involute(pair.pressure_angle_rad)
        uc = jnp.sqrt(jnp.clip((rc / rb) ** 2 - 1.0, 0.0, None))
        thc = a2 - sg * (uc - jnp.arctan(uc))             # half-angle of the contact point
        a1 = jnp.arctan(uc) - sg * thc                    # load angle to the centre-line normal
        yc, hc = rc * jnp.cos(thc), rc * jnp.sin(thc)
        ca, sa = jnp.cos(a1), jnp.sin(a1)

        x, w = np.polynomial.legendre.leggauss(self.nodes)
        x, w = jnp.asarray(x), jnp.asarray(w)
        # involute part: roll parameter u over the tooth between the root (or base)
        # circle and the contact point
        u0 = jnp.sqrt(jnp.clip((rf / rb) ** 2 - 1.0, 0.0, None))
        uc_ = uc[..., None]
        lo, hi = (uc_, u0) if ring else (u0, uc_)
        u = lo + (hi - lo) * (x + 1) / 2
        wu = w * (hi - lo) / 2
        r = rb * jnp.sqrt(1 + u ** 2)
        th = a2 - sg * (u - jnp.arctan(u))
        y, h = r * jnp.cos(th), r * jnp.sin(th)
        dy = (rb * u / jnp.sqrt(1 + u ** 2)) * jnp.cos(th) + sg * r * jnp.sin(th) * u ** 2 / (1 + u ** 2)
        # straight flank of constant half-thickness below the base circle (Tian 2004);
        # none on a ring tooth
        hb = rb * jnp.sin(a2)
        yb = rb * jnp.cos(a2)
        yr = jnp.sqrt(jnp.clip(rf ** 2 - hb ** 2, 0.0, None))
        ls = 0.0 if ring else jnp.clip(yb - yr, 0.0, None) * (rf < rb)
        ys = yr + ls * (x + 1) / 2
        ws = w * ls / 2
        ys = jnp.broadcast_to(ys, u.shape)
        ys_w = jnp.broadcast_to(ws, u.shape)

        def integrals(yy, hh, weight):
            m = ca[..., None] * sg * (yc[..., None] - yy) - sa[..., None] * hc[..., None]
            bend = jnp.sum(weight * m ** 2 / (eb * 2 * hh ** 3 / 3), axis=-1)
            shear = jnp.sum(weight * 1.2 / (gmod * 2 * hh), axis=-1) * ca ** 2
            axial = jnp.sum(weight / (eb * 2 * hh), axis=-1) * sa ** 2
            return bend + shear + axial

        c = integrals(y, h, wu * dy)
        if not ring:
            c = c + integrals(ys, jnp.full_like(ys, hb), ys_w)
        if self.foundation:
            if ring:
                theta_f = a2 + (u0 - jnp.arctan(u0))
                hf = rf / (2 * rf - pair.bore_radius_m[gear])
            else:
                theta_f = jnp.where(rf < rb, jnp.arcsin(jnp.clip(hb / rf, -1.0, 1.0)),
                                    a2 - (u0 - jnp.arctan(u0)))
                hf = rf / pair.bore_radius_m[gear]
            basis = jnp.stack([1 / theta_f ** 2, hf ** 2, hf / theta_f, 1 / theta_f, hf,
                               jnp.ones_like(hf)])
            lstar, mstar, pstar, qstar = jnp.asarray(_SAINSOT) @ basis
            sf = 2 * rf * theta_f
            uf = sg * (yc - rf) - hc * jnp.tan(a1)        # load line on the centre line to the root
            c = c + ca ** 2 / eb * (lstar * (uf / sf) ** 2 + mstar * (uf / sf)
                                    + pstar * (1 + qstar * jnp.tan(a1) ** 2))
        depth = hc / ca                                   # Weber's h: contact to centre line
        return c, depth



__all__ = ["PotentialEnergyTooth"]
