"""Drawing the figures of a design study's report (matplotlib): percentile bands,
histogram, scatter against the influential parameters, sensitivities.

It imports nothing from :mod:`jaxgear.study` (the plotting layer sits below it):
:mod:`jaxgear.study.report_figures` computes what each figure needs and hands it here,
with the analysed study ``a`` (a :class:`jaxgear.study.analysed.AnalysedStudy`: its
complete rows ``dc``, summaries ``summ``, display ``scale`` and ``unit``, sensitivities).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

_BRANCH_STYLE = {"up": {"color": "C0", "marker": "^"}, "down": {"color": "C3", "marker": "v"}}


def _title(a, what):
    t = str(a.ds.attrs.get("title", "")).strip()
    return f"{t}: {what}" if t else what


def bands_figure(a, bands, max_lines):
    """``bands.png``: rms[coordinate] against speed, the 5-95 % band and the median per branch
    (``bands``: :func:`jaxgear.study.summaries.percentile_bands` at 5, 50, 95 %), up to
    ``max_lines`` designs as thin grey lines, the speed band marked."""
    fig = Figure(figsize=(9, 4.6), layout="constrained")
    ax = fig.subplots()
    rpm = bands["rpm"]
    r = np.asarray(a.dc["rms"].isel(coordinate=a.coordinate).transpose("design", "branch", "rpm").values, float)
    n = r.shape[0]
    pick = np.unique(np.linspace(0, n - 1, min(n, int(max_lines))).astype(int)) if max_lines > 0 else []
    for k, i in enumerate(pick):
        for b in range(r.shape[1]):
            ax.plot(rpm, r[i, b] * a.scale, color="0.75", lw=0.4, zorder=1,
                    label=f"{len(pick)} individual designs" if k == 0 and b == 0 else "_nolegend_")
    for name in (key for key in bands if key != "rpm"):    # the branches, in the study's order
        st = _BRANCH_STYLE.get(name, {"color": "C2", "marker": "o"})
        q = bands[name]
        ax.fill_between(rpm, q[5] * a.scale, q[95] * a.scale, color=st["color"], alpha=0.22, lw=0, zorder=2,
                        label=f"{name}: 5-95 %")
        ax.plot(rpm, q[50] * a.scale, color=st["color"], lw=1.4, ls="-" if name != "down" else "--", zorder=3,
                label=f"{name}: median")
    lo, hi = a.summ.attrs["band"]
    if lo > rpm.min() or hi < rpm.max():
        ax.axvspan(lo, hi, color="0.5", alpha=0.07, lw=0, label="speed band")
    lab = a.summ.attrs["coordinate"]
    ax.set_xlabel("input speed (rev/min)")
    ax.set_ylabel(f"{lab} rms ({a.unit})")
    ax.set_title(_title(a, f"rms {lab} ({a.unit}) over {n} designs: median and 5-95 % band"), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def histogram_figure(a, exceedance):
    """``histogram.png``: the band maximum over the designs; with a threshold, its line and
    ``exceedance`` = (P(band max > threshold), its standard error)."""
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.subplots()
    y = a.summ["band_max"].values * a.scale
    y = y[np.isfinite(y)]
    bins = int(np.clip(np.sqrt(max(y.size, 1)), 5, 60))
    if y.size:
        ax.hist(y, bins=bins, color="C0", alpha=0.75, edgecolor="white", lw=0.5)
    lo, hi = a.summ.attrs["band"]
    if a.threshold is not None:
        p, se = exceedance
        t = a.threshold * a.scale
        ax.axvline(t, color="C3", ls="--", lw=1.2,
                   label=f"threshold {t:.4g} {a.unit}\nP(band max > threshold) = {p:.3f} +/- {se:.3f}")
        ax.legend(fontsize=8, loc="best", framealpha=0.9)
    lab = a.summ.attrs["coordinate"]
    ax.set_xlabel(f"max rms {lab} in {lo:g}-{hi:g} rev/min ({a.unit})")
    ax.set_ylabel("designs")
    ax.set_title(_title(a, f"band maximum of rms {lab} ({a.unit}), {y.size} designs"), fontsize=10)
    ax.grid(alpha=0.3)
    return fig


def scatter_figure(a):
    """``scatter.png``: the band maximum against each of the (up to 3) most influential parameters."""
    names = a.top["names"] if a.top else []
    k = max(1, len(names))
    fig = Figure(figsize=(4.2 * k, 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, k, sharey=True, squeeze=False)[0])
    y = a.summ["band_max"].values * a.scale
    jump = a.summ["jump"].values
    x_all = np.asarray(a.dc["values"].transpose("design", "param").values, float)
    lab = a.summ.attrs["coordinate"]
    for ax, name, score in zip(axes, names, a.top["scores"] if a.top else []):
        x = x_all[:, a.names.index(name)]
        ax.scatter(x[~jump], y[~jump], s=9, color="C0", marker="o", alpha=0.6, lw=0, label="no jump in band")
        if jump.any():
            ax.scatter(x[jump], y[jump], s=16, color="C3", marker="x", lw=0.9, label="jump in band")
        unit = str(a.specs.get(name, {}).get("unit", "") or "")
        ax.set_xlabel(f"{name}" + (f" ({unit})" if unit else ""))
        ax.set_title(f"{name}: {a.top['method']} = {score:.3g}", fontsize=9)
        ax.grid(alpha=0.3)
    if not names:
        axes[0].text(0.5, 0.5, "no parameters", ha="center", va="center", transform=axes[0].transAxes)
    axes[0].set_ylabel(f"band max rms {lab} ({a.unit})")
    axes[0].legend(fontsize=7, frameon=False)
    fig.suptitle(_title(a, f"band maximum of rms {lab} ({a.unit}) against the most influential parameters"),
                 fontsize=10)
    return fig


def sensitivity_figure(a):
    """``sensitivity.png``: S1 and ST (Sobol study) or |Spearman rho|, and the DGSM bounds."""
    panels = 2 if a.dgsm is not None else 1
    fig = Figure(figsize=(max(6.0, 0.9 * len(a.names) + 3) * (1 if panels == 1 else 1.6), 4.2),
                 layout="constrained")
    axes = fig.subplots(1, panels, squeeze=False)[0]
    x = np.arange(len(a.names))
    ax = axes[0]
    if a.sobol is not None:
        w = 0.38
        s1 = [a.sobol[n]["S1"] for n in a.names]
        st = [a.sobol[n]["ST"] for n in a.names]
        ax.bar(x - w / 2, s1, w, yerr=[a.sobol[n]["S1_conf"] for n in a.names], capsize=3, color="C0",
               label="S1 (first order)")
        ax.bar(x + w / 2, st, w, yerr=[a.sobol[n]["ST_conf"] for n in a.names], capsize=3, color="C1",
               label="ST (total)")
        ax.set_ylabel("Sobol index (-)")
        ax.set_title("Sobol indices of the band maximum (-), 95 % intervals", fontsize=9)
        ax.legend(fontsize=7, frameon=False)
    else:
        rho = [abs(a.rank[n]) if np.isfinite(a.rank[n]) else 0.0 for n in a.names]
        ax.bar(x, rho, 0.6, color="C0")
        ax.set_ylim(0, 1)
        ax.set_ylabel("|Spearman rho| (-)")
        ax.set_title("|rank correlation| of the band maximum with each parameter (-)", fontsize=9)
    if a.dgsm is not None:
        b = axes[1]
        b.bar(x, [a.dgsm[n]["bound"] for n in a.names], 0.6, color="C2")
        b.set_ylabel("DGSM bound on ST (-)")
        b.set_title("DGSM upper bound on ST of the objective (-)", fontsize=9)
    for axx in axes:
        axx.set_xticks(x, a.names, rotation=30, ha="right", fontsize=8)
        axx.grid(alpha=0.3, axis="y")
    fig.suptitle(_title(a, "sensitivity"), fontsize=10)
    return fig
