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

This module holds the two sweeps, the steady histories that continue them
(:func:`record_steady`) and their results (:class:`Branch`, :class:`SweepResult`). The
windows live in :mod:`jaxgear.analysis.windows` (:func:`choose_windows`: settle and measure
from the physics of the train), the integrator and the excitation table in
:mod:`jaxgear.analysis.integrator`; both are imported here, where they were defined
before.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._progress import progress_bar
from .._errors import ParameterError, SolverError, check_positive
from .._runtime import compile_seconds
from ..model.equations import GearTrainModel, coordinate_count, static_equilibrium
from ..model.excitation import rpm_to_rad_s
from ..model.graph import GearTrain, as_train
from ..model.params import Drivetrain
from .integrator import (MAX_TABLE_ENTRIES, _advance, _aligned, _blocks, _measure, _packed,  # noqa: F401
                         measure_constants, rk4_steps, sweep_table)
from .metrics import GRAZING_DEPTH, MOTION_NAMES, motion_from_minimum
from .windows import BLOCKS_PER_REV, MAX_STEP_ANGLE, Windows, check_rpm_grid, choose_windows  # noqa: F401


# ---- results -------------------------------------------------------------------------
def _motion_code(min_relative, half_backlash, depth=GRAZING_DEPTH):
    """Motion codes (NumPy int) of a sweep's minima: :func:`jaxgear.analysis.metrics.motion_from_minimum`."""
    return np.asarray(motion_from_minimum(np.asarray(min_relative), np.asarray(half_backlash), depth, np),
                      dtype=np.int64)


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
        motion: 0 NI, 1 SSI, 2 DSI per mesh (:func:`jaxgear.motion_type`), shape (S, 2).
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


def _in_threads(fn, count: int, name: str, daemon: bool = False) -> None:
    """``fn(k)`` for k = 0 .. count - 1, each in a thread of its own; the first error is
    re-raised in the caller's thread once all have ended."""
    errors = []

    def run(k):
        try:
            fn(k)
        except BaseException as err:  # re-raised in the caller's thread
            errors.append(err)

    threads = [threading.Thread(target=run, args=(k,), name=f"{name}-{k}", daemon=daemon) for k in range(count)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]


#: Fewest speeds per thread of :func:`sweep_parallel` (smaller batches cost more per lane).
MIN_LANES_PER_WORKER = 32


def _parallel_split(model, system, w1, ys, th, windows, tabulate, workers):
    """:func:`_parallel` with the speeds split over ``workers`` threads, each a vmapped call
    of one size (the last chunk padded with its last speed: one compiled program). XLA runs
    one call on about one core; two threads of 256 lanes ran 1.4x faster than one call of
    512 on two cores, with the same numbers (benchmarks/README.md)."""
    s = w1.shape[0]
    if workers <= 1:
        return _parallel(model, system, w1, ys, th, windows, tabulate)
    size = -(-s // workers)
    idx = np.minimum(np.arange(size * workers), s - 1).reshape(workers, size)
    w1, ys, th = np.asarray(w1), np.asarray(ys), np.asarray(th)
    out = [None] * workers

    def run(k):
        i = idx[k]
        out[k] = jax.block_until_ready(_parallel(model, system, jax.device_put(w1[i]), jax.device_put(ys[i]),
                                                 jax.device_put(th[i]), windows, tabulate))

    _in_threads(run, workers, "jaxgear-sweep-parallel")
    return jax.tree_util.tree_map(lambda *parts: np.concatenate([np.asarray(p) for p in parts])[:s], *out)


def sweep_parallel(system: Drivetrain | GearTrain, model: GearTrainModel, rpm, initial_states=None, *,
                   windows: Windows | None = None, theta0: float = 0.0, workers: int | None = None) -> SweepResult:
    """Every speed at once from each initial state (vmap over speeds and states).

    Args:
        rpm: speeds (rev/min), shape (S,).
        initial_states: {name: state} with states of shape (2 dof,) or (S, 2 dof)
            (SI units); default ``{"equilibrium": static_equilibrium}``.
        windows: default :func:`choose_windows` for the grid.
        theta0: input-shaft angle at the start (rad), a scalar or one per speed.
        workers: threads the speeds are split over, each one vmapped call; default one per
            CPU core, with at least :data:`MIN_LANES_PER_WORKER` speeds each. The results do
            not depend on it.

    Returns:
        :class:`SweepResult` with one branch per initial state, speeds ascending (rows of
        a per-speed ``initial_states`` follow ``rpm`` as given, then are sorted with it).
    """
    rpm = check_rpm_grid(rpm)
    if workers is None:
        workers = max(1, min(os.cpu_count() or 1, rpm.size // MIN_LANES_PER_WORKER))
    elif isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers = {workers!r}: need a whole number >= 1")
    workers = int(min(workers, rpm.size))
    system = as_train(system)        # converted once here: everything below takes the train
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
        thetas, states, stats = _parallel_split(model, system, w1, ys, th, windows,
                                                _aligned(th, windows.steps_per_rev), workers)
        out[name] = _branch(name, rpm, stats, states, thetas, system.half_backlash,
                            system.coordinate_names(model.grounded)).sorted()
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
def _continue(model, system, w1s, y, theta, windows, table, constants):
    """A chunk of speeds w1s (rad/s), shape (C,), in continuation along one lane;
    ``constants``: :func:`measure_constants` of the train (solved once, outside)."""
    def step(carry, w1):
        theta, y = carry
        theta, y = _advance(model, system, w1, theta, y, windows.settle_blocks,
                            windows.steps_per_rev, table)
        theta, y, stats = _measure(model, system, w1, theta, y, windows.measure_blocks,
                                   windows.steps_per_rev, table, constants)
        return (theta, y), (y, theta, stats)

    (theta, y), out = jax.lax.scan(step, (theta, y), w1s)
    return theta, y, out


def _run_lane(model, system, grid, y0, windows, c, lane_done, report, table, constants, first_chunk_done=None,
              wait_for=None):
    """Run one direction chunk by chunk; returns (pieces, timing dict)."""
    n = grid.size
    pad = (-n) % c
    w1 = rpm_to_rad_s(np.concatenate([grid, np.repeat(grid[-1:], pad)]))   # numpy: no eager ops
    if wait_for is not None:
        wait_for.wait()
    c0 = compile_seconds()                     # this thread's compile clock
    t0 = time.perf_counter()
    theta, y = _start(model, system, jax.device_put(w1[0]), y0, windows, table)   # device_put: no program
    jax.block_until_ready(y)
    timing = {"first": time.perf_counter() - t0, "chunks": []}
    pieces = []
    for k in range(0, n + pad, c):
        t_chunk = time.perf_counter()
        theta, y, out = _continue(model, system, jax.device_put(w1[k:k + c]), y, theta, windows, table,
                                  constants)
        jax.block_until_ready(y)
        timing["chunks"].append(time.perf_counter() - t_chunk)
        pieces.append(out)
        if first_chunk_done is not None:
            first_chunk_done.set()
        report(lane_done, min(k + c, n))
    timing["compile"] = compile_seconds() - c0
    return pieces, timing


def sweep_continuation(system: Drivetrain | GearTrain, model: GearTrainModel, rpm, *, direction: str = "both",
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
    rpm = np.sort(check_rpm_grid(rpm))
    if direction not in ("up", "down", "both"):
        raise ParameterError(f"direction = {direction!r}: choose up, down or both")
    system = as_train(system)        # converted once here: everything below takes the train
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
    results = [None] * len(labels)
    table = _table(model, system, windows)           # once for both lanes (None: angle addition)
    constants = measure_constants(model, system)     # solved here, not in the lanes' program

    def lane(i):
        try:
            results[i] = _run_lane(model, system, grids[i], y0, windows, c, i, report, table, constants,
                                   first_chunk_done=compiled if i == 0 else None,
                                   wait_for=compiled if i > 0 else None)
        except BaseException:
            compiled.set()                 # the other lane waits for this one's first chunk
            raise

    _in_threads(lane, len(labels), "jaxgear-sweep", daemon=True)
    branches = {}
    for i, lab in enumerate(labels):
        pieces, _ = results[i]
        states = np.concatenate([np.asarray(p[0]) for p in pieces])[:n]
        thetas = np.concatenate([np.asarray(p[1]) for p in pieces])[:n]
        stats = {key: np.concatenate([np.asarray(p[2][key]) for p in pieces])[:n] for key in pieces[0][2]}
        branches[lab] = _branch(lab, grids[i], stats, states, thetas, system.half_backlash,
                                system.coordinate_names(model.grounded)).sorted()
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


def record_steady(system: Drivetrain | GearTrain, model: GearTrainModel, branch: Branch, rpm, *,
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
    system = as_train(system)        # converted once here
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
    """A progress-bar callback ``(done, total)`` over the speeds of a sweep, drawn on ``stream``
    (stderr) when it is a terminal, else None: :func:`jaxgear._progress.progress_bar` (the
    one progress bar of the package, on tqdm)."""
    return progress_bar(label, stream, unit=" speeds")
