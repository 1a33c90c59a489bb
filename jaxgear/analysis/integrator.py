"""The one integrator of the sweeps, the recorded histories and the objectives: classical
RK4 in blocks of steps tied to the input-shaft angle, and the sweeps' excitation table.

The step is ``h = 2 pi / (w1 steps_per_rev)``; each block holds ``steps_per_rev /
BLOCKS_PER_REV`` steps whose time-only inputs (excitations) are evaluated for all stage
times at once, then the steps run in a ``lax.scan`` over the state-dependent part of the
vector field (:func:`jaxgear.model.equations.dynamics`). With a constant mean motor
torque the excitations repeat after one fundamental period, and :func:`sweep_table`
tabulates them once per sweep. :func:`_measure` integrates while accumulating the
steady-state metrics of a measuring window (rms, peak-to-peak, mean, forces, torques).
"""

from __future__ import annotations

import math
from fractions import Fraction

import jax
import jax.numpy as jnp
import numpy as np

from .._errors import _concrete
from ..model.equations import (Prepared, coordinates, dynamics, excitation_steps, excitation_table, mesh_forces,
                               prepare, start_trig, static_coordinates_of, step_rotations)
from ..model.graph import as_train
from ..model.linear_form import apply_q, reported_rows, with_spin
from .windows import BLOCKS_PER_REV


# ---- RK4 steps -----------------------------------------------------------------------
def _packed(ex):
    """(array (P, F), unpack): the leaves of a pytree with leading axis P side by side, so
    that a scan slices one array per step instead of one per leaf (measured: 18% off the
    step loop of the sweep)."""
    leaves, tree = jax.tree_util.tree_flatten(ex)
    p = leaves[0].shape[0]
    shapes = [leaf.shape[1:] for leaf in leaves]
    sizes = [math.prod(sh) for sh in shapes]
    arr = jnp.concatenate([leaf.reshape(p, -1) for leaf in leaves], axis=1)

    def unpack(row):
        out, i = [], 0
        for sh, n in zip(shapes, sizes):
            out.append(row[i:i + n].reshape(sh))
            i += n
        return jax.tree_util.tree_unflatten(tree, out)

    return arr, unpack


def rk4_steps(model, form, ex, y, h, save: bool = True, packed: bool = True):
    """Classical RK4 steps of length ``h`` (s) under precomputed excitations.

    Args:
        ex: the :class:`jaxgear.model.equations.Excitation` at the 2 N + 1 half-step
            times ``t0, t0 + h/2, ..., t0 + N h`` (leading axis).
        y: state at ``t0``, shape (2 n,).
        save: keep every step-end state; otherwise only the last.
        packed: hand each step its excitations as one array (:func:`_packed`). Faster
            forward (18% off the sweep's step loop); in reverse mode the transposed
            slicing costs more than that at every step, so the gradient path passes False
            (measured on the 41-speed band objective: the gradient 0.79-0.87 s packed,
            0.55-0.73 s not).

    Returns (ys, stages): the N step-end states, shape (N, 2 n) (with ``save=False`` the
    last one, shape (2 n,)), and the excitations at (step starts, midpoints, step ends).
    """
    stages = (jax.tree_util.tree_map(lambda a: a[0:-1:2], ex),
              jax.tree_util.tree_map(lambda a: a[1::2], ex),
              jax.tree_util.tree_map(lambda a: a[2::2], ex))
    if packed:
        arr, unpack = _packed(ex)
        xs = jnp.stack([arr[0:-1:2], arr[1::2], arr[2::2]], axis=1)    # (N, 3, F)
    else:
        xs, unpack = stages, lambda e: e

    def step(y, e):
        e0, em, e1 = unpack(e[0]), unpack(e[1]), unpack(e[2])
        k1 = dynamics(model, form, y, e0)
        k2 = dynamics(model, form, y + h / 2 * k1, em)
        k3 = dynamics(model, form, y + h / 2 * k2, em)
        k4 = dynamics(model, form, y + h * k3, e1)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y, (y if save else None)

    y_end, ys = jax.lax.scan(step, y, xs)
    return (ys if save else y_end), stages


def _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev, accumulate=None, acc0=None,
            record=False, checkpoint=False, table=None, packed=True):
    """Integrate ``n_blocks`` blocks of RK4 steps from shaft angle ``theta`` (rad).

    In each block the time-only inputs are first evaluated for every stage time at once
    (:func:`jaxgear.model.equations.excitation_steps`: cosines and sines at the block's
    first instant, carried to the others by angle addition with rotations built once per
    call), then the steps run in a ``lax.scan`` over the state-dependent part
    (:func:`jaxgear.model.equations.dynamics`). This is the one
    integrator of the sweeps, the recorded histories and the objectives
    (:mod:`jaxgear.analysis.sensitivity`).

    Args:
        accumulate: optional ``accumulate(acc, kb, zs, forces, torques) -> acc``, called
            after every block with the block index ``kb`` (float), the step-end
            coordinates ``zs`` (block, C) (mesh deflections q_j, shaft twists:
            :func:`coordinates`), their :class:`MeshState` and the shaft torques (N m),
            shape (block, shafts); ``acc0`` is the initial accumulator.
        record: also return every step-end coordinate vector, mesh force and shaft torque.
        checkpoint: rematerialise each block in reverse mode (memory O(blocks)).
        table: the sweep's :class:`jaxgear.model.equations.ExcitationTable`
            (:func:`sweep_table`), or None. With it each block's excitation is one slice of
            the table instead of an evaluation; ``theta`` must then be a whole number of
            half steps (every sweep's angle is: it starts at 0 and moves by whole blocks).
        packed: see :func:`rk4_steps` (False on the gradient path).

    Returns (theta, y, acc or None), or (theta, y, (coordinates, forces, torques)) with ``record``.
    """
    block = steps_per_rev // BLOCKS_PER_REV
    h = 2 * jnp.pi / (w1 * steps_per_rev)
    t0 = theta / w1
    train, form = prepare(model, system)
    form = with_spin(form, w1)                 # a coupled train's gyroscopic term at this speed
    keep = accumulate is not None or record
    kbs = jnp.arange(n_blocks, dtype=float)
    if table is None:
        loads = train.excitation_loads()                                   # once per call
        rotations = step_rotations(model, train, w1, h / 2, 2 * block + 1)     # once per call
        starts = start_trig(model, train, t0 + kbs * block * h, w1)        # every block's, at once
    else:
        first = jnp.round(theta / table.dtheta).astype(int)               # half steps from 0
        starts = first + 2 * block * jnp.arange(n_blocks)

    def block_excitation(kb, start):
        if table is None:
            return excitation_steps(model, train, t0 + kb * block * h, w1, rotations, start, loads)
        return table.lookup(start, 2 * block + 1, w1)

    def one_block(carry, xs):
        y, acc = carry
        kb, start = xs
        ex = block_excitation(kb, start)
        ys, stages = rk4_steps(model, form, ex, y, h, save=keep, packed=packed)
        y = ys[-1] if keep else ys
        if keep:
            ms = jax.vmap(lambda yy, e: mesh_forces(model, form, yy, e))(ys, stages[2])
            zs = jax.vmap(lambda yy, e: coordinates(form, yy, e))(ys, stages[2])
            zs = reported_rows(form, zs, ms.force, stages[2].torque)   # coupled: left-out modes
            m = form.n_mesh
            ns = form.shaft_k.shape[0]
            zr = apply_q(form, ys[:, form.n:])[:, m:]
            taus = form.shaft_k * zs[:, m:m + ns] + form.shaft_c * zr      # shaft torques (N m)
        if accumulate is not None:
            acc = accumulate(acc, kb, zs, ms, taus)
        return (y, acc), ((zs, ms.force, taus) if record else None)

    if checkpoint:
        one_block = jax.checkpoint(one_block)
    (y, acc), rec = jax.lax.scan(one_block, (y, acc0), (kbs, starts))
    theta = theta + n_blocks * 2 * jnp.pi / BLOCKS_PER_REV
    if record:
        return theta, y, jax.tree_util.tree_map(lambda a: a.reshape((a.shape[0] * a.shape[1],) + a.shape[2:]), rec)
    return theta, y, acc


# ---- the excitation table of the sweeps -----------------------------------------------
#: Largest excitation table :func:`sweep_table` builds (entries); the paper's train at 16
#: steps per mesh cycle needs 13 201 (20.5 revolutions of 640 half steps, and one block).
MAX_TABLE_ENTRIES = 1 << 18


def sweep_table(model, system, steps_per_rev: int):
    """The excitation table of the sweeps (:class:`jaxgear.model.equations.ExcitationTable`),
    or None where the excitation is not a function of the shaft angle alone.

    The steps are tied to the input-shaft angle (half step pi / steps_per_rev), so with a
    constant mean motor torque every excitation repeats after one fundamental period
    tau_f = 1 / GCD(mesh orders, Ze) revolutions (docs/model.md 8), whatever the speed: it
    is tabulated once over that period, at every half step, and each block of steps takes
    its slice. The result is the same as evaluating the series at every stage, to rounding
    (``tests/test_sweep_table.py``).

    None (the sweeps then evaluate the excitation in every block by angle addition) when:
    the motor reverses (a finite ``t_star``); Ze or t_star is traced (a design parameter
    under ``jit``/``grad``); Ze is not a fraction of denominator at most 1000; the period is
    not a whole number of half steps; or the table would exceed :data:`MAX_TABLE_ENTRIES`.
    """
    train = system.train if isinstance(system, Prepared) else as_train(system)
    ze, t_star = _concrete(train.motor.ze), _concrete(train.motor.t_star)
    if ze is None or t_star is None or ze.ndim or t_star.ndim or np.isfinite(t_star):
        return None
    ze_frac = Fraction(float(ze)).limit_denominator(1000)
    if float(ze_frac) != float(ze):
        return None
    try:
        order = train.fundamental_order(float(ze))
    except (ValueError, ZeroDivisionError):
        return None
    if order <= 0:
        return None
    period = Fraction(2 * steps_per_rev) / order                  # half steps per tau_f
    block = steps_per_rev // BLOCKS_PER_REV
    if period.denominator != 1 or period + 2 * block > MAX_TABLE_ENTRIES:
        return None
    return excitation_table(model, train, math.pi / steps_per_rev, int(period), 2 * block)


def _aligned(theta, steps_per_rev) -> bool:
    """Whether every angle (rad) is a whole number of half steps pi / steps_per_rev."""
    k = np.asarray(theta, float) * steps_per_rev / np.pi
    return bool(np.all(np.abs(k - np.round(k)) < 1e-6))


# ---- settle and measure ----------------------------------------------------------------
def _advance(model, system, w1, theta, y, n_blocks, steps_per_rev, table=None):
    """Integrate ``n_blocks`` blocks from shaft angle ``theta`` (rad); returns (theta, y)."""
    theta, y, _ = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev, table=table)
    return theta, y


def measure_constants(model, system):
    """(ref, fbar): the static rows that :func:`_measure` measures about and the mean mesh
    forces (N), constants of a train. A caller that measures one train at many speeds
    and lanes may build them once and pass them on (a coupled train's are linear solves:
    :func:`jaxgear.study.batch.sweep_batch`)."""
    train, form = prepare(model, system)
    return static_coordinates_of(model, train, form), train.mean_mesh_forces()


def _measure(model, system, w1, theta, y, n_blocks, steps_per_rev, table=None, constants=None):
    """Integrate while accumulating the steady-state metrics of the window;
    ``constants``: :func:`measure_constants`, if the caller has them."""
    prepared = prepare(model, system)
    train, form = prepared
    ref, fbar = measure_constants(model, prepared) if constants is None else constants
    n, m = ref.shape[0], form.n_mesh
    b = train.half_backlash

    tref = form.shaft_k * ref[m:m + form.shaft_k.shape[0]]

    n_t = tref.shape[0]
    # (sums, maxima, minima): each a single reduction per block over the quantities side by
    # side, [dq, dq^2, dF, dF^2, dtau, dtau^2, separated], [dq, |F|] and [dq, q - e] (eleven
    # reductions made the measuring blocks 1.6x slower than the settling ones)
    cuts = np.cumsum([n, n, m, m, n_t, n_t])

    def accumulate(acc, kb, zs, ms, taus):
        dq = zs - ref
        df = ms.force - fbar
        dt = taus - tref
        sums, maxs, mins = acc
        sep = (ms.relative <= b).astype(dq.dtype)
        block_sums = jnp.concatenate([dq, dq * dq, df, df * df, dt, dt * dt, sep], axis=1).sum(0)
        block_max = jnp.concatenate([dq, jnp.abs(ms.force)], axis=1).max(0)
        block_min = jnp.concatenate([dq, ms.relative], axis=1).min(0)
        return sums + block_sums, jnp.maximum(maxs, block_max), jnp.minimum(mins, block_min)

    acc0 = (jnp.zeros(int(cuts[-1]) + m), jnp.full(n + m, -jnp.inf), jnp.full(n + m, jnp.inf))
    theta, y, acc = _blocks(model, prepared, w1, theta, y, n_blocks, steps_per_rev, accumulate, acc0,
                            table=table)
    sums, maxs, mins = acc
    s1, s2, f1, f2, t1, t2, nsep = jnp.split(sums, cuts)
    qmax, fmax = maxs[:n], maxs[n:]
    qmin, rmin = mins[:n], mins[n:]
    count = n_blocks * (steps_per_rev // BLOCKS_PER_REV)

    def mean_rms(a1, a2):
        mean = a1 / count
        return mean, jnp.sqrt(jnp.maximum(a2 / count - mean ** 2, 0.0))

    mean, rms = mean_rms(s1, s2)
    fmean, frms = mean_rms(f1, f2)
    tmean, trms = mean_rms(t1, t2)
    stats = {
        "rms": rms, "mean": mean + ref, "p2p": qmax - qmin,
        "max_force_ratio": fmax / fbar,
        "separated_fraction": nsep / count, "min_relative": rmin,
        "force_mean": fmean + fbar, "force_rms": frms, "torque_mean": tmean + tref, "torque_rms": trms,
    }
    return theta, y, stats
