"""TOML text of single values, as both file writers (paper and graph form) write them.

Floats are rounded to 15 significant digits where that only removes float noise, so
that a written file reads as the numbers a person typed and reads back to the same
values (to one unit in the last place).
"""

from __future__ import annotations

import math

import numpy as np


def float_text(v) -> str:
    """Text of ``v``: rounded to 15 significant digits where that moves it by at most one
    unit in the last place (float noise: 0.338e-3 / 2 -> 0.000169, not
    0.00016900000000000002), else the shortest text that reads back exactly."""
    v = float(np.asarray(v))
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if math.isnan(v):
        return "nan"
    short = float(f"{v:.15g}")
    if abs(short - v) <= math.ulp(v):
        return repr(short)
    return repr(v)


def toml_value(v) -> str:
    """TOML text of a string, bool, int, float or list of them (TypeError otherwise)."""
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return float_text(v)           # 15 significant digits where that is float noise only
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


__all__ = ["float_text", "toml_value"]
