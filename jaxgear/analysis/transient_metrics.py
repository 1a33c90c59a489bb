"""Metrics of a transient run, per reversal: impacts, double-sided returns, peak mesh forces,
settling and arrival times, the motion types before and after, and the driveline's dominant
frequency (see :func:`reversal_metrics`)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_positive
from .metrics import GRAZING_DEPTH, MOTION_NAMES, motion_type
from .signals import contact_states, dominant_frequency, flank_switches, impact_times
from .simulate import TimeHistory
from .transient_result import TransientResult, driveline_column


def reversal_metrics(history: TimeHistory, t_star: float, t_end: float, old_sign: int, new_sign: int,
                     reference_force, *, depth: float = GRAZING_DEPTH,
                     window: float | None = None, driveline: str | None = None) -> dict:
    """Metrics of one reversal from flank ``old_sign`` to ``new_sign`` (+1 drive, -1 coast).

    Over ``[t_star, t_end)`` per mesh j:

    - ``impacts``: entries into contact with either flank (:func:`impact_times`);
    - ``drive_side_returns``: double-sided impact cycles, the returns to the old
      flank (the drive flank for drive-to-regen) after the first arrival on the new
      one, each counted once however many impacts the visit holds
      (:func:`flank_switches`);
    - ``peak_force_ratio``: max |F_j| / ``reference_force[j]``;
    - ``settle_time_s``: time from t* to the last sample off the new flank, or None
      if the mesh is still off it during the final ``window`` s (not settled, or an
      impacting steady motion);
    - ``arrival_time_s``: time from t* to the first contact with the new flank, or None;
    - ``motion_before`` / ``motion_after``: :func:`jaxgear.motion_type` ("NI", "SSI",
      "DSI") relative to the old flank over the ``window`` s before t*, and relative
      to the new flank over the final ``window`` s;

    and ``xi_dominant_hz``: :func:`dominant_frequency` of xi over ``[t_star, t_end)``
    (Hz; the driveline mode fd, 45 Hz in the paper, when it dominates), None for a
    2-DOF history or where no oscillation is resolved (under two cycles after t*).

    Args:
        window: seconds (default a quarter of ``t_end - t_star``).
        driveline: name of the shaft whose twist is xi (the load shaft,
            :attr:`TransientResult.driveline`); None: the first shaft.
    """
    t = np.asarray(history.t)
    rel = np.asarray(history.relative)
    b = np.asarray(history.half_backlash)
    force = np.asarray(history.force)
    ref = np.asarray(reference_force, float)
    if window is None:
        window = 0.25 * (t_end - t_star)
    check_positive("window", window, "s")
    after = (t >= t_star) & (t < t_end)
    if not np.any(after):
        raise ParameterError(f"t_star = {t_star!r} s: no samples after it in the history")
    last = t[after][-1]
    final = after & (t >= last - window)
    before = (t < t_star) & (t >= t_star - window)
    states = contact_states(rel, b, depth)
    out = {k: [] for k in ("peak_force_ratio", "impacts", "drive_side_returns", "settle_time_s",
                           "arrival_time_s", "motion_before", "motion_after")}
    for j in range(rel.shape[1]):
        # include the last sample before t* so that a contact change at t* is seen
        i0 = max(int(np.argmax(after)) - 1, 0)
        sl = slice(i0, int(np.nonzero(after)[0][-1]) + 1)
        sj, tj = states[sl, j], t[sl]
        hits = impact_times(sj, tj)
        hits = hits[hits >= t_star]
        arrivals = impact_times(sj, tj, flank=new_sign)
        arrivals = arrivals[arrivals >= t_star]
        if arrivals.size:
            first = arrivals[0]
            returns = flank_switches(sj[tj >= first], old_sign)
            arrival = float(first - t_star)
        else:
            returns, arrival = 0, None
        off = after & (states[:, j] != new_sign)
        if np.any(off & final):
            settle = None
        elif np.any(off):
            settle = float(t[off][-1] - t_star)
        else:
            settle = 0.0
        out["impacts"].append(int(hits.size))
        out["drive_side_returns"].append(returns)
        out["settle_time_s"].append(settle)
        out["arrival_time_s"].append(arrival)
        out["peak_force_ratio"].append(float(np.max(np.abs(force[after, j])) / ref[j]))
    mb = motion_type(jnp.asarray(old_sign * rel), jnp.asarray(b), jnp.asarray(before), depth) \
        if np.any(before) else None
    ma = motion_type(jnp.asarray(new_sign * rel), jnp.asarray(b), jnp.asarray(final), depth)
    out["motion_before"] = [MOTION_NAMES[int(i)] for i in np.asarray(mb)] if mb is not None else [None] * rel.shape[1]
    out["motion_after"] = [MOTION_NAMES[int(i)] for i in np.asarray(ma)]
    q = np.asarray(history.q)
    col = driveline_column(history, driveline)
    if col is not None:            # the load shaft's twist (the paper's driveline xi)
        f = dominant_frequency(q[after, col], float(t[1] - t[0]))
        out["xi_dominant_hz"] = f if np.isfinite(f) else None     # None: none resolved
    else:
        out["xi_dominant_hz"] = None
    return out


def transient_metrics(result: TransientResult, *, depth: float = GRAZING_DEPTH,
                      window: float | None = None) -> dict:
    """Metrics of a :class:`TransientResult` (see :func:`reversal_metrics`).

    Returns the first reversal's metrics at the top level, and when the scenario has
    two reversals also ``"reversals"``: the list of both, each over the time up to
    the next reversal (or the end of the record).
    """
    h = result.history
    t_end = float(h.t[-1] + (h.t[1] - h.t[0]))   # the window includes the last sample
    per = [reversal_metrics(h, ts, te, so, sn, result.reference_force, depth=depth, window=window,
                            driveline=result.driveline)
           for ts, te, so, sn in result.scenario.phases(t_end)]
    out = dict(per[0])
    if len(per) > 1:
        out["reversals"] = per
    return out


JSON_KEYS = ("peak_force_ratio", "impacts", "drive_side_returns", "settle_time_s", "xi_dominant_hz",
             "motion_before", "motion_after")
