"""Response metrics of a steady or transient time history (pure functions, SI units)."""

from __future__ import annotations

import jax.numpy as jnp

NI, SSI, DSI = 0, 1, 2
MOTION_NAMES = ("NI", "SSI", "DSI")

#: Depth (m) by which a mesh must cross a backlash boundary for the crossing to
#: count as a separation or an impact. Grazing excursions smaller than this (a few
#: nanometres, of the order of the solver and smoothing error) are ignored.
GRAZING_DEPTH = 5e-9


def rms_about_mean(x, mask=None, axis=0):
    """Root mean square about the mean, over ``axis``, of the samples where ``mask``: the
    (population) standard deviation ``sqrt(mean((x - mean(x))^2))``, in the unit of x."""
    if mask is None:
        mask = jnp.ones(x.shape[axis], bool)
    w = mask.astype(x.dtype)
    w = w.reshape((-1,) + (1,) * (x.ndim - 1)) if axis == 0 else w
    n = jnp.sum(w, axis=axis)
    mean = jnp.sum(w * x, axis=axis) / n
    return jnp.sqrt(jnp.sum(w * (x - mean) ** 2, axis=axis) / n)


#: The former name of :func:`rms_about_mean` (``jaxgear.rms`` warns and returns it).
rms = rms_about_mean


def motion_type(relative, half_backlash, mask=None, depth=GRAZING_DEPTH):
    """Motion type per mesh: 0 no impact (NI), 1 single-sided (SSI), 2 double-sided (DSI).

    NI: the mesh never leaves the drive flank by more than ``depth``; SSI: it
    separates (enters the backlash) but never reaches the coast flank; DSI: it
    reaches the coast flank (q_j - e_j < -b_j - depth).

    Args:
        relative: q_j - e_j (m), shape (N, 2).
        half_backlash: b_j (m), shape (2,).
        mask: samples to consider, shape (N,).
    """
    if mask is None:
        mask = jnp.ones(relative.shape[0], bool)
    lowest = jnp.min(jnp.where(mask[:, None], relative, jnp.inf), axis=0)
    return motion_from_minimum(lowest, half_backlash, depth)


def motion_from_minimum(min_relative, half_backlash, depth=GRAZING_DEPTH, xp=jnp):
    """:func:`motion_type` from the minimum over the record of q_j - e_j (m) per mesh (the
    sweeps accumulate the minimum, not the samples): the one rule of NI, SSI and DSI.
    ``xp``: the array namespace (NumPy for results already on the host)."""
    separated = min_relative < half_backlash - depth
    coast = min_relative < -half_backlash - depth
    return xp.where(coast, DSI, xp.where(separated, SSI, NI))


def separated_fraction(relative, half_backlash, mask=None):
    """Fraction of the samples in which mesh j is off its drive flank (q_j - e_j <= b_j)."""
    if mask is None:
        mask = jnp.ones(relative.shape[0], bool)
    w = mask.astype(relative.dtype)[:, None]
    return jnp.sum(w * (relative <= half_backlash), axis=0) / jnp.sum(w)


def steady_metrics(history, start: float | None = None) -> dict:
    """Summary of a steady run over ``t >= start`` (default: the second half).

    Returns a dict in SI-derived report units, one entry per mesh: ``rms_um`` (q_j rms
    about the mean, um), ``p2p_um``, ``mean_force_n``, ``max_force_ratio`` (max |F_j| / Fbar_j),
    ``separated_fraction`` and ``motion`` ("NI", "SSI" or "DSI").
    """
    t = history.t
    if start is None:
        start = float(t[0] + 0.5 * (t[-1] - t[0]))
    mask = t >= start
    q = history.q[:, :history.half_backlash.shape[0]]
    qm = jnp.where(mask[:, None], q, jnp.nan)
    f = history.force
    fm = jnp.where(mask[:, None], f, jnp.nan)
    motion = motion_type(history.relative, history.half_backlash, mask)
    return {
        "rms_um": (rms_about_mean(q, mask) * 1e6).tolist(),
        "p2p_um": ((jnp.nanmax(qm, 0) - jnp.nanmin(qm, 0)) * 1e6).tolist(),
        "mean_force_n": jnp.nanmean(fm, 0).tolist(),
        "max_force_ratio": (jnp.nanmax(jnp.abs(fm), 0) / history.mean_force).tolist(),
        "separated_fraction": separated_fraction(history.relative, history.half_backlash,
                                                 mask).tolist(),
        "motion": [MOTION_NAMES[int(i)] for i in motion],
    }
