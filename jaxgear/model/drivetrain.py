"""The paper's two-stage countershaft drivetrain as one pytree in SI units (Fig. 1,
docs/model.md sections 1-7; Donmez & Kahraman 2024, Eqs. (1)-(5)), and the base radius
of a gear.

Every quantity a user may want a gradient for is a leaf (float or array); the
choices that fix array shapes or the equations (numbers of teeth) are static.
Objects validate themselves when built from concrete numbers; inside ``jit``,
``vmap`` or ``grad`` their leaves are tracers and the checks are skipped.

Units: m, N, N/m, N m, N m/rad, kg m^2, rad, s.
"""

from __future__ import annotations

from fractions import Fraction

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, check_nonnegative, check_plausible, check_positive
from .leaves import _as_array, _leaf
from .motor import Motor, check_motor_loads
from .ranges import (BASE_RADIUS_WHY, HALF_BACKLASH_WHY, INERTIA_WHY, MAX_BASE_RADIUS_M, MAX_HALF_BACKLASH_M,
                     MAX_SHAFT_STIFFNESS, MIN_INERTIA_KGM2, SHAFT_STIFFNESS_WHY, check_tooth_ratio)
from .rational import rational_gcd


def base_radius(module_m, teeth, pressure_angle_rad):
    """Base-circle radius of a gear, ``r = m_t Z cos(alpha_t) / 2`` (m).

    Args:
        module_m: transverse module m_t (m).
        teeth: number of teeth Z.
        pressure_angle_rad: transverse pressure angle alpha_t (rad).
    """
    check_positive("module", module_m, "m")
    check_positive("teeth", teeth)
    traced = any(isinstance(v, jax.Array) for v in (module_m, teeth, pressure_angle_rad))
    cos = jnp.cos if traced else np.cos           # host numbers: no program dispatched
    return module_m * teeth * cos(pressure_angle_rad) / 2.0


class Drivetrain(eqx.Module):
    """The paper's motor - two-stage countershaft - driveline system (Fig. 1, docs/model.md 1-3).

    Attributes:
        I1: motor + gear g1 inertia (kg m^2).
        I23: countershaft inertia, gears g2 + g3 (kg m^2).
        I4: output gear g4 inertia (kg m^2).
        radii: base radii r1..r4 (m), shape (4,).
        half_backlash: b1, b2, half of the total backlash of each mesh along its line of
            action (m), shape (2,).
        meshes: (mesh 1, mesh 2) excitations, :class:`MeshExcitation`.
        motor: :class:`Motor`.
        kt: output driveline torsional stiffness (N m/rad); ct = beta * kt.
        alpha: Rayleigh mass-proportional damping (1/s), Eq. (5k).
        beta: Rayleigh stiffness-proportional damping (s); mesh damper c_j = beta kbar_j.
        teeth: Z1..Z4 (static): they set the mesh orders Z1 and Z1 Z3 / Z2.
    """

    I1: float
    I23: float
    I4: float
    radii: jnp.ndarray
    half_backlash: jnp.ndarray
    meshes: tuple
    motor: Motor
    kt: float
    alpha: float
    beta: float
    teeth: tuple = eqx.field(static=True)

    def __init__(self, I1, I23, I4, radii, half_backlash, meshes, motor, kt, alpha, beta, teeth):
        self.I1 = _leaf(I1)
        self.I23 = _leaf(I23)
        self.I4 = _leaf(I4)
        self.radii = _as_array(radii)
        self.half_backlash = _as_array(half_backlash)
        self.meshes = tuple(meshes)
        self.motor = motor
        self.kt = _leaf(kt)
        self.alpha = _leaf(alpha)
        self.beta = _leaf(beta)
        self.teeth = tuple(int(z) for z in teeth)

    def __check_init__(self):
        for name in ("I1", "I23", "I4"):
            check_positive(name, getattr(self, name), "kg m^2")
            check_plausible(name, getattr(self, name), MIN_INERTIA_KGM2, np.inf, "kg m^2", INERTIA_WHY)
        check_positive("radii", self.radii, "m")
        check_plausible("radii", self.radii, 0.0, MAX_BASE_RADIUS_M, "m", BASE_RADIUS_WHY)
        hb = _concrete(self.half_backlash)
        if hb is not None and hb.shape == (2,):
            for j in (0, 1):
                check_positive(f"b{j + 1}", hb[j], "m (half backlash)")
                check_plausible(f"b{j + 1}", hb[j], 0.0, MAX_HALF_BACKLASH_M, "m", HALF_BACKLASH_WHY)
        check_positive("kt", self.kt, "N m/rad")
        check_plausible("kt", self.kt, 0.0, MAX_SHAFT_STIFFNESS, "N m/rad", SHAFT_STIFFNESS_WHY)
        check_nonnegative("alpha", self.alpha, "1/s")
        check_nonnegative("beta", self.beta, "s")
        if np.shape(self.radii) != (4,):
            raise ParameterError(f"radii must hold r1..r4, got shape {np.shape(self.radii)}")
        if np.shape(self.half_backlash) != (2,):
            raise ParameterError(
                f"half_backlash must hold b1, b2, got shape {np.shape(self.half_backlash)}"
            )
        if len(self.meshes) != 2:
            raise ParameterError(f"meshes must hold two MeshExcitation, got {len(self.meshes)}")
        if len(self.teeth) != 4 or min(self.teeth) <= 0:
            raise ParameterError(f"teeth = {self.teeth}: need four positive tooth counts")
        r = _concrete(self.radii)
        for j, (a, b) in enumerate(((0, 1), (2, 3)), start=1):
            check_tooth_ratio(f"mesh {j}", (self.teeth[a], self.teeth[b]),
                              None if r is None else r[[a, b]], f"teeth Z{a + 1}, Z{b + 1}",
                              f"radii r{a + 1}, r{b + 1}")
        if r is not None:
            # meshes named as in its graph (paper_graph: m1, m2), as --set names them
            check_motor_loads(self.motor, (1.0 / r[0], r[1] / (r[0] * r[2])),
                              [(f"mesh.m{j}", m) for j, m in enumerate(self.meshes, start=1)])

    # ---- derived quantities -------------------------------------------------
    @property
    def inertias(self):
        """(I1, I23, I4) as an array (kg m^2)."""
        return jnp.stack([jnp.asarray(self.I1, float), jnp.asarray(self.I23, float),
                          jnp.asarray(self.I4, float)])

    @property
    def mesh_orders(self):
        """Mesh orders per input revolution: (Z1, Z1 Z3 / Z2)."""
        z1, z2, z3, _ = self.teeth
        return (float(z1), z1 * z3 / z2)

    def mean_mesh_forces(self, torque=None):
        """Static mesh forces ``Fbar_1 = T/r1``, ``Fbar_2 = T r2/(r1 r3)`` (N), docs/model.md 4."""
        t = self.motor.torque if torque is None else torque
        r1, r2, r3, _ = self.radii
        return jnp.stack([t / r1, t * r2 / (r1 * r3)])

    def excitation_loads(self):
        """Static mesh forces (N) at which each mesh's series hold (``MeshExcitation.load``)."""
        drive = self.mean_mesh_forces()
        return jnp.stack([drive[j] if m.load is None else jnp.asarray(m.load, float)
                          for j, m in enumerate(self.meshes)])

    def output_torque(self, torque=None):
        """Balanced mean torque at g4, ``Tout = T r2 r4 / (r1 r3)`` (N m), Eqs. (6)-(7)."""
        t = self.motor.torque if torque is None else torque
        r1, r2, r3, r4 = self.radii
        return t * r2 * r4 / (r1 * r3)

    @property
    def kbar(self):
        """Mean mesh stiffnesses (kbar_1, kbar_2) (N/m)."""
        return jnp.stack([jnp.asarray(m.kbar, float) for m in self.meshes])

    @property
    def dbar(self):
        """Mean static deflections (dbar_1, dbar_2) (m)."""
        return jnp.stack([jnp.asarray(m.dbar, float) for m in self.meshes])

    def fundamental_order(self, ze=None) -> Fraction:
        """Order of the fundamental frequency w_f / w1 = GCD(Z1, Z1 Z3/Z2, Ze) (docs/model.md 8).

        The GCD is over the rationals; ``ze`` must be concrete and (close to) a
        rational with a small denominator. Returns a :class:`fractions.Fraction`.
        """
        z1, z2, z3, _ = self.teeth
        ze = float(np.asarray(self.motor.ze if ze is None else ze))
        ze_frac = Fraction(ze).limit_denominator(1000)
        return rational_gcd([Fraction(z1), Fraction(z1 * z3, z2), ze_frac])
