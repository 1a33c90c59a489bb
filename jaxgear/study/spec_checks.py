"""Checking the tables of a study spec: the error that names where, unknown keys (with a
"did you mean"), numbers (finite, positive, whole)."""

from __future__ import annotations

import math

from .._errors import ParameterError
from .._text import did_you_mean


def fail(where, msg):
    """Raise ParameterError ``where: msg`` (``where``: the file and its section)."""
    raise ParameterError(f"{where}: {msg}")


def check_keys(tbl, allowed, where):
    """``tbl`` is a table whose keys are all in ``allowed``; an unknown key is named with the
    nearest known one."""
    if not isinstance(tbl, dict):
        fail(where, f"must be a table, got {tbl!r}")
    unknown = sorted(set(tbl) - set(allowed))
    if unknown:
        hints = [did_you_mean(k, allowed, quote=True) for k in unknown]
        said = ", ".join(f"{k!r}" + (f" ({h})" if h else "") for k, h in zip(unknown, hints))
        fail(where, f"unknown key {said}; known: {', '.join(sorted(allowed))}")


def table_number(tbl, key, where, *, positive=False, integer=False, default=None):
    """The number ``tbl[key]`` (finite; > 0 with ``positive``; an int with ``integer``), or
    ``default`` when the key is missing (required when ``default`` is None)."""
    if key not in tbl:
        if default is None:
            fail(where, f"{key} is missing")
        return default
    v = tbl[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        fail(where, f"{key} = {v!r}: must be a number")
    if not math.isfinite(v):
        fail(where, f"{key} = {v!r}: must be finite")
    if integer and (not float(v).is_integer()):
        fail(where, f"{key} = {v!r}: must be a whole number")
    if positive and not v > 0:
        fail(where, f"{key} = {v!r}: must be > 0")
    return int(v) if integer else float(v)
