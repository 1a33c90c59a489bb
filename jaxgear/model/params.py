"""Parameters of a two-stage countershaft drivetrain, as pytrees in SI units.

Every quantity a user may want a gradient for is a leaf (float or array); the
choices that fix array shapes or the equations (numbers of teeth) are static.
Objects validate themselves when built from concrete numbers; inside ``jit``,
``vmap`` or ``grad`` their leaves are tracers and the checks are skipped.

Units: m, N, N/m, N m, N m/rad, kg m^2, rad, s. See docs/model.md sections 1-7 and the
paper (Donmez & Kahraman 2024), Eqs. (1)-(5).
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from math import gcd

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import (
    ParameterError,
    _concrete,
    _fmt,
    check_finite,
    check_interval,
    check_nonnegative,
    check_plausible,
    check_positive,
)

#: Band of mesh loads, as multiples of the load ``MeshExcitation.load`` its series were
#: computed at, over which a motor torque may use those series (docs/model.md,
#: "Validity ranges"). Between the paper's 70 and 200 N m tables (x2.86 in load) the
#: first static-TE harmonic of mesh 1 grows x2.5 and kbar by 6 %: a factor 2 off the
#: tabulated load keeps the excitation within about a factor 2 of the truth.
LOAD_BAND = (0.5, 2.0)

#: Largest static mesh deflection Fbar_j / kbar_j (m) the linear tooth-stiffness model
#: is used for (docs/model.md, "Validity ranges"): loaded teeth deflect 4-22 um in the
#: paper's tables; 100 um is several times the full-load deflection of any EV gear.
MAX_STATIC_DEFLECTION_M = 100e-6

#: Ripple ratios Ta_k / Tbar allowed per harmonic (docs/model.md, "Validity ranges").
RIPPLE_RANGE = (0.0, 1.0)

#: Largest half backlash b (m) taken for a gear mesh (docs/model.md, "Validity ranges"):
#: total backlash is 0.05-1 mm even on large-module industrial gears (the paper: 0.338 and
#: 0.240 mm); 5 mm of half backlash is no gear's, and 40 (um typed as m) is refused.
MAX_HALF_BACKLASH_M = 5e-3

#: Largest base radius (m) taken for a gear (docs/model.md, "Validity ranges"): a 10 m
#: gear is larger than the largest girth gears; a radius in mm typed as m (28.775 for
#: 28.775 mm) is refused.
MAX_BASE_RADIUS_M = 5.0

#: Mean mesh stiffness range (N/m) (docs/model.md, "Validity ranges"): 0.1 to 1e7 N/um.
#: Steel gears have 10-30 N/um per mm of face width (the paper: 629-831 N/um), plastic
#: gears about 1 N/um; below 1e5 N/m (0.1 N/um) is a stiffness in N/um typed as N/m
#: (668 for 668 N/um), above 1e13 N/m a face hundreds of metres wide.
KBAR_RANGE = (1e5, 1e13)

#: Largest unloaded transmission error harmonic (m) (docs/model.md, "Validity ranges"):
#: 1 mm is several times the profile tolerance of the coarsest gear grade; um typed as
#: m (5 for 5 um) is refused.
MAX_TRANSMISSION_ERROR_M = 1e-3

#: Smallest polar inertia (kg m^2) taken for a body (docs/model.md, "Validity ranges"): a
#: steel gear of 1 mm radius has about 6e-12 kg m^2; below 1e-12 no body of a gear train,
#: and near 1e-300 the inverse inertias of the model overflow.
MIN_INERTIA_KGM2 = 1e-12

#: Largest torsional stiffness (N m/rad) taken for a shaft (docs/model.md, "Validity
#: ranges"): a solid steel shaft 1 m across and 0.1 m long has about 8e10 N m/rad; two
#: bodies joined more stiffly than 1e12 N m/rad are one body (and far stiffer springs
#: overflow the model's matrices).
MAX_SHAFT_STIFFNESS = 1e12

#: Largest relative difference between a mesh's base-radius ratio and its tooth ratio
#: (docs/model.md, "Validity ranges"): gears in mesh share the base pitch
#: ``2 pi r_b / Z``, so ``r_b2 / r_b1 = Z2 / Z1`` exactly; 1 % leaves room for radii
#: rounded in a file (the three-stage example's are rounded to 1 um: 2e-5).
TOOTH_RATIO_TOLERANCE = 0.01


#: What the inertia and shaft-stiffness ranges stand for (the end of their messages).
INERTIA_WHY = "below that of a steel gear of 1 mm radius (6e-12 kg m^2); is the unit kg m^2?"
SHAFT_STIFFNESS_WHY = ("stiffer than any shaft (a steel shaft 1 m across, 0.1 m long: 8e10 N m/rad);"
                       " join rigidly connected gears into one body")

#: What the half-backlash and base-radius ranges stand for (the end of their messages).
HALF_BACKLASH_WHY = ("a half backlash above 5 mm is not a gear backlash (the paper's: 0.169 and"
                     " 0.12 mm); is the unit m? (um x 1e-6, mm x 1e-3)")
BASE_RADIUS_WHY = "a gear of more than 10 m; is the unit m? (mm x 1e-3)"


def check_tooth_ratio(where: str, teeth, radii, teeth_name: str = "teeth",
                      radii_name: str = "base_radius_m") -> None:
    """Refuse a mesh whose base-radius ratio ``r_b / r_a`` differs from its tooth ratio
    ``Z_b / Z_a`` by more than :data:`TOOTH_RATIO_TOLERANCE` (both share the base pitch).
    ``where`` prefixes the message; ``teeth_name``/``radii_name`` name the two fields."""
    r = _concrete(radii)
    if r is None or r.shape != (2,) or not np.all(np.isfinite(r) & (r > 0)) or min(teeth) <= 0:
        return
    rz = teeth[1] / teeth[0]
    rr = float(r[1] / r[0])
    if abs(rr / rz - 1.0) > TOOTH_RATIO_TOLERANCE:
        raise ParameterError(
            f"{where}: {teeth_name} = {list(teeth)} and {radii_name} = [{float(r[0]):.6g}, {float(r[1]):.6g}] m"
            f" disagree: the tooth ratio is {rz:.6g}, the base-radius ratio {rr:.6g} (gears in mesh"
            f" share the base pitch 2 pi r / Z, so they must agree to {TOOTH_RATIO_TOLERANCE:.0%};"
            " a radius in mm typed as m, or the wrong teeth?)")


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


def _leaf(x):
    """A number as a float64 0-d array (arrays, tracers and None pass through).

    A Python float in an ``eqx.Module`` is static under ``jit``: two trains that differ only
    in a value (train B against A, 70 against 200 N m, an inertia) compiled every integrator
    again. As an array leaf, the value is traced and the compiled programs are shared.
    (Ze and t_star stay as given: the period and the sweeps' excitation table need them
    concrete.)
    """
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float, np.number)):
        return x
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
        self.kbar = _leaf(kbar)
        self.kappa = _as_array(kappa)
        self.phi = _as_array(phi)
        self.dbar = _leaf(dbar)
        self.delta = _as_array(delta)
        self.psi = _as_array(psi)
        self.upsilon = _as_array(upsilon)
        self.theta = _as_array(theta)
        self.load = _leaf(load)

    def __check_init__(self):
        p = self.name
        check_positive(f"{p}.kbar", self.kbar, "N/m")
        check_plausible(f"{p}.kbar", self.kbar, *KBAR_RANGE, "N/m",
                        "0.1 to 1e7 N/um; steel gears have 10-30 N/um per mm of face width;"
                        " is the unit N/m? (N/um x 1e6)")
        if self.load is not None:
            check_positive(f"{p}.load", self.load, "N")
        check_positive(f"{p}.dbar", self.dbar, "m")
        check_plausible(f"{p}.dbar", self.dbar, 0.0, MAX_STATIC_DEFLECTION_M, "m",
                        "loaded teeth deflect some um (the paper: 4-22 um); is the unit m? (um x 1e-6)")
        for field in ("kappa", "phi", "delta", "psi", "upsilon", "theta"):
            check_finite(f"{p}.{field}", getattr(self, field))
        ups = _concrete(self.upsilon)
        if ups is not None:
            check_plausible(f"{p}.upsilon", ups, -MAX_TRANSMISSION_ERROR_M, MAX_TRANSMISSION_ERROR_M, "m",
                            "no gear has an unloaded transmission error of a millimetre; is the"
                            " unit m? (um x 1e-6)")
        if _concrete(self.kappa) is not None:
            _check_same_length(
                [(f"{p}.kappa", self.kappa), (f"{p}.phi", self.phi)]
            )
            _check_same_length([(f"{p}.delta", self.delta), (f"{p}.psi", self.psi)])
            _check_same_length([(f"{p}.upsilon", self.upsilon), (f"{p}.theta", self.theta)])
        kbar, kappa = _concrete(self.kbar), _concrete(self.kappa)
        if kbar is not None and kappa is not None and np.sum(np.abs(kappa)) >= float(kbar):
            raise ParameterError(
                f"{p}.kappa = {_fmt(kappa)} N/m: the stiffness harmonics may"
                f" not add up to kbar = {float(kbar)!r} N/m (k(t) would reach zero)"
            )
        dbar, delta = _concrete(self.dbar), _concrete(self.delta)
        if dbar is not None and delta is not None and np.sum(np.abs(delta)) >= float(dbar):
            raise ParameterError(
                f"{p}.delta = {_fmt(delta)} m: the deflection harmonics may"
                f" not add up to dbar = {float(dbar)!r} m"
            )
        load = None if self.load is None else _concrete(self.load)
        if load is not None and kbar is not None and float(load) / float(kbar) > MAX_STATIC_DEFLECTION_M:
            raise ParameterError(
                f"{p}.load = {float(load)!r} N: at kbar = {float(kbar)!r} N/m the teeth deflect"
                f" {float(load) / float(kbar) * 1e6:.4g} um, above the"
                f" {MAX_STATIC_DEFLECTION_M * 1e6:g} um of the linear tooth-stiffness model"
                " (docs/model.md, Validity ranges)")


def _check_ripple_keeps_sign(ripple, phase, note="") -> None:
    """Refuse ripple harmonics that together reverse the torque: ``1 + sum_k That_k
    sin(k theta + gamma_k)`` must stay >= 0 over a ripple period (Eq. 1)."""
    r, g = np.asarray(ripple, float).reshape(-1), np.asarray(phase, float).reshape(-1)
    if r.size < 2 or np.sum(r) <= 1.0:
        return
    theta = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    k = np.arange(1, r.size + 1)
    low = float(np.min(1.0 + np.sin(np.outer(theta, k) + g) @ r))
    if low < 0:
        raise ParameterError(
            f"motor.ripple = {_fmt(r)}{note}: with motor.ripple_phase = {_fmt(g)} rad the harmonics"
            f" together take the motor torque to {low:.3g} x its mean: it reverses every ripple"
            " cycle (docs/model.md, Validity ranges)")


class Motor(eqx.Module):
    """Electric-motor torque with ripple and a drive-regen schedule (Eqs. 1, 10).

    ``Te(t) = T(t) * (1 + sum_k ripple_k sin(k w_e t + ripple_phase_k))``,
    ``w_e = ze * w1``, where the mean torque ``T(t)`` is ``torque`` before ``t_star``
    and ``regen_torque`` after it, reached linearly over ``ramp`` seconds (a step
    when ``ramp = 0``, Eq. 10).

    Attributes:
        torque: mean drive torque Tbar_d (N m); the excitations are given at this load.
            Finite and non-zero; against the meshes it must lie in the band the mesh
            tables hold for (0.5x to 2x their load, of their sign) and deflect no mesh
            by more than 100 um (checked by the train, docs/model.md "Validity ranges").
        ripple: ripple ratios That_k = Ta_k / Tbar (dimensionless), one per harmonic,
            each in [0, 1] (above 1 the torque reverses every ripple cycle; the paper
            uses 0.3) and together such that ``Te`` keeps the sign of ``T``.
        ripple_phase: ripple phases gamma_k (rad).
        ze: ripple order Ze (ripple periods per input revolution); a real number.
        regen_torque: mean torque after the reversal Tbar_r (N m); of either sign, its
            magnitude in the same band as ``torque`` (checked by the train when
            ``t_star`` is finite).
        t_star: reversal instant t* (s); ``inf`` for steady drive.
        ramp: duration of the reversal (s); 0 for the step of Eq. (10).
        ripple_map_torque: optional torque-ripple map, the breakpoints |T| (N m) of the
            mean torque magnitude: 1-D, finite, > 0, strictly ascending. None (default):
            no map, the ripple ratios are constant (``ripple``).
        ripple_map_ratio: the first-harmonic ripple ratio That_1 = Ta_1 / Tbar
            (dimensionless) at those breakpoints, each in [0, 1]; given together with
            ``ripple_map_torque`` (same length) or not at all.

    Torque-dependent ripple (a ripple map). With a map, the first harmonic's ratio at
    time t is ``jnp.interp(|T(t)|, ripple_map_torque, ripple_map_ratio)``: linear
    between the breakpoints, held at the end values outside them; so a sweep at steady
    torque uses the map's value at ``|torque|`` and a drive-regen transient switches to
    its value at ``|regen_torque|`` (and follows the ramp). The higher harmonics keep
    ``ripple[1:]``. Both map arrays are pytree leaves (gradients flow through them).
    ``ripple[0]`` is then not used by the torque: it must be 0 (the default) or equal
    the map's value at ``|torque|`` to within 1e-9, else a :class:`ParameterError`.
    :meth:`ripple_at` / :attr:`effective_ripple` give the ripple vector at a mean
    torque / at the drive torque; :func:`paper_ripple_map` builds the paper's map.
    """

    torque: float
    ripple: jnp.ndarray
    ripple_phase: jnp.ndarray
    ze: float
    regen_torque: float
    t_star: float
    ramp: float
    ripple_map_torque: jnp.ndarray | None
    ripple_map_ratio: jnp.ndarray | None

    def __init__(self, torque, ripple=0.0, ze=12.0, ripple_phase=None, regen_torque=None,
                 t_star=float("inf"), ramp=0.0, ripple_map_torque=None, ripple_map_ratio=None):
        self.torque = _leaf(torque)
        self.ripple = jnp.atleast_1d(_as_array(ripple))
        if ripple_phase is None:
            ripple_phase = np.zeros(np.shape(self.ripple))
        self.ripple_phase = jnp.atleast_1d(_as_array(ripple_phase))
        self.ze = ze
        self.regen_torque = self.torque if regen_torque is None else _leaf(regen_torque)
        self.t_star = t_star
        self.ramp = _leaf(ramp)
        self.ripple_map_torque = None if ripple_map_torque is None else _as_array(ripple_map_torque)
        self.ripple_map_ratio = None if ripple_map_ratio is None else _as_array(ripple_map_ratio)

    @property
    def has_ripple_map(self) -> bool:
        """True when the first-harmonic ripple ratio follows a torque map."""
        return self.ripple_map_torque is not None and self.ripple_map_ratio is not None

    def ripple_ratio_at(self, torque):
        """First-harmonic ripple ratio That_1 (-) at mean torque ``torque`` (N m): the map
        interpolated at ``|torque|`` (traceable), or ``ripple[0]`` without a map."""
        if not self.has_ripple_map:
            return self.ripple[0]
        return jnp.interp(jnp.abs(jnp.asarray(torque, float)), self.ripple_map_torque,
                          self.ripple_map_ratio)

    def ripple_at(self, torque):
        """Ripple ratios That_k (-), one per harmonic, at mean torque ``torque`` (N m):
        ``ripple`` with its first entry from the map (when there is one). A ``torque``
        with leading axes (a grid of instants) gives those axes before the harmonics'."""
        if not self.has_ripple_map:
            return self.ripple
        first = self.ripple_ratio_at(torque)
        rest = jnp.broadcast_to(self.ripple[1:], jnp.shape(first) + (self.ripple.shape[0] - 1,))
        return jnp.concatenate([first[..., None], rest], axis=-1)

    @property
    def effective_ripple(self):
        """Ripple ratios That_k (-) at the mean drive torque ``torque``: ``ripple_at(torque)``."""
        return self.ripple_at(self.torque)

    def __check_init__(self):
        check_finite("motor.torque", self.torque, "N m")
        t = _concrete(self.torque)
        if t is not None and float(t) == 0.0:
            raise ParameterError("motor.torque = 0.0 N m: the mesh excitations need a non-zero mean load")
        check_interval("motor.ripple", self.ripple, *RIPPLE_RANGE,
                       why="Ta/Tbar; above 1 the motor torque reverses every ripple cycle")
        check_finite("motor.ripple_phase", self.ripple_phase, "rad")
        check_positive("motor.ze", self.ze)
        check_finite("motor.regen_torque", self.regen_torque, "N m")
        check_nonnegative("motor.ramp", self.ramp, "s")
        ts = _concrete(self.t_star)
        if ts is not None and np.isnan(ts):
            raise ParameterError("motor.t_star = nan s: must be a time or inf")
        largest = _check_ripple_map(self)
        if _concrete(self.ripple) is not None:
            _check_same_length([("motor.ripple", self.ripple), ("motor.ripple_phase", self.ripple_phase)])
            r = self.ripple
            if largest is not None:       # the largest first-harmonic ratio the map can give
                r = np.asarray(r, float).copy()
                r[0] = largest
            _check_ripple_keeps_sign(r, self.ripple_phase, "" if largest is None else
                                     " (first entry: the largest of motor.ripple_map_ratio)")


def paper_ripple_map(peak_torque_nm):
    """The paper's motor ripple map: ``(torque, ratio)`` breakpoints for
    :class:`Motor` (``ripple_map_torque``, ``ripple_map_ratio``).

    Donmez & Kahraman (2024) give three figures for the first-harmonic ratio
    That = Ta / Tbar: 10 % at a tenth of the peak torque, 7.5 % at half and 5 % at the
    peak. Returns ``|T| = [0.1, 0.5, 1.0] x peak_torque_nm`` (N m) and
    ``That = [0.10, 0.075, 0.05]`` (-). Linear interpolation between these points and
    constant values outside them are this package's choice, not the paper's.

    Example:
        >>> tq, r = paper_ripple_map(200.0)
        >>> Motor(200.0, ripple_map_torque=tq, ripple_map_ratio=r)
    """
    check_positive("peak_torque_nm", peak_torque_nm, "N m")
    peak = float(np.asarray(peak_torque_nm))
    return (jnp.asarray([0.1 * peak, 0.5 * peak, peak], float),
            jnp.asarray([0.10, 0.075, 0.05], float))


def _check_ripple_map(motor):
    """Check the ripple map of ``motor``; return the largest map ratio (None: no map or
    tracers)."""
    tq, rt = motor.ripple_map_torque, motor.ripple_map_ratio
    if tq is None and rt is None:
        return None
    if tq is None or rt is None:
        given, missing = (("motor.ripple_map_torque", tq), "motor.ripple_map_ratio") if rt is None \
            else (("motor.ripple_map_ratio", rt), "motor.ripple_map_torque")
        raise ParameterError(f"{given[0]} = {_fmt(np.asarray(given[1]))}: given without {missing};"
                             " a ripple map needs both (or neither)")
    t, r = _concrete(tq), _concrete(rt)
    if t is not None:
        if t.ndim != 1 or t.size == 0:
            raise ParameterError(f"motor.ripple_map_torque = {_fmt(t)} N m: must be a non-empty"
                                 " 1-D list of torques")
        check_positive("motor.ripple_map_torque", t, "N m")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ParameterError(f"motor.ripple_map_torque = {_fmt(t)} N m: the breakpoints must be"
                                 " strictly ascending")
    if r is not None:
        if r.ndim != 1:
            raise ParameterError(f"motor.ripple_map_ratio = {_fmt(r)}: must be a 1-D list of ratios")
        check_interval("motor.ripple_map_ratio", r, *RIPPLE_RANGE,
                       why="Ta/Tbar; above 1 the motor torque reverses every ripple cycle")
    if t is None or r is None:
        return None
    if t.shape != r.shape:
        raise ParameterError(f"motor.ripple_map_ratio = {_fmt(r)}: {r.size} ratios for the"
                             f" {t.size} torques of motor.ripple_map_torque = {_fmt(t)} N m;"
                             " they must have one length")
    ripple, torque = _concrete(motor.ripple), _concrete(motor.torque)
    if ripple is not None and ripple.size == 0:
        raise ParameterError("motor.ripple = []: with a ripple map it needs at least the first"
                             " harmonic's entry (0: taken from the map)")
    if ripple is not None and torque is not None and ripple.size:
        at = float(np.interp(abs(float(torque)), t, r))
        r0 = float(ripple.reshape(-1)[0])
        if r0 != 0.0 and abs(r0 - at) > 1e-9:
            raise ParameterError(
                f"motor.ripple = {_fmt(ripple)}: with a ripple map its first entry must be 0 or"
                f" the map's value {at!r} at |motor.torque| = {abs(float(torque))!r} N m"
                " (the first harmonic follows motor.ripple_map_ratio)")
    return float(np.max(r))


def check_motor_loads(motor, force_per_torque, meshes) -> None:
    """Refuse mean motor torques outside what the meshes' series hold for.

    Args:
        motor: the :class:`Motor`.
        force_per_torque: static mesh force per unit mean motor torque, one per mesh
            (N per N m), positive on the flank the train is oriented for: ``1/r1``,
            ``r2/(r1 r3)`` for the paper's train (docs/model.md 4).
        meshes: ``(name, MeshExcitation)`` per mesh; the name is for the messages.

    For each mean torque the motor runs at (``torque``; ``regen_torque`` too when
    ``t_star`` is finite) and each mesh, with ``Fbar = c T`` (c = force_per_torque):

    * a mesh whose ``load`` L is given: ``|Fbar| / L`` must lie in :data:`LOAD_BAND`;
      in steady running (``t_star = inf``) ``torque`` must load it on the tables' flank
      (``Fbar > 0``); with a reversal, ``torque`` or ``regen_torque`` may be the other
      flank, not both. Exempt: series that do not depend on the load (no harmonics and
      ``dbar = L/kbar``, a linear spring without transmission error);
    * every mesh: ``|Fbar| / kbar <= MAX_STATIC_DEFLECTION_M`` (linear tooth stiffness).

    Only concrete values are checked (tracers are skipped). Raises
    :class:`ParameterError` naming ``motor.torque`` or ``motor.regen_torque``, its value,
    the mesh, and the torque range (N m) the series hold for. docs/model.md, Validity ranges.
    """
    c = [_concrete(x) for x in force_per_torque]
    tq, rg, ts = (_concrete(x) for x in (motor.torque, motor.regen_torque, motor.t_star))
    if any(x is None for x in c) or tq is None or rg is None or ts is None:
        return
    c = [float(x) for x in c]
    rows = []            # (name, c, load or None, kbar)
    for cj, (name, exc) in zip(c, meshes):
        k = _concrete(exc.kbar)
        load = None if exc.load is None else _concrete(exc.load)
        if k is None or (exc.load is not None and load is None):
            return
        if load is not None and _load_free(exc, float(load), float(k)):
            load = None
        rows.append((name, cj, None if load is None else float(load), float(k)))
    tq, rg, ts = float(tq), float(rg), float(ts)
    lo_band, hi_band = LOAD_BAND
    tabled = [(n, cj, L) for n, cj, L, _ in rows if L is not None and cj != 0.0]
    lo = max([lo_band * L / abs(cj) for _, cj, L in tabled], default=0.0)
    hi = min([hi_band * L / abs(cj) for _, cj, L in tabled]
             + [MAX_STATIC_DEFLECTION_M * k / abs(cj) for _, cj, _, k in rows if cj != 0.0],
             default=float("inf"))
    span = f"{lo:.6g} to {hi:.6g} N m" + ("" if lo <= hi else " (none: the mesh loads disagree)")
    reversal = ts < float("inf")
    checks = [("motor.torque", tq)] + ([("motor.regen_torque", rg)] if reversal else [])
    for field, t in checks:
        for name, cj, L, k in rows:
            f = cj * t
            if L is not None and cj != 0.0:
                at = L / abs(cj)
                if not lo_band <= abs(f) / L <= hi_band:
                    raise ParameterError(
                        f"{field} = {t!r} N m: outside the torques the excitation series of"
                        f" {name} hold for: |T| from {span} ({lo_band:g}x to {hi_band:g}x the"
                        f" {at:.6g} N m, mesh load {L:.6g} N, they were computed at;"
                        " docs/model.md, Validity ranges)")
            if abs(f) / k > MAX_STATIC_DEFLECTION_M:
                raise ParameterError(
                    f"{field} = {t!r} N m: the static force {abs(f):.6g} N on mesh {name} deflects"
                    f" its teeth {abs(f) / k * 1e6:.4g} um (Fbar/kbar), above the"
                    f" {MAX_STATIC_DEFLECTION_M * 1e6:g} um of the linear tooth-stiffness model;"
                    f" the meshes allow |T| up to {hi:.6g} N m (docs/model.md, Validity ranges)")
    for name, cj, L, _ in rows:
        if L is None or cj == 0.0:
            continue
        wrong = [t for t in ((tq,) + ((rg,) if reversal else ())) if cj * t < 0]
        if (not reversal and wrong) or (reversal and len(wrong) == 2):
            raise ParameterError(
                f"motor.torque = {tq!r} N m: it loads {name} on the flank opposite to the one"
                f" its excitation series were computed for (mesh load {L:.6g} N at"
                f" {L / abs(cj):.6g} N m); steady running needs {span} of the tables' sign"
                " (a reversal to the other flank: motor.regen_torque with a finite motor.t_star;"
                " docs/model.md, Validity ranges)")


def _load_free(exc, load: float, kbar: float) -> bool:
    """True when the series of ``exc`` do not depend on the load: no harmonics and
    ``dbar = load / kbar`` (a linear spring without transmission error, e_j = 0)."""
    parts = [_concrete(getattr(exc, f)) for f in ("kappa", "delta", "upsilon", "dbar")]
    if any(p is None for p in parts):
        return False
    kappa, delta, upsilon, dbar = parts
    return (not np.any(kappa) and not np.any(delta) and not np.any(upsilon)
            and abs(float(dbar) - load / kbar) <= 1e-9 * float(dbar))


def validate(system):
    """Re-run the checks of building on every part of ``system``; return ``system``.

    ``eqx.tree_at`` edits skip the checks that construction runs (each class's
    ``__check_init__``); this walks the pytree (dataclass fields, tuples, lists,
    dicts) and runs the ``__check_init__`` of every :class:`equinox.Module` in it, the
    parts before the whole (a mesh before its train), so the message names the most
    specific field. Only concrete values are checked: tracer leaves are skipped, as in
    building under ``jit``/``grad``. The ranges live in those ``__check_init__``
    (docs/model.md, Validity ranges). Raises :class:`jaxgear.ParameterError`.

    Example:
        >>> s = eqx.tree_at(lambda s: s.motor.torque, paper_train("A", 200.0), 1e9)
        >>> validate(s)     # ParameterError: motor.torque = 1000000000.0 N m: outside ...
    """
    _validate(system)
    return system


def _validate(obj) -> None:
    if isinstance(obj, eqx.Module):
        for f in dataclasses.fields(obj):
            if not f.metadata.get("static", False):
                _validate(getattr(obj, f.name, None))
        for cls in type(obj).__mro__:
            check = cls.__dict__.get("__check_init__")
            if check is not None:
                check(obj)
    elif isinstance(obj, (tuple, list)):
        for x in obj:
            _validate(x)
    elif isinstance(obj, dict):
        for x in obj.values():
            _validate(x)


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
        return _rational_gcd([Fraction(z1), Fraction(z1 * z3, z2), ze_frac])


def _rational_gcd(fracs):
    den = 1
    for f in fracs:
        den = den * f.denominator // gcd(den, f.denominator)
    g = 0
    for f in fracs:
        g = gcd(g, int(f * den))
    return Fraction(g, den)
