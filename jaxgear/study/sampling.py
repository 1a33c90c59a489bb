"""Seeded designs of a study: Monte Carlo, Latin hypercube, Sobol/Saltelli, full grid.

Every method draws points in the unit cube, then maps each column through its
parameter's inverse CDF (:func:`to_values`, scipy.stats): the same spec and seed give
the same designs on every machine (NumPy's PCG64 for ``mc``, ``scipy.stats.qmc`` for
``lhs``, SALib's Saltelli scheme on a scrambled Sobol sequence for ``sobol``).

``sobol``: ``samples`` = N (a power of 2) base points; the designs are SALib's
``N (P + 2)`` rows (``N (2 P + 2)`` with second-order indices) in its order, which
:func:`jaxgear.study.report.sobol_indices` hands back to ``SALib.analyze.sobol``.
"""

from __future__ import annotations

import itertools

import numpy as np

from .spec import StudySpec
from .variables import U_CLIP, Variable


def unit_samples(spec: StudySpec) -> np.ndarray:
    """Points in [0, 1)^P of the spec's method and seed, shape (designs, P)."""
    p = len(spec.variables)
    if spec.method == "mc":
        return np.random.default_rng(spec.seed).random((spec.samples, p))
    if spec.method == "lhs":
        from scipy.stats import qmc  # lazy: scipy (the study extra)

        return qmc.LatinHypercube(d=p, seed=spec.seed).random(spec.samples)
    if spec.method == "sobol":
        from SALib.sample import sobol  # lazy: SALib (the study extra)

        problem = {"num_vars": p, "names": spec.names, "bounds": [[0.0, 1.0]] * p}
        return sobol.sample(problem, spec.samples, calc_second_order=spec.second_order,
                            scramble=True, seed=spec.seed)
    raise ValueError(f"method {spec.method!r} has no unit samples")


def ppf(v: Variable, u) -> np.ndarray:
    """The values of ``v`` at the probabilities ``u`` (inverse CDF, SI units)."""
    from scipy import stats  # lazy: scipy (the study extra)

    a, u = v.args, np.asarray(u, float)
    if v.dist == "uniform":
        return a["low"] + (a["high"] - a["low"]) * u
    if v.dist == "normal":
        return stats.norm.ppf(u, loc=a["mean"], scale=a["std"])
    if v.dist == "truncnormal":
        lo, hi = (a["low"] - a["mean"]) / a["std"], (a["high"] - a["mean"]) / a["std"]
        return stats.truncnorm.ppf(u, lo, hi, loc=a["mean"], scale=a["std"])
    if v.dist == "lognormal":
        return stats.lognorm.ppf(u, s=a["sigma"], scale=np.exp(a["mu"]))
    raise ValueError(f"dist {v.dist!r} has no inverse CDF")


def sample_designs(spec: StudySpec) -> np.ndarray:
    """The study's designs, shape (designs, P), SI units, in design order."""
    if spec.method == "grid":
        rows = list(itertools.product(*(v.args["levels"] for v in spec.variables)))
        return np.asarray(rows, float).reshape(len(rows), len(spec.variables))
    u = unit_samples(spec)
    # strictly inside (0, 1): the inverse CDF of an unbounded law is infinite at 0 and 1
    u = np.clip(u, U_CLIP, 1 - U_CLIP)
    return np.column_stack([ppf(v, u[:, i]) for i, v in enumerate(spec.variables)])
