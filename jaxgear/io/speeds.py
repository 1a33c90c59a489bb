"""Speed ranges as users write them: the one parser of ``--rpm`` options and spec files.

Every command and the study spec read speeds (rev/min) through these functions, so a
range means the same everywhere and a bad one gets the same message:

* :func:`parse_rpm`: a grid ``start:stop:step`` (stop included) or a comma list, for
  sweeps, sensitivities and studies. Speeds must ascend (results are stored ascending:
  a list given out of order would have its rows read against the wrong speed), with no
  speed twice.
* :func:`parse_span`: ``A:B``, two ends (a continuation from A towards B, or the range of
  a Campbell diagram).
* :func:`parse_speed`: one speed.

Speeds are finite, > 0 (the input shaft turns one way: regen is a negative torque, not a
negative speed) and at most :data:`jaxgear._errors.MAX_SPEED_RPM`. Every error is a
:class:`~jaxgear.ParameterError` that names the option (``--rpm``, or ``rpm`` in a file)
and the text as given. This module is below the command line: it imports numpy and the
checks only.
"""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError, check_speed

#: Most speeds one range may hold.
MAX_SPEEDS = 100_000
#: A ``start:stop:step`` stop must be start + k step to within this fraction of a step.
GRID_TOLERANCE = 1e-9


def number(text, part, what, option="--rpm", unit=" (rev/min)") -> float:
    """``part`` of the option value ``text`` as a finite float; ParameterError naming both."""
    try:
        v = float(part)
    except (TypeError, ValueError):
        raise ParameterError(f"{option} {text!r}: {what} {str(part).strip()!r} is not a number{unit}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{option} {text!r}: {what} {str(part).strip()!r} must be finite{unit}")
    return v


def _summarise(values, limit: int = 4) -> str:
    vals = [f"{v:g}" for v in values]
    if len(vals) <= limit:
        return ", ".join(vals)
    return f"{', '.join(vals[:2])}, ..., {vals[-1]} ({len(vals)} speeds)"


def _usage(option, text) -> str:
    return (f"{option} {text!r}: write start:stop:step (rev/min, stop included, e.g. 4000:20000:100)"
            " or a comma list (e.g. 5000,6000)")


def check_speeds(option: str, text, values) -> np.ndarray:
    """``values`` (rev/min) as an array after the speed checks, errors naming ``option`` and ``text``."""
    grid = np.asarray(values, float)
    bad = grid[~(grid > 0)]
    if bad.size:
        raise ParameterError(f"{option} {text!r}: speeds must be > 0 rev/min (the input shaft turns one"
                             " way; regen is a negative torque, not a negative speed); not > 0: "
                             + _summarise(bad))
    try:
        check_speed("rpm", grid)        # and the upper limit of the speeds accepted
    except ParameterError as err:
        raise ParameterError(f"{option} {text!r}: {err}") from None
    return grid


def parse_rpm(text, option: str = "--rpm") -> np.ndarray:
    """The speeds of a range (rev/min): ``start:stop:step`` or a comma list, ascending.

    ``start:stop:step`` includes the stop, which must lie on the grid (start + k step,
    to within :data:`GRID_TOLERANCE` of a step); step > 0 and start <= stop. A comma
    list must ascend strictly: results are stored by ascending speed, so a list out of
    order or with a speed twice is refused, naming the first pair that is. A range holds
    at most :data:`MAX_SPEEDS` speeds. A list or tuple of numbers (a TOML array) is taken
    as a comma list.

    Args:
        text: the option's value.
        option: how messages name it (``"--rpm"``; ``"rpm"`` in a spec file).

    Returns:
        The speeds, ascending (rev/min).

    Raises:
        ParameterError: naming ``option``, the text and, for bad speeds, only those.
    """
    if isinstance(text, (list, tuple)):
        text = ",".join(str(v) for v in text)
    text = "" if text is None else str(text)
    s = text.strip()
    if not s or not s.replace(",", "").strip():
        raise ParameterError(f"{option} {text!r}: rpm is empty: give start:stop:step or a comma list"
                             " (rev/min)")
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3 or "," in s:
            raise ParameterError(_usage(option, text))
        start, stop, step = (number(text, p, w, option) for p, w in zip(parts, ("start", "stop", "step")))
        if not step > 0:
            raise ParameterError(f"{option} {text!r}: step = {step:g} rev/min must be > 0")
        if start > stop:
            raise ParameterError(f"{option} {text!r}: need start <= stop (start:stop:step, rev/min);"
                                 f" got start {start:g} > stop {stop:g}")
        k = (stop - start) / step
        if k > MAX_SPEEDS:
            raise ParameterError(f"{option} {text!r}: {math.floor(k) + 1:.3g} speeds; at most {MAX_SPEEDS}"
                                 " per range (take a larger step)")
        kr = round(k)
        if abs(k - kr) > GRID_TOLERANCE:
            lo, hi = start + math.floor(k) * step, start + math.ceil(k) * step
            raise ParameterError(f"{option} {text!r}: stop {stop:g} rev/min is not start + k step;"
                                 f" the nearest grid stops are {lo:g} and {hi:g}")
        grid = start + step * np.arange(kr + 1)
    else:
        parts = [p for p in s.split(",") if p.strip()]
        if len(parts) > MAX_SPEEDS:
            raise ParameterError(f"{option}: {len(parts)} speeds; at most {MAX_SPEEDS}")
        grid = np.array([number(text, p, "speed", option) for p in parts])
    grid = check_speeds(option, text, grid)
    back = np.flatnonzero(np.diff(grid) <= 0)
    if back.size:
        i = int(back[0])
        what = "twice" if grid[i + 1] == grid[i] else f"after {grid[i]:g}"
        raise ParameterError(f"{option} {text!r}: list the speeds ascending, each once (results are"
                             f" stored by ascending speed); {grid[i + 1]:g} rev/min comes {what}")
    return grid


def parse_span(text, option: str = "--rpm", *, speed: bool = True, ordered: bool = False):
    """``"A:B"`` to (A, B): finite, A != B (A < B if ``ordered``); speeds also > 0 and in range.

    Args:
        text: the option's value.
        option: how messages name it.
        speed: the ends are speeds (rev/min), checked as such; else SI values of a parameter.
        ordered: require A < B (a range rather than a direction).
    """
    text = "" if text is None else str(text)
    unit = " (rev/min)" if speed else " (SI units)"
    if not text.strip():
        raise ParameterError(f"{option} {text!r}: the range is empty: write A:B{unit}")
    parts = text.split(":")
    if len(parts) != 2:
        raise ParameterError(f"{option} {text!r}: write the range as A:B{unit}, e.g."
                             + (" 6900:7200" if speed else " 0.1:0.3"))
    u = unit if speed else ""
    a, b = (number(text, p, w, option, u) for p, w in zip(parts, ("start", "stop")))
    if a == b:
        raise ParameterError(f"{option} {text!r}: the range is empty (start = stop = {a:g}{unit})")
    if ordered and a > b:
        raise ParameterError(f"{option} {text!r}: need start < stop{unit}; got {a:g} > {b:g}")
    if speed:
        check_speeds(option, text, (a, b))
    return a, b


def parse_speed(text, option: str = "--rpm") -> float:
    """One speed (rev/min)."""
    text = "" if text is None else str(text)
    if not text.strip():
        raise ParameterError(f"{option} {text!r}: the speed is empty (rev/min)")
    if ":" in text or "," in text:
        raise ParameterError(f"{option} {text!r}: give one speed (rev/min, e.g. 5000), not a range or"
                             " a list")
    v = number(text, text, "speed", option)
    check_speeds(option, text, (v,))
    return v


__all__ = ["GRID_TOLERANCE", "MAX_SPEEDS", "check_speeds", "number", "parse_rpm", "parse_span", "parse_speed"]
