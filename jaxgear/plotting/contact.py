"""Figures of a loaded tooth contact solution: the load over the plane of action.

An engineer checks an LTCA result by where the load sits on the flank and how the
tooth pairs share it over the mesh cycle. The figures here take a finished
:class:`jaxgear.contact.ltca.ContactSolution` and the :class:`GearPair` it was solved
for and return a matplotlib Figure; they run no contact solve and write no file.

* :func:`load_map_figure`: the line load over the plane of action at one instant
  (a heat map over the face width ``z`` and the roll length ``s``, with the
  instant's contact lines drawn on it), and the line load along each contact line.
* :func:`load_cycle_figure`: over one mesh cycle, the force carried by each tooth
  pair and the peak line load, and one tooth pair's force through its whole passage
  of the zone of contact.

The numbers they draw (pure numpy, no I/O) are in
:mod:`jaxgear.contact.load_distribution`, with its conventions for the lines axis:
:func:`pair_loads`, :func:`peak_line_load`, :func:`mean_line_load`, :func:`load_at`,
:func:`line_positions` and :func:`tooth_passage`, imported here too so that the old
paths keep working. "Line load" is the load per unit face width (N/m, drawn in N/mm).
"""

from __future__ import annotations

import numpy as np

from ..contact.load_distribution import (MM, InstantLoad, ToothPassage, check_instant, contact_limits,
                                        contact_line_grid, line_positions, load_at, mean_force,
                                        mean_line_load, pair_loads, peak_line_load, pitch_point,
                                        solution_arrays, tooth_passage)


# ---- figures ----------------------------------------------------------------------
def _plt():
    import matplotlib  # lazy: matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib

    return plt


def _line_color(j: int) -> str:
    """The colour of line index ``j`` in both figures."""
    return f"C{j % 10}"


def _line_label(n: int) -> str:
    return f"line n = {n:+d}" if n else "line n = 0"


def load_map_figure(sol, pair, instant: float = 0.0, title: str = ""):
    """The load over the plane of action at the cycle point nearest ``instant``.

    Top: a heat map of the line load (N/mm, per unit face width) over the plane of
    action, face position ``z`` (mm) across and roll length ``s`` (mm, from the
    pinion's base tangent point) up, equal scales. The colour field is the load that
    each point of the zone carries when a contact line passes over it (all cycle
    points together, so it is the load pattern a flank sees); the instant's contact
    lines are drawn on it as outlined coloured points on the same scale, each
    labelled with the force its tooth pair carries. The zone of contact
    (``s_A <= s <= s_E``, ``|z| <= b/2``) is outlined and the pitch point marked.
    Bottom: the line load along each contact line in the zone against ``z``.

    Args:
        sol: a :class:`ContactSolution`.
        pair: the :class:`GearPair` it was solved for.
        instant: mesh-cycle fraction in [0, 1); the nearest cycle point is drawn.
        title: goes above the figure.

    Returns:
        The matplotlib Figure (two axes and a colorbar).
    """
    at = load_at(sol, instant)
    c = line_positions(sol, pair)
    plt = _plt()
    import matplotlib.patheffects as pe  # lazy: matplotlib
    from matplotlib.patches import Rectangle  # lazy: matplotlib
    from matplotlib.tri import Triangulation  # lazy: matplotlib

    rho, s_all, z_all, w_all, q_all = solution_arrays(sol)
    s_a, s_e, pbt, t, b, nums = contact_line_grid(pair, c.shape[1])
    fbar = mean_force(sol)
    on_all = w_all > 0
    vmax = max(float(np.max(np.where(on_all, q_all, 0.0))) * MM, 1e-12)
    cmap = plt.get_cmap("viridis")

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8.0, 7.0), constrained_layout=True,
                                  gridspec_kw={"height_ratios": [1.1, 1.0]})
    zz, ss, qq = (a[on_all] for a in (z_all / MM, s_all / MM, q_all * MM))
    from matplotlib.ticker import MaxNLocator  # lazy: matplotlib

    levels = MaxNLocator(nbins=20).tick_values(0.0, vmax)
    levels = levels[levels >= 0.0]
    if levels[-1] < vmax:
        levels = np.append(levels, levels[-1] + (levels[1] - levels[0]))
    norm = plt.Normalize(0.0, levels[-1])
    if zz.size >= 3:
        try:
            tri = Triangulation(zz, ss)
            field = ax.tricontourf(tri, qq, levels=levels, cmap=cmap, norm=norm, extend="neither")
        except (ValueError, RuntimeError):     # degenerate point set: points only
            field = ax.scatter(zz, ss, c=qq, s=4, cmap=cmap, norm=norm)
    else:
        field = ax.scatter(zz, ss, c=qq, s=4, cmap=cmap, norm=norm)
    ax.add_patch(Rectangle((-b / 2 / MM, s_a / MM), b / MM, (s_e - s_a) / MM, fill=False,
                           ec="k", lw=1.2, label="zone of contact"))
    sp = pitch_point(pair) / MM
    ax.axhline(sp, color="w", lw=0.8, ls="--")
    ax.annotate("pitch point", (-b / 2 / MM, sp), xytext=(3, 2), textcoords="offset points",
                va="bottom", fontsize=7, color="w")
    on = at.width > 0
    fpair = pair_loads(sol)[at.index]
    margin = 0.08 * (s_e - s_a)
    for j in range(at.s.shape[0]):
        if not np.any(on[j]):
            continue
        zj, sj, qj = at.z[j][on[j]] / MM, at.s[j][on[j]] / MM, at.load[j][on[j]] * MM
        stroke = [pe.withStroke(linewidth=3.5, foreground=_line_color(j))]
        ax.plot(zj, sj, "-", color="k", lw=1.0, path_effects=stroke, zorder=3)
        ax.scatter(zj, sj, c=qj, cmap=cmap, norm=norm, s=16, edgecolors=_line_color(j),
                   linewidths=0.8, zorder=4)
        k = len(zj) // 2
        inside = (s_a + margin < sj[k] * MM < s_e - margin) and abs(zj[k]) < 0.4 * b / MM
        if inside:
            ax.annotate(_line_label(int(nums[j]))[5:], (zj[k], sj[k]), xytext=(6, -11),
                        textcoords="offset points", fontsize=8, color="k",
                        bbox=dict(boxstyle="round,pad=0.15", fc="w", ec=_line_color(j), lw=0.8,
                                  alpha=0.85), zorder=5)
    ax.set_xlim(-b / 2 / MM * 1.02, b / 2 / MM * 1.02)
    pad = 0.03 * (s_e - s_a) / MM
    ax.set_ylim(s_a / MM - pad, s_e / MM + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("face position z (mm)")
    ax.set_ylabel("roll length s (mm)")
    ax.set_title(f"load over the plane of action at rho = {at.rho:.3f}"
                 f" (cycle point {at.index} of {rho.size}), Fbar = {fbar:.0f} N\n"
                 "colour: load as a contact line passes (whole cycle); points: the instant's lines",
                 fontsize=9)
    cb = fig.colorbar(field, ax=ax, shrink=0.9, pad=0.02)
    cb.set_label("line load q (N/mm)")

    for j in range(at.s.shape[0]):
        if not np.any(on[j]):
            continue
        order = np.argsort(at.z[j][on[j]])
        zj = at.z[j][on[j]][order] / MM
        qj = at.load[j][on[j]][order] * MM
        ax2.plot(zj, qj, "o-", ms=3, lw=1.2, color=_line_color(j),
                 label=f"{_line_label(int(nums[j]))} (s = {c[at.index, j] / MM:.1f} mm at z = 0):"
                       f" {fpair[j]:.0f} N")
    mean = mean_line_load(sol)[at.index] * MM
    ax2.axhline(mean, color="0.4", ls="--", lw=0.9, label=f"mean Fbar / contact width = {mean:.0f} N/mm")
    ax2.set_xlim(ax.get_xlim())
    ax2.set_ylim(0.0, vmax * 1.08)
    ax2.set_xlabel("face position z (mm)")
    ax2.set_ylabel("line load q (N/mm)")
    ax2.set_title("line load along each contact line at that instant", fontsize=9, loc="left")
    ax2.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=7, frameon=False)
    ax2.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def load_cycle_figure(sol, pair, title: str = ""):
    """How the tooth pairs share the load over one mesh cycle.

    (a) the force carried by each contact line (tooth pair, N) against the mesh-cycle
    fraction, each curve closed at ``rho = 1`` by the next line's value at ``rho = 0``
    (the same tooth pair), with their total; (b) the peak line load over the face
    (N/mm) and the mean ``Fbar / contact width``; (c) one tooth pair's force through
    its whole passage (:func:`tooth_passage`) against the roll length of its contact
    line at mid-face (mm), from first to last contact, with the share of Fbar on the
    right-hand axis and the cycle wraps (where the pair moves to the next line index)
    marked.

    Args:
        sol: a :class:`ContactSolution`.
        pair: the :class:`GearPair` it was solved for.
        title: goes above the figure.

    Returns:
        The matplotlib Figure (three axes).
    """
    line_positions(sol, pair)          # refuses a pair that does not match the solution
    plt = _plt()
    rho = np.asarray(sol.cycle, float)
    f = pair_loads(sol)
    fbar = mean_force(sol)
    _, _, _, _, _, nums = contact_line_grid(pair, f.shape[1])
    first, last = contact_limits(pair)
    s_a, s_e = (float(np.asarray(v)) for v in pair.path)

    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8.0, 9.5), constrained_layout=True)
    rr = np.append(rho, 1.0)
    for j in range(f.shape[1]):
        nxt = f[0, j + 1] if j + 1 < f.shape[1] else 0.0
        y = np.append(f[:, j], nxt)
        if np.max(y) <= 0:
            continue
        a1.plot(rr, y, "o-", ms=2.5, lw=1.2, color=_line_color(j), label=_line_label(int(nums[j])))
    total = np.append(f.sum(axis=1), f[0].sum())
    a1.plot(rr, total, "k-", lw=1.5, label="total")
    a1.axhline(fbar, color="0.5", ls=":", lw=1.0)
    a1.set_xlim(0.0, 1.0)
    a1.set_ylim(0.0, fbar * 1.12)
    a1.set_ylabel("force per tooth pair (N)")
    a1.set_title(f"(a) force carried by each tooth pair, Fbar = {fbar:.0f} N", fontsize=9, loc="left")
    a1.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7, frameon=False)
    a1.grid(alpha=0.3)

    peak = np.append(peak_line_load(sol), peak_line_load(sol)[0]) * MM
    mean = np.append(mean_line_load(sol), mean_line_load(sol)[0]) * MM
    a2.plot(rr, peak, "o-", ms=2.5, color="C3", label="peak")
    a2.plot(rr, mean, "--", color="0.4", label="mean (Fbar / contact width)")
    a2.set_xlim(0.0, 1.0)
    a2.set_ylim(0.0, max(peak.max(), mean.max()) * 1.12)
    a2.set_xlabel("mesh cycle fraction rho (w_m t / 2 pi)")
    a2.set_ylabel("line load q (N/mm)")
    a2.set_title(f"(b) peak line load over the face (peak / mean up to {np.max(peak / mean):.2f})",
                 fontsize=9, loc="left")
    a2.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7, frameon=False)
    a2.grid(alpha=0.3)

    p = tooth_passage(sol, pair, trim=True)
    top = max(float(np.max(p.force)), 1e-12) * 1.25
    a3.axvspan(s_a / MM, s_e / MM, color="0.92", zorder=0, label="s_A..s_E (path of contact)")
    a3.plot(p.roll / MM, p.force, "o-", ms=2.5, lw=1.2, color="C0", label="force of the pair")
    wraps = p.roll[1:][np.diff(p.line) != 0]
    for k, x in enumerate(wraps):
        a3.axvline(x / MM, color="0.6", lw=0.7, ls=":",
                   label="cycle wrap (next line index)" if k == 0 else None)
    for x, name in ((first, "first contact"), (last, "last contact")):
        a3.axvline(x / MM, color="k", lw=0.9, ls="--")
        a3.annotate(name, (x / MM, top), xytext=(3, -3), textcoords="offset points",
                    fontsize=7, va="top", rotation=90)
    span = last - first
    a3.set_xlim((first - 0.04 * span) / MM, (last + 0.04 * span) / MM)
    a3.set_ylim(0.0, top)
    a3.set_xlabel("roll length of the pair's contact line at mid-face, s(z = 0) (mm)")
    a3.set_ylabel("force of the pair (N)")
    sec = a3.secondary_yaxis("right", functions=(lambda x: x / fbar, lambda x: x * fbar))
    sec.set_ylabel("share of Fbar")
    a3.set_title("(c) one tooth pair through the zone of contact, entry to exit", fontsize=9, loc="left")
    a3.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=3, fontsize=7, frameon=False)
    a3.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


__all__ = ["pair_loads", "peak_line_load", "mean_line_load", "check_instant", "InstantLoad", "load_at",
           "line_positions", "ToothPassage", "tooth_passage", "contact_limits", "pitch_point",
           "load_map_figure", "load_cycle_figure"]
