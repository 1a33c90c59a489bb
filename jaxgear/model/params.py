"""Parameters of a two-stage countershaft drivetrain, as pytrees in SI units.

Every quantity a user may want a gradient for is a leaf (float or array); the
choices that fix array shapes or the equations (numbers of teeth) are static.
Objects validate themselves when built from concrete numbers; inside ``jit``,
``vmap`` or ``grad`` their leaves are tracers and the checks are skipped.

Units: m, N, N/m, N m, N m/rad, kg m^2, rad, s. See docs/model.md sections 1-7 and the
paper (Donmez & Kahraman 2024), Eqs. (1)-(5).
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import (
    ParameterError,
    _concrete,
    check_finite,
    check_nonnegative,
    check_positive,
)


def base_radius(module_m, teeth, pressure_angle_rad):
    """Base-circle radius of a gear, ``r = m_t Z cos(alpha_t) / 2`` (m).

    Args:
        module_m: transverse module m_t (m).
        teeth: number of teeth Z.
        pressure_angle_rad: transverse pressure angle alpha_t (rad).
    """
    check_positive("module", module_m, "m")
    check_positive("teeth", teeth)
    return module_m * teeth * jnp.cos(pressure_angle_rad) / 2.0


def _as_array(x):
    return jnp.asarray(x, dtype=float)


def _check_same_length(names_values):
    lengths = {n: np.shape(v) for n, v in names_values}
    shapes = set(lengths.values())
    if len(shapes) > 1:
        raise ParameterError(
            "Fourier coefficient arrays must have one length: "
            + ", ".join(f"{n} has shape {s}" for n, s in lengths.items())
        )
    for n, s in lengths.items():
        if len(s) != 1:
            raise ParameterError(f"{n} must be a 1-D array of harmonics, got shape {s}")


class MeshExcitation(eqx.Module):
    """Quasi-static excitation of one gear mesh, as K-term Fourier series (Eq. 3b-3d).

    ``k(t)   = kbar + sum_k kappa_k cos(k w_m t + phi_k)``   (N/m)
    ``q_s(t) = dbar + sum_k delta_k cos(k w_m t + psi_k)``   (m)
    ``eps(t) =        sum_k upsilon_k cos(k w_m t + theta_k)`` (m)

    Attributes:
        kbar: mean mesh stiffness (N/m).
        kappa, phi: stiffness harmonic amplitudes (N/m) and phases (rad).
        dbar: mean loaded static deflection (m).
        delta, psi: static-deflection harmonic amplitudes (m) and phases (rad).
        upsilon, theta: unloaded transmission-error harmonics (m) and phases (rad).
        load: the static mesh force Fbar_j (N) at which the series were computed
            (Eq. 9: k = Fbar / q_s). It fixes e_j = q_s - Fbar_j / k_j whatever the
            motor does, so a reversal to regen keeps the same e_j on the coast flank
            (docs/model.md 4). None: take it from the drivetrain's mean drive torque.
    """

    kbar: float
    kappa: jnp.ndarray
    phi: jnp.ndarray
    dbar: float
    delta: jnp.ndarray
    psi: jnp.ndarray
    upsilon: jnp.ndarray
    theta: jnp.ndarray
    load: float | None
    name: str = eqx.field(static=True, default="mesh")

    def __init__(self, kbar, kappa, phi, dbar, delta, psi, upsilon=None, theta=None, load=None,
                 name="mesh"):
        n = np.shape(kappa)[0] if np.ndim(kappa) == 1 else None
        if upsilon is None:
            upsilon = np.zeros(n if n is not None else 0)
        if theta is None:
            theta = np.zeros(np.shape(upsilon))
        self.name = name
        self.kbar = kbar
        self.kappa = _as_array(kappa)
        self.phi = _as_array(phi)
        self.dbar = dbar
        self.delta = _as_array(delta)
        self.psi = _as_array(psi)
        self.upsilon = _as_array(upsilon)
        self.theta = _as_array(theta)
        self.load = load

    def __check_init__(self):
        p = self.name
        check_positive(f"{p}.kbar", self.kbar, "N/m")
        if self.load is not None:
            check_positive(f"{p}.load", self.load, "N")
        check_positive(f"{p}.dbar", self.dbar, "m")
        for field in ("kappa", "phi", "delta", "psi", "upsilon", "theta"):
            check_finite(f"{p}.{field}", getattr(self, field))
        if _concrete(self.kappa) is not None:
            _check_same_length(
                [(f"{p}.kappa", self.kappa), (f"{p}.phi", self.phi)]
            )
            _check_same_length([(f"{p}.delta", self.delta), (f"{p}.psi", self.psi)])
            _check_same_length([(f"{p}.upsilon", self.upsilon), (f"{p}.theta", self.theta)])
            kbar = float(np.asarray(self.kbar))
            if np.sum(np.abs(np.asarray(self.kappa))) >= kbar:
                raise ParameterError(
                    f"{p}.kappa = {np.asarray(self.kappa)} N/m: the stiffness harmonics may"
                    f" not add up to kbar = {kbar} N/m (k(t) would reach zero)"
                )
            dbar = float(np.asarray(self.dbar))
            if np.sum(np.abs(np.asarray(self.delta))) >= dbar:
                raise ParameterError(
                    f"{p}.delta = {np.asarray(self.delta)} m: the deflection harmonics may"
                    f" not add up to dbar = {dbar} m"
                )


class Motor(eqx.Module):
    """Electric-motor torque with ripple and a drive-regen schedule (Eqs. 1, 10).

    ``Te(t) = T(t) * (1 + sum_k ripple_k sin(k w_e t + ripple_phase_k))``,
    ``w_e = ze * w1``, where the mean torque ``T(t)`` is ``torque`` before ``t_star``
    and ``regen_torque`` after it, reached linearly over ``ramp`` seconds (a step
    when ``ramp = 0``, Eq. 10).

    Attributes:
        torque: mean drive torque Tbar_d (N m); the excitations are given at this load.
        ripple: ripple ratios That_k = Ta_k / Tbar (dimensionless), one per harmonic.
        ripple_phase: ripple phases gamma_k (rad).
        ze: ripple order Ze (ripple periods per input revolution); a real number.
        regen_torque: mean torque after the reversal Tbar_r (N m).
        t_star: reversal instant t* (s); ``inf`` for steady drive.
        ramp: duration of the reversal (s); 0 for the step of Eq. (10).
    """

    torque: float
    ripple: jnp.ndarray
    ripple_phase: jnp.ndarray
    ze: float
    regen_torque: float
    t_star: float
    ramp: float

    def __init__(self, torque, ripple=0.0, ze=12.0, ripple_phase=None, regen_torque=None,
                 t_star=float("inf"), ramp=0.0):
        self.torque = torque
        self.ripple = jnp.atleast_1d(_as_array(ripple))
        if ripple_phase is None:
            ripple_phase = np.zeros(np.shape(self.ripple))
        self.ripple_phase = jnp.atleast_1d(_as_array(ripple_phase))
        self.ze = ze
        self.regen_torque = torque if regen_torque is None else regen_torque
        self.t_star = t_star
        self.ramp = ramp

    def __check_init__(self):
        check_finite("motor.torque", self.torque, "N m")
        t = _concrete(self.torque)
        if t is not None and float(t) == 0.0:
            raise ParameterError("motor.torque = 0.0 N m: the mesh excitations need a non-zero mean load")
        check_finite("motor.ripple", self.ripple)
        check_nonnegative("motor.ripple", self.ripple)
        check_finite("motor.ripple_phase", self.ripple_phase, "rad")
        check_positive("motor.ze", self.ze)
        check_finite("motor.regen_torque", self.regen_torque, "N m")
        check_nonnegative("motor.ramp", self.ramp, "s")
        ts = _concrete(self.t_star)
        if ts is not None and np.isnan(ts):
            raise ParameterError("motor.t_star = nan s: must be a time or inf")
        if _concrete(self.ripple) is not None:
            _check_same_length([("motor.ripple", self.ripple), ("motor.ripple_phase", self.ripple_phase)])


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
        self.I1 = I1
        self.I23 = I23
        self.I4 = I4
        self.radii = _as_array(radii)
        self.half_backlash = _as_array(half_backlash)
        self.meshes = tuple(meshes)
        self.motor = motor
        self.kt = kt
        self.alpha = alpha
        self.beta = beta
        self.teeth = tuple(int(z) for z in teeth)

    def __check_init__(self):
        check_positive("I1", self.I1, "kg m^2")
        check_positive("I23", self.I23, "kg m^2")
        check_positive("I4", self.I4, "kg m^2")
        check_positive("radii", self.radii, "m")
        hb = _concrete(self.half_backlash)
        if hb is not None and hb.shape == (2,):
            check_positive("b1", hb[0], "m (half backlash)")
            check_positive("b2", hb[1], "m (half backlash)")
        check_positive("kt", self.kt, "N m/rad")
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
        return _rational_gcd([Fraction(z1), Fraction(z1 * z3, z2), ze_frac])


def _rational_gcd(fracs):
    den = 1
    for f in fracs:
        den = den * f.denominator // gcd(den, f.denominator)
    g = 0
    for f in fracs:
        g = gcd(g, int(f * den))
    return Fraction(g, den)
