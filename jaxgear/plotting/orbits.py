"""Figures of periodic-orbit branches (``jaxgear orbits``) in the style of the paper's Fig. 2.

Each function takes finished results (a :class:`jaxgear.analysis.continuation.OrbitBranch`,
a :class:`jaxgear.analysis.sweep.SweepResult`, a fold curve of
:func:`jaxgear.analysis.folds.fold_curve`) and returns a matplotlib Figure; nothing here
runs the numerics or writes a file.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .labels import mesh_text, panel_letter
from .layout import clear_label, legend_outside

#: Short labels and marker styles of the bifurcation kinds.
KIND_LABELS = {"fold": "F", "period-doubling": "PD", "neimark-sacker": "NS", "limit": "L", "grazing": "G"}
KIND_MARKERS = {"fold": ("o", "k"), "period-doubling": ("s", "C3"), "neimark-sacker": ("D", "C2"),
                "limit": ("X", "C1"), "grazing": ("^", "C4")}
#: Legend text of the bifurcation kinds.
KIND_LEGEND = {"limit": "branch end at a limit (canard-like family)",
               "grazing": "grazing (a contact begins or ends)"}


def parameter_axis(parameter: str):
    """(scale, axis label) of a continuation parameter: krpm for the speed, else the value."""
    if parameter == "rpm":
        return 1e-3, "input speed (krpm)"
    return 1.0, parameter


def stability_runs(stable):
    """Index ranges ``(i0, i1, stable)`` of the runs of equal stability along a branch; each run
    ends on the first point of the next, so that drawn one after the other the runs join."""
    stable = np.asarray(stable, bool)
    runs, i0 = [], 0
    for i in range(1, stable.size + 1):
        if i == stable.size or stable[i] != stable[i0]:
            runs.append((i0, min(i, stable.size - 1), bool(stable[i0])))
            i0 = i
    return runs


def _as_list(branches):
    return list(branches) if isinstance(branches, (list, tuple)) else [branches]


def branch_figure(branches, sweep=None, title: str = "", coordinates=(0, 1), units=None, labels=None):
    """rms of the coordinates against the parameter: the branches of periodic orbits (stable solid,
    unstable dashed, one colour per branch), their bifurcations marked and labelled, a branch's
    end at a limit as a cross, and, optionally, the up and down sweep of the same band and model
    as markers (``sweep`` a SweepResult, speeds in rpm).

    Args:
        branches: an OrbitBranch or a list of them (``values`` in the parameter's unit, ``rms``
            in m or rad).
        sweep: a SweepResult or None (drawn only when the parameter is the speed).
        coordinates: rms columns to draw, one panel each (0: q1, 1: q2).
        units: the unit of each drawn column after the 1e6 scaling (default "um").
        labels: a label per branch for the legend (with several branches).
    """
    branches = _as_list(branches)
    first = branches[0]
    ncol = np.asarray(first.rms).shape[1]
    coordinates = [j for j in coordinates if j < ncol]
    scale, xlabel = parameter_axis(first.parameter)
    names = tuple(first.names)
    fig, axes = plt.subplots(len(coordinates), 1, figsize=(9, 3.0 * len(coordinates) + 0.8),
                             sharex=True, constrained_layout=True, squeeze=False)
    for k, (a, j) in enumerate(zip(axes[:, 0], coordinates)):
        seen = set()
        count, placed = {}, []
        for nb, branch in enumerate(branches):
            values = np.asarray(branch.values, float)
            rms = np.asarray(branch.rms, float) * 1e6
            color = f"C{(0, 4, 5, 6, 8, 9)[nb % 6]}"
            name = ("" if len(branches) == 1 else
                    f", {labels[nb] if labels is not None else f'branch {nb + 1}'}")
            for i0, i1, st in stability_runs(branch.stable):
                lab = ("periodic orbits, stable" if st else "periodic orbits, unstable") + name
                a.plot(values[i0:i1 + 1] * scale, rms[i0:i1 + 1, j], color=color, lw=1.4,
                       ls="-" if st else "--", label=lab if lab not in seen else "_nolegend_")
                seen.add(lab)
            for b in branch.bifurcations:
                marker, mcolor = KIND_MARKERS.get(b.kind, ("x", "k"))
                count[b.kind] = count.get(b.kind, 0) + 1
                text = f"{KIND_LABELS.get(b.kind, b.kind)}{count[b.kind]}"
                y = float(np.asarray(b.rms)[j]) * 1e6 if b.rms is not None else np.nan
                a.plot([b.value * scale], [y], ls="", marker=marker, ms=7 if marker == "X" else 6, mfc=mcolor,
                       mec="k", zorder=5, label=(KIND_LEGEND.get(b.kind, b.kind) if b.kind not in seen
                                                 else "_nolegend_"))
                seen.add(b.kind)
                if np.isfinite(y):                # off the curves, markers and other labels
                    placed.append(clear_label(a, f"{text}: {b.value:.6g}", (b.value * scale, y), placed,
                                              fontsize=7, color="0.2"))
        if sweep is not None and first.parameter == "rpm":
            for lab, marker, color in (("up", "^", "C1"), ("down", "v", "C2")):
                if lab in sweep.branches:
                    br = sweep.branches[lab]
                    a.plot(np.asarray(br.rpm) * scale, np.asarray(br.rms)[:, j] * 1e6, ls="",
                           marker=marker, ms=4, mfc="none", mec=color, mew=0.9,
                           label=f"sweep {lab}")
        unit = "um" if units is None else units[j]
        name = names[j] if j < len(names) else f"q{j + 1}"
        a.set_ylabel(mesh_text(names, j, "q{j} rms (um)") if unit == "um" else f"{name} rms ({unit})")
        a.set_title(panel_letter(k, len(coordinates)), loc="left", fontsize=9)
        a.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(xlabel)
    legend_outside(axes[0, 0], loc="right", fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def compress_radius(mu):
    """Multipliers mapped for drawing: inside the unit circle as they are, outside at radius
    1 + log10 |mu| with their angle kept (so that 1e38 and the unit circle share one plot)."""
    mu = np.asarray(mu, complex)
    r = np.abs(mu)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(r > 1.0, (1.0 + np.log10(np.where(r > 1.0, r, 1.0))) / np.where(r > 0, r, 1.0), 1.0)
    return mu * scale


def multipliers_figure(branches, title: str = ""):
    """The Floquet multipliers of every point of the branches (an OrbitBranch or a list) in the
    complex plane, with the unit circle, coloured by the parameter value; bifurcation points'
    multipliers as black crosses. Where some |mu| exceeds 10 the radius outside the unit circle
    is drawn as 1 + log10 |mu| (:func:`compress_radius`), with circles at the powers of ten."""
    branches = _as_list(branches)
    branch = branches[0]
    mu = np.concatenate([np.asarray(b.multipliers) for b in branches])
    values = np.concatenate([np.asarray(b.values, float) for b in branches])
    big = bool(mu.size) and float(np.nanmax(np.abs(mu))) > 10.0
    draw = compress_radius if big else (lambda m: np.asarray(m, complex))
    fig, ax = plt.subplots(figsize=(6.4, 5.6), constrained_layout=True)
    th = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), color="0.4", lw=0.9, label="|mu| = 1")
    if big:
        top = int(np.ceil(np.log10(float(np.nanmax(np.abs(mu))))))
        step = max(1, int(np.ceil(top / 6)))
        for k in range(step, top + 1, step):
            ax.plot((1 + k) * np.cos(th), (1 + k) * np.sin(th), color="0.75", lw=0.6, ls=":")
            ax.annotate(f"1e{k}", xy=((1 + k) * np.cos(0.8), (1 + k) * np.sin(0.8)), fontsize=7, color="0.45")
    d = draw(mu)
    cval = np.repeat(values, mu.shape[1]) if mu.size else values
    sc = ax.scatter(d.real.ravel(), d.imag.ravel(), c=cval, s=10, cmap="viridis", zorder=3)
    first = True
    for b in [b for br in branches for b in br.bifurcations]:
        m = draw(np.asarray(b.multipliers))
        ax.plot(m.real, m.imag, "x", color="k", ms=6, zorder=4,
                label="at the bifurcations and limits" if first else "_nolegend_")
        first = False
    cb = fig.colorbar(sc, ax=ax)
    cb.set_label("input speed (rpm)" if branch.parameter == "rpm" else branch.parameter)
    lim = max(1.1, float(np.nanmax(np.abs(d))) * 1.05) if mu.size else 1.1
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.8", lw=0.6, zorder=0)
    ax.axvline(0, color="0.8", lw=0.6, zorder=0)
    note = " (outside |mu| = 1: radius 1 + log10 |mu|)" if big else ""
    ax.set_xlabel("Re mu" + note)
    ax.set_ylabel("Im mu")
    ax.grid(alpha=0.25)
    legend_outside(ax, loc="above")
    if title:
        ax.set_title(title, loc="left", fontsize=9, pad=18)
    return fig


def coexistence_band(folds_rpm):
    """(low, high, where) of the coexistence region of a fold curve: between the lowest and
    highest fold speed at each parameter value where two or more folds exist."""
    f = np.asarray(folds_rpm, float)
    if f.ndim != 2 or f.shape[1] == 0:
        n = f.shape[0] if f.ndim else 0
        return np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, bool)
    count = np.sum(np.isfinite(f), axis=1)
    where = count >= 2
    safe = np.where(np.isfinite(f), f, np.nan)
    with np.errstate(all="ignore"):
        lo = np.where(where, np.nanmin(np.where(where[:, None], safe, 0.0), axis=1), np.nan)
        hi = np.where(where, np.nanmax(np.where(where[:, None], safe, 0.0), axis=1), np.nan)
    return lo, hi, where


def fold_curve_figure(curve, title: str = ""):
    """Fold speeds (rpm) against the parameter of a fold curve (``name``, ``values`` (K,),
    ``folds`` (K, F) rpm, NaN where a fold no longer exists, ``cusp``): the region of two
    coexisting orbits between the folds shaded, the cusp marked."""
    values = np.asarray(curve.values, float)
    folds = np.asarray(curve.folds, float)
    if folds.ndim == 1:
        folds = folds.reshape(values.size, -1)
    fig, ax = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    lo, hi, where = coexistence_band(folds)
    if np.any(where):
        ax.fill_between(values, np.where(where, lo, np.nan), np.where(where, hi, np.nan),
                        color="C0", alpha=0.15, lw=0, label="coexisting orbits (between folds)")
    for f in range(folds.shape[1]):
        ax.plot(values, folds[:, f], marker="o", ms=3, lw=1.2, color=f"C{(f + 1) % 10}",
                label=f"fold F{f + 1}")
    cusp = getattr(curve, "cusp", np.nan)
    cusp = np.nan if cusp is None else float(cusp)
    if np.isfinite(cusp):
        ax.axvline(cusp, color="k", ls=":", lw=0.9, label=f"cusp ({curve.name} = {cusp:.4g})")
        y = float(getattr(curve, "cusp_at", np.nan))           # the fold speed there, if known
        if not np.isfinite(y) and np.isfinite(folds).any():
            k = int(np.argmin(np.abs(values - cusp)))
            row = folds[k][np.isfinite(folds[k])]
            y = float(np.mean(row)) if row.size else float(np.nanmean(folds))
        if np.isfinite(y):
            ax.plot([cusp], [y], marker="*", ms=12, color="k", ls="", zorder=5)
    if folds.shape[1] == 0:
        ax.text(0.5, 0.5, "no fold on the branch", transform=ax.transAxes, ha="center", va="center",
                color="0.4")
    ax.set_xlabel(curve.name)
    ax.set_ylabel("fold speed (rpm)")
    ax.grid(alpha=0.3)
    legend_outside(ax, loc="right", fontsize=8)
    if title:
        ax.set_title(title, loc="left", fontsize=9)
    return fig


__all__ = ["branch_figure", "multipliers_figure", "compress_radius", "fold_curve_figure", "stability_runs",
           "coexistence_band", "parameter_axis", "KIND_LABELS"]
