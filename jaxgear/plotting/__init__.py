"""Figures in the paper's style. Each function takes finished results, returns a Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.text import Annotation, Text  # noqa: E402

from ..output import spectrum  # noqa: E402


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


def panel_letter(k: int, n: int, suffix: str = "") -> str:
    """``"(a)"``, ``"(b)"``, ... (with ``suffix``: ``"(a1)"``) for panel ``k`` of ``n`` lettered
    panels; ``""`` when there is only one, which needs no letter."""
    if n <= 1 and not suffix:
        return ""
    return f"({'abcdefghijklmnopqrstuvwxyz'[k % 26]}{suffix})"


def mesh_names_of(obj, count: int) -> tuple:
    """The names of the first ``count`` coordinates of ``obj`` (its ``names``: meshes, then
    shafts), or ``m1``, ``m2``, ... where it carries none."""
    names = tuple(getattr(obj, "names", ()) or ())
    return tuple(names[j] if j < len(names) else f"m{j + 1}" for j in range(count))


def paper_notation(names, j: int) -> bool:
    """Whether mesh ``j`` is written as the paper writes it (q1, F1, b1): its name is
    ``m<j+1>``, as the paper's meshes m1, m2 are (and those of trains that follow it)."""
    return j >= len(names) or names[j] == f"m{j + 1}"


def mesh_text(names, j: int, text: str) -> str:
    """``text`` for mesh ``j``, its ``{j}`` fields the mesh's index in the paper's notation
    (``"q{j} - b{j} (um)"`` -> ``"q1 - b1 (um)"`` for a mesh named m1) or, for a mesh of any
    other name, dropped and the name put in front (``"stage.sp1: q - b (um)"``): the names
    the train carries, as the CSV and JSON columns use them."""
    if paper_notation(names, j):
        return text.format(j=j + 1)
    return f"{names[j]}: " + text.format(j="")


def mesh_marks(frequencies_hz, names, prefix: str = "fm"):
    """[(frequency, label)]: one mark per distinct frequency (meshes of equal frequency, as in
    a planetary stage, share one, their names joined: ``"fm stage.sp1-3 & stage.rp1-3"``);
    ``"fm1"``, ``"fm2"`` where the meshes are named as in the paper."""
    from ..analysis.campbell import join_names, mesh_groups

    fm = np.atleast_1d(np.asarray(frequencies_hz, float))
    names = tuple(names) + tuple(f"m{j + 1}" for j in range(len(names), fm.size))
    index = {n: j for j, n in enumerate(names[:fm.size])}
    out = []
    for f, group in mesh_groups(names[:fm.size], fm):
        if len(group) == 1 and paper_notation(names, index[group[0]]):
            out.append((f, f"{prefix}{index[group[0]] + 1}"))
        else:
            out.append((f, f"{prefix} {join_names(group)}"))
    return out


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
            not given, the dominant frequency of each F_j and the spectrum's content
            are used instead.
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
        strong = np.flatnonzero((amps >= 0.1 * amps.max(axis=0)).any(axis=1) & (fr > 0))
        f_slow = float(fr[strong[0]]) if strong.size else 1.0 / (t[-1] - t[0])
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
                    + f" ({fj[j]:.5g} Hz" + (")" if fm is not None else f", the strongest line of {strongest})"),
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


def mesh_grid(count: int, most: int = 3) -> tuple:
    """(columns, rows) of a grid of ``count`` per-mesh panel groups: at most ``most`` columns,
    the rows filled as evenly as they go (4 -> 2 x 2, 5 and 6 -> 3 x 2, 7 -> 3 x 3)."""
    count = max(int(count), 1)
    rows = -(-count // most)
    cols = -(-count // rows)
    return cols, rows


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
    from matplotlib.lines import Line2D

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


#: Entries of a mode shape below this fraction of its largest are round-off (a body at
#: rest in that mode): they are drawn and labelled as 0.
SHAPE_ROUNDOFF = 1e-9


def shape_values(v, rel: float = SHAPE_ROUNDOFF):
    """A mode shape with the entries below ``rel`` x its largest |entry| set to 0
    (+0.0: a body at rest is labelled "0", not "9.37e-17" or "-0")."""
    v = np.asarray(v, float)
    big = float(np.nanmax(np.abs(v))) if v.size else 0.0
    return np.where(np.abs(v) <= rel * big, 0.0, v)


def mode_shapes_figure(modes, title: str = ""):
    """One bar chart per mode: the body rotations (largest = 1) by body name. Entries
    below :data:`SHAPE_ROUNDOFF` of the mode's largest are shown as 0.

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
        v = shape_values(shapes[:, i])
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


#: Bar colours of :func:`sensitivity_figure` and what they mean (the legend says it).
ELASTICITY_COLORS = (("C3", "raises J (d ln J / d ln p > 0)"), ("C0", "lowers J (d ln J / d ln p < 0)"),
                     ("0.6", "no effect (d ln J / d ln p = 0)"))


def sensitivity_figure(p: dict):
    """Horizontal bars of the elasticities d ln J / d ln p of a ``jaxgear sensitivity``
    payload (:func:`jaxgear.cli.sensitivity.run_sensitivity`: ``gradient``,
    ``elasticity``, ``values``, ``objective``, ``rpm``, ``branch``, ``kind``, and
    ``finite_difference`` when computed), one row per parameter, with the
    finite-difference elasticities ``p FD / J`` as black ticks when they were computed.

    The parameter names (``body.g1.inertia``, ``mesh.m1.kbar``) are the row labels, so
    that long dotted names never overlap; the figure grows with their number and
    length. A bar's colour says the sign (:data:`ELASTICITY_COLORS`), and the legend,
    below the axes, names each colour drawn.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    names = list(p["gradient"])
    el = np.array([p["elasticity"][n] for n in names], float)
    longest = max((len(n) for n in names), default=1)
    fig, ax = plt.subplots(figsize=(max(6.0, 4.2 + 0.075 * longest), 1.6 + 0.32 * max(len(names), 1)),
                           constrained_layout=True)
    y = np.arange(len(names))
    kind = np.where(el > 0, 0, np.where(el < 0, 1, 2))
    colors = [ELASTICITY_COLORS[k][0] for k in kind]
    ax.barh(y, el, height=0.6, color=colors)
    handles = [Patch(color=ELASTICITY_COLORS[k][0], label=ELASTICITY_COLORS[k][1])
               for k in range(len(ELASTICITY_COLORS)) if np.any(kind == k)]
    if "finite_difference" in p:
        fd = [p["values"][n] * p["finite_difference"][n] / p["objective"] for n in names]
        ax.plot(fd, y, "k|", ms=14, mew=2)
        handles.append(Line2D([], [], color="k", ls="", marker="|", ms=10, mew=2,
                              label="central differences"))
    ax.axvline(0.0, color="k", lw=0.7)
    ax.set_yticks(y, names, fontsize=9)
    ax.set_ylim(len(names) - 0.5, -0.5)          # the first parameter at the top
    ax.set_xlabel("elasticity d ln J / d ln p (-)")
    ax.grid(axis="x", alpha=0.3)
    where = (f"at {p['rpm']['at']:g} rpm" if "at" in p["rpm"] else
             f"{p['rpm']['min']:g}-{p['rpm']['max']:g} rpm")
    branch = "both branches" if p["branch"] == "both" else f"{p['branch']} branch"
    ax.set_title(f"{p['kind']} {where}, {branch}", fontsize=10)
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 2), fontsize=8,
               frameon=False)
    return fig


# ---- labels that keep off the data ------------------------------------------------------
def _segments_hit(p0, p1, box) -> np.ndarray:
    """Which segments p0 -> p1 (display px, arrays (N, 2)) meet the rectangle ``box`` =
    (x0, y0, x1, y1) (Liang-Barsky clipping)."""
    x0, y0, x1, y1 = box
    d = p1 - p0
    lo = np.zeros(len(p0))
    hi = np.ones(len(p0))
    ok = np.ones(len(p0), bool)
    for p, q in ((-d[:, 0], p0[:, 0] - x0), (d[:, 0], x1 - p0[:, 0]),
                 (-d[:, 1], p0[:, 1] - y0), (d[:, 1], y1 - p0[:, 1])):
        zero = p == 0
        ok &= ~(zero & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(zero, 0.0, q / np.where(zero, 1.0, p))
        lo = np.where(~zero & (p < 0), np.maximum(lo, r), lo)
        hi = np.where(~zero & (p > 0), np.minimum(hi, r), hi)
    return ok & (lo <= hi)


def _obstacles(ax, skip=()):
    """(p0, p1, points, radii) in display px of what ``ax`` draws as lines: the segments of
    every drawn line and the markers (centre, radius) of every marked one."""
    p0, p1, pts, rad = [], [], [], []
    px = ax.figure.dpi / 72.0
    for ln in ax.get_lines():
        if ln in skip or not ln.get_visible():
            continue
        xy = np.column_stack([np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if not xy.size:
            continue
        d = ln.get_transform().transform(xy)
        if ln.get_linestyle() not in ("None", "", " ") and len(d) > 1:
            p0.append(d[:-1])
            p1.append(d[1:])
        if ln.get_marker() not in (None, "None", "", " "):
            pts.append(d)
            rad.append(np.full(len(d), 0.5 * ln.get_markersize() * px))
    cat = (lambda a, n: np.concatenate(a) if a else np.zeros((0, n)))
    return cat(p0, 2), cat(p1, 2), cat(pts, 2), (np.concatenate(rad) if rad else np.zeros(0))


class ClearLabel(Annotation):
    """A label of a point that, each time it is drawn, puts its text at the nearest of a ring
    of offsets around the point (6 to 70 pt, away from the nearby data first) where the
    text box meets no line or marker of the axes and no earlier :class:`ClearLabel`, and
    stays inside the axes; a thin leader joins it to the point. Placed at draw time, so
    that it holds for the final layout. Where no offset is clear it takes the one with
    the fewest crossings."""

    RADII_PT = (6.0, 10.0, 16.0, 24.0, 34.0, 48.0, 70.0)
    ANGLES = tuple(np.deg2rad(a) for a in range(0, 360, 30))

    def __init__(self, text, xy, ax, others=(), pad_pt: float = 4.0, **kw):
        kw.setdefault("arrowprops", dict(arrowstyle="-", lw=0.5, color="0.5", shrinkA=0.5, shrinkB=3.0))
        super().__init__(text, xy, xytext=(self.RADII_PT[0], self.RADII_PT[0]), textcoords="offset points",
                         **kw)
        self._ax = ax
        self._others = list(others)
        self._pad = pad_pt

    def _hits(self, box, segs, pts, rad, others):
        p0, p1 = segs
        n = int(np.count_nonzero(_segments_hit(p0, p1, box))) if len(p0) else 0
        if len(pts):
            cx = np.clip(pts[:, 0], box[0], box[2])
            cy = np.clip(pts[:, 1], box[1], box[3])
            n += int(np.count_nonzero(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) < rad))
        for o in others:
            if box[0] < o.x1 and o.x0 < box[2] and box[1] < o.y1 and o.y0 < box[3]:
                n += 1
        return n

    def place(self, renderer):
        """Choose the offset for the present transforms (called by :meth:`draw`)."""
        ax = self._ax
        px = ax.figure.dpi / 72.0
        p0, p1, pts, rad = _obstacles(ax)
        others = [Text.get_window_extent(o, renderer) for o in self._others if o.get_visible()]
        frame = ax.get_window_extent(renderer)
        anchor = ax.transData.transform(np.asarray(self.xy, float))
        # the nearby data's side: try the directions away from it first
        near = np.concatenate([p0, pts]) if len(p0) or len(pts) else np.zeros((0, 2))
        near = near[np.hypot(*(near - anchor).T) < 60 * px] if len(near) else near
        away = anchor - near.mean(axis=0) if len(near) else np.array([1.0, 1.0])
        heading = np.arctan2(away[1], away[0])
        angles = sorted(self.ANGLES, key=lambda a: -np.cos(a - heading))
        pad = self._pad * px
        best = None
        for r in self.RADII_PT:
            for a in angles:
                c, s = np.cos(a), np.sin(a)
                self.set_horizontalalignment("left" if c > 0.3 else "right" if c < -0.3 else "center")
                self.set_verticalalignment("bottom" if s > 0.3 else "top" if s < -0.3 else "center")
                self.xyann = (r * c, r * s)
                bb = Text.get_window_extent(self, renderer)
                box = (bb.x0 - pad, bb.y0 - pad, bb.x1 + pad, bb.y1 + pad)
                outside = bb.x0 < frame.x0 or bb.x1 > frame.x1 or bb.y0 < frame.y0 or bb.y1 > frame.y1
                n = self._hits(box, (p0, p1), pts, rad, others) + (1000 if outside else 0)
                if best is None or n < best[0]:
                    best = (n, self.xyann, self.get_horizontalalignment(), self.get_verticalalignment())
                if n == 0:
                    return
        _, self.xyann, ha, va = best
        self.set_horizontalalignment(ha)
        self.set_verticalalignment(va)

    def draw(self, renderer):
        if self.get_visible():
            self.place(renderer)
        super().draw(renderer)


def clear_label(ax, text, xy, others=(), **kw):
    """Add a :class:`ClearLabel` of the data point ``xy`` to ``ax``, clear of ``others``
    (earlier labels) and of the axes' lines and markers; returns it."""
    from matplotlib.transforms import IdentityTransform

    label = ClearLabel(text, xy, ax, others, **kw)
    label.set_transform(IdentityTransform())
    ax._add_text(label)
    return label
