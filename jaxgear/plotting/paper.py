"""Drawing the paper's figures that the other plotting modules do not draw: the steady
motion at one point of a sweep (Figs. 3, 4) and the long-period motion (Fig. 10).

:mod:`jaxgear.figures` runs the analyses and hands their numbers here (SI units in,
the axes in ms, um, kN and kHz).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..analysis.spectrum_lines import spectrum, spectrum_limit_hz
from .layout import legend_outside


def point_figure(runs, j, title):
    """One row per model: q_j/b_j over one revolution (with the backlash boundaries
    where the motion reaches them), the spectrum of q_j (um, up to 3.5 x the higher
    mesh frequency) and F_j (kN).

    ``runs``: one ``(model name, rpm (rev/min), t (s), q (m), F (N), system)`` per row, the
    recorded steady motion of that model."""
    fig, ax = plt.subplots(len(runs), 3, figsize=(13, 3.4 * len(runs)), constrained_layout=True,
                           squeeze=False)
    for row, (model, rpm, t, q, f, s) in zip(ax, runs):
        b = float(s.half_backlash[j])
        show = t <= 60.0 / rpm               # one revolution = 12 ripple periods at Ze = 12
        row[0].plot(t[show] * 1e3, q[show, j] / b, lw=0.7)
        lo = float(np.min(q[show, j] / b))
        drawn = False
        for y in (-1, 1):
            if y >= lo - 0.1:                # the coast boundary only when it is reached
                row[0].axhline(y, color="k", ls="--", lw=0.7,
                               label="_nolegend_" if drawn else "backlash (q = +-b)")
                drawn = True
        row[0].set_ylabel(f"{model.upper()}: q{j + 1}/b{j + 1}")
        row[0].set_xlabel("t (ms)")
        legend_outside(row[0])
        fr, a = spectrum(q[:, j], t[1] - t[0])
        fm = np.asarray(s.mesh_orders, float) * rpm / 60.0
        row[1].plot(fr / 1e3, a * 1e6, lw=0.8, color="C2")
        row[1].set_xlim(0, spectrum_limit_hz(fr, a, fm) / 1e3)
        for k, fk in enumerate(fm):
            row[1].text(fk / 1e3, 1.01, f"fm{k + 1}", transform=row[1].get_xaxis_transform(), ha="center",
                        va="bottom", fontsize=7, color="0.3")
            row[1].axvline(fk / 1e3, color="0.5", ls=":", lw=0.7, label=f"fm{k + 1}")
        row[1].set_xlabel("frequency (kHz)")
        row[1].set_ylabel(f"|q{j + 1}| (um)")
        row[2].plot(t[show] * 1e3, f[show, j] / 1e3, lw=0.7, color="C1")
        row[2].set_xlabel("t (ms)")
        row[2].set_ylabel(f"F{j + 1} (kN)")
    fig.suptitle(title)
    return fig


def long_period_figure(t, q, f, s, rpm, tau_f_revs):
    """Fig. 10: q1 (um) and F1 (kN) over the recorded fundamental period tau_f (``tau_f_revs``
    revolutions at ``rpm`` rev/min, t in s), and the spectrum of q1 up to 4 kHz."""
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), constrained_layout=True)
    ax[0].plot(t * 1e3, q[:, 0] * 1e6, lw=0.5)
    ax[0].set_ylabel("q1 (um)")
    ax[0].set_xlabel("t (ms)")
    ax[1].plot(t * 1e3, f[:, 0] / 1e3, lw=0.5, color="C1")
    ax[1].set_ylabel("F1 (kN)")
    ax[1].set_xlabel("t (ms)")
    fr, a = spectrum(q[:, 0], t[1] - t[0])
    ax[2].plot(fr / 1e3, a * 1e6, lw=0.7, color="C2")
    ax[2].set_xlim(0, 4)
    ax[2].set_xlabel("frequency (kHz)")
    ax[2].set_ylabel("|q1| (um)")
    fig.suptitle(f"Fig. 10: long-period motion, Ze = 8, {rpm:g} rpm; tau_f = {tau_f_revs:g} rev"
                 f" = {tau_f_revs * 8:g} ripple periods")
    return fig
