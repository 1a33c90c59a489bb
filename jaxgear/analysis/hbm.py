"""Harmonic balance (alternating frequency-time, AFT): periodic orbits as Fourier coefficients.

The second periodic-orbit method behind :class:`jaxgear.analysis.periodic.AbstractPeriodicProblem`
(the first is shooting). The integrated coordinates over one fundamental period
``tau_f`` (docs/model.md 8) are written as a truncated Fourier series of the
fundamental ``w_f = 2 pi / tau_f``,

    x(t) = a_0 + sum_{k in K} a_k cos(k w_f t) + b_k sin(k w_f t),

over a SET ``K`` of harmonic indices (a static tuple of positive ints), and the
residual is the Galerkin projection of ``x'' - f(x, x', t)`` onto ``{1, cos, sin}`` of
``K``. AFT: x, x', x'' are synthesised on a uniform grid of ``samples`` times of one
period (inverse real FFT), the acceleration is evaluated there by the one vector field
(:func:`jaxgear.model.equations.dynamics`, the time-only inputs by
:func:`jaxgear.model.equations.excitation`), and the bins of ``K`` are read off a real
FFT of the difference.

Default harmonic set (:func:`combination_harmonics`). The forcing of a gear train sits
on a few base orders: the ripple ``a = Ze / f`` and the meshes ``b_j = order_j / f``
(``f`` the fundamental order). For the paper's train A (Ze = 12) those are the
fundamental's harmonics 246, 410 and 165 of a 20.5-revolution period: the set 1..H
would need H of several hundreds to hold the forcing alone (and thousands of unknowns
for the nonlinear harmonics), while almost all of them stay zero. The default set is
instead the lattice of combination tones that a polynomial-like nonlinearity of the
forced motion generates:

    K = { |m a + sum_j n_j b_j| : |m| <= ripple_harmonics, sum_j |n_j| <= order } \\ {0}

plus every forcing harmonic itself (ripple harmonics 1..len(ripple) of a, mesh-table
harmonics 1..len(table_j) of b_j), so that a linear system is represented exactly:
each ripple harmonic with its mesh sidebands up to ``order``. Sources whose excitation
is identically zero (no ripple; a mesh without harmonics) are left out unless
``skip_silent=False`` (continuation in a ripple amplitude from zero).

Scaling. The unknowns are the coefficients in micrometres (x / 1e-6; microradians for
shaft twists), so ``u`` is O(1)-O(100). The residual of harmonic k is divided by
``1e-6 (w_ref^2 + (k w_f)^2)``, ``w_ref`` the highest undamped natural frequency of the
linear model: in these units the Jacobian is O(1) on its diagonal, and a residual of 1
is the force that would deflect the stiffest mode by 1 um.

Where it stops paying. AFT costs ``O(samples log samples)`` per residual and the
Jacobian (forward mode) ``size`` of those; ``samples`` is set by the LARGEST index in K
(next power of two >= 4 max K), not by |K|: a long fundamental period (a near
incommensurate Ze against the mesh orders) pushes every index up and the grid with it.
Train A, 6500 rpm, set (2, 2) (34 harmonics, 138 unknowns): Ze = 12 (tau_f = 20.5 rev,
8192 samples) 0.3 s per residual + Jacobian; Ze = 12.1 (tau_f = 410 rev, 131072 samples)
6 s, where :class:`TorusBalance` (one base frequency per source, a 16 x 32 x 32 phase
grid whatever the period) takes 1.1 s (2 shared CPU cores, warm).

Non-smooth force law. The exact backlash law has a slope jump in g and a jump in the
contact damper h, so on impacting orbits the coefficients decay only algebraically:
Fig. 2 upper branch (6500 rpm, tooth separation on mesh 1 for 48% of the period), ripple
harmonics m of q1: 24.8, 3.16, 0.029, 0.116, 0.0096, 0.021 um (m = 1..6), about m^-4
beyond. The rms still settles fast (1% with 34 harmonics, 2e-5 with 164); the peak mesh
force slower (0.2% at 99); derivatives (``linearise``) are those of the SAMPLED residual,
which is piecewise smooth in u and lam with a kink or jump at every sample that crosses a
contact boundary: on impacting orbits they agree with finite differences of converged
solutions to about 1% only (the smooth law: 3e-6). :func:`harmonic_convergence` measures
the convergence in the harmonic set.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError, _traced
from ..model.equations import GearTrainModel, coordinates, dynamics, excitation, prepare
from ..model.graph import as_train
from ..model.linear_form import mass_matrices
from .periodic import (AbstractPeriodicProblem, SPEED, as_arrays, check_parameter, check_value,
                       period_revolutions)
from .sweep import rk4_steps

#: Unit of the unknowns: coefficients are stored in micrometres (microradians).
LENGTH_SCALE = 1e-6

#: Default ripple harmonics and combination order of :func:`combination_harmonics`.
DEFAULT_RIPPLE_HARMONICS = 4
DEFAULT_ORDER = 2


# ---- harmonic sets ---------------------------------------------------------------------


def base_indices(system) -> tuple[int, tuple[int, ...]]:
    """(a, (b_1, ...)): the ripple and mesh orders as harmonic indices of the fundamental.

    For the paper's train A at Ze = 12: (246, (410, 165)).
    """
    train = as_train(system)
    f = train.fundamental_order()
    if f <= 0:
        raise ParameterError("the excitation orders have no common period (fundamental order 0)")
    ze = Fraction(float(np.asarray(train.motor.ze))).limit_denominator(1000)
    idx = [ze / f] + [Fraction(o) / f for o in train.structure.orders]
    for v in idx:
        if v.denominator != 1:      # cannot happen for a GCD; guard anyway
            raise ParameterError(f"order {float(v * f)!r} is not a multiple of the fundamental {float(f)!r}")
    return int(idx[0]), tuple(int(v) for v in idx[1:])


def _silent(arr) -> bool:
    if _traced(arr):
        return False
    try:
        return not np.any(np.asarray(arr, float) != 0.0)
    except Exception:       # not numbers: not silent
        return False


def combination_harmonics(system, ripple_harmonics: int = DEFAULT_RIPPLE_HARMONICS,
                          order: int = DEFAULT_ORDER, *, skip_silent: bool = True) -> tuple[int, ...]:
    """The default harmonic set K: combination tones of the excitation's base orders.

    ``K = {|m a + sum_j n_j b_j| : |m| <= ripple_harmonics, sum_j |n_j| <= order} minus 0``,
    with a = Ze / f and b_j = (mesh order j) / f the harmonic indices of the ripple and
    the meshes in the fundamental f (:func:`base_indices`), plus every forcing harmonic
    (ripple harmonics 1..len(ripple), mesh-table harmonics 1..len(series)), deduplicated
    and sorted. A source whose excitation is identically zero is left out when
    ``skip_silent`` (its tones would stay zero in a system without it).

    Args:
        ripple_harmonics: highest multiple He of the ripple (>= 0).
        order: highest total mesh order sum |n_j| of a sideband (>= 0).
    """
    for name, v in (("ripple_harmonics", ripple_harmonics), ("order", order)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ParameterError(f"{name} = {v!r}: must be a non-negative integer")
    train = as_train(system)
    a, bs = base_indices(train)
    ripple_on = not (skip_silent and _silent(train.motor.effective_ripple))
    forcing = set()
    if ripple_on:
        forcing |= {k * a for k in range(1, int(np.size(train.motor.ripple)) + 1)}
    mesh_on = []
    for j, mesh in enumerate(train.meshes):
        ex = mesh.excitation
        series = (ex.kappa, ex.delta, ex.upsilon)
        on = not (skip_silent and all(_silent(s) for s in series))
        mesh_on.append(on)
        if on:
            h = max(int(np.size(s)) for s in series)
            forcing |= {k * bs[j] for k in range(1, h + 1)}
    bases = [bj for bj, on in zip(bs, mesh_on) if on]
    he = ripple_harmonics if ripple_on else 0
    out = set(forcing)
    for m in range(-he, he + 1):
        for ns in itertools.product(range(-order, order + 1), repeat=len(bases)):
            if sum(abs(v) for v in ns) > order:
                continue
            out.add(abs(m * a + sum(v * b for v, b in zip(ns, bases))))
    out.discard(0)
    if not out:
        raise ParameterError("harmonics: the train has no excitation (no ripple, no mesh harmonics);"
                             " pass an explicit harmonic set")
    return tuple(sorted(out))


def check_harmonics(harmonics) -> tuple[int, ...]:
    """``harmonics`` as a sorted tuple of distinct positive ints; ParameterError otherwise."""
    try:
        items = list(harmonics)
    except TypeError:
        raise ParameterError(f"harmonics = {harmonics!r}: need a sequence of positive integers") from None
    if not items:
        raise ParameterError("harmonics = (): the harmonic set is empty (need at least one positive"
                             " harmonic index; the mean, 0, is always included)")
    out = []
    for i, k in enumerate(items):
        ok = not isinstance(k, (bool, np.bool_))
        try:
            ok = ok and float(k) == int(k) and int(k) > 0
        except (TypeError, ValueError, OverflowError):
            ok = False
        if not ok:
            raise ParameterError(f"harmonics[{i}] = {k!r}: each harmonic index must be a positive integer"
                                 " (multiple of the fundamental; the mean, 0, is always included)")
        out.append(int(k))
    return tuple(sorted(set(out)))


def default_samples(harmonics) -> int:
    """Time samples per period: the next power of two >= 4 max(K) (at least 16)."""
    return max(16, 1 << int(math.ceil(math.log2(4 * max(harmonics)))))


# ---- the problem -------------------------------------------------------------------------


class HarmonicBalance(AbstractPeriodicProblem):
    """Periodic orbits as zeros of the AFT harmonic-balance residual (module doc).

    Unknowns ``u``: the flattened (1 + 2 |K|, n) array ``[a_0; a_k (k in K); b_k (k in K)]``
    of the integrated coordinates x, in micrometres (microradians).

    Attributes (beyond the interface's):
        harmonics: the harmonic set K, indices of the fundamental (static).
        samples: AFT time samples per period (static).
        w_ref: reference frequency of the residual scaling (rad/s, static).
        steps_per_cycle: RK4 steps per period of the fastest excitation in
            :meth:`from_state` and :func:`march` (static).
        rpm_min: the lowest speed (rev/min) those steps are for: raised there for stiff
            modes as the sweeps raise theirs (static; None: not raised).
    """

    harmonics: tuple = eqx.field(static=True)
    samples: int = eqx.field(static=True)
    w_ref: float = eqx.field(static=True)
    steps_per_cycle: int = eqx.field(static=True, default=16)
    rpm_min: float | None = eqx.field(static=True, default=None)

    # -- sizes and layout --
    @property
    def size(self) -> int:
        return self.n * (1 + 2 * len(self.harmonics))

    @property
    def march_steps(self) -> int:
        """RK4 steps per fundamental period (static): as the sweep's step (raised for stiff modes
        at ``rpm_min``, :func:`jaxgear.analysis.shooting.steps_per_revolution`), at least ``samples``."""
        from .shooting import steps_per_revolution

        per_rev = steps_per_revolution(self.system, self.steps_per_cycle, self.ze0, self.rpm_min)
        return max(int(math.ceil(per_rev * self.revs)), self.samples)

    def coefficients(self, u):
        """(a0 (n,), a (K, n), b (K, n)) in SI units from ``u``."""
        nk = len(self.harmonics)
        c = jnp.reshape(u, (1 + 2 * nk, self.n)) * LENGTH_SCALE
        return c[0], c[1:1 + nk], c[1 + nk:]

    def pack(self, a0, a, b):
        """``u`` from SI coefficients (a0 (n,), a (K, n), b (K, n))."""
        return jnp.concatenate([a0[None], a, b], axis=0).reshape(-1) / LENGTH_SCALE

    def _spectrum(self, u, w_f, derivative):
        """rfft bins (N/2 + 1, n) of the ``derivative``-th time derivative of x on the grid."""
        a0, a, b = self.coefficients(u)
        big = self.samples
        k = jnp.asarray(self.harmonics)
        spec = jnp.zeros((big // 2 + 1, self.n), complex)
        ck = (a - 1j * b) * (big / 2)
        ck = ck * ((1j * k * w_f) ** derivative)[:, None]
        spec = spec.at[k].set(ck)
        if derivative == 0:
            spec = spec.at[0].set(a0 * big)
        return spec

    def _grid(self, u, w_f):
        """x, x', x'' on the grid, each (N, n)."""
        big = self.samples
        return [jnp.fft.irfft(self._spectrum(u, w_f, d), n=big, axis=0) for d in range(3)]

    def _project(self, r):
        """Coefficients (a0, a_K, b_K) of the samples r (N, n)."""
        spec = jnp.fft.rfft(r, axis=0) / self.samples
        k = jnp.asarray(self.harmonics)
        return spec[0].real, 2 * spec[k].real, -2 * spec[k].imag

    def _excitation_grid(self, train, w1, period, count):
        t = jnp.arange(count) * (period / count)
        return jax.vmap(lambda tt: excitation(self.model, train, tt, w1))(t)

    # -- the interface --
    def residual(self, u, lam):
        system, w1, period = self.at(lam)
        train, form = prepare(self.model, system)
        w_f = 2 * jnp.pi / period
        x, v, acc_x = self._grid(u, w_f)
        exc = self._excitation_grid(train, w1, period, self.samples)
        y = jnp.concatenate([x, v], axis=1)
        f = jax.vmap(lambda yy, e: dynamics(self.model, form, yy, e))(y, exc)[:, self.n:]
        r0, ra, rb = self._project(acc_x - f)
        k = jnp.asarray(self.harmonics, float)
        scale = LENGTH_SCALE * (self.w_ref ** 2 + (k * w_f) ** 2)[:, None]
        r = jnp.concatenate([(r0 / (LENGTH_SCALE * self.w_ref ** 2))[None], ra / scale, rb / scale])
        return r.reshape(-1)

    def state(self, u, lam):
        return self.state_at(u, lam, 0.0)

    def state_at(self, u, lam, t):
        """y = (x, x') (SI) of the orbit at time t (s) in its period, from the series."""
        _, _, period = self.at(lam)
        w_f = 2 * jnp.pi / period
        a0, a, b = self.coefficients(u)
        k = jnp.asarray(self.harmonics, float)[:, None]
        c, s = jnp.cos(k * w_f * t), jnp.sin(k * w_f * t)
        return jnp.concatenate([a0 + jnp.sum(a * c + b * s, 0), jnp.sum((b * c - a * s) * k * w_f, 0)])

    def monodromy(self, u, lam):
        """Floquet monodromy of the orbit: the shooting problem's (:func:`shooting_like`) segment
        Jacobians at the orbit's own states at the segment starts, multiplied. Starting every
        segment on the orbit keeps an unstable orbit's product exact (one integration of the
        whole period from y(0) would drift off it)."""
        from .shooting import monodromy_from_blocks, shooting_like

        sh = shooting_like(self)
        _, _, period = self.at(lam)
        ts = jnp.arange(sh.segments) * (period / sh.segments)
        ys = jax.vmap(lambda t: self.state_at(u, lam, t))(ts)
        u_sh = (ys / sh._scale()).ravel()
        return monodromy_from_blocks(sh.linearise(u_sh, lam)[3])

    def trajectory(self, y0, lam):
        """RK4 (the sweep's integrator) over one period from y0 at t = 0.

        Returns (starts, exc, y_end): the states at the ``march_steps`` step starts
        t_i = i tau / M (starts[0] = y0), shape (M, 2 n), their excitations, and y(tau).
        """
        system, w1, period = self.at(lam)
        train, form = prepare(self.model, system)
        steps = self.march_steps
        h = period / steps
        t = jnp.arange(2 * steps + 1) * (h / 2)
        ex = jax.vmap(lambda tt: excitation(self.model, train, tt, w1))(t)
        ys, stages = rk4_steps(self.model, form, ex, jnp.asarray(y0, float), h)
        starts = jnp.concatenate([jnp.asarray(y0, float)[None], ys[:-1]])
        return starts, stages[0], ys[-1]

    def from_state(self, y0, lam):
        starts, _, _ = self.trajectory(y0, lam)
        return self.from_samples(starts)

    def from_samples(self, y):
        """Unknowns of the orbit sampled uniformly over one period from t = 0: y (N, 2 n) or (N, n)
        (e.g. :meth:`jaxgear.analysis.shooting.Shooting.samples`, an unstable orbit included)."""
        starts = jnp.asarray(y, float)
        spec = jnp.fft.rfft(starts[:, :self.n], axis=0) / starts.shape[0]
        k = jnp.asarray(self.harmonics)
        return self.pack(spec[0].real, 2 * spec[k].real, -2 * spec[k].imag)

    def samples_at(self, u, lam):
        """(t (N,), y (N, 2 n), reported coordinates (N, C)) of the orbit on the AFT grid (SI)."""
        system, w1, period = self.at(lam)
        train, form = prepare(self.model, system)
        x, v, _ = self._grid(u, 2 * jnp.pi / period)
        exc = self._excitation_grid(train, w1, period, self.samples)
        y = jnp.concatenate([x, v], axis=1)
        z = jax.vmap(lambda yy, e: coordinates(form, yy, e))(y, exc)
        return jnp.arange(self.samples) * (period / self.samples), y, z

    def rms(self, u, lam):
        _, _, z = self.samples_at(u, lam)
        return jnp.sqrt(jnp.mean((z - jnp.mean(z, 0)) ** 2, axis=0))


def _reference_frequency(model, system) -> float:
    train = as_train(system)
    _, a, kx = mass_matrices(train, model.grounded)
    ev = np.linalg.eigvals(np.asarray(a) @ np.asarray(kx))
    return float(np.sqrt(np.max(np.abs(ev))))


def harmonic_balance(system, model: GearTrainModel, *, parameter: str = SPEED, rpm=None,
                     harmonics=None, ripple_harmonics: int = DEFAULT_RIPPLE_HARMONICS,
                     order: int = DEFAULT_ORDER, samples: int | None = None,
                     steps_per_cycle: int = 16, skip_silent: bool = True,
                     rpm_min: float | None = None) -> HarmonicBalance:
    """The harmonic-balance problem of ``system`` under ``model``.

    Args:
        parameter: "rpm" (the input speed, rev/min) or a design-parameter name.
        rpm: the speed (rev/min) when the parameter is not the speed.
        harmonics: explicit harmonic set K (positive ints, indices of the fundamental);
            default :func:`combination_harmonics` (``ripple_harmonics``, ``order``).
        samples: AFT samples per period; default :func:`default_samples` (>= 4 max K).
            Fewer than 2 max K + 1 alias the highest harmonic and are refused.
        steps_per_cycle: RK4 steps per period of the fastest excitation in
            :meth:`HarmonicBalance.from_state`.
        rpm_min: the lowest speed (rev/min) of the range: those steps are raised there
            where a stiff mode needs it (as :func:`jaxgear.analysis.shooting.shooting`;
            default ``rpm`` when the parameter is not the speed).
    """
    check_parameter(system, parameter)
    if parameter != SPEED:
        if rpm is None:
            raise ParameterError(f"continuation in {parameter!r} needs the speed rpm")
        rpm = check_value(SPEED, rpm)
    if harmonics is None:
        harmonics = combination_harmonics(system, ripple_harmonics, order, skip_silent=skip_silent)
    harmonics = check_harmonics(harmonics)
    if samples is None:
        samples = default_samples(harmonics)
    elif isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) \
            or samples < 2 * max(harmonics) + 1:
        raise ParameterError(f"samples = {samples!r}: need an integer >= 2 max(harmonics) + 1 ="
                             f" {2 * max(harmonics) + 1} (fewer alias the highest harmonic)")
    if isinstance(steps_per_cycle, bool) or not isinstance(steps_per_cycle, (int, np.integer)) \
            or steps_per_cycle < 4:
        raise ParameterError(f"steps_per_cycle = {steps_per_cycle!r}: need an integer >= 4")
    if rpm_min is None and parameter != SPEED:
        rpm_min = rpm
    if rpm_min is not None:
        from .shooting import steps_per_revolution

        rpm_min = check_value(SPEED, rpm_min)
        if steps_per_revolution(system, int(steps_per_cycle), None, rpm_min) == \
                steps_per_revolution(system, int(steps_per_cycle)):
            rpm_min = None                 # not raised: one compiled program whatever the speed
    return HarmonicBalance(model=model, system=as_arrays(system), parameter=parameter, rpm=rpm,
                           revs=period_revolutions(system), ze0=float(as_train(system).motor.ze),
                           harmonics=harmonics, samples=int(samples),
                           w_ref=_reference_frequency(model, system),
                           steps_per_cycle=int(steps_per_cycle), rpm_min=rpm_min)


# ---- marching (initial guesses, independent check) -----------------------------------------


@eqx.filter_jit
def _march(problem, y0, lam, periods):
    def one(y, _):
        starts, exc, y_end = problem.trajectory(y, lam)
        return y_end, None

    y, _ = jax.lax.scan(one, y0, None, length=periods - 1) if periods > 1 else (y0, None)
    starts, exc, y_end = problem.trajectory(y, lam)
    _, form = prepare(problem.model, problem.at(lam)[0])
    z = jax.vmap(lambda yy, e: coordinates(form, yy, e))(starts, exc)
    return y_end, jnp.sqrt(jnp.mean((z - jnp.mean(z, 0)) ** 2, axis=0))


def march(problem: HarmonicBalance, y0, lam, periods: int = 1):
    """Integrate ``periods`` fundamental periods from y0 at t = 0 with the sweep's RK4.

    Returns (y, rms): the state after the last period (again at the phase t = 0) and the
    rms about the mean of the reported coordinates over that last period (SI), both
    NumPy. An independent time-domain check of a harmonic-balance orbit.
    """
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ParameterError(f"periods = {periods!r}: need a positive integer")
    lam = check_value(problem.parameter, lam)
    y, r = _march(problem, jnp.asarray(y0, float), jnp.asarray(lam, float), int(periods))
    return np.asarray(y), np.asarray(r)


# ---- Newton ----------------------------------------------------------------------------------


@eqx.filter_jit
def _residual(problem, u, lam):
    return problem.residual(u, lam)


@eqx.filter_jit
def _linearise(problem, u, lam):
    r, fu, _ = problem.linearise(u, lam)
    return r, fu


@dataclass
class HBMInfo:
    """How a harmonic-balance Newton solve went.

    Attributes:
        iterations: Newton iterations taken.
        residual_norms: max-norm of the scaled residual before each iteration and at the end.
        steps: max-norm of each Newton step (um).
        damping: the line-search factor of each step (1 = full Newton step).
        seconds: wall time of the solve (s).
    """

    iterations: int = 0
    residual_norms: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    damping: list = field(default_factory=list)
    seconds: float = 0.0


def solve_hbm(problem: AbstractPeriodicProblem, lam, u0, *, tol: float = 1e-9, max_iter: int = 30):
    """Newton on the harmonic-balance residual (with a backtracking line search).

    Converged when the max-norm of the scaled residual (um-equivalent, module doc) is
    ``<= tol``. The residual and its Jacobian (forward mode) are compiled once per
    problem structure (``eqx.filter_jit`` at module level), not per call.

    Returns (u, :class:`HBMInfo`). Raises :class:`SolverError` naming ``lam`` and the last
    residual when it does not converge in ``max_iter`` iterations or meets a non-finite
    value.
    """
    lam_v = check_value(problem.parameter, lam)
    lam_j = jnp.asarray(lam_v, float)
    u = jnp.asarray(u0, float)
    if u.shape != (problem.size,):
        raise ParameterError(f"u0: need shape ({problem.size},), got {tuple(u.shape)}")
    info = HBMInfo()
    t0 = time.perf_counter()
    where = f"{problem.parameter} = {lam_v!r}"
    r, jac = _linearise(problem, u, lam_j)
    norm = float(jnp.max(jnp.abs(r)))
    info.residual_norms.append(norm)
    for it in range(max_iter):
        if not math.isfinite(norm):
            raise SolverError(f"harmonic balance at {where}: the residual became non-finite")
        if norm <= tol:
            break
        try:
            du = np.linalg.solve(np.asarray(jac), -np.asarray(r))
        except np.linalg.LinAlgError:
            du = np.full(problem.size, np.nan)
        if not np.all(np.isfinite(du)):
            raise SolverError(f"harmonic balance at {where}: singular Jacobian (residual {norm:.3g})")
        phi0 = float(np.sum(np.asarray(r) ** 2))
        step = 1.0
        for _ in range(12):
            trial = u + step * du
            rt = _residual(problem, trial, lam_j)
            phi = float(jnp.sum(rt ** 2))
            if math.isfinite(phi) and phi <= (1 - 1e-4 * step) * phi0:
                break
            step *= 0.5
        u = trial
        info.steps.append(float(np.max(np.abs(du))) * step)
        info.damping.append(step)
        info.iterations = it + 1
        r, jac = _linearise(problem, u, lam_j)
        norm = float(jnp.max(jnp.abs(r)))
        info.residual_norms.append(norm)
    info.seconds = time.perf_counter() - t0
    if not (norm <= tol):
        raise SolverError(f"harmonic balance at {where}: no convergence in {max_iter} Newton iterations"
                          f" (last residual {norm:.3g} > tol {tol:g}; {problem.size} unknowns)")
    return u, info


# ---- convergence in the harmonic set --------------------------------------------------------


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


# ---- multi-frequency (torus) balance --------------------------------------------------------


def source_orders(system) -> tuple[float, ...]:
    """Base orders (per input revolution) of the torus balance: (Ze, mesh orders ...)."""
    train = as_train(system)
    return (float(np.asarray(train.motor.ze)),) + tuple(train.mesh_orders)


def combination_lattice(system, ripple_harmonics: int = DEFAULT_RIPPLE_HARMONICS,
                        order: int = DEFAULT_ORDER, *, skip_silent: bool = True) -> tuple[tuple[int, ...], ...]:
    """The torus counterpart of :func:`combination_harmonics`: multi-indices (m, n_1, ...).

    ``{(m, n) : |m| <= ripple_harmonics, sum |n_j| <= order}`` plus the forcing harmonics
    (k, 0, ...) and (0, .., k, ..), one of each +-pair (first non-zero entry positive),
    zero excluded. Silent sources (no excitation) only take the index 0.
    """
    for name, v in (("ripple_harmonics", ripple_harmonics), ("order", order)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ParameterError(f"{name} = {v!r}: must be a non-negative integer")
    train = as_train(system)
    d = 1 + len(train.meshes)
    on = [not (skip_silent and _silent(train.motor.effective_ripple))]
    tables = [int(np.size(train.motor.ripple))]
    for mesh in train.meshes:
        ex = mesh.excitation
        series = (ex.kappa, ex.delta, ex.upsilon)
        on.append(not (skip_silent and all(_silent(x) for x in series)))
        tables.append(max(int(np.size(x)) for x in series))
    out = set()
    for i in range(d):
        if on[i]:
            for k in range(1, tables[i] + 1):
                out.add(tuple(k if j == i else 0 for j in range(d)))
    he = ripple_harmonics if on[0] else 0
    ranges = [range(-order, order + 1) if on[j + 1] else range(0, 1) for j in range(d - 1)]
    for m in range(-he, he + 1):
        for ns in itertools.product(*ranges):
            if sum(abs(v) for v in ns) <= order:
                out.add((m,) + tuple(ns))
    out.discard((0,) * d)
    return check_lattice(out, d)


def _canonical(k):
    for v in k:
        if v != 0:
            return tuple(k) if v > 0 else tuple(-x for x in k)
    return None


def check_lattice(lattice, d: int) -> tuple[tuple[int, ...], ...]:
    """Multi-indices as a sorted tuple of distinct int tuples of length ``d``, one per +-pair."""
    try:
        items = list(lattice)
    except TypeError:
        raise ParameterError(f"lattice = {lattice!r}: need a sequence of integer tuples") from None
    if not items:
        raise ParameterError("lattice = (): the harmonic lattice is empty (need at least one non-zero"
                             " multi-index; the mean is always included)")
    out = set()
    for i, k in enumerate(items):
        try:
            kk = tuple(k)
            ok = len(kk) == d and all(not isinstance(v, (bool, np.bool_)) and float(v) == int(v) for v in kk)
        except (TypeError, ValueError, OverflowError):
            ok = False
        if not ok:
            raise ParameterError(f"lattice[{i}] = {k!r}: each multi-index must be {d} integers"
                                 " (ripple, then one per mesh)")
        c = _canonical([int(v) for v in kk])
        if c is None:
            raise ParameterError(f"lattice[{i}] = {k!r}: the zero index is the mean, always included")
        out.add(c)
    return tuple(sorted(out, key=lambda k: (sum(map(abs, k)), k)))


class TorusBalance(AbstractPeriodicProblem):
    """Multi-frequency (torus) harmonic balance: each excitation source its own base frequency.

    The response is sought as a function on the torus of the source phases
    ``theta = (Ze w1 t, order_1 w1 t, ...)``,
    ``x = a_0 + sum_{k in L} a_k cos(k . theta) + b_k sin(k . theta)`` over a lattice L of
    multi-indices (:func:`combination_lattice`), and the residual is balanced on a
    d-dimensional phase grid (``grid`` points per source, FFT over every axis). The
    periodic orbit is its restriction to ``theta = w t``: when no two multi-indices of the
    products' bandwidth fall on the same harmonic of the fundamental this is the same
    Galerkin problem as :class:`HarmonicBalance` on the set ``{|k . (a, b)|}``, but the
    grid size no longer depends on how long the fundamental period is (on the largest
    1-D index), only on the lattice's extent per source.

    Unknowns: the flattened (1 + 2 |L|, n) array ``[a_0; a_k; b_k]`` in um (urad).
    :meth:`from_state` and :meth:`rms` work on the 1-D orbit (:meth:`line`, the
    :class:`HarmonicBalance` of the mapped indices over one fundamental period).
    """

    lattice: tuple = eqx.field(static=True)
    grid: tuple = eqx.field(static=True)
    w_ref: float = eqx.field(static=True)
    steps_per_cycle: int = eqx.field(static=True, default=16)

    @property
    def size(self) -> int:
        return self.n * (1 + 2 * len(self.lattice))

    @property
    def indices(self) -> tuple[int, ...]:
        """The 1-D harmonic index k . (a, b_1, ...) of each multi-index (signed)."""
        a, bs = base_indices(self.system)
        base = (a,) + bs
        return tuple(int(sum(ki * bi for ki, bi in zip(k, base))) for k in self.lattice)

    def line(self) -> HarmonicBalance:
        """The 1-D :class:`HarmonicBalance` on the indices ``|k . (a, b)|`` (orbit sampling)."""
        idx = tuple(sorted({abs(i) for i in self.indices if i != 0}))
        return HarmonicBalance(model=self.model, system=self.system, parameter=self.parameter,
                               rpm=self.rpm, revs=self.revs, ze0=self.ze0, harmonics=idx,
                               samples=default_samples(idx), w_ref=self.w_ref,
                               steps_per_cycle=self.steps_per_cycle)

    def coefficients(self, u):
        nk = len(self.lattice)
        c = jnp.reshape(u, (1 + 2 * nk, self.n)) * LENGTH_SCALE
        return c[0], c[1:1 + nk], c[1 + nk:]

    def pack(self, a0, a, b):
        return jnp.concatenate([a0[None], a, b], axis=0).reshape(-1) / LENGTH_SCALE

    def _freqs(self, lam):
        system, w1, period = self.at(lam)
        train = as_train(system)
        w = jnp.stack([jnp.asarray(train.motor.ze, float) * w1] + [o * w1 for o in train.mesh_orders])
        kw = jnp.asarray(self.lattice, float) @ w
        return system, w1, w, kw

    def _grid(self, u, kw):
        a0, a, b = self.coefficients(u)
        shape = self.grid
        total = int(np.prod(shape))
        lat = np.asarray(self.lattice)
        pos = tuple(np.mod(lat[:, i], shape[i]) for i in range(len(shape)))
        neg = tuple(np.mod(-lat[:, i], shape[i]) for i in range(len(shape)))
        out = []
        for d in range(3):
            ck = (a - 1j * b) * (total / 2) * ((1j * kw) ** d)[:, None]
            spec = jnp.zeros(shape + (self.n,), complex)
            spec = spec.at[pos].add(ck).at[neg].add(jnp.conj(ck))
            if d == 0:
                spec = spec.at[(0,) * len(shape)].add(a0 * total)
            axes = tuple(range(len(shape)))
            out.append(jnp.fft.ifftn(spec, axes=axes).real.reshape(total, self.n))
        return out

    def _project(self, r):
        shape = self.grid
        total = int(np.prod(shape))
        spec = jnp.fft.fftn(r.reshape(shape + (self.n,)), axes=tuple(range(len(shape)))) / total
        lat = np.asarray(self.lattice)
        pos = tuple(np.mod(lat[:, i], shape[i]) for i in range(len(shape)))
        c = spec[pos]
        return spec[(0,) * len(shape)].real, 2 * c.real, -2 * c.imag

    def _excitation_grid(self, train, w1, w):
        """The excitation on the phase grid: source i evaluated at its own phase (flattened)."""
        shape = self.grid
        d = len(shape)
        per = []
        for i in range(d):
            th = jnp.arange(shape[i]) * (2 * jnp.pi / shape[i])
            per.append(jax.vmap(lambda tt: excitation(self.model, train, tt, w1))(th / w[i]))

        def bcast(arr, axis):
            sh = [1] * d
            sh[axis] = shape[axis]
            return jnp.broadcast_to(arr.reshape(sh), shape).reshape(-1)

        meshes = [[bcast(getattr(per[j + 1], f)[:, j], j + 1) for j in range(d - 1)]
                  for f in ("stiffness", "offset", "offset_rate", "eps")]
        k, off, rate, eps = (jnp.stack(m, axis=1) for m in meshes)
        return type(per[0])(stiffness=k, offset=off, offset_rate=rate, eps=eps,
                            torque=bcast(per[0].torque, 0))

    def residual(self, u, lam):
        system, w1, w, kw = self._freqs(lam)
        train, form = prepare(self.model, system)
        x, v, acc_x = self._grid(u, kw)
        exc = self._excitation_grid(train, w1, w)
        y = jnp.concatenate([x, v], axis=1)
        f = jax.vmap(lambda yy, e: dynamics(self.model, form, yy, e))(y, exc)[:, self.n:]
        r0, ra, rb = self._project(acc_x - f)
        scale = LENGTH_SCALE * (self.w_ref ** 2 + kw ** 2)[:, None]
        return jnp.concatenate([(r0 / (LENGTH_SCALE * self.w_ref ** 2))[None], ra / scale,
                                rb / scale]).reshape(-1)

    def to_line(self, u, line=None):
        """The 1-D coefficients (:meth:`line`'s unknowns) of the orbit theta = w t."""
        line = line or self.line()
        a0, a, b = self.coefficients(u)
        pos = {k: i for i, k in enumerate(line.harmonics)}
        la = jnp.zeros((len(line.harmonics), self.n))
        lb = jnp.zeros_like(la)
        for i, n1 in enumerate(self.indices):
            if n1 == 0:
                a0 = a0 + a[i]
                continue
            j = pos[abs(n1)]
            la = la.at[j].add(a[i])
            lb = lb.at[j].add(b[i] * (1 if n1 > 0 else -1))
        return line.pack(a0, la, lb)

    def monodromy(self, u, lam):
        """The monodromy of the same orbit on the single-base line (:meth:`HarmonicBalance.monodromy`)."""
        line = self.line()
        return line.monodromy(self.to_line(u, line), lam)

    def state(self, u, lam):
        _, _, _, kw = self._freqs(lam)
        a0, a, b = self.coefficients(u)
        return jnp.concatenate([a0 + jnp.sum(a, 0), jnp.sum(b * kw[:, None], 0)])

    def from_state(self, y0, lam):
        line = self.line()
        a0, a, b = line.coefficients(line.from_state(y0, lam))
        pos = {k: i for i, k in enumerate(line.harmonics)}
        na = jnp.zeros((len(self.lattice), self.n))
        nb = jnp.zeros_like(na)
        used = set()
        for i, n1 in enumerate(self.indices):
            if n1 == 0 or abs(n1) in used:
                continue
            used.add(abs(n1))
            j = pos[abs(n1)]
            na = na.at[i].set(a[j])
            nb = nb.at[i].set(b[j] * (1 if n1 > 0 else -1))
        return self.pack(a0, na, nb)

    def rms(self, u, lam):
        line = self.line()
        return line.rms(self.to_line(u, line), lam)


def torus_balance(system, model: GearTrainModel, *, parameter: str = SPEED, rpm=None, lattice=None,
                  ripple_harmonics: int = DEFAULT_RIPPLE_HARMONICS, order: int = DEFAULT_ORDER,
                  grid=None, oversample: int = 8, steps_per_cycle: int = 16,
                  skip_silent: bool = True) -> TorusBalance:
    """The torus balance of ``system`` (:class:`TorusBalance`).

    Args:
        lattice: explicit multi-indices (m, n_1, ...) (ripple, then one per mesh); default
            :func:`combination_lattice` (``ripple_harmonics``, ``order``).
        grid: phase-grid points per source; default the next power of two >=
            ``oversample`` max |k_i| on each axis (1 on an axis the lattice does not use).
            The exact backlash is non-smooth: on an impacting orbit a grid of 4 max|k_i|
            aliases (Fig. 2 upper branch, lattice (2, 2): q1 rms 1.7% low on (8, 16, 16),
            0.1% on (32, 16, 16)), hence the default 8.
    """
    check_parameter(system, parameter)
    if parameter != SPEED:
        if rpm is None:
            raise ParameterError(f"continuation in {parameter!r} needs the speed rpm")
        rpm = check_value(SPEED, rpm)
    d = 1 + len(as_train(system).meshes)
    if lattice is None:
        lattice = combination_lattice(system, ripple_harmonics, order, skip_silent=skip_silent)
    lattice = check_lattice(lattice, d)
    ext = np.max(np.abs(np.asarray(lattice)), axis=0)
    if isinstance(oversample, bool) or not isinstance(oversample, (int, np.integer)) or oversample < 3:
        raise ParameterError(f"oversample = {oversample!r}: need an integer >= 3")
    need = tuple(1 if e == 0 else max(4, 1 << int(math.ceil(math.log2(oversample * e)))) for e in ext)
    if grid is None:
        grid = need
    else:
        grid = tuple(int(g) for g in grid)
        if len(grid) != d or any(g < 2 * e + 1 and e > 0 for g, e in zip(grid, ext)):
            raise ParameterError(f"grid = {grid!r}: need {d} sizes, each >= 2 max|k_i| + 1 ="
                                 f" {tuple(int(2 * e + 1) for e in ext)}")
    return TorusBalance(model=model, system=as_arrays(system), parameter=parameter, rpm=rpm,
                        revs=period_revolutions(system), ze0=float(as_train(system).motor.ze),
                        lattice=lattice, grid=tuple(grid), w_ref=_reference_frequency(model, system),
                        steps_per_cycle=int(steps_per_cycle))


__all__ = ["LENGTH_SCALE", "base_indices", "combination_harmonics", "check_harmonics",
           "default_samples", "HarmonicBalance", "harmonic_balance", "march", "HBMInfo",
           "solve_hbm", "transfer", "HarmonicConvergence", "harmonic_convergence", "DEFAULT_LEVELS",
           "source_orders", "combination_lattice", "check_lattice", "TorusBalance", "torus_balance"]
