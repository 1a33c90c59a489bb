"""Exceptions raised by jaxgear, and the checks that raise them.

Every check takes the parameter's name and unit and, on failure, raises a
:class:`ParameterError` whose message names the parameter, the offending value(s)
and the unit. For an array only the offending entries are named, with their index
and how many of the entries fail (``rpm[0] = 0.0 rev/min (1 of 201 speeds): must be
> 0``), so that a long speed grid does not flood the message.
"""

from __future__ import annotations

import math

import numpy as np

#: Highest input (motor) speed accepted (rev/min). EV traction motors run to about
#: 20 000 - 30 000 rev/min; a value above 100 000 is taken as a unit slip (rad/s or
#: Hz typed as rev/min) or a typo. docs/model.md, "Validity ranges".
MAX_SPEED_RPM = 100_000.0

#: How many offending entries of an array a message lists before summarising.
_MAX_LISTED = 3


class ParameterError(ValueError):
    """A parameter has a value that the model cannot use.

    The message names the parameter, its value and its unit.
    """


class SolverError(RuntimeError):
    """A time integration did not finish (max steps, non-finite state)."""


def _traced(value) -> bool:
    """Whether any leaf of ``value`` is a JAX tracer (checked without converting it:
    a refused conversion builds an error message from the whole trace's stack)."""
    from jax.core import Tracer
    from jax.tree_util import tree_leaves

    return any(isinstance(leaf, Tracer) for leaf in tree_leaves(value))


def _concrete(value):
    """Return ``value`` as a numpy array, or ``None`` when it is a JAX tracer.

    Validation runs only on concrete values: inside ``jit``/``vmap``/``grad`` the
    leaves are tracers and were validated when the object was first built.
    Tracers are recognised before any conversion is tried: a refused conversion builds
    an error message from the whole trace's stack, which cost seconds per traced
    function (a train rebuilt under ``jit`` runs every check of every body and mesh).
    """
    if _traced(value):
        return None
    try:
        return np.asarray(value, dtype=float)
    except Exception:  # not numbers (strings, ragged lists): nothing to check
        return None


def _require(name: str, arr: np.ndarray, bad: np.ndarray, unit: str, requirement: str,
             noun: str = "values") -> None:
    """Raise naming ``name``, the entries of ``arr`` where ``bad`` holds, and ``requirement``."""
    if not np.any(bad):
        return
    raise ParameterError(f"{_describe(name, arr, bad, unit, noun)}: {requirement}")


def _describe(name: str, arr: np.ndarray, bad: np.ndarray, unit: str, noun: str = "values") -> str:
    """``name = v unit`` (scalar or one entry), else the failing entries ``name[i] = v unit``."""
    if arr.size == 1:
        return f"{name} = {_fmt(arr.reshape(()))}{_u(unit)}"
    idx = np.flatnonzero(np.asarray(bad).reshape(-1))
    flat = arr.reshape(-1)
    parts = []
    for i in idx[:_MAX_LISTED]:
        where = ", ".join(str(int(k)) for k in np.unravel_index(int(i), arr.shape))
        parts.append(f"{name}[{where}] = {_fmt(flat[i])}{_u(unit)}")
    more = f" and {len(idx) - _MAX_LISTED} more" if len(idx) > _MAX_LISTED else ""
    return f"{', '.join(parts)}{more} ({len(idx)} of {arr.size} {noun})"


def check_positive(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry of ``value`` is finite and > 0."""
    arr = _concrete(value)
    if arr is None:
        return
    if arr.size == 0:
        raise ParameterError(f"{name} is empty: it needs a value{_u(unit)}")
    _require(name, arr, ~(np.isfinite(arr) & (arr > 0)), unit, "must be finite and positive")


def check_nonnegative(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry is finite and >= 0."""
    arr = _concrete(value)
    if arr is None:
        return
    _require(name, arr, ~(np.isfinite(arr) & (arr >= 0)), unit, "must be finite and non-negative")


def check_finite(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry is finite."""
    arr = _concrete(value)
    if arr is None:
        return
    _require(name, arr, ~np.isfinite(arr), unit, "must be finite (got NaN or inf)")


def check_interval(name: str, value, lo: float, hi: float, unit: str = "", why: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry is finite and in ``[lo, hi]``.

    ``why`` (optional) says what the bounds stand for; it ends the message.
    """
    arr = _concrete(value)
    if arr is None:
        return
    bad = ~(np.isfinite(arr) & (arr >= lo) & (arr <= hi))
    _require(name, arr, bad, unit, f"must lie in [{lo:g}, {hi:g}]" + (f" ({why})" if why else ""))


def check_plausible(name: str, value, lo: float, hi: float, unit: str, why: str) -> None:
    """Raise :class:`ParameterError` for entries of ``value`` outside ``[lo, hi]`` (``unit``):
    a value no gear train has, most often a unit slip (mm or um typed as m, N/um as N/m).

    Run after the sign and finiteness checks (it assumes finite entries). ``why`` says
    what the range stands for and which slip it catches; it ends the message. The
    ranges and their reasons: docs/model.md, "Validity ranges".
    """
    arr = _concrete(value)
    if arr is None:
        return
    bad = np.isfinite(arr) & ((arr < lo) | (arr > hi))
    if lo == 0:
        _require(name, arr, bad, unit, f"above {hi:g}{_u(unit)}: {why}")
    elif hi == np.inf:
        _require(name, arr, bad, unit, f"below {lo:g}{_u(unit)}: {why}")
    else:
        _require(name, arr, bad, unit, f"outside [{lo:g}, {hi:g}]{_u(unit)}: {why}")


def check_speed(name: str, rpm) -> None:
    """Raise :class:`ParameterError` unless every speed of ``rpm`` (rev/min) is finite,
    > 0 and <= :data:`MAX_SPEED_RPM` (docs/model.md, "Validity ranges").

    For an array the message names only the offending speeds, with their index:
    ``rpm[0] = 0.0 rev/min (1 of 201 speeds): must be > 0``.
    """
    arr = _concrete(rpm)
    if arr is None:
        return
    if arr.size == 0:
        raise ParameterError(f"{name} is empty: it needs a speed in rev/min")
    unit = "rev/min"
    _require(name, arr, ~np.isfinite(arr), unit, "must be finite", "speeds")
    _require(name, arr, ~(arr > 0), unit, "must be > 0", "speeds")
    _require(name, arr, arr > MAX_SPEED_RPM, unit,
             f"must be <= {MAX_SPEED_RPM:.0f} rev/min (the highest input speed accepted; is the"
             " unit rev/min?)", "speeds")


def _u(unit: str) -> str:
    return f" {unit}" if unit else ""


def _fmt(arr) -> str:
    """Text of a value: a number as ``repr``; an array in full up to 8 entries, else
    its first and last 3 entries and its size."""
    arr = np.asarray(arr)
    if arr.ndim == 0:
        v = float(arr)
        return repr(v) if not math.isnan(v) else "nan"
    if arr.size > 8:
        text = np.array2string(arr, precision=6, separator=", ", threshold=6, edgeitems=3)
        return f"{text} ({arr.size} values)"
    return np.array2string(arr, precision=6, separator=", ")
