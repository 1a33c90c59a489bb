"""Signals of a transient history: contact states with hysteresis, impact instants, flank
switches, the dominant frequency and a short-time spectrum (NumPy, SI units)."""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError, check_positive
from .metrics import GRAZING_DEPTH


def contact_states(relative, half_backlash, depth: float = GRAZING_DEPTH) -> np.ndarray:
    """Contact state per sample and mesh with hysteresis: +1 drive, 0 backlash, -1 coast.

    A sample is +1 if ``q - e > b + depth``, -1 if ``q - e < -b - depth``, 0 if
    ``|q - e| < b - depth``; inside the +-depth bands about a boundary it keeps the
    previous state (leading band samples count as touching that flank). Excursions that stay
    within ``depth`` of a boundary therefore never change the state.

    Args:
        relative: q_j - e_j (m), shape (N, 2) (or (N,)).
        half_backlash: b_j (m), shape (2,) (or scalar).
        depth: hysteresis half-width (m), >= 0.
    """
    x = np.asarray(relative, float)
    b = np.asarray(half_backlash, float)
    if depth < 0 or not math.isfinite(depth):
        raise ParameterError(f"depth = {depth!r} m: must be finite and non-negative")
    one = x.ndim == 1
    if one:
        x = x[:, None]
        b = np.atleast_1d(b)
    st = np.full(x.shape, 2, dtype=np.int8)   # 2: undetermined (inside a band)
    st[x > b + depth] = 1
    st[x < -b - depth] = -1
    st[np.abs(x) < b - depth] = 0
    nearest = np.where(x > 0, 1, -1).astype(np.int8)   # a band sample touches that flank
    out = np.empty_like(st)
    for j in range(x.shape[1]):
        col = st[:, j]
        known = col != 2
        idx = np.where(known, np.arange(col.size), 0)
        np.maximum.accumulate(idx, out=idx)
        filled = col[idx]
        before_first = ~np.maximum.accumulate(known)
        filled[before_first] = nearest[before_first, j]
        out[:, j] = filled
    return out[:, 0] if one else out


def impact_times(states, t, flank: int | None = None) -> np.ndarray:
    """Times (s) of the entries into contact (impacts) in a state sequence of
    :func:`contact_states` for one mesh: state 0 followed by +-1 (or ``flank`` only).
    Returns the time of the first sample in contact."""
    s = np.asarray(states)
    t = np.asarray(t)
    prev, cur = s[:-1], s[1:]
    hit = (cur != 0) & (cur != prev)
    if flank is not None:
        hit &= cur == flank
    return t[1:][hit]


def flank_switches(states, flank: int) -> int:
    """Number of times a state sequence of :func:`contact_states` (one mesh) arrives on
    ``flank`` having last touched the other flank: the visits to ``flank``, however
    many impacts (rattle) each visit holds. After the first arrival on the new flank
    these are the double-sided impact cycles."""
    s = np.asarray(states)
    touched = s[s != 0]
    if touched.size < 2:
        return 0
    return int(np.sum((touched[1:] == flank) & (touched[:-1] == -flank)))


def dominant_frequency(x, dt: float, *, pad: int = 8) -> float:
    """Frequency (Hz) of the largest peak of the Hann-windowed amplitude spectrum of x
    (mean and linear trend removed, zero-padded ``pad`` times, parabolic peak
    interpolation); NaN when that peak lies below two cycles of the record (f < 2 / T):
    no oscillation is resolved there (an overdamped decay after the reversal put its
    peak at 0.96 Hz in a 0.4 s record, whose resolution is 2.5 Hz)."""
    x = np.asarray(x, float)
    if x.size < 8:
        return float("nan")
    n = np.arange(x.size)
    x = x - np.polyval(np.polyfit(n, x, 1), n)
    nfft = int(2 ** math.ceil(math.log2(x.size * pad)))
    amp = np.abs(np.fft.rfft(x * np.hanning(x.size), nfft))
    k = int(np.argmax(amp[1:])) + 1
    if 1 <= k < amp.size - 1:
        a, b_, c = np.log(amp[k - 1:k + 2] + 1e-300)
        den = a - 2 * b_ + c
        k = k + (0.5 * (a - c) / den if den != 0 else 0.0)
    f = float(k / (nfft * dt))
    return f if f >= 2.0 / (x.size * dt) else float("nan")


def spectrogram(x, dt: float, *, window_s: float, overlap: float = 0.75):
    """Short-time amplitude spectrum of x (Hann windows of ``window_s`` s).

    Returns (times s: window centres, frequencies Hz, amplitudes (n_freq, n_time) in
    the unit of x, a pure sine of amplitude A showing a peak close to A).
    """
    x = np.asarray(x, float)
    check_positive("window_s", window_s, "s")
    if not 0 <= overlap < 1:
        raise ParameterError(f"overlap = {overlap!r}: must be in [0, 1)")
    n = max(int(round(window_s / dt)), 8)
    if x.size < n:
        raise ParameterError(f"window_s = {window_s!r} s is longer than the signal ({x.size * dt:g} s)")
    hop = max(int(n * (1 - overlap)), 1)
    starts = np.arange(0, x.size - n + 1, hop)
    w = np.hanning(n)
    frames = np.stack([x[s:s + n] - x[s:s + n].mean() for s in starts]) * w
    amp = np.abs(np.fft.rfft(frames, axis=1)).T * 2.0 / w.sum()
    return (starts + n / 2) * dt, np.fft.rfftfreq(n, dt), amp
