"""The one Newton corrector of the periodic-orbit code, and its record of how a solve went.

:func:`newton` iterates ``u <- u + s du`` with ``a du = -b`` from a linearisation
``(r, a, b, ...)`` of the caller's choosing: the plain step at a fixed parameter
(``a = dF/du``, ``b = F``: :func:`solve_hbm`,
:func:`jaxgear.analysis.periodic.orbit.periodic_orbit`) or the bordered step of the
pseudo-arclength corrector (``F = 0`` and the arclength condition:
:mod:`jaxgear.analysis.periodic.continuation`). Convergence is on the max-norm of the
scaled residual ``r`` (``<= tol``). With ``residual`` given the step is damped by a
backtracking line search on ``|F|^2`` (Armijo, halving up to 12 times); without it every
step is a full Newton step.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, SolverError
from .compiled import _jacobian, _residual
from .problem import AbstractPeriodicProblem, check_value


@dataclass
class NewtonInfo:
    """How a Newton solve went.

    Attributes:
        iterations: Newton iterations taken.
        residual_norms: max-norm of the scaled residual before each iteration and at the end.
        steps: max-norm of each Newton step (in the unknowns' units; harmonic balance: um).
        damping: the line-search factor of each step (1 = full Newton step).
        seconds: wall time of the solve (s).
        linearisation: what the linearisation returned at the final point (with the
            continuation's: the Jacobians and the monodromy there).
    """

    iterations: int = 0
    residual_norms: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    damping: list = field(default_factory=list)
    seconds: float = 0.0
    linearisation: tuple = field(default=(), repr=False)


#: The record of :func:`solve_hbm` (its name before the Newton solvers were one).
HBMInfo = NewtonInfo


def newton(linearise, u0, *, tol: float, max_iter: int, where: str, residual=None,
           min_iterations: int = 0):
    """Newton's method from ``u0``.

    Args:
        linearise: u -> (r, a, b, ...): the residual r whose max-norm is tested, the Newton
            matrix a and right side b (the step solves ``a du = -b``), anything else kept in
            :attr:`NewtonInfo.linearisation`.
        tol: converged when max |r| <= tol (after at least ``min_iterations`` steps).
        max_iter: most Newton steps.
        where: what is solved, for the error messages (e.g. "Newton at rpm = 6000").
        residual: u -> r for the line search (:mod:`module doc <jaxgear.analysis.periodic.newton>`);
            None: full steps.

    Returns (u (NumPy), :class:`NewtonInfo`). Raises :class:`SolverError` naming ``where``
    and the last residual when the residual becomes non-finite, the matrix is singular, or
    it does not converge in ``max_iter`` steps.
    """
    t0 = time.perf_counter()
    info = NewtonInfo()
    u = np.asarray(u0, float)
    out = linearise(u)
    for it in range(max_iter + 1):
        r = np.asarray(out[0])
        norm = float(np.max(np.abs(r)))
        info.residual_norms.append(norm)
        if not math.isfinite(norm):
            raise SolverError(f"{where}: the residual became non-finite (the start is too far off, or"
                              " the integration diverged: use more steps_per_cycle, or a better start)")
        if norm <= tol and it >= min_iterations:
            break
        if it == max_iter:
            raise SolverError(f"{where}: no convergence in {max_iter} Newton iterations (last residual"
                              f" {norm:.3g} > tol {tol:g}; {u.size} unknowns)")
        b = np.asarray(out[2])
        try:
            du = np.linalg.solve(np.asarray(out[1]), -b)
        except np.linalg.LinAlgError:
            du = np.full(b.shape, np.nan)
        if not np.all(np.isfinite(du)):
            raise SolverError(f"{where}: singular Jacobian (residual {norm:.3g}: a fold or a branch point"
                              " here; continue through it instead)")
        step, trial = 1.0, u + du
        if residual is not None:
            phi0 = float(np.sum(r ** 2))
            for _ in range(12):
                trial = u + step * du
                phi = float(jnp.sum(jnp.asarray(residual(trial)) ** 2))
                if math.isfinite(phi) and phi <= (1 - 1e-4 * step) * phi0:
                    break
                step *= 0.5
        u = trial
        info.steps.append(float(np.max(np.abs(du))) * step)
        info.damping.append(step)
        info.iterations = it + 1
        out = linearise(u)
    info.linearisation = tuple(out)
    info.seconds = time.perf_counter() - t0
    return u, info


def solve_hbm(problem: AbstractPeriodicProblem, lam, u0, *, tol: float = 1e-9, max_iter: int = 30):
    """Newton on the problem's residual at the parameter value ``lam``, with a backtracking
    line search (:func:`newton`); made for harmonic balance, any periodic problem works.

    Converged when the max-norm of the scaled residual (harmonic balance: um-equivalent,
    :mod:`jaxgear.analysis.periodic.harmonic`) is ``<= tol``. The residual and its Jacobian
    (forward mode) are compiled once per problem structure (``eqx.filter_jit`` at module
    level), not per call.

    Returns (u, :class:`NewtonInfo`). Raises :class:`SolverError` naming ``lam`` and the last
    residual when it does not converge in ``max_iter`` iterations or meets a non-finite
    value.
    """
    lam_v = check_value(problem.parameter, lam)
    lam_j = jnp.asarray(lam_v, float)
    u = jnp.asarray(u0, float)
    if u.shape != (problem.size,):
        raise ParameterError(f"u0: need shape ({problem.size},), got {tuple(u.shape)}")

    def linearise(uu):
        r, jac = _jacobian(problem, jnp.asarray(uu), lam_j)
        return r, jac, r

    u, info = newton(linearise, u, tol=tol, max_iter=max_iter,
                     where=f"harmonic balance at {problem.parameter} = {lam_v!r}",
                     residual=lambda uu: _residual(problem, jnp.asarray(uu), lam_j))
    return jnp.asarray(u), info


__all__ = ["NewtonInfo", "HBMInfo", "newton", "solve_hbm"]
