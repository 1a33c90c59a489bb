"""Where legends, labels and panels go so that they cover no data: a legend outside the axes,
the grid of per-mesh panel groups, margin labels spread apart, and :class:`ClearLabel`,
a label of a point that finds, at draw time, a place clear of every line and marker.
"""

from __future__ import annotations

import numpy as np
from matplotlib.text import Annotation, Text
from matplotlib.transforms import IdentityTransform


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


def mesh_grid(count: int, most: int = 3) -> tuple:
    """(columns, rows) of a grid of ``count`` per-mesh panel groups: at most ``most`` columns,
    the rows filled as evenly as they go (4 -> 2 x 2, 5 and 6 -> 3 x 2, 7 -> 3 x 3)."""
    count = max(int(count), 1)
    rows = -(-count // most)
    cols = -(-count // rows)
    return cols, rows


def spread_positions(pos, gap, lo=0.0, hi=1.0):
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
    label = ClearLabel(text, xy, ax, others, **kw)
    label.set_transform(IdentityTransform())
    ax._add_text(label)
    return label
