"""Figures in the paper's style. Each function takes finished results, returns a Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .output import spectrum  # noqa: E402


def legend_outside(ax, loc="above", **kw):
    """A legend of ``ax`` placed outside the data area, so that it covers no curve.

    ``loc="above"``: in one row over the right end of the axes (the panel's title
    sits on the left); ``"right"``: beside the axes. Returns the Legend, or None when
    nothing in ``ax`` has a label.
    """
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    opts = dict(fontsize=7, frameon=False, handlelength=2.2, borderaxespad=0.2)
    if loc == "above":
        opts.update(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=len(handles), columnspacing=1.0)
    else:
        opts.update(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    opts.update(kw)
    return ax.legend(handles, labels, **opts)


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
    """Frequency (Hz) of the largest peak of the spectrum of ``x``."""
    fr, a = spectrum(x, dt)
    return float(fr[1 + int(np.argmax(a[1:]))]) if fr.size > 1 else 0.0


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
    """A simulated run, one column per mesh: (a) the tooth deflection past the backlash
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
            not given, the dominant frequency of each F_j and the spectrum's content
            are used instead.
        cycles: mesh cycles in the zoomed panels.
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
        strong = np.flatnonzero((amps >= 0.1 * amps.max(axis=0)).any(axis=1) & (fr > 0))
        f_slow = float(fr[strong[0]]) if strong.size else 1.0 / (t[-1] - t[0])
    bins = int(np.clip((t[-1] - t[0]) * f_slow / 2.0, 50, 600))   # each slice >= 2 slow cycles
    fig, ax = plt.subplots(4, nm, figsize=(5.5 * nm, 11), constrained_layout=True, squeeze=False)
    for j in range(nm):
        bj = b[j] * 1e6
        qj = q[:, j] * 1e6 - bj                 # d_j = q_j - b_j (um)
        span = min(cycles / fj[j] if fj[j] > 0 else np.inf, t[-1] - t[0])
        z = t >= t[-1] - max(span, 20 * dt)
        t0 = t[z][0]
        # (a) the whole run
        a = ax[0, j]
        tc, lo, hi = _envelope(t, qj, bins)
        a.fill_between(tc, lo, hi, color="C0", lw=0.4, alpha=0.8)
        a.axvspan(t0, t[-1], color="0.85", zorder=0)
        off = _backlash_lines(a, bj, qj.min(), qj.max())
        note = ""
        if off:
            note = ("; flanks" if len(off) == 2 else ("; drive flank" if off[0] == 0 else "; coast flank"))
            note += " off scale (" + ", ".join(f"{y:.4g}" for y in off) + " um)"
        a.set_title(f"(a{j + 1}) whole run (min-max envelope), zoom shaded{note}", loc="left", fontsize=8)
        a.set_ylabel(f"q{j + 1} - b{j + 1} (um)")
        a.set_xlabel("t (s)")
        legend_outside(a)
        # (b) deflection over the last cycles
        tz = (t[z] - t0) * 1e3
        a = ax[1, j]
        a.plot(tz, qj[z], lw=0.9, color="C0")
        _backlash_lines(a, bj, qj[z].min(), qj[z].max())
        a.set_title(f"(b{j + 1}) last {span * fj[j]:.3g} " + ("mesh cycles" if fm is not None else "cycles")
                    + f" ({fj[j]:.5g} Hz" + (")" if fm is not None else f", the strongest line of F{j + 1})"),
                    loc="left", fontsize=8)
        a.set_ylabel(f"q{j + 1} - b{j + 1} (um)")
        a.set_xlabel(f"t - {t0:.4g} s (ms)")
        legend_outside(a)
        # (c) force over the last cycles
        a = ax[2, j]
        a.plot(tz, f[z, j] / 1e3, lw=0.9, color="C1")
        a.axhline(fbar[j] / 1e3, color="k", ls=":", lw=0.8, label=f"Fbar{j + 1} (static)")
        a.set_title(f"(c{j + 1})", loc="left", fontsize=8)
        a.set_ylabel(f"F{j + 1} (kN)")
        a.set_xlabel(f"t - {t0:.4g} s (ms)")
        legend_outside(a)
        # (d) spectrum; the mesh frequencies lie in the left 1/3.5 of the axis, the
        # title on the right
        a = ax[3, j]
        keep = fr <= fmax
        aj = amps[keep, j]
        a.semilogy(fr[keep] / 1e3, np.maximum(aj, 1e-30), lw=0.8, color="C2")
        top = float(aj.max()) if aj.size and aj.max() > 0 else 1.0
        a.set_ylim(top * 1e-4, top * 2.0)
        a.set_xlim(0, fmax / 1e3)
        if fm is not None:
            for k, fk in enumerate(fm):
                a.axvline(fk / 1e3, color="0.4", ls=":", lw=0.8, label=f"fm{k + 1}")
                a.text(fk / 1e3, 1.01, f"fm{k + 1}", transform=a.get_xaxis_transform(), ha="center",
                       va="bottom", fontsize=7, color="0.3")
        a.set_title(f"(d{j + 1}) spectrum of t >= {start:.4g} s", loc="right", fontsize=8)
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


def backlash_text(backlash) -> str:
    """``"exact backlash"`` or ``"smooth backlash (0.25 um)"`` from a name, a force law
    (:class:`jaxgear.ExactBacklash`, :class:`jaxgear.SmoothBacklash`) or a model."""
    if backlash is None:
        return ""
    if isinstance(backlash, str):
        return backlash if "backlash" in backlash else f"{backlash} backlash"
    law = getattr(backlash, "backlash", backlash)
    width = getattr(law, "width", None)
    if width is not None:
        return f"smooth backlash ({float(width) * 1e6:.3g} um)"
    name = type(law).__name__.lower().replace("backlash", "")
    return f"{name} backlash"


def sweep_title(title: str = "", train=None, backlash=None) -> str:
    """``title`` with the train and the backlash law added where it does not name them."""
    extra = []
    if train is not None and f"train {train}" not in title and f"trains {train}" not in title:
        extra.append(f"train {train}")
    bt = backlash_text(backlash)
    if bt and bt not in title:
        extra.append(bt)
    if not extra:
        return title
    return f"{title}; {', '.join(extra)}" if title else ", ".join(extra)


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
        ylabels: axis labels, one per coordinate (default ``"q<j> rms (um)"``).
        train: the gear train's name (``"A"``); added to the title unless it names it.
        backlash: the backlash law: ``"exact"``, ``"smooth"``, a force law or a model
            (see :func:`backlash_text`); added to the title.

    The legend sits beside the top panel, outside the data.
    """
    fig, axes = plt.subplots(len(coordinates), 1, figsize=(9, 3.2 * len(coordinates) + 0.6),
                             sharex=True, constrained_layout=True, squeeze=False)
    for a, j in zip(axes[:, 0], coordinates):
        for label, br, style in curves:
            a.plot(np.asarray(br.rpm) / 1e3, np.asarray(br.rms)[:, j] * 1e6, label=label, **style)
        if headroom:
            a.set_ylim(top=a.get_ylim()[1] * (1.0 + headroom))
        a.set_ylabel(f"q{j + 1} rms (um)" if ylabels is None else ylabels[list(coordinates).index(j)])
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
    xs = _spread([(x - x0) / (x1 - x0) for x, _ in shown], gap)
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
    from matplotlib.colors import LogNorm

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
