"""Reading an amplitude spectrum (frequencies Hz, amplitudes; e.g. :func:`jaxgear.output.spectrum`):
its strongest bin, its lowest strong line, and the top of the band that holds its content.

Numbers only: the figure of a simulated run (:func:`jaxgear.plotting.time_history_figure`)
and the paper's point figures set their zoom and their frequency axes with these.

Two estimates of "the" frequency of a signal exist, on purpose:

* :func:`peak_bin_hz`: the frequency of the spectrum's largest bin, to the bin spacing
  1 / T of a record of T s (no interpolation, no detrending): what a drawn spectrum
  shows as its highest line, so that a figure's title and its spectrum panel agree;
* :func:`jaxgear.analysis.transient.dominant_frequency`: the same peak found between the
  bins (linear trend removed, zero-padded, parabolic interpolation), NaN where it lies
  below two cycles of the record: a measured number (``xi_dominant_hz``).

On a 0.05 s record of a 1666.7 Hz sine the first gives 1660 Hz, the second 1666.7 Hz.
"""

from __future__ import annotations

import numpy as np


def peak_bin_hz(freqs_hz, amps) -> float:
    """Frequency (Hz) of the largest amplitude above the first bin (0 Hz) of a spectrum,
    to the bin spacing; 0.0 for a spectrum of one bin.

    Args:
        freqs_hz: the spectrum's frequencies (Hz), increasing from 0.
        amps: its amplitudes, shape (F,).
    """
    fr = np.asarray(freqs_hz)
    a = np.asarray(amps)
    return float(fr[1 + int(np.argmax(a[1:]))]) if fr.size > 1 else 0.0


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


__all__ = ["lowest_strong_line_hz", "peak_bin_hz", "spectrum_limit_hz"]
