"""Bounded design optimisation: a projected optimiser and the penalty that keeps a motor's
ripple order away from the gear-mesh orders.

The pieces that notebooks 03 and 04 use, as library functions:

* :func:`minimise`: any ``optax`` optimiser on named design parameters inside a box
  ``lo <= p <= hi`` (SI units) and, optionally, one linear budget ``sum_n a_n p_n <= limit``
  (:class:`Budget`, e.g. the inertia reflected to the motor). The optimiser steps in
  box-normalised coordinates ``x_n = (p_n - lo_n) / (hi_n - lo_n)`` (so a learning rate of
  0.05 is 5 % of every range per step, whatever the units) and each iterate is projected
  back onto the feasible set (Euclidean projection in x). Returns a :class:`OptimisationHistory`.
* :func:`band_speeds` and :class:`BandObjective`: the response over a speed band
  **widened by a margin**, steady-state or linear, with its exact gradient; defined in
  :mod:`jaxgear.analysis.band_objective` (where the margin is explained), importable here.
* :func:`mesh_order_penalty`: a smooth, compactly supported bump at every mesh order
  (and harmonic) that the ripple order Ze must keep clear of.
* :func:`resonance_speeds`: ``rpm = 60 f_n / order``, where an excitation order meets a
  natural frequency (docs/model.md 6-8; the paper's Figs. 2 and 11); defined with the
  Campbell diagram (:func:`jaxgear.analysis.campbell.resonance_speeds`), importable here.

Everything here is numerics: SI units (speeds in rev/min, as the rest of the package), no
files, plots or printing (a ``progress`` callback may print).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .._errors import ParameterError
from ..model.graph import as_train
from .band_objective import BandObjective, band_speeds
from .campbell import resonance_speeds
from .design import PARAMETERS


def _unit(name: str) -> str:
    p = PARAMETERS.get(name)
    return "" if p is None or p.unit == "-" else " " + p.unit


# ---- the projected optimiser -------------------------------------------------------
@dataclass(frozen=True)
class Budget:
    """A linear budget ``sum_n coefficients[n] * p_n <= limit`` on named parameters.

    Example: the inertia reflected to the motor, ``I1 + I23 (r1/r2)^2 <= I1* + I23* (r1/r2)^2``
    (``Budget({"I1": 1.0, "I23": (r1 / r2) ** 2}, limit)``, kg m^2).

    Attributes:
        coefficients: {name: a_n}, in (unit of limit) per (unit of p_n).
        limit: the bound on the sum.
    """

    coefficients: dict
    limit: float

    def value(self, params: dict) -> float:
        """``sum_n a_n p_n`` at ``params``."""
        return float(sum(float(a) * float(params[n]) for n, a in self.coefficients.items()))


@dataclass(frozen=True)
class OptimisationHistory:
    """The iterates of :func:`minimise` (NumPy float64, SI units).

    Attributes:
        names: the parameter names, in order.
        params: {name: values at iterates 0..steps}, shape (steps + 1,); iterate 0 is
            ``params0`` (projected onto the feasible set).
        values: the minimised value J = objective + penalty at each iterate, (steps + 1,).
        objective: the objective's part of J, (steps + 1,).
        gradients: {name: dJ/dp_n at each iterate}, shape (steps + 1,).
        best: index of the lowest value.
    """

    names: tuple
    params: dict
    values: np.ndarray
    objective: np.ndarray
    gradients: dict
    best: int

    @property
    def best_params(self) -> dict:
        """{name: float} at the lowest value."""
        return {n: float(self.params[n][self.best]) for n in self.names}

    @property
    def best_value(self) -> float:
        return float(self.values[self.best])

    def path(self) -> np.ndarray:
        """Iterates as an array, shape (steps + 1, len(names))."""
        return np.stack([self.params[n] for n in self.names], axis=1)

    def __len__(self) -> int:
        return int(self.values.shape[0])


def _check_bounds(names, bounds):
    lo, hi = [], []
    for n in names:
        if n not in bounds:
            raise ParameterError(f"bounds: no (lo, hi) for parameter {n!r}")
        b = tuple(float(v) for v in bounds[n])
        if len(b) != 2 or not all(math.isfinite(v) for v in b) or not b[0] < b[1]:
            raise ParameterError(f"bounds of {n} = {tuple(bounds[n])!r}{_unit(n)}: need finite lo < hi")
        lo.append(b[0])
        hi.append(b[1])
    return np.array(lo), np.array(hi)


def _projector(names, lo, hi, budget):
    """Euclidean projection (in box-normalised x) onto [0, 1]^n and ``c . x <= d``."""
    if budget is None:
        return lambda x: np.clip(x, 0.0, 1.0)
    unknown = [n for n in budget.coefficients if n not in names]
    if unknown:
        raise ParameterError(f"budget: {unknown[0]!r} is not one of the optimised parameters {list(names)}")
    a = np.array([float(budget.coefficients.get(n, 0.0)) for n in names])
    c = a * (hi - lo)
    d = float(budget.limit) - float(a @ lo)
    if float(np.minimum(c, 0.0).sum()) > d:
        least = float(a @ lo + np.minimum(c, 0.0).sum())
        raise ParameterError(f"budget: limit = {float(budget.limit)!r} cannot be met inside the bounds"
                             f" (the least the sum can be there is {least!r})")

    def project(x):
        x = np.clip(x, 0.0, 1.0)
        if c @ x <= d:
            return x
        lam_lo, lam_hi = 0.0, 1.0
        while c @ np.clip(x - lam_hi * c, 0.0, 1.0) > d:
            lam_hi *= 2.0
        for _ in range(80):
            lam = 0.5 * (lam_lo + lam_hi)
            if c @ np.clip(x - lam * c, 0.0, 1.0) > d:
                lam_lo = lam
            else:
                lam_hi = lam
        return np.clip(x - lam_hi * c, 0.0, 1.0)

    return project


def _value_and_grad_fn(objective, names):
    """(params dict -> (float, {name: float})) for an objective with ``value_and_grad`` or a
    JAX-differentiable callable of the params dict."""
    if hasattr(objective, "value_and_grad"):
        return objective.value_and_grad
    vg = jax.jit(jax.value_and_grad(objective))

    def f(params):
        v, g = vg({n: jnp.asarray(params[n], float) for n in names})
        return float(v), {n: float(g[n]) for n in names}

    return f


def minimise(objective, params0: dict, bounds: dict, *, optimiser=None, steps: int = 30,
             budget: Budget | None = None, penalty: Callable | None = None,
             progress: Callable | None = None, tol: float = 1e-7) -> OptimisationHistory:
    """Minimise ``objective(params) [+ penalty(params)]`` inside physical bounds.

    Projected gradient descent with any ``optax`` optimiser, in box-normalised
    coordinates ``x_n = (p_n - lo_n) / (hi_n - lo_n)``: the gradient it is fed is
    ``dJ/dx_n = (hi_n - lo_n) dJ/dp_n``, and after every step the iterate is projected
    (Euclidean, in x) onto the box and the optional :class:`Budget`. A minimum outside
    the bounds therefore ends on the bound, one inside is approached as the optimiser
    converges to it. ``steps`` updates use ``steps + 1`` evaluations (the last iterate is
    evaluated too); the best iterate is reported, not only the last. The run stops early
    when an update moves no parameter by more than ``tol`` of its range (the projected
    iterate is stationary, e.g. pinned in a corner of the feasible set).

    Args:
        objective: either a JAX-differentiable function of the params dict (it is
            jitted with ``jax.value_and_grad``), or an object with a
            ``value_and_grad(params) -> (float, {name: float})`` method such as
            :class:`BandObjective` (for objectives that rebuild their start states).
        params0: {name: start value} (SI units, see :data:`jaxgear.analysis.design.PARAMETERS`
            for the named parameters; any names work for a plain function).
        bounds: {name: (lo, hi)}, same units; :func:`jaxgear.analysis.design.bounds`
            gives defaults for the named parameters.
        optimiser: an ``optax.GradientTransformation``; default ``optax.adam(0.05)``
            (5 % of each range per step at most, about).
        steps: number of updates (>= 0).
        budget: an optional linear budget on the parameters.
        penalty: optional JAX function of the params dict added to the objective (its
            gradient by ``jax.grad``), e.g. :func:`mesh_order_penalty` or a cost.
        progress: optional ``progress(k, params, value)`` after each evaluation.
        tol: early-stop threshold on the step, box-normalised (0: never stop early).

    Returns:
        :class:`OptimisationHistory` (NumPy float64).

    Raises:
        ParameterError: a parameter without bounds, lo >= hi, a start outside its bounds,
            a budget that cannot be met inside the bounds, steps < 0.
    """
    names = tuple(params0)
    if not names:
        raise ParameterError("params0 is empty: give at least one parameter to optimise")
    if not (isinstance(steps, (int, np.integer)) and steps >= 0):
        raise ParameterError(f"steps = {steps!r}: need an integer >= 0")
    lo, hi = _check_bounds(names, bounds)
    p0 = np.array([float(np.asarray(params0[n])) for n in names])
    for n, v, a, b in zip(names, p0.tolist(), lo.tolist(), hi.tolist()):
        if not (a <= v <= b):
            raise ParameterError(f"{n} = {v!r}{_unit(n)}: the start lies outside its bounds [{a!r}, {b!r}]")
    project = _projector(names, lo, hi, budget)
    span = hi - lo
    f = _value_and_grad_fn(objective, names)
    pen = None if penalty is None else jax.jit(jax.value_and_grad(penalty))
    optimiser = optax.adam(0.05) if optimiser is None else optimiser

    def to_params(x):
        return {n: float(v) for n, v in zip(names, lo + x * span)}

    def evaluate(x):
        p = to_params(x)
        v, g = f(p)
        obj = float(v)
        g = np.array([float(g[n]) for n in names])
        if pen is not None:
            pv, pg = pen({n: jnp.asarray(p[n], float) for n in names})
            v = obj + float(pv)
            g = g + np.array([float(pg[n]) for n in names])
        return p, float(v), obj, g

    x = project((p0 - lo) / span)
    state = optimiser.init(jnp.asarray(x))
    xs, vals, objs, grads = [], [], [], []
    for k in range(steps + 1):
        p, v, obj, g = evaluate(x)
        xs.append(lo + x * span)
        vals.append(v)
        objs.append(obj)
        grads.append(g)
        if progress is not None:
            progress(k, p, v)
        if k == steps:
            break
        upd, state = optimiser.update(jnp.asarray(g * span), state, jnp.asarray(x))
        x_new = project(np.asarray(optax.apply_updates(jnp.asarray(x), upd), float))
        if np.max(np.abs(x_new - x)) <= tol:
            break
        x = x_new
    xs, grads = np.array(xs), np.array(grads)
    vals = np.asarray(vals, float)
    return OptimisationHistory(names=names, params={n: xs[:, i] for i, n in enumerate(names)},
                               values=vals, objective=np.asarray(objs, float),
                               gradients={n: grads[:, i] for i, n in enumerate(names)},
                               best=int(np.argmin(vals)))


# ---- mesh orders and the order-clearance penalty -----------------------------------
def mesh_orders(system, harmonics: int | None = None) -> np.ndarray:
    """The mesh orders ``k Z_j`` (per input revolution) of every mesh j, sorted.

    ``harmonics``: k = 1..harmonics; default (None) the harmonics that the model's mesh
    excitation holds (the length of each mesh's kappa/delta/upsilon series: 3 for the
    paper's tables, so Z1, 2 Z1, 3 Z1 and the same for mesh 2).
    """
    train = as_train(system)
    z = np.asarray(train.mesh_orders, float)
    if harmonics is None:
        ks = [max(int(np.size(m.excitation.kappa)), int(np.size(m.excitation.delta)),
                  int(np.size(m.excitation.upsilon)), 1) for m in train.meshes]
    elif isinstance(harmonics, (int, np.integer)) and harmonics >= 1:
        ks = [int(harmonics)] * z.size
    else:
        raise ParameterError(f"harmonics = {harmonics!r}: need an integer >= 1")
    return np.sort(np.concatenate([np.arange(1, k + 1) * zj for zj, k in zip(z, ks)]))


def mesh_order_penalty(ze, system, *, width: float = 0.5, harmonics: int | None = None):
    """Order-clearance penalty ``P(Ze) = sum_m B((Ze - m) / width)`` over the mesh orders m.

    ``m`` runs over :func:`mesh_orders` (``k Z_j``, k = 1..harmonics, default the harmonics of
    the mesh excitation; for the paper's train Z1 = 20 and Z1 Z3 / Z2 = 8.049, Sec. 2.2), and
    ``B(u) = (1 - u^2)^3`` for ``|u| < 1``,
    0 otherwise: B(0) = 1 where the ripple order Ze equals a mesh order (the ripple and
    the mesh then drive the same frequency and their resonances coincide on the speed
    axis, paper Sec. 3.1), exactly 0 once Ze is ``width`` orders or more from every mesh
    order, and twice continuously differentiable. Dimensionless; traceable in ``ze``.

    Args:
        ze: ripple order (real, per input revolution).
        system: supplies the mesh orders.
        width: half-width of each bump (orders, > 0).
        harmonics: mesh harmonics counted (default: those of the excitation).
    """
    if not (math.isfinite(float(width)) and width > 0):
        raise ParameterError(f"width = {width!r} orders: must be finite and positive")
    u = (jnp.asarray(ze, float) - jnp.asarray(mesh_orders(system, harmonics))) / width
    inside = jnp.abs(u) < 1.0
    return jnp.sum(jnp.where(inside, (1.0 - jnp.where(inside, u, 0.0) ** 2) ** 3, 0.0))


__all__ = ["Budget", "OptimisationHistory", "minimise", "mesh_orders", "mesh_order_penalty",
           "resonance_speeds", "band_speeds", "BandObjective"]
