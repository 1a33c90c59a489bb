"""The amplitude spectrum of a sampled signal (:func:`spectrum`) and how to read one
(frequencies Hz, amplitudes): its lowest strong line, and the top of the band that holds
its content.

Numbers only: the figure of a simulated run (:func:`jaxgear.plotting.time_history_figure`)
and the paper's point figures set their zoom and their frequency axes with these. The
frequency of a signal's strongest line is :func:`jaxgear.analysis.signals.dominant_frequency`
(one estimate for the whole package: the peak found between the bins, NaN below two
cycles of the record).
"""

from __future__ import annotations

import numpy as np


def spectrum(x, dt):
    """One-sided amplitude spectrum of ``x`` (mean removed, Hann window), sampled every
    ``dt`` s.

    Returns (frequencies Hz, amplitudes in the unit of x), scaled so that a pure
    sine of amplitude A shows a peak close to A.
    """
    x = np.asarray(x, float)
    x = x - x.mean()
    w = np.hanning(x.size)
    amp = np.abs(np.fft.rfft(x * w)) * 2.0 / w.sum()
    return np.fft.rfftfreq(x.size, dt), amp


def lowest_strong_line_hz(freqs_hz, amps, rel: float = 0.1):
    """The lowest frequency above 0 Hz (Hz) at which some spectrum reaches ``rel`` of its
    largest amplitude, or None where none does.

    Args:
        freqs_hz: the spectra's frequencies (Hz), shape (F,).
        amps: amplitudes, shape (F, K) for K spectra on the same frequencies.
        rel: the fraction of each spectrum's largest amplitude that counts as strong.
    """
    fr = np.asarray(freqs_hz)
    a = np.asarray(amps)
    strong = np.flatnonzero((a >= rel * a.max(axis=0)).any(axis=1) & (fr > 0))
    return float(fr[strong[0]]) if strong.size else None


def spectrum_limit_hz(freqs_hz, amps, mesh_frequencies_hz=None, *, factor: float = 3.5,
                      rel_floor: float = 1e-2):
    """Top of a spectrum's frequency axis (Hz), set by the excitation.

    Args:
        freqs_hz: the spectrum's frequencies (Hz), increasing; the last is taken as
            the Nyquist limit.
        amps: amplitudes, shape (F,) or (F, K) for K spectra drawn on the same scale.
        mesh_frequencies_hz: the mesh frequencies f_mj = Z_j Omega_j / 60 of the run
            (Hz; docs/model.md, "Excitations"). Given: the axis ends at ``factor`` x
            the highest (3.5 shows the third harmonic). Not given: 1.5 x the highest
            frequency whose amplitude reaches ``rel_floor`` of the largest of its
            spectrum.

    Returns the limit (Hz), never above the Nyquist limit and at least 10 bins.
    """
    fr = np.asarray(freqs_hz, float)
    a = np.asarray(amps, float).reshape(fr.size, -1)
    nyq = float(fr[-1])
    if mesh_frequencies_hz is not None and np.size(mesh_frequencies_hz):
        top = factor * float(np.max(mesh_frequencies_hz))
    else:
        peak = a.max(axis=0)
        big = [np.flatnonzero(a[:, k] >= rel_floor * peak[k])[-1] for k in range(a.shape[1]) if peak[k] > 0]
        top = 1.5 * float(fr[max(big)]) if big else nyq
    df = float(fr[1] - fr[0]) if fr.size > 1 else nyq
    return float(min(nyq, max(top, 10.0 * df)))


__all__ = ["lowest_strong_line_hz", "spectrum_limit_hz"]
