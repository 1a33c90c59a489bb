"""Mode shapes as bar charts (``jaxgear modes --out``): the body rotations of each mode, round-off
drawn as 0.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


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
