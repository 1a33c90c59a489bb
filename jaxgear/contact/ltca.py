"""Quasi-static loaded tooth contact analysis (LTCA) of a helical gear pair.

The paper takes ``k_j(t)``, ``q_sj(t)`` and ``eps_j(t)`` (its Eqs. 3b-3d and 9) from a
quasi-static load distribution program run upfront. This module computes them, so
that a gradient can run from the tooth micro-geometry (profile crown, lead crown,
tip relief) and the torque through the dynamics to the response.

The model, in the transverse plane of action (docs/model.md 4 for the outputs):

* **Contact lines.** In the plane of action (roll length ``s`` along the transverse
  line of action, measured from the pinion's base-circle tangent point, by axial
  position ``z``) the contact lines of successive tooth pairs are straight lines
  ``s = s_A + (rho + n) p_bt + z tan(beta_b)`` clipped to the zone
  ``s_A <= s <= s_E``, ``|z| <= b/2``; ``rho`` in [0, 1) is the mesh-cycle fraction
  (``w_m t = 2 pi rho``). Each line is sliced across the face: Gauss-Legendre nodes
  along its clipped length, each node carrying a strip of face width ``dz``. The
  total contact stiffness therefore varies continuously with ``rho``.
* **Slice stiffness: potential energy.** Each slice is a thin spur gear with the
  transverse profile (the "slice method"). The tooth compliance per unit face width
  at contact radius ``r`` is the potential-energy model of Yang & Lin (1987) as
  extended by Tian (2004): beam bending, shear (factor 1.2) and axial
  compression of the non-uniform involute tooth, a straight flank of constant
  thickness below the base circle, plus the fillet-foundation (gear body) term of
  Sainsot, Velex & Duverger (2004). Plane strain (``E / (1 - nu^2)``) by default,
  since the faces (38-40 mm) are about 13 modules wide.
* **Contact: Hertz with flattening.** The local contact approach of the two flanks
  follows Weber's (1949) line-contact formula,
  ``delta_H = C w [ln(h1 h2 / (C R w)) - nu / (1 - nu)]``, ``C = 2 (1 - nu^2) / (pi E)``,
  with ``w`` the normal line load, ``R`` the relative normal radius of curvature and
  ``h_i`` the distances from the contact point to the tooth centre lines along the
  load. It makes the mesh stiffer as the load grows, which is what Table 2 shows
  (629 N/um at 70 N m, 668 N/um at 200 N m). :class:`LinearHertz` (Yang & Lin's
  constant ``pi E / (4 (1 - nu^2))``) is the load-independent alternative.
* **Initial separations** from the micro-geometry (:class:`Modifications`): parabolic
  profile crown along the active path, parabolic lead crown across the face, and tip
  relief (linear or parabolic) at both tips, all as separations along the transverse
  line of action of the mesh (the pair's combined modification).
* **Load sharing.** The gears are rigid bodies apart from the slices: at each
  ``rho`` one approach ``delta`` (the loaded static TE) brings slice ``p`` to
  ``delta - g_p``, taken up by the tooth deflection and the local contact, with the
  loads non-negative, carried only by the slices that touch (complementarity) and
  adding up to ``Fbar``. How a slice's load deflects its neighbours is the face model
  (:mod:`jaxgear.contact.face`): :class:`CoupledSlices` (default), a shear-coupled
  (Pasternak) foundation along each tooth pair's contact line with Weber's approach
  local to each slice, or :class:`IndependentSlices`, every slice on its own. Newton's
  method runs a fixed number of times with gradients stopped; one last Newton step
  with gradients gives the implicit-function derivative at the converged point, so
  ``jax.grad`` and ``jax.jacfwd`` work with respect to the modifications, the torque,
  the material constants and the calibration scale.

Choices where Table 1 is silent: steel (E = 206 GPa, nu = 0.3) and gear bodies held
at half the root radius (Sainsot's ``h_f = r_f / r_bore = 2``: a solid blank on a
shaft of half the root radius); both are fields of :class:`GearPair`.
``GearPair.stiffness_scale`` (1 by default) calibrates the slice stiffness to a
reference (:func:`calibrate_stiffness_scale`).

* **Internal pairs** (``GearPair(internal=True)``: a pinion in a ring gear, the
  ring-planet meshes of a planetary stage). The same model with the internal
  geometry: the ring's roll length is ``T1T2 + s`` (T1 lies between T2 and the pitch
  point), its flank is concave, so the relative radius of curvature is
  ``rho1 rho2 / (rho2 - rho1)``, and the ring tooth hangs inwards from its root circle
  and thickens towards it (:meth:`PotentialEnergyTooth.compliance`, after Chen &
  Shao 2013).

Limitations: the coupling acts along each contact line, not over the whole tooth
face (the unloaded remainder of a tooth beyond the zone of contact does not carry
load); the teeth of one gear do not interact through the body; a ring gear's rim is
taken as a solid body of the same depth (its bending, which thin rims show, is not
modelled); no misalignment, friction or shaft deflection.

How it compares with the paper (tests/test_contact_face.py; README has the table):
with the defaults, train A's mesh 1 is within 3% of Table 2 in kbar and dbar at 70
and 200 N m; mesh 2 is 18-21% softer than Table 2, and within 7% of ISO 6336-1 (the
paper's 831 N/um is 24% stiffer per unit face width than its mesh 1 at equal line
load, which neither this model nor ISO 6336-1 reproduces). The crowns of trains B
and C lower kbar by 0.7, 4.9% (mesh 1) and 0.1, 1.1% (mesh 2), Table 4: 1.0, 5.4,
0.6, 1.9%; independent slices move it by under 1%, the secant split by 13-34%.

Outputs over the mesh cycle: the loaded static TE ``delta(rho)`` and its split
(``definition``, see :func:`solve_contact`) into the unloaded TE ``eps``, the static
mesh deflection ``q_s = delta - eps`` and the mesh stiffness ``k = Fbar / q_s``
(paper Eq. 9): "tangent" (default) takes ``k = dF/d delta``, the slope of the
contact for small vibrations about the loaded state, ``q_s = Fbar / k`` and
``eps = delta - q_s``; "secant" takes ``eps = min_p g_p`` (the rigid rotation to
first contact). Their Fourier coefficients in docs/model.md's convention form a
:class:`jaxgear.MeshExcitation`; the mean of ``eps`` is dropped (the excitation has
harmonics only), which shifts the backlash zone by a constant.

References:
    Yang, D.C.H., Lin, J.Y. (1987) Hertzian damping, tooth friction and bending
    elasticity in gear impact dynamics. J. Mech. Trans. Autom. Des. 109, 189-196.
    Tian, X. (2004) Dynamic simulation for system response of gearbox including
    localized gear faults. MSc thesis, University of Alberta.
    Sainsot, P., Velex, P., Duverger, O. (2004) Contribution of gear body to tooth
    deflections - a new bidimensional analytical formula. J. Mech. Des. 126, 748-752.
    Weber, C. (1949) The deformation of loaded gears and the effect on their
    load-carrying capacity. Sponsored Research (Germany), Report No. 3.
    ISO 6336-1:2006, Calculation of load capacity of spur and helical gears, Sec. 9
    (single stiffness c' and mesh stiffness c_gamma), used here as a cross-check.
    Chen, Z., Shao, Y. (2013) Mesh stiffness of an internal spur gear pair with ring
    gear rim deformation. Mech. Mach. Theory 69, 1-12.
"""

from __future__ import annotations

import abc
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, check_finite, check_nonnegative, check_positive
from ..model.params import Drivetrain, MeshExcitation, Motor
from .face import AbstractFace, CoupledSlices, IndependentSlices

UM = 1e-6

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


# ---- geometry --------------------------------------------------------------------
class GearPair(eqx.Module):
    """Geometry and material of one helical mesh, external or internal (SI units, transverse plane).

    Gear 1 is the pinion (an external gear). Arrays of shape (2,) hold (pinion, gear).
    With ``internal=True`` gear 2 is an internal gear (a ring): its tip radius is its
    inner (minor) radius and its root radius the outer one, its tooth thickens towards
    the root, and the pair's centre distance is ``(r_b2 - r_b1) / cos(alpha_wt)``
    (docs/model.md 11). Every field but ``line_count`` and ``internal`` is a leaf, so
    the two meshes of the paper share one compiled contact solve.

    Attributes:
        teeth: tooth counts (Z1, Z2), shape (2,) (whole numbers, stored as floats).
        module_m: transverse module m_t (m).
        pressure_angle_rad: transverse pressure angle alpha_t at the reference circle (rad).
        helix_angle_rad: helix angle beta at the reference circle (rad).
        tip_radius_m: tip (major) radii r_a (m), shape (2,).
        root_radius_m: root (minor) radii r_f (m), shape (2,).
        tooth_thickness_m: transverse circular tooth thickness at the reference circle (m), (2,).
        face_width_m: common face width b (m).
        center_distance_m: operating centre distance a (m).
        bore_radius_m: radius at which each gear body is held (m), shape (2,): sets the
            fillet-foundation term h_f = r_f / r_bore of Sainsot et al. (2004); default
            half the root radius (h_f = 2). For an internal gear the outer radius of its
            rim (between r_f and 2 r_f), taken into Sainsot's formula as the external
            body of equal depth below the root, ``h_f = r_f / (2 r_f - r_rim)``; default
            1.5 r_f (h_f = 2).
        young_pa: Young's modulus E (Pa), both gears.
        poisson: Poisson's ratio nu, both gears.
        stiffness_scale: calibration factor on the stiffness of every slice (tooth and
            contact: the tooth compliance is divided by it and the contact law's modulus
            multiplied), 1 by default: the model's own prediction. Set by
            :func:`calibrate_stiffness_scale` to match a mean stiffness from FE, a rig or
            another program; a leaf, so it is differentiable like the rest.
        line_count: number of contact lines tracked per mesh cycle (static; set from the
            concrete geometry so that every line that can touch the zone of contact is
            among them).
        internal: gear 2 is an internal gear (a ring; static). False: an external pair.
    """

    teeth: jnp.ndarray
    module_m: float
    pressure_angle_rad: float
    helix_angle_rad: float
    tip_radius_m: jnp.ndarray
    root_radius_m: jnp.ndarray
    tooth_thickness_m: jnp.ndarray
    face_width_m: float
    center_distance_m: float
    bore_radius_m: jnp.ndarray
    young_pa: float
    poisson: float
    stiffness_scale: float
    line_count: int = eqx.field(static=True)
    internal: bool = eqx.field(static=True)

    def __init__(self, teeth, module_m, pressure_angle_rad, helix_angle_rad, tip_radius_m,
                 root_radius_m, tooth_thickness_m, face_width_m, center_distance_m,
                 bore_radius_m=None, young_pa=206e9, poisson=0.3, stiffness_scale=1.0,
                 line_count=None, internal=False):
        self.teeth = jnp.asarray(teeth, float)
        self.module_m = module_m
        self.pressure_angle_rad = pressure_angle_rad
        self.helix_angle_rad = helix_angle_rad
        self.tip_radius_m = jnp.asarray(tip_radius_m, float)
        self.root_radius_m = jnp.asarray(root_radius_m, float)
        self.tooth_thickness_m = jnp.asarray(tooth_thickness_m, float)
        self.face_width_m = face_width_m
        self.center_distance_m = center_distance_m
        self.internal = bool(internal)
        if bore_radius_m is None:
            bore_radius_m = self.root_radius_m * jnp.array(
                [DEFAULT_BORE_FRACTION, DEFAULT_RIM_FRACTION if self.internal else DEFAULT_BORE_FRACTION])
        self.bore_radius_m = jnp.asarray(bore_radius_m, float)
        self.young_pa = young_pa
        self.poisson = poisson
        # an array, not a float: a float field is static under jit, and every calibration step
        # (a new scale) compiled the contact solve again
        self.stiffness_scale = jnp.asarray(stiffness_scale, float)
        if line_count is None:
            line_count = _line_count(self)
        self.line_count = int(line_count)

    def __check_init__(self):
        z = _concrete(self.teeth)
        if z is not None and (z.shape != (2,) or np.any(z < 5) or np.any(z != np.round(z))):
            raise ParameterError(f"teeth = {z.tolist()}: need two whole tooth counts of at least 5")
        check_positive("module_m", self.module_m, "m")
        check_positive("pressure_angle_rad", self.pressure_angle_rad, "rad")
        check_nonnegative("helix_angle_rad", self.helix_angle_rad, "rad")
        for name in ("tip_radius_m", "root_radius_m", "tooth_thickness_m", "bore_radius_m"):
            v = getattr(self, name)
            if np.shape(v) != (2,):
                raise ParameterError(f"{name} must hold (pinion, gear), got shape {np.shape(v)}")
            check_positive(name, v, "m")
        check_positive("face_width_m", self.face_width_m, "m")
        check_positive("center_distance_m", self.center_distance_m, "m")
        check_positive("young_pa", self.young_pa, "Pa")
        check_positive("poisson", self.poisson)
        check_positive("stiffness_scale", self.stiffness_scale)
        nu = _concrete(self.poisson)
        if nu is not None and float(nu) >= 0.5:
            raise ParameterError(f"poisson = {float(nu)}: must be below 0.5")
        geo = _concrete_geometry(self)
        if geo is None:
            return
        ra, rf, rb, bore = geo["ra"], geo["rf"], geo["rb"], geo["bore"]
        if self.internal and not z[1] > z[0]:
            raise ParameterError(f"teeth = {z.tolist()}: an internal gear (ring, the second count)"
                                 " needs more teeth than its pinion")
        for i, who in enumerate(("pinion", "ring" if self.internal else "gear")):
            if ra[i] <= rb[i]:
                raise ParameterError(f"tip_radius_m[{i}] = {ra[i]} m ({who}) must exceed the base"
                                     f" radius {rb[i]} m")
            if i == 1 and self.internal:
                if rf[i] <= ra[i]:
                    raise ParameterError(f"root_radius_m[1] = {rf[i]} m (ring) must be above its tip"
                                         f" (inner) radius {ra[i]} m")
                if not rf[i] < bore[i] < 2 * rf[i]:
                    raise ParameterError(f"bore_radius_m[1] = {bore[i]} m (the ring's rim radius) must"
                                         f" lie between its root radius {rf[i]} m and twice that")
                continue
            if rf[i] >= ra[i]:
                raise ParameterError(f"root_radius_m[{i}] = {rf[i]} m ({who}) must be below the tip"
                                     f" radius {ra[i]} m")
            if bore[i] >= rf[i]:
                raise ParameterError(f"bore_radius_m[{i}] = {bore[i]} m ({who}) must be below the root"
                                     f" radius {rf[i]} m")
        if geo["cos_awt"] >= 1.0 or geo["cos_awt"] <= 0.0:
            want = (f"the difference of the base radii {rb[1] - rb[0]} m" if self.internal
                    else f"the sum of the base radii {rb[0] + rb[1]} m")
            raise ParameterError(f"center_distance_m = {geo['a']} m is below {want}")
        if geo["s_a"] <= 0.0:
            raise ParameterError(f"tip_radius_m[1] = {ra[1]} m: the {'ring' if self.internal else 'gear'}"
                                 " tip reaches past the pinion's base circle (interference)")
        if geo["eps_alpha"] <= 1.0:
            raise ParameterError(f"transverse contact ratio {geo['eps_alpha']:.3f} <= 1: the tip radii"
                                 " are too small for continuous contact")

    # ---- derived quantities (all differentiable) --------------------------------
    @property
    def base_radii(self):
        """Base radii r_b = m_t Z cos(alpha_t) / 2 (m), shape (2,)."""
        return self.module_m * self.teeth * jnp.cos(self.pressure_angle_rad) / 2.0

    @property
    def reference_radii(self):
        """Reference (pitch) radii m_t Z / 2 (m), shape (2,)."""
        return self.module_m * self.teeth / 2.0

    @property
    def operating_pressure_angle(self):
        """Transverse operating pressure angle alpha_wt = acos((r_b2 +- r_b1) / a) (rad);
        + for an external pair, - for an internal one."""
        rb = self.base_radii
        return jnp.arccos((rb[1] + (-1 if self.internal else 1) * rb[0]) / self.center_distance_m)

    @property
    def base_helix_angle(self):
        """Base helix angle beta_b, tan(beta_b) = tan(beta) cos(alpha_t) (rad)."""
        return jnp.arctan(jnp.tan(self.helix_angle_rad) * jnp.cos(self.pressure_angle_rad))

    @property
    def base_pitch(self):
        """Transverse base pitch p_bt = 2 pi r_b1 / Z1 (m): one mesh cycle of roll."""
        return 2 * jnp.pi * self.base_radii[0] / self.teeth[0]

    @property
    def tangent_length(self):
        """Length T1 T2 = a sin(alpha_wt) of the line of action between the base circles (m).

        External pair: T2 lies beyond the pitch point, so a point at roll length s from
        T1 has roll length T1T2 - s on gear 2. Internal pair: T1 lies between T2 and the
        pitch point, and the ring's roll length is T1T2 + s."""
        return self.center_distance_m * jnp.sin(self.operating_pressure_angle)

    def gear_roll_length(self, s):
        """Roll length on gear 2 (m) of the point at roll length s (m) from T1."""
        tl = self.tangent_length
        return tl + s if self.internal else tl - s

    @property
    def path(self):
        """(s_A, s_E): start and end of the path of contact, roll length from T1 (m):
        where gear 2's tip circle and the pinion's tip circle cross the line of action."""
        rb, ra = self.base_radii, self.tip_radius_m
        s_e = jnp.sqrt(ra[0] ** 2 - rb[0] ** 2)
        u2 = jnp.sqrt(ra[1] ** 2 - rb[1] ** 2)
        s_a = u2 - self.tangent_length if self.internal else self.tangent_length - u2
        return s_a, s_e

    @property
    def transverse_contact_ratio(self):
        """eps_alpha = (s_E - s_A) / p_bt."""
        s_a, s_e = self.path
        return (s_e - s_a) / self.base_pitch

    @property
    def overlap_ratio(self):
        """eps_beta = b tan(beta_b) / p_bt."""
        return self.face_width_m * jnp.tan(self.base_helix_angle) / self.base_pitch


#: Default bore radius as a fraction of the root radius (Sainsot's h_f = 2).
DEFAULT_BORE_FRACTION = 0.5
#: Default rim radius of an internal gear as a fraction of its root radius (the same
#: depth below the root as the external default: h_f = 2).
DEFAULT_RIM_FRACTION = 1.5


def _concrete_geometry(pair):
    vals = {}
    for name in ("teeth", "module_m", "pressure_angle_rad", "helix_angle_rad", "tip_radius_m",
                 "root_radius_m", "face_width_m", "center_distance_m", "bore_radius_m"):
        v = _concrete(getattr(pair, name))
        if v is None:
            return None
        vals[name] = v
    z = vals["teeth"]
    rb = vals["module_m"] * z * np.cos(vals["pressure_angle_rad"]) / 2
    ra, rf, a = vals["tip_radius_m"], vals["root_radius_m"], float(vals["center_distance_m"])
    sign = -1.0 if pair.internal else 1.0
    cos_awt = (rb[1] + sign * rb[0]) / a
    tl = a * math.sqrt(max(1 - cos_awt ** 2, 0.0))
    pbt = 2 * math.pi * rb[0] / z[0]
    s_e = math.sqrt(max(ra[0] ** 2 - rb[0] ** 2, 0.0))
    s_a = sign * (tl - math.sqrt(max(ra[1] ** 2 - rb[1] ** 2, 0.0)))
    tbb = math.tan(float(vals["helix_angle_rad"])) * math.cos(float(vals["pressure_angle_rad"]))
    return {"ra": ra, "rf": rf, "rb": rb, "a": a, "bore": vals["bore_radius_m"], "cos_awt": cos_awt,
            "s_a": s_a, "s_e": s_e, "pbt": pbt, "eps_alpha": (s_e - s_a) / pbt,
            "eps_beta": float(vals["face_width_m"]) * tbb / pbt}


def _line_count(pair) -> int:
    geo = _concrete_geometry(pair)
    if geo is None:
        raise ParameterError("GearPair built from traced values needs an explicit line_count")
    # lines n = -ceil(eps_beta/2)-1 .. ceil(eps_alpha + eps_beta/2) can touch the zone;
    # contact_grid takes n = -(line_count // 2) .. line_count // 2.
    lo = int(math.ceil(geo["eps_beta"] / 2)) + 1
    hi = int(math.ceil(geo["eps_alpha"] + geo["eps_beta"] / 2))
    return 2 * max(lo, hi) + 1


def paper_gear_pair(mesh: int, **overrides) -> GearPair:
    """Mesh ``mesh`` (1: g1-g2, 2: g3-g4) of the paper's Table 1, in SI units.

    Table 1 gives teeth, transverse module, transverse pressure angle, helix angle,
    major/minor diameters, transverse tooth thickness, face widths and centre
    distances; it gives no material or bores: steel (E = 206 GPa, nu = 0.3) and
    bores at half the root radius are this module's choices. ``overrides`` replace
    any :class:`GearPair` argument.
    """
    from ..model.presets import TABLE1

    if mesh not in (1, 2):
        raise ParameterError(f"mesh = {mesh!r}: choose 1 (g1-g2) or 2 (g3-g4)")
    i = slice(0, 2) if mesh == 1 else slice(2, 4)
    t = TABLE1
    mm = 1e-3
    kw = dict(
        teeth=t["teeth"][i],
        module_m=t["transverse_module_mm"][i][0] * mm,
        pressure_angle_rad=math.radians(t["transverse_pressure_angle_deg"][i][0]),
        helix_angle_rad=math.radians(t["helix_angle_deg"][i][0]),
        tip_radius_m=np.array(t["major_diameter_mm"][i]) * mm / 2,
        root_radius_m=np.array(t["minor_diameter_mm"][i]) * mm / 2,
        tooth_thickness_m=np.array(t["tooth_thickness_mm"][i]) * mm,
        face_width_m=min(t["face_width_mm"][i]) * mm,
        center_distance_m=t["center_distance_mm"][mesh - 1] * mm,
    )
    kw.update(overrides)
    return GearPair(**kw)


# ---- micro-geometry --------------------------------------------------------------
class Modifications(eqx.Module):
    """Tooth micro-geometry of one mesh, as separations along the transverse line of action.

    Amounts are the pair's combined modification (pinion plus gear) and are all
    leaves, so gradients can be taken with respect to them.

    ``g(s, z) = lambda ((s - s_m) / (L / 2))^2 + eta (2 z / b)^2 + relief(s)`` with
    ``s_m`` the middle and ``L = s_E - s_A`` the length of the path of contact, and
    ``relief = C_a (x / L_a)^p`` over the last ``L_a`` of roll at each tip
    (``x`` the distance into the relief zone; ``p = 1`` linear, ``p = 2`` parabolic).

    Attributes:
        profile_crown_m: profile crown lambda (m), the separation at both ends of the
            active path (paper Table 3).
        lead_crown_m: lead crown eta (m), the separation at both face ends (Table 3).
        tip_relief_m: tip relief C_a (m) at the tip of each gear (both ends of the path).
        tip_relief_length_m: roll length L_a of each relief zone (m); ``None``: the
            zone of single-pair contact in the transverse section, ``(eps_alpha - 1) p_bt``.
        tip_relief_shape: "linear" or "parabolic" (static).
    """

    profile_crown_m: float = 0.0
    lead_crown_m: float = 0.0
    tip_relief_m: float = 0.0
    tip_relief_length_m: float | None = None
    tip_relief_shape: str = eqx.field(static=True, default="linear")

    def __check_init__(self):
        check_nonnegative("profile_crown_m", self.profile_crown_m, "m")
        check_nonnegative("lead_crown_m", self.lead_crown_m, "m")
        check_nonnegative("tip_relief_m", self.tip_relief_m, "m")
        if self.tip_relief_length_m is not None:
            check_positive("tip_relief_length_m", self.tip_relief_length_m, "m")
        if self.tip_relief_shape not in ("linear", "parabolic"):
            raise ParameterError(f"tip_relief_shape = {self.tip_relief_shape!r}: choose 'linear' or"
                                 " 'parabolic'")


def table3_modifications(train: str) -> tuple[Modifications, Modifications]:
    """(mesh 1, mesh 2) modifications of gear train ``train`` ("A", "B", "C") in Table 3."""
    from ..model.presets import TABLE3

    key = str(train).upper()
    if key not in TABLE3:
        raise ParameterError(f"train = {train!r}: Table 3 has {', '.join(sorted(TABLE3))}")
    d = TABLE3[key]
    return tuple(Modifications(profile_crown_m=d["profile_crown_um"][j] * UM,
                               lead_crown_m=d["lead_crown_um"][j] * UM) for j in range(2))


def separation(pair: GearPair, mods: Modifications, s, z):
    """Initial (unloaded) separation g(s, z) (m) of the flanks at roll length s, axial z (m)."""
    s_a, s_e = pair.path
    half = (s_e - s_a) / 2
    g = mods.profile_crown_m * ((s - (s_a + half)) / half) ** 2
    g = g + mods.lead_crown_m * (2 * z / pair.face_width_m) ** 2
    la = mods.tip_relief_length_m
    if la is None:
        la = (pair.transverse_contact_ratio - 1.0) * pair.base_pitch
    p = 1 if mods.tip_relief_shape == "linear" else 2
    x_tip1 = jnp.clip((s - (s_e - la)) / la, 0.0, None)     # pinion tip (end of path)
    x_tip2 = jnp.clip(((s_a + la) - s) / la, 0.0, None)     # gear tip (start of path)
    return g + mods.tip_relief_m * (x_tip1 ** p + x_tip2 ** p)


# ---- tooth compliance: potential energy ------------------------------------------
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


# ---- contact law -----------------------------------------------------------------
class SliceContact(eqx.Module):
    """Per-slice data of the contact law: linear compliance and contact geometry (SI)."""

    compliance: jnp.ndarray   # tooth pair compliance per unit face width (m^2/N), transverse
    radius: jnp.ndarray       # relative normal radius of curvature R (m)
    depth1: jnp.ndarray       # Weber's h_1 (m)
    depth2: jnp.ndarray       # Weber's h_2 (m)
    cos_bb: jnp.ndarray       # cos(beta_b)
    young: jnp.ndarray
    poisson: jnp.ndarray


class AbstractHertz(eqx.Module):
    """Interface: force-approach law of one slice (tooth compliance in series with contact)."""

    @abc.abstractmethod
    def deflection(self, f, sc: SliceContact):
        """Approach u (m) along the transverse line of action at load f (N/m of face width)."""

    @abc.abstractmethod
    def force(self, u, sc: SliceContact):
        """Load f (N/m of face width) at approach u >= 0 (m); 0 where u <= 0."""

    @abc.abstractmethod
    def slope(self, u, sc: SliceContact):
        """df/du (N/m^2) at approach u (m), 0 where u <= 0; written in closed form in f, so
        that its own derivative is exact (the iterative inversion in ``force`` gives exact
        first derivatives only)."""


class LinearHertz(AbstractHertz):
    """Load-independent contact stiffness of Yang & Lin (1987): ``k_h = pi E L / (4 (1 - nu^2))``."""

    def _c(self, sc):
        return sc.compliance + 4 * (1 - sc.poisson ** 2) / (jnp.pi * sc.young) / sc.cos_bb

    def deflection(self, f, sc):
        return f * self._c(sc)

    def force(self, u, sc):
        return jnp.clip(u, 0.0, None) / self._c(sc)

    def slope(self, u, sc):
        return jnp.where(u > 0, 1.0 / self._c(sc), 0.0)


class WeberHertz(AbstractHertz):
    """Weber's (1949) line-contact approach with Hertzian flattening (stiffens with load).

    Normal approach at normal line load w: ``C w [ln(h1 h2 / (C R w)) - nu/(1-nu)]``,
    ``C = 2 (1 - nu^2) / (pi E)``. For a transverse slice force f per unit face width
    the normal line load is ``w = f`` (the contact line is ``1/cos(beta_b)`` longer
    and the normal force ``1/cos(beta_b)`` larger) and the transverse approach is the
    normal one over ``cos(beta_b)``.

    Attributes:
        iterations: Newton iterations of the inversion u -> f (static).
    """

    iterations: int = eqx.field(static=True, default=12)

    def _terms(self, sc):
        cc = 2 * (1 - sc.poisson ** 2) / (jnp.pi * sc.young)
        lam = jnp.log(sc.depth1 * sc.depth2 / (cc * sc.radius)) - sc.poisson / (1 - sc.poisson)
        return sc.compliance, cc / sc.cos_bb, lam

    def deflection(self, f, sc):
        a, b, lam = self._terms(sc)
        return f * (a + b * (lam - jnp.log(f)))

    def force(self, u, sc):
        a, b, lam = self._terms(sc)
        pos = u > 0
        lu = jnp.log(jnp.where(pos, u, 1.0))

        def resid(x, a, b, lam, lu):             # ln u(e^x) - ln u = 0, concave increasing in x
            return x + jnp.log(a + b * (lam - x)) - lu

        def step(x, a, b, lam, lu):
            d = a + b * (lam - x)
            return x - resid(x, a, b, lam, lu) / (1 - b / d)

        sg = jax.lax.stop_gradient
        a0, b0, l0, lu0 = sg(a), sg(b), sg(lam), sg(lu)
        # load with the linear compliance only; with none (the Hertzian part alone, as the
        # coupled face model uses it) the start is the top of Weber's range, f = e^(lam - 1)
        x = jnp.where(a0 > 0, lu0 - jnp.log(jnp.where(a0 > 0, a0, 1.0)), l0 - 1.0)
        x = jnp.minimum(x, l0)                   # Weber's law holds for f < e^lam only
        x = lu0 - jnp.log(a0 + b0 * (l0 - x))    # >= root, and the tangent step lands left
        x = jax.lax.fori_loop(0, self.iterations, lambda i, x: step(x, a0, b0, l0, lu0), x)
        x = step(sg(x), a, b, lam, lu)           # implicit-function derivative
        return jnp.where(pos, jnp.exp(x), 0.0)

    def slope(self, u, sc):
        a, b, lam = self._terms(sc)
        f = self.force(u, sc)
        lf = jnp.log(jnp.where(u > 0, f, 1.0))
        return jnp.where(u > 0, 1.0 / (a + b * (lam - lf - 1.0)), 0.0)   # 1 / (du/df)


# ---- the contact solve ------------------------------------------------------------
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


def _slice_contact(pair: GearPair, tooth: PotentialEnergyTooth, s):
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
    sc = _slice_contact(pair, tooth, s)
    g = separation(pair, mods, s, z)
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


# ---- Fourier series in docs/model.md's convention -------------------------------------
def _safe_abs_angle(x):
    r2 = jnp.real(x) ** 2 + jnp.imag(x) ** 2
    nz = r2 > 0
    r2s = jnp.where(nz, r2, 1.0)
    amp = jnp.where(nz, jnp.sqrt(r2s), 0.0)
    re = jnp.where(nz, jnp.real(x), 1.0)
    im = jnp.where(nz, jnp.imag(x), 0.0)
    return amp, jnp.where(nz, jnp.arctan2(im, re), 0.0)


def fourier_coefficients(samples, harmonics: int = 3):
    """Mean, amplitudes and phases of ``x(rho) = a_0 + sum_k a_k cos(2 pi k rho + p_k)``.

    Args:
        samples: x at rho = i / N, i = 0..N-1, shape (N,) (one period, uniform).
        harmonics: K (static), K <= (N - 1) // 2.

    Returns:
        (a_0, a, p): a and p of shape (K,); amplitudes >= 0, phases in (-pi, pi].
    """
    x = jnp.asarray(samples)
    n = x.shape[-1]
    if not 0 <= harmonics <= (n - 1) // 2:
        raise ParameterError(f"harmonics = {harmonics}: {n} samples resolve at most {(n - 1) // 2}")
    spec = jnp.fft.rfft(x) / n
    amp, ph = _safe_abs_angle(spec[1:harmonics + 1])
    return jnp.real(spec[0]), 2 * amp, ph


@jax.jit
def _three_series_spectra(k, qs, eps):
    n = k.shape[-1]
    return tuple(jnp.fft.rfft(x) / n for x in (k, qs, eps))


def excitation_from_contact(sol: ContactSolution, harmonics: int = 3,
                            name: str = "mesh") -> MeshExcitation:
    """The :class:`MeshExcitation` (Eqs. 3b-3d) of a contact solution's k, q_s and eps."""
    n = sol.stiffness.shape[-1]
    if not 0 <= harmonics <= (n - 1) // 2:
        raise ParameterError(f"harmonics = {harmonics}: {n} samples resolve at most {(n - 1) // 2}")
    series = []
    for spec in _three_series_spectra(sol.stiffness, sol.deflection, sol.unloaded_te):
        amp, ph = _safe_abs_angle(spec[1:harmonics + 1])
        series.append((jnp.real(spec[0]), 2 * amp, ph))
    (kbar, kappa, phi), (dbar, delta, psi), (_, ups, theta) = series
    return MeshExcitation(kbar=kbar, kappa=kappa, phi=phi, dbar=dbar, delta=delta, psi=psi,
                          upsilon=ups, theta=theta, load=sol.force, name=name)


def ltca_excitation(pair: GearPair, mods: Modifications, force, *, harmonics: int = 3,
                    name: str = "mesh", **solver) -> MeshExcitation:
    """Mesh excitation of ``pair`` with ``mods`` at transverse mesh force ``force`` (N).

    ``solver`` goes to :func:`solve_contact`. Differentiable with respect to
    ``mods`` and ``force``.
    """
    return excitation_from_contact(solve_contact(pair, mods, force, **solver), harmonics, name)


# ---- calibration to a reference stiffness -------------------------------------------
def calibrate_stiffness_scale(pair: GearPair, mods: Modifications, force, kbar_n_per_m, *,
                              rtol: float = 1e-6, max_iterations: int = 12, **solver) -> float:
    """The :attr:`GearPair.stiffness_scale` at which the mean mesh stiffness is ``kbar_n_per_m``.

    For a reference mean stiffness from FE, a test rig or another program (never on by
    default: the model's own answer is its prediction). Every slice's stiffness is
    scaled, so a linear slice law scales kbar exactly; with Weber's contact the
    fixed-point iteration ``s <- s kbar_ref / kbar(s)`` converges in a few steps.

    Args:
        pair, mods, force: as :func:`solve_contact` (the design and load to match at).
        kbar_n_per_m: the reference mean stiffness (N/m), > 0.
        rtol: relative tolerance on kbar.
        max_iterations: at most this many contact solves.
        solver: options of :func:`solve_contact` (the same as the model uses later).

    Returns:
        The scale (a float, > 0). The scaled pair is ``eqx.tree_at(lambda p:
        p.stiffness_scale, pair, scale)`` or :func:`calibrated_pair`.

    Raises:
        ParameterError: a non-positive target, or no convergence (naming both kbar).
    """
    check_positive("kbar_n_per_m", kbar_n_per_m, "N/m")
    target = float(kbar_n_per_m)
    scale = float(np.asarray(pair.stiffness_scale))
    kbar = float("nan")
    for _ in range(int(max_iterations)):
        trial = eqx.tree_at(lambda p: p.stiffness_scale, pair, jnp.asarray(scale, float))
        kbar = float(np.mean(np.asarray(solve_contact(trial, mods, force, **solver).stiffness)))
        if abs(kbar / target - 1) < rtol:
            return scale
        scale *= target / kbar
    raise ParameterError(f"calibration to kbar = {target / 1e6:.6g} N/um did not converge: kbar ="
                         f" {kbar / 1e6:.6g} N/um after {max_iterations} solves")


def calibrated_pair(pair: GearPair, mods: Modifications, force, kbar_n_per_m, **solver) -> GearPair:
    """``pair`` with the :func:`calibrate_stiffness_scale` that gives mean stiffness ``kbar_n_per_m``."""
    scale = calibrate_stiffness_scale(pair, mods, force, kbar_n_per_m, **solver)
    return eqx.tree_at(lambda p: p.stiffness_scale, pair, jnp.asarray(scale, float))


def reference_kbar_from_csv(path, *, teeth: int | None = None, force_n=None) -> float:
    """Mean mesh stiffness (N/m) of a TE/stiffness curve in the CSV import's layout.

    The table's own stiffness column when it has one, else Eq. (9) ``Fbar / q_s`` at
    ``force_n`` (:func:`jaxgear.read_excitation_csv`).
    """
    from .te_import import read_excitation_csv

    ex = read_excitation_csv(path, teeth=teeth, force_n=force_n, harmonics=1)
    return float(np.asarray(ex.kbar))


# ---- the paper's drivetrain --------------------------------------------------------
def _as_mods(modifications):
    if modifications is None:
        return (Modifications(), Modifications())
    if isinstance(modifications, str):
        return table3_modifications(modifications)
    mods = tuple(modifications)
    if len(mods) != 2 or not all(isinstance(m, Modifications) for m in mods):
        raise ParameterError("modifications must be a train name or a pair of Modifications"
                             " (mesh 1, mesh 2)")
    return mods


def with_ltca_excitations(system: Drivetrain, modifications=None, *, pairs=None,
                          harmonics: int = 3, **solver) -> Drivetrain:
    """``system`` with both meshes' excitations from the contact model.

    The mesh forces are the system's static ones at its mean drive torque,
    ``Fbar_1 = T / r1`` and ``Fbar_2 = T r2 / (r1 r3)`` (docs/model.md 4).

    Args:
        system: the drivetrain; its motor torque sets the load.
        modifications: a Table 3 train name ("A", "B", "C"), a pair of
            :class:`Modifications` (mesh 1, mesh 2), or None (unmodified).
        pairs: (mesh 1, mesh 2) :class:`GearPair`; default Table 1's. For a
            :class:`jaxgear.GearTrain`: one GearPair per mesh (a sequence in mesh order
            or a dict by mesh name), and ``modifications`` likewise (default none);
            default each mesh's ``[mesh.tooth]`` table (pair and modifications).
        harmonics: Fourier terms K.
        solver: options of :func:`solve_contact`.

    Returns:
        The :class:`Drivetrain`, differentiable with respect to the modifications and
        the torque.
    """
    from ..model.graph import GearTrain

    if isinstance(system, GearTrain):
        return _graph_with_ltca(system, modifications, pairs, harmonics, solver)
    mods = _as_mods(modifications)
    pairs = (paper_gear_pair(1), paper_gear_pair(2)) if pairs is None else tuple(pairs)
    fbar = system.mean_mesh_forces()
    meshes = tuple(ltca_excitation(pairs[j], mods[j], fbar[j], harmonics=harmonics,
                                   name=f"mesh{j + 1}", **solver) for j in range(2))
    return eqx.tree_at(lambda s: s.meshes, system, meshes)


def _per_mesh(train, what, value, default):
    names = train.mesh_names
    if value is None:
        if default is None:
            raise ParameterError(f"{what}: a graph train needs one per mesh ({', '.join(names)})")
        return [default] * len(names)
    if isinstance(value, dict):
        unknown = [k for k in value if k not in names]
        if unknown:
            raise ParameterError(f"{what}: unknown mesh {unknown[0]!r} (meshes: {', '.join(names)})")
        if default is None and len(value) != len(names):
            missing = [n for n in names if n not in value]
            raise ParameterError(f"{what}: no entry for mesh {missing[0]!r}")
        return [value.get(n, default) for n in names]
    value = list(value)
    if len(value) != len(names):
        raise ParameterError(f"{what}: need {len(names)} entries (meshes {', '.join(names)}), got {len(value)}")
    return value


def _graph_with_ltca(train, modifications, pairs, harmonics, solver):
    """Every mesh of a graph train from the contact model, each from its own geometry
    (``pairs``, or each mesh's ``[mesh.tooth]`` table when ``pairs`` is None); an
    internal (ring-planet) mesh takes an internal GearPair (``internal=True``)."""
    if pairs is None:
        from .tooth_tables import mesh_pairs

        table_pairs, table_mods, missing = mesh_pairs(train)
        if missing:
            raise ParameterError(f"pairs: mesh {missing[0]!r} has neither a GearPair in pairs= nor a"
                                 " [mesh.tooth] table (docs/model.md 11)")
        pairs = table_pairs
        if modifications is None:
            modifications = table_mods
    pairs = _per_mesh(train, "pairs", pairs, None)
    mods = _per_mesh(train, "modifications", modifications, Modifications())
    for mesh, pair in zip(train.meshes, pairs):
        if bool(pair.internal) != bool(mesh.internal):
            raise ParameterError(f"pairs: mesh {mesh.name!r} is {'an internal' if mesh.internal else 'an external'}"
                                 f" mesh but its GearPair has internal = {bool(pair.internal)}")
    fbar = train.mean_mesh_forces()
    meshes = tuple(eqx.tree_at(lambda m: m.excitation, mesh,
                               ltca_excitation(pairs[j], mods[j], fbar[j], harmonics=harmonics,
                                               name=mesh.name, **solver))
                   for j, mesh in enumerate(train.meshes))
    return eqx.tree_at(lambda s: s.meshes, train, meshes)


def paper_train_ltca(train: str = "A", torque: float = 200.0, *, modifications=None,
                     damping: str = "steady", ripple: float = 0.0, ze: float = 12.0,
                     fd_hz: float | None = None, harmonics: int = 3, **solver) -> Drivetrain:
    """The paper's drivetrain with excitations from the contact model, at any torque.

    Args:
        train: "A", "B" or "C": Table 3's modifications unless ``modifications`` is given.
        torque: mean motor torque (N m), non-zero.
        modifications: a pair of :class:`Modifications` overriding the train's.
        damping, ripple, ze, fd_hz: as :func:`jaxgear.paper_train` (fd default 45 Hz).
        harmonics, solver: as :func:`with_ltca_excitations`.
    """
    from ..model.presets import DRIVELINE_FREQUENCY_HZ, paper_train, with_driveline_frequency

    check_finite("torque", torque, "N m")
    tq = _concrete(torque)
    if tq is not None and float(tq) == 0.0:
        raise ParameterError("torque = 0.0 N m: the contact model needs a non-zero load")
    mods = table3_modifications(train) if modifications is None else _as_mods(modifications)
    base = paper_train("A", 200.0, damping=damping, ripple=ripple, ze=ze)
    motor = Motor(torque=torque, ripple=base.motor.ripple, ze=base.motor.ze,
                  ripple_phase=base.motor.ripple_phase)
    system = eqx.tree_at(lambda s: s.motor, base, motor)
    system = with_ltca_excitations(system, mods, harmonics=harmonics, **solver)
    return with_driveline_frequency(system, DRIVELINE_FREQUENCY_HZ if fd_hz is None else fd_hz)


# ---- ISO 6336-1 cross-check ------------------------------------------------------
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


__all__ = [
    "GearPair", "paper_gear_pair", "Modifications", "table3_modifications", "separation",
    "PotentialEnergyTooth", "AbstractHertz", "LinearHertz", "WeberHertz", "SliceContact",
    "ContactSolution", "contact_grid", "solve_contact", "fourier_coefficients",
    "excitation_from_contact", "ltca_excitation", "with_ltca_excitations", "paper_train_ltca",
    "iso6336_mesh_stiffness", "calibrate_stiffness_scale", "calibrated_pair",
    "reference_kbar_from_csv", "CoupledSlices", "IndependentSlices",
]
