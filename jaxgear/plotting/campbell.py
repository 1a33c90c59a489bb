"""The Campbell diagram (``jaxgear campbell --out``): excitation order lines, natural
frequencies and their crossings, every label in the margins.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from .layout import spread_positions


_HARMONIC_STYLES = ("-", "--", ":", "-.")


def campbell_top_hz(frequencies_hz, orders, rpm_max: float, *, margin: float = 1.25,
                    squeeze: float = 4.0) -> float:
    """Top of a Campbell diagram's frequency axis (Hz), set by what it draws.

    The larger of ``margin`` x the highest natural frequency and the frequency of the
    flattest excitation line at ``rpm_max``, ``min(orders) rpm_max / 60``, so that the
    flattest line runs across the whole speed range instead of leaving the top early
    and an empty band beside it; the line's end is capped at ``squeeze`` x the highest
    mode so that the modes keep a readable share of the height. Without a mode: the
    steepest line's end.

    Args:
        frequencies_hz: the natural frequencies (Hz); NaN or <= 0 are ignored.
        orders: the excitation orders per motor revolution.
        rpm_max: the top of the speed range (rev/min).
    """
    f = np.asarray(frequencies_hz, float)
    f = f[np.isfinite(f) & (f > 0)]
    o = np.asarray(orders, float)
    o = o[np.isfinite(o) & (o > 0)]
    if not f.size:
        return float(o.max() * rpm_max / 60.0) if o.size else 1.0
    top = margin * float(f.max())
    if o.size:
        top = max(top, min(float(o.min()) * rpm_max / 60.0, squeeze * float(f.max())))
    return top


def campbell_figure(result, title: str = ""):
    """Campbell diagram: order lines ``f = order rpm / 60``, natural frequencies, crossings.

    Args:
        result: a :class:`jaxgear.analysis.campbell.CampbellResult`.

    The frequency axis is set by what is drawn (:func:`campbell_top_hz`): it reaches
    the flattest excitation line's frequency at the top speed, so that some line
    crosses the whole speed range, and 25 % above the highest mode. Meshes that share
    an order are one line (:func:`jaxgear.analysis.campbell.excitation_orders`). Each
    order line is labelled in the margin where it leaves the plot (top or right,
    joined by a thin leader; by its harmonic alone, ``x2``, where its source's name is
    long, the legend naming the source by colour), each mode on the right margin, so
    that no label sits on a curve. Crossings are circles; colours mark the source (mesh or ripple), line
    styles the harmonic.
    """
    lo, hi = result.rpm_range
    f = np.asarray(result.frequencies_hz, float)
    good = np.isfinite(f) & (f > 0)
    orders = list(result.orders)
    ytop = campbell_top_hz(f, [o.order for o in orders], hi)
    fig, ax = plt.subplots(figsize=(10, 6.2), constrained_layout=True)
    sources = list(dict.fromkeys(o.source for o in orders))
    colors = {s: f"C{i % 10}" for i, s in enumerate(sources)}
    x = np.array([lo, hi])
    right, top = [], []                                  # (data position, text, colour)
    for o in orders:
        c = colors[o.source]
        ls = _HARMONIC_STYLES[(o.harmonic - 1) % len(_HARMONIC_STYLES)]
        ax.plot(x, o.order * x / 60.0, color=c, ls=ls, lw=1.2)
        y_end = o.order * hi / 60.0
        # a long source name (meshes grouped) is in the legend, by colour; the margin says the harmonic
        text = o.label if len(o.source) <= 14 else f"x{o.harmonic}"
        if y_end <= ytop:
            right.append((y_end, hi, y_end, text, c))
        else:
            r_exit = 60.0 * ytop / o.order
            if r_exit >= lo:
                top.append((r_exit, r_exit, ytop, text, c))
    for i in np.flatnonzero(good):
        ax.axhline(f[i], color="0.55", ls="-", lw=2.2, alpha=0.6, zorder=1)
        right.append((f[i], hi, f[i], f"mode {i + 1}: {f[i]:.1f} Hz", "0.15"))
    cr = result.crossings
    if cr:
        ax.plot([c.rpm for c in cr], [c.frequency_hz for c in cr], "o", ms=7, mfc="none", mec="k",
                mew=1.3, zorder=5)
    ax.set_xlim(lo, hi)
    ax.set_ylim(0, ytop)
    # labels in the margins, spread so that they do not overlap
    ys = spread_positions([r[0] / ytop for r in right], 0.035)
    for (_, xd, yd, text, c), yl in zip(right, ys):
        ax.annotate(text, xy=(xd, yd), xycoords="data", xytext=(1.015, yl), textcoords="axes fraction",
                    va="center", ha="left", fontsize=8, color=c, annotation_clip=False,
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=c, shrinkA=0, shrinkB=0))
    xs = spread_positions([(t[0] - lo) / (hi - lo) for t in top], 0.026)
    for (_, xd, yd, text, c), xl in zip(top, xs):
        ax.annotate(text, xy=(xd, yd), xycoords="data", xytext=(xl, 1.015), textcoords="axes fraction",
                    va="bottom", ha="center", rotation=90, fontsize=8, color=c, annotation_clip=False,
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=c, shrinkA=0, shrinkB=0))
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.grid(alpha=0.25)
    count = {o.source: len(o.meshes) for o in orders}
    handles = [Line2D([], [], color=colors[s], lw=1.5,
                      label=("motor ripple" if s == "ripple" else f"mesh{'es' if count[s] > 1 else ''} {s}"))
               for s in sources]
    nh = max((o.harmonic for o in orders), default=1)
    handles += [Line2D([], [], color="0.4", ls=_HARMONIC_STYLES[(k - 1) % len(_HARMONIC_STYLES)], lw=1.2,
                       label=f"x{k}") for k in range(1, min(nh, len(_HARMONIC_STYLES)) + 1)]
    handles += [Line2D([], [], color="0.55", ls="-", lw=2.2, alpha=0.6, label="natural frequency"),
                Line2D([], [], ls="", marker="o", ms=7, mfc="none", mec="k", mew=1.3,
                       label=f"crossing ({len(cr)})")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=min(len(handles), 8),
              fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)                     # above the rotated labels, however long
    return fig
