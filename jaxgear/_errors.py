"""Exceptions raised by jaxgear, and the checks that raise them."""

from __future__ import annotations

import math

import numpy as np


class ParameterError(ValueError):
    """A parameter has a value that the model cannot use.

    The message names the parameter, its value and its unit.
    """


class SolverError(RuntimeError):
    """A time integration did not finish (max steps, non-finite state)."""


def _concrete(value):
    """Return ``value`` as a numpy array, or ``None`` when it is a JAX tracer.

    Validation runs only on concrete values: inside ``jit``/``vmap``/``grad`` the
    leaves are tracers and were validated when the object was first built.
    """
    try:
        return np.asarray(value, dtype=float)
    except Exception:  # jax tracers refuse conversion
        return None


def check_positive(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry of ``value`` is finite and > 0."""
    arr = _concrete(value)
    if arr is None:
        return
    if arr.size == 0:
        raise ParameterError(f"{name} is empty: it needs a value{_u(unit)}")
    if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise ParameterError(f"{name} = {_fmt(arr)}{_u(unit)}: must be finite and positive")


def check_nonnegative(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry is finite and >= 0."""
    arr = _concrete(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)) or not np.all(arr >= 0):
        raise ParameterError(f"{name} = {_fmt(arr)}{_u(unit)}: must be finite and non-negative")


def check_finite(name: str, value, unit: str = "") -> None:
    """Raise :class:`ParameterError` unless every entry is finite."""
    arr = _concrete(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} = {_fmt(arr)}{_u(unit)}: must be finite (got NaN or inf)")


def _u(unit: str) -> str:
    return f" {unit}" if unit else ""


def _fmt(arr: np.ndarray) -> str:
    if arr.ndim == 0:
        v = float(arr)
        return repr(v) if not math.isnan(v) else "nan"
    return np.array2string(arr, precision=6, separator=", ")
