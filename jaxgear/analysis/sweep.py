"""Steady-state forced response over speed grids (paper Sec. 2.2-3, Figs. 2, 5-12).

Two ways to sweep a grid of input speeds:

* :func:`sweep_parallel` runs every speed at once (``vmap``) from one or several
  initial states, e.g. the lower branch and an impacting one, to map coexisting
  motions in one parallel run.
* :func:`sweep_continuation` sweeps up and/or down, each speed starting from the
  state reached at the previous one, as the paper does; up and down run side by side
  in two threads.

Integration: fixed-step classical RK4 on the one vector field
(:func:`jaxgear.vector_field`), with the step tied to the input-shaft angle,
``h = 2 pi / (w1 N_rev)``, ``N_rev = steps_per_cycle * max(Z1, Ze)`` steps per
revolution. Excitations are functions of the shaft angle theta = w1 t, so a speed
change continues the angle (``t0 = theta / w1``): the excitation phases carry over and
continuation needs only a short settle. ``tests/test_sweep.py`` checks the result
against diffrax's adaptive Tsit5 and against the linear frequency-domain response.

Windows (:func:`choose_windows`) come from the physics: settle for a number of the
slowest gear-mode decay times ``1 / (zeta_i w_i)`` at the highest speed of the grid;
measure over whole fundamental periods tau_f = 2 pi / (w1 GCD(Z1, Z1 Z3/Z2, Ze))
(docs/model.md 8) when tau_f is at most ``max_measure_revs`` revolutions, otherwise over
``max_measure_revs`` revolutions (for the paper's Ze = 12, tau_f = 20.5 revolutions;
8 revolutions hold the rms of the linear response within 0.4%).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError, _concrete, check_positive, check_speed
from .._runtime import compile_seconds
from ..model.excitation import rpm_to_rad_s
from ..analysis.metrics import GRAZING_DEPTH, MOTION_NAMES
from ..model.equations import (GearTrainModel, coordinate_count, coordinates, dynamics, excitation_steps, mesh_forces,
                               prepare, start_trig, static_coordinates, static_equilibrium,
                               step_rotations, excitation_table)
from ..model.graph import as_train
from ..model.linear_form import apply_q
from ..analysis.modes import modes
from ..model.params import Drivetrain

#: Excitations are evaluated in blocks of steps_per_rev / BLOCKS_PER_REV steps.
BLOCKS_PER_REV = 8

#: Largest w_max h (rad per step) that :func:`choose_windows` lets the highest natural
#: frequency take at the lowest speed: classical RK4 is stable for w h < 2.83 on the
#: imaginary axis; 2.5 leaves a margin for the stiffness variation and the contact.
MAX_STEP_ANGLE = 2.5


@dataclass(frozen=True)
class Windows:
    """Integration windows of a sweep (all counts are per speed).

    Attributes:
        steps_per_rev: RK4 steps per input revolution.
        start_revs: settle revolutions from the initial state (first speed, or every
            speed of a parallel sweep).
        settle_revs: settle revolutions after each speed change in a continuation.
        measure_revs: revolutions over which the metrics are taken.
        note: how they were chosen. Not part of equality: windows are static data of the
            compiled integrators, and a note that differs only in a quoted decay time (a
            calibrated stiffness, another design) must not compile them again.
    """

    steps_per_rev: int
    start_revs: int
    settle_revs: int
    measure_revs: float
    note: str = field(default="", compare=False)

    @property
    def start_blocks(self):
        return int(self.start_revs * BLOCKS_PER_REV)

    @property
    def settle_blocks(self):
        return int(self.settle_revs * BLOCKS_PER_REV)

    @property
    def measure_blocks(self):
        return max(1, int(round(self.measure_revs * BLOCKS_PER_REV)))


def check_rpm_grid(rpm) -> np.ndarray:
    rpm = np.atleast_1d(np.asarray(rpm, float))
    if rpm.size == 0:
        raise ParameterError("rpm is empty: the speed range holds no speed")
    check_speed("rpm", rpm)
    return rpm


def choose_windows(system: Drivetrain, rpm, *, steps_per_cycle: int = 16,
                   settle_time_constants: float = 6.0, start_time_constants: float = 10.0,
                   max_measure_revs: float = 8.0, measure_revs: float | None = None) -> Windows:
    """Windows from the physics of ``system`` over the speed grid ``rpm`` (rev/min).

    The steps per revolution are raised above ``steps_per_cycle`` where the highest
    natural frequency f_max would otherwise take more than :data:`MAX_STEP_ANGLE` rad
    per step at the lowest speed (RK4's stability limit; stiff planet modes need it):
    ``2 pi f_max h <= 2.5`` with ``h = 60 / (rpm_min steps_per_rev)``. Such a mode is
    stable but damped by the integrator; ask for more ``steps_per_cycle`` to resolve it.

    Args:
        steps_per_cycle: RK4 steps per period of the fastest fundamental excitation
            (mesh 1 at Z1 or the ripple at Ze per revolution).
        settle_time_constants: continuation settle, in slowest gear-mode decay times
            ``1 / (zeta_i w_i)`` at the highest speed.
        start_time_constants: settle from an initial state, in the same unit.
        max_measure_revs: cap on the measuring window (revolutions).
        measure_revs: force the measuring window (revolutions).
    """
    rpm = check_rpm_grid(rpm)
    if steps_per_cycle < 4:
        raise ParameterError(f"steps_per_cycle = {steps_per_cycle}: need at least 4")
    ze = float(np.asarray(system.motor.ze))
    order = max(max(as_train(system).mesh_orders), ze)
    steps_per_rev = BLOCKS_PER_REV * int(math.ceil(steps_per_cycle * order / BLOCKS_PER_REV))
    m = modes(system)
    f_max = float(np.max(np.asarray(m.frequencies_hz)))
    need = 2 * math.pi * f_max * 60.0 / float(np.min(rpm)) / MAX_STEP_ANGLE
    raised = ""
    if need > steps_per_rev:
        raised = (f" (raised from {steps_per_rev}: the highest mode, {f_max:.6g} Hz, at most"
                  f" {MAX_STEP_ANGLE:g} rad per step at {float(np.min(rpm)):g} rpm)")
        steps_per_rev = BLOCKS_PER_REV * int(math.ceil(need / BLOCKS_PER_REV))
    sigma = np.asarray(m.damping_ratios) * 2 * np.pi * np.asarray(m.frequencies_hz)
    tau = 1.0 / float(np.min(sigma))                      # slowest decay time (s)
    rev_time = 60.0 / float(np.max(rpm))                  # shortest revolution (s)
    settle = max(1, int(math.ceil(settle_time_constants * tau / rev_time)))
    start = max(settle, int(math.ceil(start_time_constants * tau / rev_time)))
    try:
        f_order = float(system.fundamental_order(ze))
        tau_f_revs = 1.0 / f_order if f_order > 0 else math.inf
    except (ValueError, ZeroDivisionError):
        tau_f_revs = math.inf
    if measure_revs is None:
        if tau_f_revs <= max_measure_revs:
            measure_revs = tau_f_revs * max(1, math.floor(max_measure_revs / tau_f_revs))
            how = f"{measure_revs / tau_f_revs:.0f} fundamental period(s) tau_f = {tau_f_revs:g} rev"
        else:
            measure_revs = max_measure_revs
            how = f"capped at {max_measure_revs:g} rev (tau_f = {tau_f_revs:g} rev)"
    else:
        check_positive("measure_revs", measure_revs, "rev")
        how = f"{measure_revs:g} rev as asked (tau_f = {tau_f_revs:g} rev)"
    note = (f"{steps_per_rev} RK4 steps/rev{raised}; decay time {tau * 1e3:.2f} ms; settle {settle} rev"
            f" per speed ({start} rev from the initial state); measure {how}")
    measure_revs = max(1, round(measure_revs * BLOCKS_PER_REV)) / BLOCKS_PER_REV
    return Windows(steps_per_rev=steps_per_rev, start_revs=start, settle_revs=settle,
                   measure_revs=float(measure_revs), note=note)


# ---- the integrator ------------------------------------------------------------------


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
    (:mod:`jaxgear._sensitivity`).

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
            m = form.n_mesh
            zr = apply_q(form, ys[:, form.n:])[:, m:]
            taus = form.shaft_k * zs[:, m:] + form.shaft_c * zr            # shaft torques (N m)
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
    from fractions import Fraction

    train = as_train(system)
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


def _advance(model, system, w1, theta, y, n_blocks, steps_per_rev, table=None):
    theta, y, _ = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev, table=table)
    return theta, y


def _measure(model, system, w1, theta, y, n_blocks, steps_per_rev, table=None):
    """Integrate while accumulating the steady-state metrics of the window."""
    train, form = prepare(model, system)
    ref = static_coordinates(model, train)
    n, m = ref.shape[0], form.n_mesh
    b = train.half_backlash

    fbar = train.mean_mesh_forces()
    tref = form.shaft_k * ref[m:]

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
    theta, y, acc = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev, accumulate, acc0,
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


def _motion_code(min_relative, half_backlash, depth=GRAZING_DEPTH):
    sep = min_relative < half_backlash - depth
    coast = min_relative < -half_backlash - depth
    return np.where(coast, 2, np.where(sep, 1, 0))


# ---- results -------------------------------------------------------------------------
@dataclass
class Branch:
    """Metrics of one sweep direction or initial state, per speed.

    Convention (all analysis results): NumPy float64 arrays (``motion`` integer codes),
    speeds ascending whatever order they were run in (the down sweep runs from the top
    speed down; its rows are stored ascending), per-speed arrays shaped (speeds, ...).

    Attributes:
        label: "up", "down", or the initial-state name of a parallel sweep.
        rpm: speeds (rev/min), ascending, shape (S,).
        rms: rms about the mean of (q1, q2[, xi]) (m[, rad]), shape (S, dof).
        p2p: peak-to-peak of the same, shape (S, dof).
        mean: mean of the same, shape (S, dof).
        max_force_ratio: max |F_j| / Fbar_j, shape (S, 2).
        separated_fraction: fraction of the window off the drive flank, shape (S, 2).
        motion: 0 NI, 1 SSI, 2 DSI per mesh (:mod:`jaxgear._metrics`), shape (S, 2).
        state: state at the end of each speed (SI), shape (S, 2 n).
        theta: input-shaft angle at the end of each speed (rad), shape (S,).
        force_mean, force_rms: mean and rms about it of every mesh force F_j (N),
            shape (S, meshes).
        torque_mean, torque_rms: the same for the torque in every shaft of the model
            (N m), shape (S, shafts).
        names: coordinate names (meshes, then shafts) of rms, p2p and mean.
    """

    label: str
    rpm: np.ndarray
    rms: np.ndarray
    p2p: np.ndarray
    mean: np.ndarray
    max_force_ratio: np.ndarray
    separated_fraction: np.ndarray
    motion: np.ndarray
    state: np.ndarray
    theta: np.ndarray
    force_mean: np.ndarray = None
    force_rms: np.ndarray = None
    torque_mean: np.ndarray = None
    torque_rms: np.ndarray = None
    names: tuple = ()

    _PER_SPEED = ("rpm", "rms", "p2p", "mean", "max_force_ratio", "separated_fraction", "motion",
                  "state", "theta", "force_mean", "force_rms", "torque_mean", "torque_rms")

    def sorted(self) -> "Branch":
        """The same branch with the speeds ascending."""
        i = np.argsort(self.rpm, kind="stable")
        return Branch(self.label, *(getattr(self, f)[i] for f in self._PER_SPEED), names=self.names)

    def motion_names(self):
        """Motion types as strings ("NI", "SSI", "DSI"), nested lists of shape (S, meshes) like ``motion``."""
        return [[MOTION_NAMES[int(c)] for c in row] for row in self.motion]

    def at(self, rpm: float) -> int:
        """Index of the speed closest to ``rpm``."""
        return int(np.argmin(np.abs(self.rpm - rpm)))


@dataclass
class SweepResult:
    """A sweep: one :class:`Branch` per direction or initial state, and how it was run.

    Attributes:
        branches: {label: :class:`Branch`}, each with the speeds ascending.
        windows: the integration :class:`Windows`.
        model: the model's name.
        timing_s: wall times (s): ``total``, the whole run; ``compile``, the part JAX spent
            tracing, lowering and compiling (or loading from the persistent compilation
            cache), measured by JAX's own monitoring events (:func:`jaxgear._runtime.compile_seconds`).
    """

    branches: dict
    windows: Windows
    model: str
    timing_s: dict = field(default_factory=dict)

    def __getitem__(self, key) -> Branch:
        return self.branches[key]


def _branch(label, rpm, stats, states, thetas, half_backlash, names=()) -> Branch:
    s = {k: np.asarray(v) for k, v in stats.items()}
    bad = ~np.all(np.isfinite(s["rms"]), axis=-1) | ~np.all(np.isfinite(np.asarray(states)), axis=-1)
    if np.any(bad):
        raise SolverError(f"sweep {label}: the state became non-finite at {np.asarray(rpm)[bad][:5]} rpm;"
                          " use more steps_per_cycle")
    return Branch(label=label, rpm=np.asarray(rpm), rms=s["rms"], p2p=s["p2p"], mean=s["mean"],
                  max_force_ratio=s["max_force_ratio"], separated_fraction=s["separated_fraction"],
                  motion=_motion_code(s["min_relative"], np.asarray(half_backlash)),
                  state=np.asarray(states), theta=np.asarray(thetas), force_mean=s["force_mean"],
                  force_rms=s["force_rms"], torque_mean=s["torque_mean"], torque_rms=s["torque_rms"],
                  names=tuple(names))


# ---- parallel sweep ------------------------------------------------------------------
@eqx.filter_jit
def _parallel(model, system, w1s, y0s, theta0s, windows, tabulate):
    """All speeds at once: vmap over (w1, y0, theta0) of shapes (S,), (S, 2 dof), (S,).
    ``tabulate`` (static): the angles are whole half steps, so the table may serve."""
    table = sweep_table(model, system, windows.steps_per_rev) if tabulate else None

    def one(w1, y0, theta0):
        theta, y = _advance(model, system, w1, theta0, y0, windows.start_blocks, windows.steps_per_rev,
                            table)
        return _measure(model, system, w1, theta, y, windows.measure_blocks, windows.steps_per_rev, table)

    return jax.vmap(one)(w1s, y0s, theta0s)


def sweep_parallel(system: Drivetrain, model: GearTrainModel, rpm, initial_states=None, *,
                   windows: Windows | None = None, theta0: float = 0.0) -> SweepResult:
    """Every speed at once from each initial state (vmap over speeds and states).

    Args:
        rpm: speeds (rev/min), shape (S,).
        initial_states: {name: state} with states of shape (2 dof,) or (S, 2 dof)
            (SI units); default ``{"equilibrium": static_equilibrium}``.
        windows: default :func:`choose_windows` for the grid.
        theta0: input-shaft angle at the start (rad), a scalar or one per speed.

    Returns:
        :class:`SweepResult` with one branch per initial state, speeds ascending (rows of
        a per-speed ``initial_states`` follow ``rpm`` as given, then are sorted with it).
    """
    rpm = check_rpm_grid(rpm)
    windows = windows or choose_windows(system, rpm)
    if initial_states is None:
        initial_states = {"equilibrium": static_equilibrium(model, system)}
    names = list(initial_states)
    n = coordinate_count(model, system)
    y0 = []
    for name in names:
        y = jnp.asarray(initial_states[name], float)
        if y.ndim == 1:
            y = jnp.broadcast_to(y, (rpm.size, y.shape[0]))
        if y.shape != (rpm.size, 2 * n) or not np.all(np.isfinite(np.asarray(y))):
            raise ParameterError(f"initial state {name!r}: need finite values of shape ({2 * n},) or"
                                 f" ({rpm.size}, {2 * n}), got {tuple(y.shape)}")
        y0.append(y)
    w1 = rpm_to_rad_s(jnp.asarray(rpm))
    t = time.perf_counter()
    c0 = compile_seconds()
    out = {}
    for name, ys in zip(names, y0):
        th = jnp.broadcast_to(jnp.asarray(theta0, float), (rpm.size,))
        thetas, states, stats = _parallel(model, system, w1, ys, th, windows,
                                          _aligned(th, windows.steps_per_rev))
        out[name] = _branch(name, rpm, stats, states, thetas, system.half_backlash,
                            as_train(system).coordinate_names(model.grounded)).sorted()
    return SweepResult(branches=out, windows=windows, model=model.name,
                       timing_s={"total": time.perf_counter() - t, "compile": compile_seconds() - c0})


# ---- continuation --------------------------------------------------------------------
@eqx.filter_jit
def _table(model, system, windows):
    return sweep_table(model, system, windows.steps_per_rev)


@eqx.filter_jit
def _start(model, system, w1, y0, windows, table):
    """Settle one lane from its initial state at its first speed w1 (rad/s)."""
    return _advance(model, system, w1, jnp.zeros_like(w1), y0, windows.start_blocks,
                    windows.steps_per_rev, table)


@eqx.filter_jit
def _continue(model, system, w1s, y, theta, windows, table):
    """A chunk of speeds w1s (rad/s), shape (C,), in continuation along one lane."""
    def step(carry, w1):
        theta, y = carry
        theta, y = _advance(model, system, w1, theta, y, windows.settle_blocks,
                            windows.steps_per_rev, table)
        theta, y, stats = _measure(model, system, w1, theta, y, windows.measure_blocks,
                                   windows.steps_per_rev, table)
        return (theta, y), (y, theta, stats)

    (theta, y), out = jax.lax.scan(step, (theta, y), w1s)
    return theta, y, out


def _run_lane(model, system, grid, y0, windows, c, lane_done, report, table, first_chunk_done=None,
              wait_for=None):
    """Run one direction chunk by chunk; returns (pieces, timing dict)."""
    n = grid.size
    pad = (-n) % c
    w1 = rpm_to_rad_s(np.concatenate([grid, np.repeat(grid[-1:], pad)]))   # numpy: no eager ops
    if wait_for is not None:
        wait_for.wait()
    c0 = compile_seconds()                     # this thread's compile clock
    t0 = time.perf_counter()
    theta, y = _start(model, system, jnp.asarray(w1[0]), y0, windows, table)
    jax.block_until_ready(y)
    timing = {"first": time.perf_counter() - t0, "chunks": []}
    pieces = []
    for k in range(0, n + pad, c):
        t_chunk = time.perf_counter()
        theta, y, out = _continue(model, system, jnp.asarray(w1[k:k + c]), y, theta, windows, table)
        jax.block_until_ready(y)
        timing["chunks"].append(time.perf_counter() - t_chunk)
        pieces.append(out)
        if first_chunk_done is not None:
            first_chunk_done.set()
        report(lane_done, min(k + c, n))
    timing["compile"] = compile_seconds() - c0
    return pieces, timing


def sweep_continuation(system: Drivetrain, model: GearTrainModel, rpm, *, direction: str = "both",
                       windows: Windows | None = None, y0=None, chunk: int = 23,
                       progress=None) -> SweepResult:
    """Up and/or down sweeps with continuation, as in the paper (Sec. 2.2).

    Each speed starts from the state and shaft angle reached at the previous one; the
    first speed of each direction starts from ``y0`` (default the static equilibrium)
    and settles for ``windows.start_revs``. With ``direction = "both"`` the two
    directions run in two threads (XLA releases the GIL), so they share the cores; the
    down sweep starts once the up sweep has compiled its first chunk.

    Args:
        rpm: speed grid (rev/min); run ascending for "up", descending for "down".
        direction: "up", "down" or "both".
        windows: default :func:`choose_windows`.
        y0: initial state (SI), shape (2 dof,).
        chunk: speeds per compiled call (a progress update after each).
        progress: callable(done, total) or None; done counts the speeds finished in
            every direction.

    Returns:
        :class:`SweepResult` with branches "up" and/or "down" (speeds ascending).
    """
    import threading

    rpm = np.sort(check_rpm_grid(rpm))
    if direction not in ("up", "down", "both"):
        raise ParameterError(f"direction = {direction!r}: choose up, down or both")
    windows = windows or choose_windows(system, rpm)
    labels = ["up", "down"] if direction == "both" else [direction]
    grids = [rpm if lab == "up" else rpm[::-1] for lab in labels]
    if y0 is None:
        y0 = static_equilibrium(model, system)
    y0 = jnp.asarray(y0, float)
    n = coordinate_count(model, system)
    if y0.shape != (2 * n,) or not np.all(np.isfinite(np.asarray(y0))):
        raise ParameterError(f"y0: need finite values of shape ({2 * n},), got {tuple(y0.shape)}")

    t_start = time.perf_counter()
    c_start = compile_seconds()
    n = rpm.size
    c = max(1, min(chunk, n))
    done = [0] * len(labels)
    lock = threading.Lock()

    def report(i, count):
        with lock:
            done[i] = count
            if progress is not None:
                progress(min(done), n)

    compiled = threading.Event()
    results, errors = [None] * len(labels), []
    table = _table(model, system, windows)           # once for both lanes (None: angle addition)

    def lane(i):
        try:
            results[i] = _run_lane(model, system, grids[i], y0, windows, c, i, report, table,
                                   first_chunk_done=compiled if i == 0 else None,
                                   wait_for=compiled if i > 0 else None)
        except BaseException as err:  # re-raised in the caller's thread
            compiled.set()
            errors.append(err)

    threads = [threading.Thread(target=lane, args=(i,), daemon=True) for i in range(len(labels))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    branches = {}
    for i, lab in enumerate(labels):
        pieces, _ = results[i]
        states = np.concatenate([np.asarray(p[0]) for p in pieces])[:n]
        thetas = np.concatenate([np.asarray(p[1]) for p in pieces])[:n]
        stats = {key: np.concatenate([np.asarray(p[2][key]) for p in pieces])[:n] for key in pieces[0][2]}
        branches[lab] = _branch(lab, grids[i], stats, states, thetas, system.half_backlash,
                                as_train(system).coordinate_names(model.grounded)).sorted()
    total = time.perf_counter() - t_start
    # JAX's own trace + lower + compile time (or persistent-cache load), in this thread and
    # in each lane's thread (jaxgear._runtime.compile_seconds), whatever the grid size
    compile_s = compile_seconds() - c_start + sum(r[1]["compile"] for r in results)
    return SweepResult(branches=branches, windows=windows, model=model.name,
                       timing_s={"total": total, "compile": compile_s})


@eqx.filter_jit
def _record(model, system, w1, y, theta, n_blocks, steps_per_rev, tabulate):
    table = sweep_table(model, system, steps_per_rev) if tabulate else None

    def one(w1, y, theta):
        _, _, (ys, force, _) = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev,
                                       record=True, table=table)
        return ys, force

    return jax.vmap(one)(w1, y, theta)


def record_steady(system: Drivetrain, model: GearTrainModel, branch: Branch, rpm, *,
                  windows: Windows, revs: float | None = None):
    """Time histories that continue a sweep's steady states at the speeds ``rpm``.

    Starts from the state and shaft angle that ``branch`` reached at each speed
    (nearest grid point) and integrates ``revs`` more revolutions (default the
    measuring window) with the sweep's integrator, saving every step.

    Returns (rpm, t, q, force): the grid speeds used (rev/min); times (s) from the
    start of the record, shape (S, N);
    coordinates (mesh deflections m, shaft twists rad), shape (S, N, C); mesh forces (N),
    shape (S, N, meshes).
    """
    rpm = check_rpm_grid(rpm)
    idx = [branch.at(r) for r in rpm]
    speeds = branch.rpm[idx]
    revs = windows.measure_revs if revs is None else revs
    check_positive("revs", revs, "rev")
    n_blocks = max(1, int(round(revs * BLOCKS_PER_REV)))
    w1 = rpm_to_rad_s(jnp.asarray(speeds))
    ys, force = _record(model, system, w1, jnp.asarray(branch.state[idx]),
                        jnp.asarray(branch.theta[idx]), n_blocks, windows.steps_per_rev,
                        _aligned(branch.theta[idx], windows.steps_per_rev))
    steps = n_blocks * (windows.steps_per_rev // BLOCKS_PER_REV)
    h = 2 * np.pi / (np.asarray(w1) * windows.steps_per_rev)
    t = h[:, None] * np.arange(1, steps + 1)[None, :]
    return speeds, t, np.asarray(ys), np.asarray(force)


def coexistence(result: SweepResult, coordinate: int = 0, rtol: float = 0.1):
    """Speed ranges (rev/min) where the up and down sweeps settle on different motions.

    A speed counts when the two rms values of ``coordinate`` differ by more than
    ``rtol`` of the larger. Returns a list of (first rpm, last rpm).
    """
    up, down = result["up"], result["down"]
    a, b = up.rms[:, coordinate], down.rms[:, coordinate]
    diff = np.abs(a - b) > rtol * np.maximum(a, b)
    ranges, start = [], None
    for i, d in enumerate(diff):
        if d and start is None:
            start = i
        if not d and start is not None:
            ranges.append((float(up.rpm[start]), float(up.rpm[i - 1])))
            start = None
    if start is not None:
        ranges.append((float(up.rpm[start]), float(up.rpm[-1])))
    return ranges


def terminal_progress(label: str = "sweep", stream=None):
    """A progress-bar callback that draws on ``stream`` (stderr) when it is a terminal."""
    stream = stream or sys.stderr
    if not stream.isatty():
        return None
    t0 = time.perf_counter()

    def show(done, total):
        width = 30
        full = int(width * done / total)
        el = time.perf_counter() - t0
        stream.write(f"\r{label} [{'#' * full}{'.' * (width - full)}] {done}/{total} speeds {el:5.1f} s")
        if done >= total:
            stream.write("\n")
        stream.flush()

    return show
