"""Figures of speed sweeps: forced-response curves in the style of the paper's Fig. 2 with the
resonances marked (:func:`resonance_marks`), the line styles of an up and a down sweep, and
the waterfall of spectra over speed.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from ..analysis.campbell import crossings_in_range
from .labels import mesh_text, sweep_title
from .layout import legend_outside, spread_positions


def resonance_marks(frequencies_hz, orders: dict, rpm_range):
    """The resonances to mark on a sweep figure (its ``resonances``): where an excitation
    order meets a natural frequency inside the speed range.

    ``orders`` maps a label (``"fe"``, ``"fm1"``) to an order per revolution; returns
    a list of (rpm, "fe = fn1") with rpm_min <= rpm <= rpm_max (rev/min), by order, then by
    mode: the crossings of :func:`jaxgear.analysis.campbell.crossings_in_range`, labelled.
    """
    labels = list(orders)
    return [(rpm, f"{labels[k]} = fn{i + 1}")
            for k, i, rpm in crossings_in_range(frequencies_hz, list(orders.values()), rpm_range)]


#: The old name of :func:`resonance_marks` (``jaxgear.resonance_speeds`` is the speeds of a
#: system's modes, :func:`jaxgear.analysis.campbell.resonance_speeds`).
resonance_speeds = resonance_marks


def sweep_figure(curves, resonances=(), title: str = "", coordinates=(0, 1), *, headroom: float = 0.0,
                 ylabels=None, train=None, backlash=None):
    """Forced-response curves in the style of the paper's Fig. 2: rms q_j against speed.

    Args:
        curves: list of (label, Branch, matplotlib style dict); a Branch's ``rms`` is
            in m and is drawn in um against krpm.
        resonances: (rpm, label) pairs drawn as dashed vertical lines; the labels sit in
            the top margin, rotated and spread apart, each joined to its line by a
            leader, so that none lies on a curve or on another label.
        coordinates: which rms columns to draw (0: q1, 1: q2).
        headroom: extra room above the curves, as a fraction of the axis height.
        ylabels: axis labels, one per coordinate (default ``"q<j> rms (um)"`` for meshes
            named m<j> as in the paper, else ``"<name>: q rms (um)"`` by the names the
            first curve's Branch carries, :func:`mesh_text`).
        train: the gear train's name (``"A"``); added to the title unless it names it.
        backlash: the backlash law: ``"exact"``, ``"smooth"``, a force law or a model
            (see :func:`backlash_text`); added to the title.

    The legend sits beside the top panel, outside the data.
    """
    fig, axes = plt.subplots(len(coordinates), 1, figsize=(9, 3.2 * len(coordinates) + 0.6),
                             sharex=True, constrained_layout=True, squeeze=False)
    names = tuple(getattr(curves[0][1], "names", ()) or ()) if curves else ()
    for a, j in zip(axes[:, 0], coordinates):
        for label, br, style in curves:
            a.plot(np.asarray(br.rpm) / 1e3, np.asarray(br.rms)[:, j] * 1e6, label=label, **style)
        if headroom:
            a.set_ylim(top=a.get_ylim()[1] * (1.0 + headroom))
        a.set_ylabel(mesh_text(names, j, "q{j} rms (um)") if ylabels is None
                     else ylabels[list(coordinates).index(j)])
        a.grid(alpha=0.3)
    top = axes[0, 0]
    x0, x1 = top.get_xlim()
    shown = sorted((r / 1e3, lab) for r, lab in resonances if x0 <= r / 1e3 <= x1)
    for a in axes[:, 0]:
        for k, (x, _) in enumerate(shown):
            a.axvline(x, color="0.4", ls="--", lw=0.7,
                      label=("fe, fm_j = fn_i (resonance)" if k == 0 and a is top else "_nolegend_"))
        a.set_xlim(x0, x1)
    # a rotated 7 pt label is about 1.8 x 7 pt wide; the axes take at least 0.7 of the
    # figure's width beside the legend
    gap = 1.8 * 7 / 72 / (0.7 * fig.get_size_inches()[0])
    xs = spread_positions([(x - x0) / (x1 - x0) for x, _ in shown], gap)
    for (x, lab), xl in zip(shown, xs):
        top.annotate(lab, xy=(x, 1.0), xycoords=("data", "axes fraction"), xytext=(xl, 1.06),
                     textcoords="axes fraction", rotation=90, ha="center", va="bottom", fontsize=7,
                     color="0.3", annotation_clip=False,
                     arrowprops=dict(arrowstyle="-", lw=0.5, color="0.5", shrinkA=0, shrinkB=0))
    axes[-1, 0].set_xlabel("input speed (krpm)")
    legend_outside(top, loc="right", fontsize=8)
    full = sweep_title(title, train, backlash)
    if full:
        fig.suptitle(full)
    return fig


def updown_style(color="C0", marker_up="^", marker_down="v"):
    """Line styles for an up sweep and a down sweep of one case."""
    return ({"color": color, "lw": 1.0, "marker": marker_up, "ms": 3, "markevery": 4},
            {"color": color, "lw": 1.0, "ls": ":", "marker": marker_down, "ms": 3, "markevery": 4})


def waterfall_figure(rpm, freqs_hz, amps, title="", marks=(), *, floor: float = 1e-3):
    """Spectra of q1 over speed as an image: speed (krpm) against frequency (kHz),
    colour = amplitude (um) on a log scale from ``floor`` x the largest amplitude
    (matplotlib LogNorm; smaller amplitudes take the lowest colour).

    Args:
        rpm: speeds (rev/min), shape (S,); freqs_hz: frequencies (Hz), shape (F,).
        amps: amplitudes (m), shape (S, F).
        marks: (frequency Hz, label) pairs drawn as dashed verticals, labelled above.
    """
    a = np.asarray(amps, float) * 1e6
    vmax = float(a.max()) if a.size and a.max() > 0 else 1.0
    vmin = floor * vmax
    fig, ax = plt.subplots(figsize=(8, 4.2), constrained_layout=True)
    extent = [freqs_hz[0] / 1e3, freqs_hz[-1] / 1e3, rpm[0] / 1e3, rpm[-1] / 1e3]
    im = ax.imshow(np.clip(a, vmin, None), aspect="auto", origin="lower", extent=extent, cmap="viridis",
                   interpolation="nearest", norm=LogNorm(vmin=vmin, vmax=vmax))
    for k, (f, lab) in enumerate(marks):
        ax.axvline(f / 1e3, color="w", ls="--", lw=0.7, label=lab)
        ax.text(f / 1e3, 1.01, lab, transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                fontsize=8, color="0.2")
    fig.colorbar(im, ax=ax, label="|q1| (um), log scale")
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("input speed (krpm)")
    if title:
        ax.set_title(title, pad=14 if marks else 6)
    return fig
