"""Batched sweeps: many designs of one gear train, up and down over one speed grid, in one call.

The numerics of a design study (:mod:`jaxgear.study`), free of I/O. A batch of B
designs is one compiled call: ``vmap`` over the designs and over the two directions of
the sweep's continuation (:func:`jaxgear.analysis.sweep.sweep_continuation`), a
``lax.scan`` over the speeds in each. It is the same integrator, the same windows and
the same metrics as the sweep, so a design of a batch gives the numbers that
``sweep_continuation`` gives for that design alone (``tests/test_study.py``).

Each design is the base train with the study's parameters set
(:func:`jaxgear.model.paths.set_value`, traceable), so the varied values are the only
inputs that change between designs: one compilation serves every batch of a study.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import SolverError
from ..analysis.continuation import continue_orbits, periodic_orbit
from ..analysis.metrics import GRAZING_DEPTH
from ..analysis.periodic import excitation_only
from ..analysis.shooting import shooting
from ..analysis.integrator import measure_constants
from ..analysis.sweep import Windows, _advance, _measure, sweep_table
from ..model.coupled.train import CoupledTrain
from ..model.excitation import rpm_to_rad_s
from ..model.equations import GearTrainModel, prepare, static_equilibrium
from ..model.paths import set_value

#: Directions of a study's sweeps, in the order of the ``branch`` dimension.
DIRECTIONS = ("up", "down")


def design_train(base, names, values, factors=None):
    """``base`` (a :class:`GearTrain`) with ``names[i]`` set to ``values[i]`` (SI units).

    ``factors``: optional ``{i: (targets, base_values)}``: parameter ``i`` is then a
    dimensionless factor that multiplies the base value of every target name.
    Traceable: ``values`` may be a tracer (no checks then).
    """
    train = base
    for i, name in enumerate(names):
        if factors and i in factors:
            targets, base_values = factors[i]
            for t, b in zip(targets, base_values):
                train = set_value(train, t, values[i] * b)
        else:
            train = set_value(train, name, values[i])
    return train


def _design(model, base, names, factors, values, steps_per_rev):
    """(prepared, y0, table, constants) of one design: its train and linear form (built once:
    a coupled train's modal basis is an eigensolve), its static equilibrium, its excitation
    table and what its measurements are taken about (:func:`measure_constants`)."""
    train = prepare(model, design_train(base, names, values, factors))
    return (train, static_equilibrium(model, train), sweep_table(model, train, steps_per_rev),
            measure_constants(model, train))


def _lanes(model, train, y0, table, constants, w1, directions, windows):
    """The design's sweeps, one lane per direction (vmapped), its rows ascending."""
    def lane(grid):
        theta, y = _advance(model, train, grid[0], jnp.zeros(()), y0, windows.start_blocks,
                            windows.steps_per_rev, table)

        def step(carry, w):
            theta, y = carry
            theta, y = _advance(model, train, w, theta, y, windows.settle_blocks, windows.steps_per_rev, table)
            theta, y, stats = _measure(model, train, w, theta, y, windows.measure_blocks,
                                       windows.steps_per_rev, table, constants)
            return (theta, y), (stats, jnp.all(jnp.isfinite(y)))

        _, (stats, finite) = jax.lax.scan(step, (theta, y), grid)
        b = train.train.half_backlash
        rmin = stats.pop("min_relative")
        stats["motion"] = jnp.where(rmin < -b - GRAZING_DEPTH, 2, jnp.where(rmin < b - GRAZING_DEPTH, 1, 0))
        return stats, finite

    grids = jnp.stack([w1 if d == "up" else w1[::-1] for d in directions])
    stats, finite = jax.vmap(lane)(grids)
    # the down lane ran from the top speed: store its rows ascending, as the sweep does
    flip = jnp.asarray([d == "down" for d in directions])

    def ascending(a):
        return jnp.where(flip.reshape((-1,) + (1,) * (a.ndim - 1)), jnp.flip(a, axis=1), a)

    return jax.tree_util.tree_map(ascending, stats), ascending(finite)


def _one_design(model, base, names, factors, values, w1, directions, windows):
    return _lanes(model, *_design(model, base, names, factors, values, windows.steps_per_rev), w1,
                  directions, windows)


@eqx.filter_jit
def _batch(model, base, names, factors, values, w1, directions, windows):
    return jax.vmap(lambda v: _one_design(model, base, names, factors, v, w1, directions, windows))(values)


_design_jit = eqx.filter_jit(_design)


@eqx.filter_jit
def _batch_built(model, built, w1, directions, windows):
    return jax.vmap(lambda b: _lanes(model, *b, w1, directions, windows))(built)


def _coupled_batch(model, base, names, factors, values, w1, directions, windows):
    """A coupled train's batch: each design's form built on its own (one compiled program,
    called per design), the forms stacked, and only the sweeps vmapped. A vmap over the
    building itself deadlocked XLA's CPU thread pool: the batched triangular solves of the
    eigensolve (LAPACK trsm, split over the pool by ``ParallelBatchMap``) ran on the pool's
    workers and waited for sub-tasks no free worker could take (seen with gdb at 16 designs
    on this 2-core machine: both workers in ``lapack_dtrsm_ffi``); the static solves of the
    measurements are built with the form for the same reason (Cholesky and LU, seen the
    same way in the vmapped sweeps)."""
    built = [_design_jit(model, base, names, factors, values[i], windows.steps_per_rev)
             for i in range(values.shape[0])]
    return _batch_built(model, jax.tree_util.tree_map(lambda *a: jnp.stack(a), *built), w1, directions,
                        windows)


def sweep_batch(base, model: GearTrainModel, names, values, rpm, windows: Windows, *,
                factors=None, directions=DIRECTIONS) -> dict:
    """Up/down continuation sweeps of a batch of designs in one vmapped call.

    Args:
        base: the base :class:`GearTrain`.
        names: the varied parameters (dotted or short names, or factor names).
        values: shape (B, P), SI units, one row per design.
        rpm: ascending speed grid (rev/min), shape (S,).
        windows: the study's integration windows (the same for every design).
        factors: see :func:`design_train`.
        directions: the sweep directions, a subset of :data:`DIRECTIONS` in that order.

    Returns:
        {metric: NumPy array of shape (B, branches, S, ...)}: ``rms``, ``p2p``, ``mean``
        (coordinates), ``max_force_ratio``, ``separated_fraction``, ``motion`` (meshes),
        ``force_rms`` (meshes), as :class:`jaxgear.analysis.sweep.Branch` defines them.

    Raises:
        SolverError: a design's state became non-finite (naming the design rows).
    """
    values = jnp.asarray(values, float)
    w1 = rpm_to_rad_s(jnp.asarray(np.asarray(rpm, float)))
    # the windows are static: drop their note (text only), so that studies whose windows
    # count the same steps share one compiled program
    windows = dataclasses.replace(windows, note="")
    run = _coupled_batch if isinstance(base, CoupledTrain) else _batch
    stats, finite = run(model, base, tuple(names), factors, values, w1, tuple(directions), windows)
    out = {k: np.asarray(v) for k, v in stats.items()}
    ok = np.asarray(finite) & np.all(np.isfinite(out["rms"]), axis=-1)
    if not np.all(ok):
        rows = np.flatnonzero(~np.all(ok, axis=(1, 2)))
        raise SolverError(f"sweep batch: the state became non-finite for design rows {rows[:8].tolist()};"
                          " use more steps_per_cycle")
    return out


def _value_and_gradient(objective, base, names, factors, v):
    """The objective and its gradient at one design's values ``v``."""
    return jax.value_and_grad(lambda p: objective(design_train(base, names, p, factors)))(v)


@eqx.filter_jit
def _objective_batch(objective, base, names, factors, values):
    return jax.vmap(lambda v: _value_and_gradient(objective, base, names, factors, v))(values)


_objective_one = eqx.filter_jit(_value_and_gradient)


def objective_batch(objective, base, names, values, *, factors=None):
    """Value and gradient of ``objective`` (:func:`jaxgear.analysis.sensitivity.make_objective`)
    at every design of a batch: one vmapped reverse-mode pass.

    Returns (value (B,), gradient (B, P)): the objective's unit, and that unit per SI
    unit of each parameter (per unit of a factor).

    Raises:
        SolverError: a non-finite value or gradient (naming the design rows).
    """
    values = jnp.asarray(values, float)
    if isinstance(base, CoupledTrain):         # one design after another (_coupled_batch says why)
        out = [_objective_one(objective, base, tuple(names), factors, v) for v in values]
        value, grad = np.asarray([o[0] for o in out]), np.asarray([o[1] for o in out])
    else:
        value, grad = _objective_batch(objective, base, tuple(names), factors, values)
        value, grad = np.asarray(value), np.asarray(grad)
    bad = ~np.isfinite(value) | ~np.all(np.isfinite(grad), axis=1)
    if np.any(bad):
        raise SolverError(f"objective batch: non-finite value or gradient for design rows"
                          f" {np.flatnonzero(bad)[:8].tolist()}")
    return value, grad


def design_folds(train, model: GearTrainModel, band, *, max_folds: int = 4, march: int = 60):
    """The fold speeds (rev/min) of a design's ripple-only periodic orbits over ``band``.

    The branch of periodic orbits of ``train`` with its mesh excitations off
    (:func:`jaxgear.analysis.periodic.excitation_only`, "ripple": the S-curve whose folds
    are the jumps of the ripple resonance, docs/model.md 10), from the orbit reached by
    marching ``march`` periods at the band's lower end, continued by pseudo-arclength to
    the upper end (:func:`jaxgear.analysis.continuation.continue_orbits`, a branch may end
    at a limit). Not vmapped: one design at a time (about a second each, warm).

    Returns (folds, status): the fold speeds ascending, NaN-padded to ``max_folds``, and
    the number found (-1 when the continuation failed: a :class:`SolverError`; the sweep
    of that design is kept).
    """
    out = np.full(max_folds, np.nan)
    lo, hi = float(band[0]), float(band[1])
    try:
        problem = shooting(excitation_only(train, "ripple"), model)
        orbit = periodic_orbit(problem, lo, march=march)
        branch = continue_orbits(problem, lo, hi, orbit=orbit, on_stall="end", stall_points=30)
    except SolverError:
        return out, -1
    folds = sorted(float(f.value) for f in branch.folds())
    out[:min(len(folds), max_folds)] = folds[:max_folds]
    return out, len(folds)
