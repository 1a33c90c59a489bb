"""What the figures call things: panel letters, mesh names in the paper's notation or the
train's, the marks of the mesh frequencies, the backlash law and the train in a title.

Strings only, nothing drawn: the figures of :mod:`jaxgear.plotting` label their axes,
legends and titles with these, so that every figure names a mesh the same way.
"""

from __future__ import annotations

import numpy as np

from ..analysis.campbell import join_names, mesh_groups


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
