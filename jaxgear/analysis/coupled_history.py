"""The bearing forces of a time history of a coupled train: their mean, rms and spectrum.

A :func:`jaxgear.simulate` run of a :class:`jaxgear.model.coupled.CoupledTrain` reports,
after the mesh deflections, each bearing's force on the housing in x, y and z (N; the rows
named ``bearing.NAME.x`` ... in ``history.names``, :mod:`jaxgear.model.coupled.form`).
:func:`bearing_force_spectrum` reads them over the steady part of the record
(``t >= start``, default the second half) and gives per bearing and direction

* the mean (N) and the rms about it (N);
* the amplitude spectrum ``A(f) = 2 |sum_i w_i F_i exp(-2 pi i f t_i)| / sum_i w_i``
  with Hann weights ``w_i = sin^2(pi i / N)`` (N): a line of amplitude A, a force
  ``A cos(2 pi f t + phi)``, reads A on its bin (between bins up to 15 % less:
  :meth:`BearingSpectrum.line` corrects for that);
* the orders ``f 60 / rpm`` per motor revolution, so the lines of the torque ripple (Ze)
  and the mesh orders read as on the Campbell diagram.

Numerics only: no files, plots or printing. SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._errors import ParameterError
from .coupled_response import FORCE_DIRECTIONS


@dataclass(frozen=True)
class BearingSpectrum:
    """Bearing forces of a steady record (module docstring).

    Attributes:
        bearings: names, in the train's order.
        rpm: the motor speed of the record (rev/min).
        frequencies_hz: the spectrum's frequencies (Hz), shape (F,).
        orders: the same per motor revolution, ``f 60 / rpm``, shape (F,).
        amplitude: one-sided amplitude (N), shape (F, bearings, 3) over x, y, z.
        mean, rms: (bearings, 3) (N): mean and rms about it over the steady part.
        duration_s: the length of the steady part analysed (s).
    """

    bearings: tuple
    rpm: float
    frequencies_hz: np.ndarray
    orders: np.ndarray
    amplitude: np.ndarray
    mean: np.ndarray
    rms: np.ndarray
    duration_s: float

    def line(self, order: float, bearing: str, direction: str = "y") -> tuple[float, float]:
        """(frequency Hz, amplitude N) of the spectral line nearest to ``order`` (per motor
        revolution) in ``bearing``'s ``direction``: the largest bin within one bin of
        ``order rpm / 60``, its offset p from the bin by parabolic interpolation of the log
        amplitudes, and the amplitude divided by the Hann window's response there,
        ``sinc(p) / (1 - p^2)`` (so that a line between bins reads its own amplitude)."""
        if bearing not in self.bearings:
            raise ParameterError(f"bearing = {bearing!r}: not one of {', '.join(self.bearings)}")
        if direction not in FORCE_DIRECTIONS:
            raise ParameterError(f"direction = {direction!r}: one of x, y, z")
        a = self.amplitude[:, self.bearings.index(bearing), FORCE_DIRECTIONS.index(direction)]
        df = float(self.frequencies_hz[1] - self.frequencies_hz[0])
        k0 = int(round(order * self.rpm / 60.0 / df))
        lo, hi = max(k0 - 1, 1), min(k0 + 2, a.size - 1)
        if lo >= hi:
            raise ParameterError(f"order = {order}: at {order * self.rpm / 60.0:g} Hz, outside the"
                                 f" spectrum (0-{self.frequencies_hz[-1]:g} Hz)")
        k = lo + int(np.argmax(a[lo:hi]))
        if min(a[k - 1:k + 2]) <= 0:
            return float(self.frequencies_hz[k]), float(a[k])
        la, lb, lc = np.log(a[k - 1:k + 2])
        p = float(np.clip(0.5 * (la - lc) / (la - 2 * lb + lc), -0.5, 0.5))
        lobe = np.sinc(p) / (1.0 - p * p)
        return float(self.frequencies_hz[k] + p * df), float(a[k] / lobe)

    def to_dict(self, top: int = 5) -> dict:
        """JSON form: the mean and rms per bearing as [x, y, z] (N), and each bearing's and
        direction's ``top`` largest lines (local maxima of the spectrum) with frequency
        (Hz), order and amplitude (N)."""
        lines = {}
        for i, b in enumerate(self.bearings):
            lines[b] = {}
            for d, name in enumerate(FORCE_DIRECTIONS):
                a = self.amplitude[:, i, d]
                pk = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
                pk = pk[np.argsort(a[pk])[::-1][:top]]
                lines[b][name] = [{"frequency_hz": float(self.frequencies_hz[k]), "order": float(self.orders[k]),
                                   "amplitude_n": float(a[k])} for k in sorted(pk)]
        return {"rpm": self.rpm, "duration_s": self.duration_s, "directions": list(FORCE_DIRECTIONS),
                "bearing_force_mean_n": {b: self.mean[i].tolist() for i, b in enumerate(self.bearings)},
                "bearing_force_rms_n": {b: self.rms[i].tolist() for i, b in enumerate(self.bearings)},
                "bearing_force_lines": lines}


def bearing_forces(history, train) -> np.ndarray:
    """Each bearing's force on the housing (N) per sample, shape (samples, bearings, 3)
    over x, y, z: the rows of ``history.q`` after the meshes (module docstring)."""
    names = tuple(history.names)
    grounded = train.load_shaft is not None and train.load_shaft in names    # a general-model run
    want = train.coordinate_names(grounded)
    if names != want:
        raise ParameterError(f"this history's rows {names[:4]}... are not those of {train.name}'s"
                             " coupled form: give the train it was run on")
    q = np.asarray(history.q)[:, train.bearing_rows(grounded)]
    return q.reshape(q.shape[0], -1, 3)


def bearing_force_spectrum(history, train, start: float | None = None) -> BearingSpectrum:
    """:class:`BearingSpectrum` of the bearing forces in ``history`` (a :func:`jaxgear.simulate`
    record of the coupled ``train``) over ``t >= start`` (s; default the second half)."""
    t = np.asarray(history.t)
    if start is None:
        start = float(t[0] + 0.5 * (t[-1] - t[0]))
    keep = t >= start
    if int(np.sum(keep)) < 16:
        raise ParameterError(f"start = {start} s leaves {int(np.sum(keep))} samples of the record"
                             f" ({t[0]:g}-{t[-1]:g} s): at least 16 are needed for a spectrum")
    f = bearing_forces(history, train)[keep]
    n = f.shape[0]
    dt = float(t[1] - t[0])
    mean = f.mean(axis=0)
    rms = np.sqrt(np.mean((f - mean) ** 2, axis=0))
    w = np.sin(np.pi * np.arange(n) / n) ** 2
    spec = np.fft.rfft((f - mean) * w[:, None, None], axis=0)
    amp = 2.0 * np.abs(spec) / w.sum()
    freqs = np.fft.rfftfreq(n, dt)
    return BearingSpectrum(bearings=tuple(b.name for b in train.bearings), rpm=float(history.rpm),
                           frequencies_hz=freqs, orders=freqs * 60.0 / float(history.rpm), amplitude=amp,
                           mean=mean, rms=rms, duration_s=float(t[keep][-1] - t[keep][0]))


def transient_bearing_loads(result, train) -> dict:
    """What a drive-regen transient (:func:`jaxgear.run_transient` on a coupled ``train``,
    the general model) does to the bearings: per bearing, the force on the housing (N,
    [x, y, z]) as the mean over the steady run before the first reversal, the largest
    |force| after it, and the largest radial force sqrt(x^2 + y^2) after it over the
    radial force before (the clunk's overload factor on the bearing).

    Returns a dict of JSON-ready lists (``bearing_force_before_n``, ``bearing_force_peak_n``:
    {bearing: [x, y, z]}; ``bearing_radial_peak_ratio``: {bearing: ratio}).
    """
    h = result.history
    t = np.asarray(h.t)
    f = bearing_forces(h, train)
    t_star = float(result.scenario.times[0])
    before, after = t < t_star, t >= t_star
    if not np.any(before) or not np.any(after):
        raise ParameterError(f"the record ({t[0]:g}-{t[-1]:g} s) must hold samples before and after"
                             f" t* = {t_star:g} s")
    mean = f[before].mean(axis=0)
    peak = np.max(np.abs(f[after]), axis=0)
    radial0 = np.hypot(mean[:, 0], mean[:, 1])
    radial = np.max(np.hypot(f[after][:, :, 0], f[after][:, :, 1]), axis=0)
    names = [b.name for b in train.bearings]
    return {"bearing_force_before_n": {b: mean[i].tolist() for i, b in enumerate(names)},
            "bearing_force_peak_n": {b: peak[i].tolist() for i, b in enumerate(names)},
            "bearing_radial_peak_ratio": {b: float(radial[i] / radial0[i]) if radial0[i] > 0 else None
                                          for i, b in enumerate(names)}}
