"""Geometry and material of one helical gear pair: :class:`GearPair` and Table 1's meshes.

The transverse-plane quantities the contact model is built on (docs/model.md 4 and 11):
base and reference radii, operating pressure angle, base helix angle, base pitch, the
path of contact ``s_A .. s_E`` along the line of action and the contact ratios, for an
external pair or a pinion in a ring gear (``internal=True``), all differentiable; the
concrete checks of a design (tip above base circle, no interference, contact ratio
above 1); and :func:`paper_gear_pair`, the two meshes of the paper's Table 1 in SI units.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, check_nonnegative, check_positive
from ..model.presets import TABLE1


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



__all__ = ["GearPair", "paper_gear_pair", "DEFAULT_BORE_FRACTION", "DEFAULT_RIM_FRACTION"]
