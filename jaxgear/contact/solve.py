"""The quasi-static contact solve over one mesh cycle: :func:`solve_contact`.

The slices of the contact lines (:func:`contact_grid`), their compliance and contact
geometry (:func:`slice_contact`), the load sharing by the face model and the split of
the loaded TE into the unloaded TE, the static mesh deflection and the mesh stiffness
(paper Eq. 9), returned as a :class:`ContactSolution`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_positive
from .compliance import PotentialEnergyTooth
from .face import AbstractFace, CoupledSlices
from .geometry import GearPair
from .hertz import AbstractHertz, SliceContact, WeberHertz
from .modifications import Modifications, modification_separation


class ContactSolution(eqx.Module):
    """Quasi-static contact over one mesh cycle (SI units).

    Attributes:
        cycle: mesh-cycle fractions rho in [0, 1), shape (N,); ``w_m t = 2 pi rho``.
        force: transverse mesh force Fbar along the line of action (N).
        loaded_te: loaded static TE delta(rho) (m): the rigid approach under load.
        unloaded_te: unloaded TE eps(rho) (m): min_p g_p ("secant"), or
            delta - Fbar / (dF/d delta) ("tangent"); see :func:`solve_contact`.
        deflection: static mesh deflection q_s = delta - eps (m), Eq. (3c).
        stiffness: mesh stiffness k = Fbar / q_s (N/m), Eq. (9).
        tangent_stiffness: dF / d delta at the load (N/m).
        s, z: roll length and axial position of every slice (m), shape (N, lines, nodes).
        width: face width carried by each slice (m); 0 off the zone of contact.
        load: load per unit face width of each slice (N/m).
        gap: initial separation of each slice (m).
        slices: the slices' :class:`SliceContact` (compliance and contact geometry).
    """

    cycle: jnp.ndarray
    force: jnp.ndarray
    loaded_te: jnp.ndarray
    unloaded_te: jnp.ndarray
    deflection: jnp.ndarray
    stiffness: jnp.ndarray
    tangent_stiffness: jnp.ndarray
    s: jnp.ndarray
    z: jnp.ndarray
    width: jnp.ndarray
    load: jnp.ndarray
    gap: jnp.ndarray
    slices: SliceContact


def contact_grid(pair: GearPair, cycle_points: int = 64, line_points: int = 24):
    """Slices of the contact lines over one mesh cycle.

    Returns (rho, s, z, dz): cycle fractions, shape (N,), and per slice the roll
    length s (m), axial position z (m) and face width dz (m), shape (N, lines, nodes).
    Lines off the zone of contact get dz = 0.
    """
    s_a, s_e = pair.path
    pbt = pair.base_pitch
    t = jnp.maximum(jnp.tan(pair.base_helix_angle), 1e-12)   # spur gears: lines across the face
    half_b = pair.face_width_m / 2
    rho = jnp.arange(cycle_points) / cycle_points
    n_first = -(pair.line_count // 2)                  # lines reaching in from z = +b/2
    n = jnp.arange(n_first, n_first + pair.line_count)
    c = s_a + (rho[:, None] + n[None, :]) * pbt        # s of line n at z = 0
    lo = jnp.maximum(-half_b, (s_a - c) / t)
    hi = jnp.minimum(half_b, (s_e - c) / t)
    length = jnp.clip(hi - lo, 0.0, None)
    x, w = (jnp.asarray(v) for v in np.polynomial.legendre.leggauss(line_points))
    z = (lo + hi)[..., None] / 2 + length[..., None] / 2 * x
    dz = length[..., None] / 2 * w
    s = c[..., None] + z * t
    s = jnp.where(dz > 0, s, (s_a + s_e) / 2)          # park unused slices mid-path
    z = jnp.where(dz > 0, z, 0.0)
    return rho, s, z, dz


def slice_contact(pair: GearPair, tooth: PotentialEnergyTooth, s):
    """The :class:`SliceContact` of the slices at roll lengths ``s`` (m) from T1, any shape:
    both teeth's compliance (``tooth``) in series, over the calibration scale, Weber's
    depths and the relative normal radius of curvature of the flanks."""
    rb = pair.base_radii
    s2 = pair.gear_roll_length(s)
    r1 = jnp.sqrt(rb[0] ** 2 + s ** 2)
    r2 = jnp.sqrt(rb[1] ** 2 + s2 ** 2)
    c1, h1 = tooth.compliance(pair, 0, r1)
    c2, h2 = tooth.compliance(pair, 1, r2)
    cb = jnp.cos(pair.base_helix_angle)
    rho1, rho2 = s / cb, s2 / cb                       # normal radii of curvature
    # relative radius: convex on convex, or convex in the ring's concave flank
    radius = rho1 * rho2 / (rho2 - rho1) if pair.internal else rho1 * rho2 / (rho1 + rho2)
    scale = pair.stiffness_scale
    return SliceContact(compliance=(c1 + c2) / scale, radius=radius,
                        depth1=h1, depth2=h2, cos_bb=jnp.broadcast_to(cb, s.shape),
                        young=jnp.broadcast_to(jnp.asarray(pair.young_pa * scale, float), s.shape),
                        poisson=jnp.broadcast_to(jnp.asarray(pair.poisson, float), s.shape))


#: How the loaded TE is split into the unloaded TE and the mesh deflection (:func:`solve_contact`).
DEFINITIONS = ("secant", "tangent")


def solve_contact(pair: GearPair, mods: Modifications, force, *, cycle_points: int = 64,
                  line_points: int = 48, hertz: AbstractHertz | None = None,
                  tooth: PotentialEnergyTooth | None = None, face: AbstractFace | None = None,
                  iterations: int = 40, definition: str = "tangent") -> ContactSolution:
    """Loaded tooth contact over one mesh cycle at transverse mesh force ``force`` (N).

    Args:
        pair: mesh geometry and material.
        mods: tooth micro-geometry.
        force: mean transverse mesh force Fbar along the line of action (N), > 0
            (``T / r_b1`` for a pinion torque T).
        cycle_points: samples of the mesh cycle (static); >= 2 K + 1 for K harmonics.
        line_points: Gauss-Legendre slices per contact line (static).
        hertz: contact law, :class:`WeberHertz` (default) or :class:`LinearHertz`.
        tooth: tooth compliance model, default :class:`PotentialEnergyTooth`.
        face: how the slices share the load along the face:
            :class:`~jaxgear.contact.face.CoupledSlices` (default; a shear-coupled
            foundation, docs/model.md 11) or :class:`~jaxgear.contact.face.IndependentSlices`.
        iterations: Newton iterations of the load sharing (static).
        definition: how the loaded TE delta splits into eps + q_s (static); both keep
            Eq. (9), ``k = Fbar / q_s``, and ``delta = eps + q_s`` (the static position):

            * "tangent" (default): ``k = dF/d delta`` at the load, the stiffness of
              small vibrations about the loaded state, ``q_s = Fbar / k``, and
              ``eps = delta - q_s``, the part of the loaded TE that the elastic
              deflection does not explain (for a linear slice law with every slice in
              contact, the stiffness-weighted mean initial separation).
            * "secant" (the textbook split): eps = min_p g_p, the TE at vanishing load
              (rigid rotation to first contact), ``q_s = delta - eps``; k is then the
              secant stiffness, which also carries the closing of the crown's gaps
              (the crowns of trains B and C then lower kbar by 13-34%, Table 4: 1-5%).

    Returns:
        :class:`ContactSolution`. Differentiable (``jax.grad``, ``jax.jacfwd``) with
        respect to ``mods``, ``force`` and the material constants.
    """
    check_positive("force", force, "N")
    hertz = WeberHertz() if hertz is None else hertz
    tooth = PotentialEnergyTooth() if tooth is None else tooth
    if cycle_points < 2 or line_points < 1 or iterations < 1:
        raise ParameterError(f"cycle_points = {cycle_points}, line_points = {line_points},"
                             f" iterations = {iterations}: need at least 2, 1 and 1")
    if definition not in DEFINITIONS:
        raise ParameterError(f"definition = {definition!r}: choose {' or '.join(DEFINITIONS)}")
    arrays = lambda t: jax.tree_util.tree_map(lambda v: jnp.asarray(v, float), t)  # noqa: E731
    face = CoupledSlices() if face is None else face
    if not isinstance(face, AbstractFace):
        raise ParameterError(f"face = {face!r}: give CoupledSlices() or IndependentSlices()")
    return _solve_contact(arrays(pair), arrays(mods), jnp.asarray(force, float), hertz, tooth,
                          face, int(cycle_points), int(line_points), int(iterations), definition)


@eqx.filter_jit
def _solve_contact(pair, mods, force, hertz, tooth, face, cycle_points, line_points, iterations,
                   definition):
    rho, s, z, dz = contact_grid(pair, cycle_points, line_points)
    n = cycle_points
    sc = slice_contact(pair, tooth, s)
    g = modification_separation(pair, mods, s, z)
    fvec = jnp.broadcast_to(force, (n,))
    delta, load, der = face.share(pair, fvec, g, z, dz, sc, hertz, iterations)
    if definition == "tangent":
        k = der
        qs = force / k
        eps = delta - qs
    else:
        eps = jnp.min(jnp.where(dz > 0, g, jnp.inf), axis=(1, 2))
        qs = delta - eps
        k = force / qs
    return ContactSolution(cycle=rho, force=force, loaded_te=delta, unloaded_te=eps,
                           deflection=qs, stiffness=k, tangent_stiffness=der,
                           s=s, z=z, width=dz, load=load, gap=g, slices=sc)



__all__ = ["ContactSolution", "contact_grid", "slice_contact", "solve_contact", "DEFINITIONS"]
