"""Probabilities over a design study's designs: binomial estimates with their standard errors."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .._errors import ParameterError


def exceedance_probability(values, threshold) -> tuple[float, float]:
    """P(value > threshold) over the finite entries of ``values``, with its binomial
    standard error sqrt(p (1 - p) / n). ``threshold`` is in the unit of ``values``.
    """
    v = np.asarray(values, float).reshape(-1)
    t = float(threshold)
    if not math.isfinite(t):
        raise ParameterError(f"threshold = {threshold!r}: must be finite")
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ParameterError("values: no finite entry; the exceedance probability needs at least one")
    return _binomial(v > t)


def jump_probability(jump) -> tuple[float, float]:
    """P(a jump in the band) = mean of the ``jump`` flags (an array or a
    :func:`summaries` Dataset), with its binomial standard error."""
    flags = jump["jump"].values if isinstance(jump, xr.Dataset) else jump
    flags = np.asarray(flags, bool).reshape(-1)
    if flags.size == 0:
        raise ParameterError("jump: no design; the jump probability needs at least one")
    return _binomial(flags)


def _binomial(flags):
    n = flags.size
    p = float(np.mean(flags))
    return p, float(math.sqrt(p * (1.0 - p) / n))
