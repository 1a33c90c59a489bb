"""Convergence of a harmonic-balance orbit in its harmonic set: the set enlarged level by level
until the orbit's rms settles (:func:`harmonic_convergence`), each level started from the
previous level's coefficients (:func:`transfer`)."""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from ...model.graph import as_train
from .harmonic import HarmonicBalance, harmonic_balance
from .newton import solve_hbm


def transfer(problem: HarmonicBalance, u, other: HarmonicBalance):
    """The coefficients ``u`` of ``problem`` on the harmonic set of ``other`` (new ones zero)."""
    a0, a, b = problem.coefficients(jnp.asarray(u, float))
    pos = {k: i for i, k in enumerate(problem.harmonics)}
    na = jnp.zeros((len(other.harmonics), problem.n))
    nb = jnp.zeros_like(na)
    for i, k in enumerate(other.harmonics):
        if k in pos:
            na = na.at[i].set(a[pos[k]])
            nb = nb.at[i].set(b[pos[k]])
    return other.pack(a0, na, nb)


@dataclass
class HarmonicConvergence:
    """Result of :func:`harmonic_convergence`.

    Attributes:
        levels: the (ripple_harmonics, order) of each level tried.
        counts: |K| of each level.
        rms: rms of the reported coordinates at each level (SI), list of arrays (C,).
        iterations: Newton iterations at each level.
        converged_level: index of the first level whose rms changed from the previous
            one by less than ``rtol`` (relative, max over the coordinates), or None.
        problem, u: the last level's problem and solution.
    """

    levels: list
    counts: list
    rms: list
    iterations: list
    converged_level: int | None
    problem: HarmonicBalance = None
    u: object = None

    @property
    def harmonics_needed(self):
        """|K| of the smallest level whose rms is within ``rtol`` of the next level's (the
        level before ``converged_level``); None when it did not converge."""
        return None if self.converged_level is None else self.counts[self.converged_level - 1]


#: Default ladder of (ripple_harmonics, order) for :func:`harmonic_convergence`.
DEFAULT_LEVELS = ((1, 1), (2, 2), (4, 2), (6, 2), (8, 3), (12, 3), (16, 4))


def harmonic_convergence(system, model, lam, y0, *, levels=DEFAULT_LEVELS, rtol: float = 0.01,
                         coordinates_index=None, tol: float = 1e-9, max_iter: int = 30,
                         **problem_kw) -> HarmonicConvergence:
    """Enlarge the harmonic set until the orbit's rms changes by less than ``rtol``.

    Procedure: for each ``(ripple_harmonics, order)`` of ``levels`` build the problem
    (:func:`harmonic_balance` with :func:`combination_harmonics`), start Newton from the
    previous level's solution (:func:`transfer`; the first level from
    :meth:`HarmonicBalance.from_state` of ``y0``, a state at t = 0 of the orbit, e.g.
    marched to steady state) and compare the rms (max relative change over the
    coordinates ``coordinates_index``, default all meshes) with the previous level's.
    Stops at the first level that changes it by less than ``rtol``.
    """
    out = HarmonicConvergence(levels=[], counts=[], rms=[], iterations=[], converged_level=None)
    prev_p = prev_u = prev_rms = None
    for he, order in levels:
        p = harmonic_balance(system, model, ripple_harmonics=he, order=order, **problem_kw)
        u0 = p.from_state(jnp.asarray(y0, float), lam) if prev_p is None else transfer(prev_p, prev_u, p)
        u, info = solve_hbm(p, lam, u0, tol=tol, max_iter=max_iter)
        r = np.asarray(p.rms(u, lam))
        sel = r[: len(as_train(system).meshes)] if coordinates_index is None else r[coordinates_index]
        out.levels.append((he, order))
        out.counts.append(len(p.harmonics))
        out.rms.append(r)
        out.iterations.append(info.iterations)
        out.problem, out.u = p, u
        if prev_rms is not None:
            change = float(np.max(np.abs(sel - prev_rms) / np.maximum(np.abs(sel), 1e-300)))
            if change < rtol:
                out.converged_level = len(out.levels) - 1
                break
        prev_p, prev_u, prev_rms = p, u, sel
    return out


__all__ = ["transfer", "HarmonicConvergence", "DEFAULT_LEVELS", "harmonic_convergence"]
