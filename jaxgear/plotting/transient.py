"""Figures of drive-regen transients in the style of the paper's Figs. 13-15.

Each function takes a finished :class:`jaxgear.analysis.transient.TransientResult` and returns
a matplotlib Figure; nothing here runs a simulation or writes a file.

The mesh panels plot ``(q_j - e_j) / b_j``, the argument of the backlash law over the
half backlash, so the boundaries at +-1 are exact; ``e_j`` is the static offset of
Eqs. (6)-(7), below 0.05 um for train A at its table load, so the curves are the
paper's ``q_j / b_j``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..analysis.transient import spectrogram
from .labels import mesh_names_of, mesh_text, panel_letter, paper_notation
from .layout import legend_outside, mesh_grid


def _arrays(result):
    h = result.history
    return (np.asarray(h.t), np.asarray(h.relative), np.asarray(h.half_backlash),
            np.asarray(h.q), np.asarray(h.force))


def _mark_reversals(ax, result, color="k"):
    """Dashed verticals at the reversal instants t* (s), one legend entry."""
    times = [float(ts) for ts in result.scenario.times]
    for i, ts in enumerate(times):
        ax.axvline(ts, color=color, ls="--", lw=0.8,
                   label=(("t* (reversal" + ("s" if len(times) > 1 else "") + ")") if i == 0
                          else "_nolegend_"))


def _names(result, m):
    return mesh_names_of(result.history, m)


def _label_panel(ax, result, ylabel: str, letter: str):
    """The reversal instants, the axis label, the panel letter and the legend (above the
    panel, off the data) of a panel over time."""
    _mark_reversals(ax, result)
    ax.set_ylabel(ylabel)
    ax.set_title(letter, loc="left", fontsize=9)
    legend_outside(ax)


def _mesh_panel(ax, t, rel, b, j, result, names, letter: str = ""):
    """q_j / b_j over time with the backlash boundaries +-1, labelled (:func:`_label_panel`)."""
    ax.plot(t, rel[:, j] / b[j], lw=0.6)
    for y in (-1, 1):
        ax.axhline(y, color="0.35", ls=(0, (5, 3)), lw=0.8,
                   label="+-1: backlash (q = +-b)" if y == 1 else "_nolegend_")
    _label_panel(ax, result, mesh_text(names, j, "q{j} / b{j}"), letter)


def displacement_figure(result, title: str = ""):
    """Fig. 13: (a) q1/b1, (b) q2/b2 with the backlash boundaries +-1, (c) xi (mrad);
    dashed verticals at the reversal instants t* (Eq. (10)); the reference lines are
    named in a legend above each panel, clear of the curves. Meshes are labelled as the
    train names them (:func:`jaxgear.plotting.mesh_text`); panels are lettered when
    there are several."""
    t, rel, b, q, _ = _arrays(result)
    m = b.shape[0]
    shafts = q.shape[1] - m
    n = m + min(shafts, 1)
    names = _names(result, m)
    fig, ax = plt.subplots(n, 1, figsize=(8, 2.7 * n), sharex=True, constrained_layout=True)
    ax = np.atleast_1d(ax)
    for j in range(m):
        _mesh_panel(ax[j], t, rel, b, j, result, names, panel_letter(j, n))
    if shafts:
        names = result.history.names
        k = getattr(result, "driveline_index", None)
        k = m if k is None else k                   # the load shaft's twist, xi on the paper's train
        label = "xi" if len(names) == 3 and names[2] == "driveline" else f"twist of {names[k]}" if names else "xi"
        ax[m].plot(t, q[:, k] * 1e3, lw=0.7, color="C2")
        _label_panel(ax[m], result, f"{label} (mrad)", panel_letter(m, n))
    ax[-1].set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    return fig


def force_figure(result, title: str = ""):
    """Fig. 14: mesh forces F1, F2 (kN) with the steady values +-Fbar_j dotted and t* dashed;
    every reference line is named in a legend above its panel. Meshes are labelled as the
    train names them; panels are lettered when there are several."""
    t, _, _, _, f = _arrays(result)
    ref = np.asarray(result.reference_force)
    m = f.shape[1]
    names = _names(result, m)
    fig, ax = plt.subplots(m, 1, figsize=(8, 3 * m), sharex=True, constrained_layout=True)
    ax = np.atleast_1d(ax)
    for j in range(m):
        ax[j].plot(t, f[:, j] / 1e3, lw=0.6, color="C1")
        for s in (-1, 1):
            ax[j].axhline(s * ref[j] / 1e3, color="k", ls=":", lw=0.8,
                          label=(f"+-Fbar{j + 1 if paper_notation(names, j) else ''}"
                                 f" (steady, {ref[j] / 1e3:.3g} kN)") if s == 1 else "_nolegend_")
        _label_panel(ax[j], result, mesh_text(names, j, "F{j} (kN)"), panel_letter(j, m))
    ax[-1].set_xlabel("t (s)")
    if title:
        fig.suptitle(title)
    return fig


def spectrogram_figure(result, title: str = "", *, window_s: float = 0.02, fmax_hz: float = 5000.0,
                       dynamic_range_db: float = 60.0):
    """Fig. 15: per mesh, q_j/b_j (top) over its spectrogram (bottom); the meshes side by
    side, at most three in a row and further rows below (:func:`jaxgear.plotting.mesh_grid`:
    two meshes 1 x 2, six 2 x 3), so that every panel keeps the size of the paper's.

    Args:
        window_s: spectrogram window (s); 20 ms resolves 50 Hz.
        fmax_hz: top of the frequency axis (Hz).
        dynamic_range_db: colour range below the largest amplitude (dB).
    """
    t, rel, b, q, _ = _arrays(result)
    dt = float(t[1] - t[0])
    m = b.shape[0]
    names = _names(result, m)
    ncols, groups = mesh_grid(m)
    fig, grid = plt.subplots(2 * groups, ncols, figsize=(5.5 * ncols, 7 * groups), sharex=True,
                             constrained_layout=True, squeeze=False)
    for j in range(m, ncols * groups):             # the empty cells of the last row
        grid[2 * (j // ncols), j % ncols].set_visible(False)
        grid[2 * (j // ncols) + 1, j % ncols].set_visible(False)
    for j in range(m):
        top_ax, map_ax = grid[2 * (j // ncols), j % ncols], grid[2 * (j // ncols) + 1, j % ncols]
        if m == 1:
            tags = (panel_letter(0, 2), panel_letter(1, 2))
        else:
            tags = (panel_letter(j, m, "1"), panel_letter(j, m, "2"))
        _mesh_panel(top_ax, t, rel, b, j, result, names, tags[0])
        tc, fr, amp = spectrogram(q[:, j], dt, window_s=window_s)
        keep = fr <= fmax_hz
        db = 20 * np.log10(amp[keep] / 1e-6 + 1e-30)
        top = float(np.max(db))
        mesh = map_ax.pcolormesh(t[0] + tc, fr[keep], db, shading="auto", cmap="viridis",
                                 vmin=top - dynamic_range_db, vmax=top)
        _mark_reversals(map_ax, result, color="w")
        map_ax.set_ylabel("frequency (Hz)")
        map_ax.set_xlabel("t (s)")
        map_ax.tick_params(labelbottom=True)          # every map shows its time axis
        which = f"q{j + 1}" if paper_notation(names, j) else names[j]
        map_ax.set_title(f"{tags[1]} spectrogram of {which}", loc="left", fontsize=9)
        leg = legend_outside(map_ax)
        if leg is not None:                        # a white line on a white page: show it on the map colour
            for h in leg.get_lines():
                h.set_color("k")
        fig.colorbar(mesh, ax=map_ax, label=mesh_text(names, j, "|q{j}| (dB re 1 um)"))
    if title:
        fig.suptitle(title)
    return fig
