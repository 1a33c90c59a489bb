"""Numbers as pytree leaves: float64 arrays that ``jit`` traces instead of baking in.

A Python float in an ``eqx.Module`` is static under ``jit``; the model's classes convert
their numbers with :func:`_leaf` (scalars) and :func:`_as_array` (arrays), so that two
trains that differ only in a value share their compiled programs.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def _as_array(x, ndmin: int = 0):
    """``x`` as a float64 array (a list of harmonics, radii, ...) of at least ``ndmin``
    dimensions. Host numbers go through NumPy and ``jax.device_put``, which compiles
    nothing, where ``jnp.asarray`` of a list, a float or a NumPy array dispatches a
    conversion program for each new shape (10-40 ms of a fresh process each)."""
    if any(isinstance(v, jax.Array) for v in jax.tree_util.tree_leaves(x)):   # traced, or on device
        x = jnp.asarray(x, dtype=float)
        return x.reshape(1) if x.ndim < ndmin else x
    return jax.device_put(np.array(x, dtype=np.float64, ndmin=ndmin))


def _leaf(x):
    """A number as a float64 0-d array (arrays, tracers and None pass through).

    A Python float in an ``eqx.Module`` is static under ``jit``: two trains that differ only
    in a value (train B against A, 70 against 200 N m, an inertia) compiled every integrator
    again. As an array leaf, the value is traced and the compiled programs are shared.
    (Ze and t_star stay as given: the period and the sweeps' excitation table need them
    concrete.)
    """
    if x is None or isinstance(x, bool) or not isinstance(x, (int, float, np.number)):
        return x
    return jax.device_put(np.float64(x))
