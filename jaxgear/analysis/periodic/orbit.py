"""One periodic orbit at a fixed parameter value: march from a state, then Newton.

Works on any :class:`jaxgear.analysis.periodic.problem.AbstractPeriodicProblem`:
:func:`periodic_orbit` marches the train's RK4 period map from a state (the problem's
:meth:`~jaxgear.analysis.periodic.problem.AbstractPeriodicProblem.one_period`; stable
orbits converge on their own), takes the problem's unknowns of the result as the guess,
and corrects it with the Newton corrector (:func:`jaxgear.analysis.periodic.newton.newton`);
the Floquet multipliers come from the monodromy at the converged orbit.
:func:`march_periods` is the march alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError
from ...model.equations import static_equilibrium
from ...model.graph import as_train
from .compiled import _from_state, _linearise, _one_period, _rms, _state
from .newton import newton
from .problem import AbstractPeriodicProblem, check_value


@dataclass
class Orbit:
    """One periodic orbit (NumPy results, SI units).

    Attributes:
        parameter: the parameter's name ("rpm" or a design name); value: its value.
        u: the unknowns of the method; state: y = (x, x') at t = 0, shape (2 n,).
        rms: rms about the mean of (mesh deflections m, shaft twists rad), shape (C,).
        multipliers: Floquet multipliers (complex), largest modulus first, shape (2 n,).
        stable: every multiplier inside the unit circle.
        iterations: Newton iterations; residuals: the residual norm (max abs, scaled)
            before each iteration and after the last, shape (iterations + 1,).
        names: coordinate names of ``rms``.
    """

    parameter: str
    value: float
    u: np.ndarray
    state: np.ndarray
    rms: np.ndarray
    multipliers: np.ndarray
    stable: bool
    iterations: int
    residuals: np.ndarray
    names: tuple = ()


#: Largest multiplier modulus of a product of segment Jacobians whose eigenvalues are taken
#: from the product itself; beyond it they come from its factors (:func:`product_eigenvalues`).
LIFT_AT = 1e6


def monodromy_matrix(mono):
    """The monodromy as a matrix: ``mono`` itself, or the product ``J_{M-1} ... J_0`` of its
    factors when given as the segment Jacobians, shape (M, k, k)."""
    m = np.asarray(mono)
    if m.ndim == 2:
        return m
    out = np.eye(m.shape[-1], dtype=m.dtype)
    for j in m:
        out = j @ out
    return out


def product_eigenvalues(blocks):
    """Eigenvalues of the product ``J_{M-1} ... J_0`` of ``blocks`` (M, k, k), each to the
    accuracy of the factors rather than of the product: the equivalent of a periodic Schur
    decomposition. The block-cyclic matrix C with ``C[i+1, i] = J_i`` (and ``C[0, M-1] =
    J_{M-1}``) has ``C^M`` block diagonal with the cyclic products on it, so its eigenvalues
    are the M-th roots of the product's: a multiplier mu gives the M values
    ``|mu|^(1/M) exp(i (arg mu + 2 pi j) / M)``, of moderate size however large or small mu
    is. The principal one (``-pi/M < arg <= pi/M``) of each, to the M-th power, is mu.

    The product's own eigenvalues carry absolute errors of about 1e-16 |mu|max: past
    |mu|max = 1e12 (an unstable orbit over many segments) the multipliers near the unit
    circle, which decide period doublings and Neimark-Sacker points, are lost in them.
    """
    j = np.asarray(blocks)
    m, k = j.shape[0], j.shape[1]
    if m == 1:
        return np.linalg.eigvals(j[0])
    c = np.zeros((m * k, m * k), dtype=j.dtype)
    for i in range(m):
        r = (i + 1) % m
        c[r * k:(r + 1) * k, i * k:(i + 1) * k] = j[i]
    lam = np.linalg.eigvals(c)
    theta = np.angle(lam)
    half, tol = np.pi / m, 1e-9 * np.pi / m
    pick = (theta > -half + tol) & (theta <= half + tol)
    if pick.sum() != k:                # rounding on the sector's edges: the k nearest its middle
        pick = np.zeros(lam.size, bool)
        pick[np.argsort(np.abs(theta - tol), kind="stable")[:k]] = True
    return lam[pick] ** m


def _sorted_multipliers(mono):
    """Floquet multipliers, largest first, of the monodromy (a matrix, or its segment
    factors: then from the factors where the product's are not resolved)."""
    m = np.asarray(mono)
    mu = np.linalg.eigvals(monodromy_matrix(m))
    if m.ndim == 3 and np.max(np.abs(mu)) > LIFT_AT:
        mu = product_eigenvalues(m)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _names(problem):
    return tuple(as_train(problem.system).coordinate_names(problem.model.grounded))


def _march_states(problem, y, lam, periods):
    """(y after ``periods`` periods, the problem's unknowns of the last one or None) with one
    compiled pass per period (:meth:`AbstractPeriodicProblem.one_period`)."""
    u = None
    for _ in range(periods):
        u, y = _one_period(problem, y, lam)
    return y, u


def march_periods(problem: AbstractPeriodicProblem, y0, value, periods: int = 1):
    """The state (SI) after ``periods`` fundamental periods from the state y0 at t = 0, with the
    train's RK4 period map (:meth:`AbstractPeriodicProblem.one_period`: one compiled pass per
    period; harmonic balance marches with the map of its default shooting problem,
    :func:`jaxgear.analysis.periodic.shooting.shooting_like`)."""
    lam = check_value(problem.parameter, value)
    if int(periods) < 0:
        raise ParameterError(f"periods = {periods}: must be >= 0")
    return np.asarray(_march_states(problem, jnp.asarray(y0, float), jnp.asarray(lam, float), int(periods))[0])


def _newton_at(problem, u, lam, tol, max_iter):
    """Newton at a fixed parameter value: (u, iterations, residual norms, monodromy at u)."""
    lam_j = jnp.asarray(lam, float)

    def linearise(uu):
        r, fu, _, mono = _linearise(problem, jnp.asarray(uu), lam_j)
        return r, fu, r, mono

    u, info = newton(linearise, u, tol=tol, max_iter=max_iter, where=f"Newton at {problem.parameter} = {lam:g}")
    return u, info.iterations, np.asarray(info.residual_norms), info.linearisation[3]


def periodic_orbit(problem: AbstractPeriodicProblem, value, *, y0=None, u0=None, march: int = 2,
                   tol: float = 1e-9, max_iter: int = 12) -> Orbit:
    """The periodic orbit at parameter value ``value``: march ``march`` periods from y0, then Newton.

    Args:
        problem: a shooting or harmonic-balance problem.
        value: the parameter's value (rpm: rev/min).
        y0: initial state at t = 0 (SI), default the static equilibrium; ignored with ``u0``.
        u0: initial unknowns (e.g. a neighbouring orbit's).
        march: fundamental periods to march from y0 first (stable orbits converge on
            their own; 0 to start Newton from y0 directly, e.g. for an unstable orbit).
            Where a pass of the period map gives the problem's unknowns (shooting), the
            guess is the last marched period's own (at least one period).
        tol: Newton tolerance on the scaled residual (max abs; shooting: um and 1e-2 m/s).
    """
    lam = check_value(problem.parameter, value)
    if u0 is None:
        y = jnp.asarray(static_equilibrium(problem.model, problem.system) if y0 is None else y0, float)
        if y.shape != (2 * problem.n,) or not np.all(np.isfinite(np.asarray(y))):
            raise ParameterError(f"y0: need finite values of shape ({2 * problem.n},), got {tuple(y.shape)}")
        lam_ = jnp.asarray(lam, float)
        y_end, u0 = _march_states(problem, y, lam_, int(march))
        if u0 is None:                 # no period marched, or the pass gives no unknowns
            u0 = _from_state(problem, y_end, lam_)
    u = np.asarray(u0, float)
    if u.shape != (problem.size,):
        raise ParameterError(f"u0: need shape ({problem.size},), got {u.shape}")
    u, it, res, mono = _newton_at(problem, u, lam, tol, max_iter)
    mu = _sorted_multipliers(mono)
    return Orbit(parameter=problem.parameter, value=lam, u=np.asarray(u),
                 state=np.asarray(_state(problem, jnp.asarray(u), jnp.asarray(lam))),
                 rms=np.asarray(_rms(problem, jnp.asarray(u), jnp.asarray(lam))), multipliers=mu,
                 stable=bool(np.all(np.abs(mu) < 1)), iterations=it, residuals=res, names=_names(problem))


__all__ = ["Orbit", "monodromy_matrix", "periodic_orbit", "march_periods", "product_eigenvalues"]
