"""The load distribution of a contact solution: per tooth pair, per slice, per instant.

An engineer checks an LTCA result by where the load sits on the flank and how the
tooth pairs share it over the mesh cycle. The functions here take a finished
:class:`jaxgear.contact.solve.ContactSolution` (and the :class:`GearPair` it was solved
for) and return numbers, pure numpy, no I/O: :func:`pair_loads`, :func:`peak_line_load`,
:func:`mean_line_load`, :func:`load_at`, :func:`line_positions`, :func:`tooth_passage`,
:func:`contact_limits` and :func:`pitch_point`. The figures that draw them are in
:mod:`jaxgear.plotting.contact`.

Conventions (see :func:`jaxgear.contact.solve.contact_grid`): index ``j`` along the
solution's ``lines`` axis is the contact line ``n = j + n_first``,
``n_first = -(line_count // 2)``, at roll length ``s = s_A + (rho + n) p_bt + z
tan(beta_b)``. As ``rho`` grows the lines move from the start ``s_A`` of the path of
contact to its end ``s_E``; at ``rho -> 1`` line ``j`` reaches where line ``j + 1``
is at ``rho = 0``. So one tooth pair is line ``j`` in one mesh cycle and line
``j + 1`` in the next: its history is ``F[:, j0], F[:, j0 + 1], ...`` end to end.
"Line load" is the load per unit face width (N/m).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._errors import ParameterError

MM = 1e-3   # m per mm


def solution_arrays(sol):
    """(rho, s, z, width, load) of ``sol`` as numpy arrays (SI units)."""
    return tuple(np.asarray(getattr(sol, n), float) for n in ("cycle", "s", "z", "width", "load"))


def pair_loads(sol) -> np.ndarray:
    """Force carried by each contact line (tooth pair) at each cycle point (N).

    ``F[i, j] = sum_nodes width * load`` over the slices of line ``j`` at cycle point
    ``i``; shape (N, lines). Its sum over ``j`` is the total mesh force ``sol.force``.
    """
    w = np.asarray(sol.width, float)
    q = np.asarray(sol.load, float)
    return np.sum(np.where(w > 0, w * q, 0.0), axis=-1)


def peak_line_load(sol) -> np.ndarray:
    """Largest line load over the slices in the zone of contact at each cycle point (N/m), (N,)."""
    w = np.asarray(sol.width, float)
    q = np.asarray(sol.load, float)
    n = q.shape[0]
    return np.max(np.where(w > 0, q, 0.0).reshape(n, -1), axis=-1)


def mean_line_load(sol) -> np.ndarray:
    """Total force over the total face width in contact, ``Fbar / sum(width)`` (N/m), (N,).

    The line load every slice would carry if the load were spread evenly over the
    contact lines; the peak over it is the load concentration.
    """
    w = np.asarray(sol.width, float)
    n = w.shape[0]
    total = np.sum(np.where(w > 0, w, 0.0).reshape(n, -1), axis=-1)
    force = np.broadcast_to(np.asarray(sol.force, float), total.shape)
    return force / total


def check_instant(instant) -> float:
    """``instant`` as a float in [0, 1) (a mesh-cycle fraction), or :class:`ParameterError`."""
    try:
        value = float(instant)
    except (TypeError, ValueError):
        raise ParameterError(f"instant = {instant!r}: must be a mesh-cycle fraction in [0, 1)") from None
    if not math.isfinite(value) or not 0.0 <= value < 1.0:
        raise ParameterError(f"instant = {value}: must be a mesh-cycle fraction in [0, 1)")
    return value


class InstantLoad(NamedTuple):
    """The slices at one cycle point (SI units); arrays of shape (lines, nodes).

    Attributes:
        index: the cycle point i.
        rho: its mesh-cycle fraction i / N.
        s: roll length of each slice from the pinion's base tangent point (m).
        z: axial position of each slice (m).
        width: face width carried by each slice (m), 0 off the zone.
        load: line load of each slice (N/m).
    """

    index: int
    rho: float
    s: np.ndarray
    z: np.ndarray
    width: np.ndarray
    load: np.ndarray


def load_at(sol, instant: float = 0.0) -> InstantLoad:
    """The slices at the cycle point nearest ``instant`` (mesh-cycle fraction in [0, 1)).

    The cycle is periodic: an instant just below 1 is nearest to cycle point 0.
    Raises :class:`ParameterError` when ``instant`` is outside [0, 1) or not finite.
    """
    value = check_instant(instant)
    rho, s, z, w, q = solution_arrays(sol)
    n = rho.size
    i = int(np.rint(value * n)) % n
    return InstantLoad(i, float(rho[i]), s[i], z[i], w[i], q[i])


def contact_line_grid(pair, lines: int):
    """(s_A, s_E, p_bt, tan beta_b, b, n) of ``pair`` as floats; n the line numbers (lines,)."""
    s_a, s_e = (float(np.asarray(v)) for v in pair.path)
    pbt = float(np.asarray(pair.base_pitch))
    t = max(math.tan(float(np.asarray(pair.base_helix_angle))), 1e-12)
    b = float(np.asarray(pair.face_width_m))
    n_first = -(int(pair.line_count) // 2)
    return s_a, s_e, pbt, t, b, n_first + np.arange(lines)


def line_positions(sol, pair) -> np.ndarray:
    """Roll length of each contact line at mid-face, ``s_A + (rho + n) p_bt`` (m), (N, lines).

    ``pair`` must be the :class:`GearPair` that ``sol`` was solved for: the line count
    and the slices' positions are checked against it (:class:`ParameterError`).
    """
    rho, s, z, w, _ = solution_arrays(sol)
    if s.ndim != 3 or s.shape[1] != int(pair.line_count):
        raise ParameterError(f"pair: line_count = {pair.line_count} but the solution has"
                             f" {s.shape[1] if s.ndim == 3 else '?'} lines: pass the GearPair"
                             " that the solution was solved for")
    s_a, _, pbt, t, _, n = contact_line_grid(pair, s.shape[1])
    c = s_a + (rho[:, None] + n[None, :]) * pbt
    on = w > 0
    err = np.max(np.abs(np.where(on, s - (c[..., None] + z * t), 0.0)), initial=0.0)
    if err > 1e-9 + 1e-6 * pbt:
        raise ParameterError(f"pair: the solution's slices lie up to {err / MM:.3g} mm off this"
                             " pair's contact lines: pass the GearPair that the solution was"
                             " solved for")
    return c


class ToothPassage(NamedTuple):
    """One tooth pair followed through the mesh (SI units); arrays of shape (M,).

    Attributes:
        time: mesh cycles since the pair's first sample (cycle m, point i: m + rho_i).
        roll: roll length of the pair's contact line at mid-face, s(z = 0) (m); contact
            runs from ``s_A - (b/2) tan(beta_b)`` (first touch, at z = +b/2) to
            ``s_E + (b/2) tan(beta_b)`` (last touch, at z = -b/2).
        force: force the pair carries (N).
        peak: the pair's largest line load (N/m).
        line: the index along the solution's lines axis that each sample comes from.
        cycle_index: the cycle point i that each sample comes from.
    """

    time: np.ndarray
    roll: np.ndarray
    force: np.ndarray
    peak: np.ndarray
    line: np.ndarray
    cycle_index: np.ndarray


def tooth_passage(sol, pair, *, trim: bool = False) -> ToothPassage:
    """One tooth pair's force over its whole passage through the zone of contact.

    The pair is line 0 of the solution in the first mesh cycle, line 1 in the next,
    and so on (the line of cycle point ``i`` at ``rho -> 1`` is the next line at
    ``rho = 0``): the samples ``F[:, 0], F[:, 1], ...`` end to end. Lines 0 and
    ``lines - 1`` lie beyond the zone, so the untrimmed passage starts and ends at
    zero force and holds every cycle point of every line exactly once (at each cycle
    point its samples sum to the total force).

    Args:
        sol: the contact solution.
        pair: the :class:`GearPair` it was solved for.
        trim: keep only the samples from the last zero force before contact to the
            first zero after it.

    Returns:
        :class:`ToothPassage`.
    """
    c = line_positions(sol, pair)
    f = pair_loads(sol)
    w = np.asarray(sol.width, float)
    q = np.where(w > 0, np.asarray(sol.load, float), 0.0)
    peak = np.max(q, axis=-1)
    n, lines = f.shape
    rho = np.asarray(sol.cycle, float)
    j = np.repeat(np.arange(lines), n)
    i = np.tile(np.arange(n), lines)
    out = ToothPassage(time=j + rho[i], roll=c[i, j], force=f[i, j], peak=peak[i, j], line=j,
                       cycle_index=i)
    if trim:
        on = np.flatnonzero(out.force > 0)
        if on.size:
            keep = slice(max(on[0] - 1, 0), min(on[-1] + 2, out.force.size))
            out = ToothPassage(*(a[keep] for a in out))
    return out


def contact_limits(pair):
    """(first, last): mid-face roll lengths (m) at which a tooth pair starts and ends contact."""
    s_a, s_e, _, t, b, _ = contact_line_grid(pair, 0)
    return s_a - b / 2 * t, s_e + b / 2 * t


def pitch_point(pair) -> float:
    """Roll length of the pitch point from the pinion's base tangent point, r_b1 tan(alpha_wt) (m)."""
    return float(np.asarray(pair.base_radii[0] * np.tan(np.asarray(pair.operating_pressure_angle))))



def mean_force(sol) -> float:
    """The solution's transverse mesh force Fbar (N), its mean over the cycle points."""
    return float(np.mean(np.asarray(sol.force, float)))


__all__ = ["pair_loads", "peak_line_load", "mean_line_load", "check_instant", "InstantLoad", "load_at",
           "line_positions", "ToothPassage", "tooth_passage", "contact_limits", "pitch_point",
           "solution_arrays", "contact_line_grid", "mean_force", "MM"]
