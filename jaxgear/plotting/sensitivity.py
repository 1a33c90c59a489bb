"""The elasticity bar chart of ``jaxgear sensitivity --out``: d ln J / d ln p per parameter,
coloured by sign, with the finite-difference check where it was computed.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch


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
