"""The figure of one simulated run (``jaxgear simulate --out``): per mesh, the deflection past
the backlash over the whole run and over its last mesh cycles, the mesh force, and the
spectrum.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..analysis.signals import dominant_frequency
from ..analysis.spectrum_lines import lowest_strong_line_hz, spectrum, spectrum_limit_hz
from .labels import mesh_marks, mesh_names_of, mesh_text, panel_letter, paper_notation
from .layout import legend_outside, mesh_grid


def _envelope(t, y, bins=600):
    """(t, min, max) of ``y`` over ``bins`` equal slices of the samples: a band that
    draws a fast oscillation over a long run without aliasing."""
    n = y.size
    if n <= 2 * bins:
        return t, y, y
    edges = np.linspace(0, n, bins + 1).astype(int)
    lo = np.minimum.reduceat(y, edges[:-1])
    hi = np.maximum.reduceat(y, edges[:-1])
    tc = t[(edges[:-1] + edges[1:]) // 2]
    return tc, lo, hi


def _dominant_hz(x, dt):
    """Frequency (Hz) of the strongest line of ``x``
    (:func:`jaxgear.analysis.signals.dominant_frequency`), 0 where none is resolved."""
    f = dominant_frequency(x, dt)
    return f if np.isfinite(f) else 0.0


def _backlash_lines(ax, b_um, lo, hi, *, labelled=True):
    """Dashed lines at the flanks of a deflection d = q - b (um): d = 0 (the drive flank,
    q = b) and d = -2b (the coast flank, q = -b), where they lie within one data span
    of [lo, hi] (so that drawing them keeps the motion readable); returns the list of
    the levels not drawn."""
    span = max(hi - lo, 1e-12)
    off = []
    for y, name in ((0.0, "drive flank (q = +b)"), (-2.0 * b_um, "coast flank (q = -b)")):
        if lo - span <= y <= hi + span:
            ax.axhline(y, color="k", ls="--" if y == 0 else "-.", lw=0.8,
                       label=(name if labelled else "_nolegend_"))
        else:
            off.append(y)
    return off


def time_history_figure(history, title: str = "", start: float | None = None, *,
                        mesh_frequencies_hz=None, cycles: float = 5.0):
    """A simulated run, one column of four panels per mesh (at most three columns, further
    meshes in further rows, :func:`mesh_grid`): (a) the tooth deflection past the backlash
    d_j = q_j - b_j (um; > 0 on the drive flank, F_j = k_j d_j there) over the whole run,
    (b) d_j and (c) the mesh force F_j (kN) over its last ``cycles`` mesh cycles, (d) the
    amplitude spectrum of q_j (um, log scale) over t >= ``start``.

    The whole run is drawn as a min-max envelope (hundreds of mesh cycles would fill a
    panel otherwise); the zoomed window is shaded on it. The flanks d_j = 0 (q_j = b_j)
    and d_j = -2 b_j (q_j = -b_j; docs/model.md, "Backlash", Eq. (4); exact for q_j - e_j,
    within e_j < 0.05 um for q_j) are drawn as dashed lines where they lie within one data
    span of the motion, else named in the panel title as off scale.

    Args:
        history: a :class:`jaxgear.TimeHistory` (``t`` s, ``q`` m, ``force`` N,
            ``half_backlash`` m, ``mean_force`` N).
        start: the spectrum uses t >= start (s); default the second half.
        mesh_frequencies_hz: f_mj = Z_j Omega_j / 60 (Hz), one per mesh (for the
            paper's train ``np.asarray(system.mesh_orders) * rpm / 60``). They set the
            zoom (``cycles`` periods of f_mj) and the spectrum's range (3.5 x the
            highest, :func:`spectrum_limit_hz`) and are marked on the spectrum; if
            not given, the strongest line of each F_j (:func:`jaxgear.analysis.signals.dominant_frequency`)
            and the spectrum's content are used instead.
        cycles: mesh cycles in the zoomed panels.

    Meshes are labelled as the train names them (``history.names``; :func:`mesh_text`):
    ``q1``, ``F1`` for meshes named m1, m2 as in the paper, else by name.
    """
    t = np.asarray(history.t, float)
    q = np.asarray(history.q, float)
    f = np.asarray(history.force, float)
    b = np.asarray(history.half_backlash, float)
    fbar = np.asarray(history.mean_force, float)
    if start is None:
        start = t[0] + 0.5 * (t[-1] - t[0])
    dt = float(t[1] - t[0])
    nm = b.shape[0]
    m = t >= start
    fm = None if mesh_frequencies_hz is None else np.atleast_1d(np.asarray(mesh_frequencies_hz, float))
    if fm is not None and fm.size != nm:
        raise ValueError(f"mesh_frequencies_hz has {fm.size} entries for {nm} meshes")
    spectra = [spectrum(q[m, j], dt) for j in range(nm)]
    fr = spectra[0][0]
    amps = np.stack([a for _, a in spectra], axis=1) * 1e6
    fmax = spectrum_limit_hz(fr, amps, fm)
    fj = fm if fm is not None else np.array([_dominant_hz(f[m, j], dt) for j in range(nm)])
    if fm is not None:
        f_slow = float(np.min(fm[fm > 0])) if np.any(fm > 0) else 1.0 / (t[-1] - t[0])
    else:                                    # the lowest strong line of the q spectra
        f_slow = lowest_strong_line_hz(fr, amps, 0.1)
        f_slow = 1.0 / (t[-1] - t[0]) if f_slow is None else f_slow
    bins = int(np.clip((t[-1] - t[0]) * f_slow / 2.0, 50, 600))   # each slice >= 2 slow cycles
    names = mesh_names_of(history, nm)
    marks = [] if fm is None else mesh_marks(fm, names)
    ncols, groups = mesh_grid(nm)
    fig, grid = plt.subplots(4 * groups, ncols, figsize=(5.5 * ncols, 11 * groups), constrained_layout=True,
                             squeeze=False)
    for a in grid.flat:
        a.set_visible(False)
    for j in range(nm):
        ax = grid[4 * (j // ncols):4 * (j // ncols) + 4, j % ncols]    # mesh j's four panels
        for a in ax:
            a.set_visible(True)
        tag = "" if nm == 1 else str(j + 1)
        bj = b[j] * 1e6
        qj = q[:, j] * 1e6 - bj                 # d_j = q_j - b_j (um)
        span = min(cycles / fj[j] if fj[j] > 0 else np.inf, t[-1] - t[0])
        z = t >= t[-1] - max(span, 20 * dt)
        t0 = t[z][0]
        # (a) the whole run
        a = ax[0]
        tc, lo, hi = _envelope(t, qj, bins)
        a.fill_between(tc, lo, hi, color="C0", lw=0.4, alpha=0.8)
        a.axvspan(t0, t[-1], color="0.85", zorder=0)
        off = _backlash_lines(a, bj, qj.min(), qj.max())
        note = ""
        if off:
            note = ("; flanks" if len(off) == 2 else ("; drive flank" if off[0] == 0 else "; coast flank"))
            note += " off scale (" + ", ".join(f"{y:.4g}" for y in off) + " um)"
        a.set_title(f"{panel_letter(0, 4, tag)} whole run (min-max envelope), zoom shaded{note}", loc="left",
                    fontsize=8)
        a.set_ylabel(mesh_text(names, j, "q{j} - b{j} (um)"))
        a.set_xlabel("t (s)")
        legend_outside(a)
        # (b) deflection over the last cycles
        tz = (t[z] - t0) * 1e3
        a = ax[1]
        a.plot(tz, qj[z], lw=0.9, color="C0")
        _backlash_lines(a, bj, qj[z].min(), qj[z].max())
        strongest = "F" if not paper_notation(names, j) else f"F{j + 1}"
        a.set_title(f"{panel_letter(1, 4, tag)} last {span * fj[j]:.3g} "
                    + ("mesh cycles" if fm is not None else "cycles")
                    + (f" ({fj[j]:.5g} Hz" + (")" if fm is not None else f", the strongest line of {strongest})")
                       if fj[j] > 0 else f" (no line of {strongest} resolved)"),
                    loc="left", fontsize=8)
        a.set_ylabel(mesh_text(names, j, "q{j} - b{j} (um)"))
        a.set_xlabel(f"t - {t0:.4g} s (ms)")
        legend_outside(a)
        # (c) force over the last cycles
        a = ax[2]
        a.plot(tz, f[z, j] / 1e3, lw=0.9, color="C1")
        a.axhline(fbar[j] / 1e3, color="k", ls=":", lw=0.8,
                  label=("Fbar" if not paper_notation(names, j) else f"Fbar{j + 1}") + " (static)")
        a.set_title(panel_letter(2, 4, tag), loc="left", fontsize=8)
        a.set_ylabel(mesh_text(names, j, "F{j} (kN)"))
        a.set_xlabel(f"t - {t0:.4g} s (ms)")
        legend_outside(a)
        # (d) spectrum; the mesh frequencies lie in the left 1/3.5 of the axis, the
        # title on the right
        a = ax[3]
        keep = fr <= fmax
        aj = amps[keep, j]
        a.semilogy(fr[keep] / 1e3, np.maximum(aj, 1e-30), lw=0.8, color="C2")
        top = float(aj.max()) if aj.size and aj.max() > 0 else 1.0
        a.set_ylim(top * 1e-4, top * 2.0)
        a.set_xlim(0, fmax / 1e3)
        for fk, lab in marks:
            a.axvline(fk / 1e3, color="0.4", ls=":", lw=0.8, label=lab)
            a.text(fk / 1e3, 1.01, lab, transform=a.get_xaxis_transform(), ha="center",
                   va="bottom", fontsize=7, color="0.3")
        a.set_title(f"{panel_letter(3, 4, tag)} spectrum of t >= {start:.4g} s", loc="right", fontsize=8)
        a.set_xlabel("frequency (kHz)")
        a.set_ylabel(mesh_text(names, j, "|q{j}| (um)"))
    if title:
        fig.suptitle(title)
    return fig
