"""Figures in the paper's style. Each function takes finished results, returns a Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .output import spectrum  # noqa: E402


def time_history_figure(history, title: str = "", start: float | None = None):
    """q_j/b_j with the backlash boundaries, mesh forces, and the spectrum of q1.

    Args:
        history: a :class:`jaxgear.TimeHistory` (one column of panels per mesh).
        start: the spectrum uses t >= start (s); default the second half.
    """
    t = np.asarray(history.t)
    q = np.asarray(history.q)
    f = np.asarray(history.force)
    b = np.asarray(history.half_backlash)
    if start is None:
        start = t[0] + 0.5 * (t[-1] - t[0])
    nm = b.shape[0]
    fig, ax = plt.subplots(3, nm, figsize=(5.5 * nm, 8), constrained_layout=True, squeeze=False)
    for j in range(nm):
        a = ax[0, j]
        a.plot(t, q[:, j] / b[j], lw=0.6)
        for y in (-1, 1):
            a.axhline(y, color="k", ls="--", lw=0.8)
        a.set_ylabel(f"q{j + 1} / b{j + 1}")
        a.set_xlabel("t (s)")
        a = ax[1, j]
        a.plot(t, f[:, j] / 1e3, lw=0.6, color="C1")
        a.axhline(np.asarray(history.mean_force)[j] / 1e3, color="k", ls=":", lw=0.8)
        a.set_ylabel(f"F{j + 1} (kN)")
        a.set_xlabel("t (s)")
        m = t >= start
        fr, amp = spectrum(q[m, j], t[1] - t[0])
        a = ax[2, j]
        a.plot(fr / 1e3, amp * 1e6, lw=0.7, color="C2")
        a.set_xlim(0, min(fr[-1], 25e3) / 1e3)
        a.set_xlabel("frequency (kHz)")
        a.set_ylabel(f"|q{j + 1}| (um)")
    if title:
        fig.suptitle(title)
    return fig


def resonance_speeds(frequencies_hz, orders: dict, rpm_range):
    """Speeds (rev/min) where an excitation order meets a natural frequency.

    ``orders`` maps a label (``"fe"``, ``"fm1"``) to an order per revolution; returns
    a list of (rpm, "fe = fn1") within ``rpm_range``.
    """
    lo, hi = rpm_range
    out = []
    for name, order in orders.items():
        for i, f in enumerate(np.asarray(frequencies_hz)):
            r = 60.0 * f / order
            if lo <= r <= hi:
                out.append((r, f"{name} = fn{i + 1}"))
    return out


def sweep_figure(curves, resonances=(), title: str = "", coordinates=(0, 1), *, headroom: float = 0.0,
                 ylabels=None):
    """Forced-response curves in the style of the paper's Fig. 2: rms q_j against speed.

    Args:
        curves: list of (label, Branch, matplotlib style dict); a Branch's ``rms`` is
            in m and is drawn in um against krpm.
        resonances: (rpm, label) pairs drawn as dashed vertical lines.
        coordinates: which rms columns to draw (0: q1, 1: q2).
        headroom: extra room above the curves, as a fraction of the axis height
            (0: matplotlib's limits), so that the resonance labels clear the peaks.
        ylabels: axis labels, one per coordinate (default ``"q<j> rms (um)"``).
    """
    fig, axes = plt.subplots(len(coordinates), 1, figsize=(8, 3.2 * len(coordinates)),
                             sharex=True, constrained_layout=True, squeeze=False)
    for a, j in zip(axes[:, 0], coordinates):
        for label, br, style in curves:
            a.plot(br.rpm / 1e3, br.rms[:, j] * 1e6, label=label, **style)
        ymax = a.get_ylim()[1]
        if headroom:
            ymax *= 1.0 + headroom
            a.set_ylim(top=ymax)
        for r, lab in resonances:
            a.axvline(r / 1e3, color="0.4", ls="--", lw=0.7)
            a.text(r / 1e3, ymax * 0.97, lab, rotation=90, va="top", ha="right", fontsize=7,
                   color="0.3")
        a.set_ylabel(f"q{j + 1} rms (um)" if ylabels is None else ylabels[list(coordinates).index(j)])
        a.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("input speed (krpm)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    return fig


def updown_style(color="C0", marker_up="^", marker_down="v"):
    """Line styles for an up sweep and a down sweep of one case."""
    return ({"color": color, "lw": 1.0, "marker": marker_up, "ms": 3, "markevery": 4},
            {"color": color, "lw": 1.0, "ls": ":", "marker": marker_down, "ms": 3, "markevery": 4})


def waterfall_figure(rpm, freqs_hz, amps, title="", marks=()):
    """Spectra of q1 over speed as an image (speed vs frequency, colour = amplitude um)."""
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    extent = [freqs_hz[0] / 1e3, freqs_hz[-1] / 1e3, rpm[0] / 1e3, rpm[-1] / 1e3]
    im = ax.imshow(np.asarray(amps) * 1e6, aspect="auto", origin="lower", extent=extent,
                   cmap="viridis", interpolation="nearest")
    for f, lab in marks:
        ax.axvline(f / 1e3, color="w", ls="--", lw=0.6)
    fig.colorbar(im, ax=ax, label="|q1| (um)")
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("input speed (krpm)")
    if title:
        ax.set_title(title)
    return fig


def _spread(pos, gap, lo=0.0, hi=1.0):
    """Positions (in axes fraction) moved apart to at least ``gap``, kept in [lo, hi]
    where they fit; the order of ``pos`` is kept. Returns a list in the input order."""
    pos = np.asarray(pos, float)
    if pos.size == 0:
        return []
    order = np.argsort(pos, kind="stable")
    p = np.clip(pos[order], lo, hi)
    for i in range(1, p.size):                      # push up
        p[i] = max(p[i], p[i - 1] + gap)
    if p[-1] > hi:                                   # then back down from the top
        p[-1] = hi
        for i in range(p.size - 2, -1, -1):
            p[i] = min(p[i], p[i + 1] - gap)
    out = np.empty_like(p)
    out[order] = p
    return out.tolist()


_HARMONIC_STYLES = ("-", "--", ":", "-.")


def campbell_figure(result, title: str = ""):
    """Campbell diagram: order lines ``f = order rpm / 60``, natural frequencies, crossings.

    Args:
        result: a :class:`jaxgear.analysis.campbell.CampbellResult`.

    The frequency axis ends 25 % above the highest mode; each order line is labelled
    in the margin where it leaves the plot (top or right, joined by a thin leader),
    each mode on the right margin, so that no label sits on a curve. Crossings are
    circles; colours mark the source (mesh or ripple), line styles the harmonic.
    """
    from matplotlib.lines import Line2D

    lo, hi = result.rpm_range
    f = np.asarray(result.frequencies_hz, float)
    good = np.isfinite(f) & (f > 0)
    orders = list(result.orders)
    vals = np.array([o.order for o in orders], float)
    ytop = 1.25 * f[good].max() if good.any() else (vals.max() * hi / 60.0 if vals.size else 1.0)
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
        if y_end <= ytop:
            right.append((y_end, hi, y_end, o.label, c))
        else:
            r_exit = 60.0 * ytop / o.order
            if r_exit >= lo:
                top.append((r_exit, r_exit, ytop, o.label, c))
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
    ys = _spread([r[0] / ytop for r in right], 0.035)
    for (_, xd, yd, text, c), yl in zip(right, ys):
        ax.annotate(text, xy=(xd, yd), xycoords="data", xytext=(1.015, yl), textcoords="axes fraction",
                    va="center", ha="left", fontsize=8, color=c, annotation_clip=False,
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=c, shrinkA=0, shrinkB=0))
    xs = _spread([(t[0] - lo) / (hi - lo) for t in top], 0.026)
    for (_, xd, yd, text, c), xl in zip(top, xs):
        ax.annotate(text, xy=(xd, yd), xycoords="data", xytext=(xl, 1.015), textcoords="axes fraction",
                    va="bottom", ha="center", rotation=90, fontsize=8, color=c, annotation_clip=False,
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=c, shrinkA=0, shrinkB=0))
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.grid(alpha=0.25)
    handles = [Line2D([], [], color=colors[s], lw=1.5, label=("motor ripple" if s == "ripple" else f"mesh {s}"))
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
        ax.set_title(title, pad=42 if top else 6)
    return fig


def mode_shapes_figure(modes, title: str = ""):
    """One bar chart per mode: the body rotations (largest = 1) by body name.

    Args:
        modes: a :class:`jaxgear.Modes`; without body shapes the coordinate shapes
            (``modes.shapes`` by ``modes.names``) are drawn instead.
    """
    f = np.asarray(modes.frequencies_hz, float)
    z = np.asarray(modes.damping_ratios, float)
    if modes.body_shapes is not None:
        shapes, names, what = np.asarray(modes.body_shapes, float), list(modes.bodies), "body rotation (max = 1)"
    else:
        shapes, names, what = np.asarray(modes.shapes, float), list(modes.names), "shape (first = 1)"
    n = f.size
    ncols = min(n, 3)
    nrows = int(np.ceil(n / ncols))
    width = max(3.2, 0.55 * len(names) + 1.2)
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, 2.9 * nrows), squeeze=False,
                             constrained_layout=True)
    xpos = np.arange(len(names))
    lim = max(1.0, float(np.nanmax(np.abs(shapes)))) * 1.25 if shapes.size else 1.25
    for i, a in enumerate(axes.flat):
        if i >= n:
            a.set_visible(False)
            continue
        v = shapes[:, i]
        a.bar(xpos, v, color=np.where(v >= 0, "C0", "C3"), width=0.6)
        a.axhline(0, color="k", lw=0.7)
        for xx, vv in zip(xpos, v):
            a.text(xx, vv + (0.04 if vv >= 0 else -0.04) * lim, f"{vv:.3g}", ha="center",
                   va="bottom" if vv >= 0 else "top", fontsize=7)
        a.set_xticks(xpos)
        a.set_xticklabels(names, rotation=45 if len(names) > 6 else 0, ha="right" if len(names) > 6 else "center",
                          fontsize=8)
        a.set_ylim(-lim, lim)
        a.set_title(f"mode {i + 1}: {f[i]:.1f} Hz, zeta = {z[i]:.4f}", fontsize=9)
        a.grid(axis="y", alpha=0.3)
        if i % ncols == 0:
            a.set_ylabel(what, fontsize=8)
    if title:
        fig.suptitle(title)
    return fig
