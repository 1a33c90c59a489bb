"""Folds of periodic orbits: exact location, gradients with respect to the design, fold curves.

A fold (saddle-node of periodic orbits, a Floquet multiplier through +1) of the branch
``F(u, lam; p) = 0`` is a point where ``F_u`` is singular. With ``w`` its left null vector,
differentiating ``F(u*(p), lam*(p); p) = 0`` and projecting on ``w`` (the implicit function
theorem on the augmented fold system ``F = 0, F_u v = 0``) gives the fold's sensitivity

    d lam* / d p = - (w . F_p) / (w . F_lam),

one forward-mode derivative ``F_p`` per parameter, no second derivatives
(docs/model.md 10). :func:`fold_gradient` evaluates it for every parameter that
:func:`jaxgear.analysis.design.set_param` knows (``I1``, ``I23``, ``ze``, ``ripple``,
``torque``, ``kt``, dotted graph names, ...). :func:`locate_fold` places a fold of a changed
system from a nearby one, and :func:`fold_curve` follows each fold of a branch over a second
parameter: the boundary of the coexistence region, and its cusp where two folds meet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, SolverError
from ..design import get_param, set_param
from .compiled import _rms
from .continuation import Bifurcation, _Curve, _point, default_scale
from .problem import AbstractPeriodicProblem, check_names


@eqx.filter_jit
def _residual_rates(problem, u, lam, names, values):
    """dF/dp at (u, lam) for each named parameter p (at ``values``), shape (size, P); forward mode."""
    def f(vs):
        system = problem.system
        for i, n in enumerate(names):
            system = set_param(system, n, vs[i])
        return problem.with_system(system).residual(u, lam)

    return jax.jacfwd(f)(values)


def _left_null(curve, z):
    r, fu, fl, mono = curve.lin(z)
    uu, sv, _ = np.linalg.svd(fu)
    return uu[:, -1], fl / curve.s, sv


def fold_gradient(problem: AbstractPeriodicProblem, fold: Bifurcation, names) -> dict:
    """d(fold value)/d(parameter) for each name (rpm per SI unit when the branch is in speed).

    Args:
        problem: the problem the fold was found on (its ``parameter`` is the fold's).
        fold: a refined fold (:func:`jaxgear.analysis.periodic.continuation.continue_orbits`).
        names: design parameter names (:func:`jaxgear.analysis.design.check_names`); not the
            continuation parameter itself.

    Returns {name: float}.
    """
    if fold.kind != "fold":
        raise ParameterError(f"fold_gradient: the bifurcation is a {fold.kind}, not a fold")
    names = check_names(problem.system, names)
    if problem.parameter in names:
        raise ParameterError(f"fold_gradient: {problem.parameter!r} is the continuation parameter itself")
    curve = _Curve(problem, default_scale(problem.parameter, fold.value), 1e-9, 8)
    z = np.concatenate([fold.u, [fold.value / curve.s]])
    w, f_lam, _ = _left_null(curve, z)
    den = float(w @ f_lam)
    if den == 0 or not math.isfinite(den):
        raise SolverError(f"fold at {fold.value:g}: w . F_lam = {den}; not a regular fold")
    u, lam = jnp.asarray(fold.u), jnp.asarray(fold.value)
    values = jnp.stack([jnp.asarray(get_param(problem.system, n), float) for n in names])
    fp = np.asarray(_residual_rates(problem, u, lam, tuple(names), values))
    return {n: float(-(w @ fp[:, i]) / den) for i, n in enumerate(names)}


def locate_fold(problem: AbstractPeriodicProblem, near: Bifurcation, *, tol: float = 1e-9,
                max_iter: int = 20, step: float = 1e-3) -> Bifurcation:
    """The fold of ``problem`` near the fold ``near`` of a neighbouring system.

    Corrects ``near`` onto the new branch (in the hyperplane normal to its tangent), then a
    secant search along the arclength for the zero of the tangent's parameter component.
    """
    curve = _Curve(problem, default_scale(problem.parameter, near.value), tol, 12)
    z0 = np.concatenate([near.u, [near.value / curve.s]])
    t0 = np.asarray(near.tangent)
    out = curve.correct(z0, t0)
    if out is None:
        raise SolverError(f"locate_fold: no branch near the fold at {near.value:g}")
    z, it, res, (r, fu, fl, mono) = out
    t = curve.tangent(fu, fl, t0)
    base = _point(curve, z, t, mono, it, res[-1])
    s_prev, f_prev = 0.0, base["t"][-1]
    s, best = step, base
    for _ in range(max_iter):
        out = curve.correct(base["z"] + s * base["t"], base["t"])
        if out is None:
            raise SolverError(f"locate_fold: the corrector failed near {near.value:g}")
        z, it, res, (r, fu, fl, mono) = out
        p = _point(curve, z, curve.tangent(fu, fl, base["t"]), mono, it, res[-1])
        fs = p["t"][-1]
        best = p
        if abs(fs) < 1e-12 or abs(s - s_prev) < 1e-13:
            break
        s, s_prev, f_prev = s - fs * (s - s_prev) / (fs - f_prev), s, fs
    if abs(best["t"][-1]) > 1e-6:
        raise SolverError(f"locate_fold: no fold near {near.value:g} (t_lam = {best['t'][-1]:.2g});"
                          " it may have vanished (a cusp)")
    return Bifurcation(kind="fold", value=float(best["lam"]),
                       rms=np.asarray(_rms(problem, jnp.asarray(best["z"][:-1]), jnp.asarray(best["lam"]))),
                       multipliers=best["mu"], u=best["z"][:-1], tangent=best["t"], index=near.index,
                       test=float(best["t"][-1]))


@dataclass
class FoldCurve:
    """Folds of a branch followed over a second parameter (NumPy, SI; rpm for speeds).

    Attributes:
        name: the second parameter; values: its values, shape (K,), in the order traced
            (from the branch's own value outward, then sorted ascending).
        folds: fold positions (the branch parameter, rpm for speed) shape (K, F), NaN where
            that fold no longer exists; columns in the order of the branch's folds.
        gradients: d(fold)/d(name) at each point, shape (K, F).
        cusp: the value of ``name`` where two folds meet (NaN if not reached): from the
            last two values where both exist, extrapolating (lam_a - lam_b)^(2/3), which is
            linear in the parameter near a cusp.
        cusp_at: the branch parameter there (the mean of the two folds' extrapolations).
    """

    name: str
    values: np.ndarray
    folds: np.ndarray
    gradients: np.ndarray
    cusp: float = math.nan
    cusp_at: float = math.nan


def _follow(problem, name, fold, v_from, v_to, min_step, max_shift, g=None):
    """The fold at ``name = v_to`` followed from the fold at ``v_from`` (``g``: its gradient there,
    if known), in sub-steps that move it by at most about ``max_shift`` (its own unit).

    Returns (fold, its gradient d fold / d name at v_to), or None where it is lost (a cusp). One
    gradient per located fold: it is the next sub-step's predictor and the reported slope."""

    def gradient(f, v):
        return fold_gradient(problem.with_system(set_param(problem.system, name, v)), f, [name])[name]

    v = v_from
    if g is None:
        g = gradient(fold, v)
    while v != v_to:
        h = v_to - v
        if g != 0 and abs(g * h) > max_shift:
            h = np.sign(h) * max_shift / abs(g)
        while True:
            target = v + h if abs(v_to - v - h) > 1e-12 * abs(v_to - v_from) else v_to
            guess = Bifurcation(kind="fold", value=fold.value + g * (target - v), rms=fold.rms,
                                multipliers=fold.multipliers, u=fold.u, tangent=fold.tangent,
                                index=fold.index, test=fold.test)
            try:
                fold = locate_fold(problem.with_system(set_param(problem.system, name, target)), guess)
                v = target
                break
            except SolverError:
                h *= 0.5
                if abs(h) < min_step:
                    return None
        g = gradient(fold, v)
    return fold, g


def fold_curve(problem: AbstractPeriodicProblem, folds, name: str, values, *, min_step: float = 1e-3,
               max_shift: float = 20.0) -> FoldCurve:
    """Follow every fold in ``folds`` over the parameter ``name`` through ``values``.

    Each fold is continued from the system's own value of ``name`` towards each end of
    ``values`` (nearest first), predicting each next fold with its gradient
    (:func:`fold_gradient`) and placing it with :func:`locate_fold`; a fold that can no
    longer be found (two folds merged at a cusp) is NaN from there on. Between two values
    the fold is moved in sub-steps that shift it by at most ``max_shift`` (rpm for speed),
    halved down to ``min_step`` of the range where it cannot be placed.
    """
    folds = [f for f in folds if f.kind == "fold"]
    if not folds:
        raise ParameterError("fold_curve: the branch has no fold to follow")
    (name,) = check_names(problem.system, [name])
    vals = np.unique(np.asarray(values, float))
    if vals.size < 2 or not np.all(np.isfinite(vals)):
        raise ParameterError(f"fold_curve: {name} values {values!r}: need two or more finite values")
    v0 = float(np.asarray(get_param(problem.system, name)))
    out = np.full((vals.size, len(folds)), np.nan)
    grads = np.full((vals.size, len(folds)), np.nan)
    order_up = [i for i in range(vals.size) if vals[i] >= v0]
    order_dn = [i for i in reversed(range(vals.size)) if vals[i] < v0]
    span = float(vals[-1] - vals[0])
    for k, fold in enumerate(folds):
        for order in (order_up, order_dn):
            cur, v_cur, g = fold, v0, None
            for i in order:
                got = _follow(problem, name, cur, v_cur, float(vals[i]), min_step * span, max_shift, g)
                if got is None:
                    break
                cur, g = got
                v_cur = float(vals[i])
                out[i, k] = cur.value
                grads[i, k] = g
    cusp, cusp_at = _cusp(vals, out)
    return FoldCurve(name=name, values=vals, folds=out, gradients=grads, cusp=cusp, cusp_at=cusp_at)


def _cusp(vals, out):
    """Extrapolated meeting point of the two folds that close in on each other (see :class:`FoldCurve`)."""
    best = (math.nan, math.nan, math.inf)
    for a in range(out.shape[1]):
        for b in range(a + 1, out.shape[1]):
            both = np.where(np.isfinite(out[:, a]) & np.isfinite(out[:, b]))[0]
            if both.size < 2 or both.size == vals.size:
                continue
            lost_low = both[0] > 0
            pair = both[:2] if lost_low else both[-2:]
            gap = np.abs(out[pair, a] - out[pair, b]) ** (2.0 / 3.0)
            if gap[0] == gap[1]:
                continue
            slope = (gap[1] - gap[0]) / (vals[pair[1]] - vals[pair[0]])
            cusp = float(vals[pair[0]] - gap[0] / slope)
            mid = 0.5 * (out[pair, a] + out[pair, b])
            at = float(mid[0] + (mid[1] - mid[0]) * (cusp - vals[pair[0]]) / (vals[pair[1]] - vals[pair[0]]))
            closing = float(np.min(np.abs(out[pair, a] - out[pair, b])))
            if closing < best[2]:
                best = (cusp, at, closing)
    return best[0], best[1]


__all__ = ["fold_gradient", "locate_fold", "FoldCurve", "fold_curve"]
