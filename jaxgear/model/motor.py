"""The electric motor: mean torque, torque ripple, ripple maps and the drive-regen
schedule (paper Eqs. 1, 10), and the check of its mean torques against the meshes'
excitation tables (docs/model.md, "Validity ranges").

Units: N m, rad, s; ripple ratios are dimensionless.
"""

from __future__ import annotations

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
    check_positive,
)
from .leaves import _as_array, _leaf
from .ranges import LOAD_BAND, MAX_STATIC_DEFLECTION_M, RIPPLE_RANGE, _check_same_length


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
        self.ripple = _as_array(ripple, ndmin=1)
        if ripple_phase is None:
            ripple_phase = np.zeros(np.shape(self.ripple))
        self.ripple_phase = _as_array(ripple_phase, ndmin=1)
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
