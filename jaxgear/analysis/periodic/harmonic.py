"""Harmonic balance (alternating frequency-time, AFT): periodic orbits as Fourier coefficients.

The second periodic-orbit method behind
:class:`jaxgear.analysis.periodic.problem.AbstractPeriodicProblem` (the first is shooting;
the multi-frequency variant is :mod:`jaxgear.analysis.periodic.torus`, the Newton solve
:func:`jaxgear.analysis.periodic.newton.solve_hbm`, the convergence in the harmonic set
:mod:`jaxgear.analysis.periodic.convergence`). This module holds the harmonic sets, the
problem :class:`HarmonicBalance` and its time march (:func:`march_with_rms`).

The integrated coordinates over one fundamental period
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
from fractions import Fraction

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ...model.coupled.train import CoupledTrain
from ..._errors import ParameterError, _traced
from ...model.equations import GearTrainModel, coordinates, dynamics, excitation, mesh_forces, prepare
from ...model.graph import as_train
from ...model.linear_form import mass_matrices, reported_rows, with_spin
from ..sweep import rk4_steps
from .problem import (AbstractPeriodicProblem, SPEED, as_arrays, check_parameter, check_value,
                      period_revolutions)
from .shooting import monodromy_from_blocks, period_map, shooting_like, steps_per_revolution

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
    idx = [ze / f] + [Fraction(o) / f for o in train.exact_mesh_orders]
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


def split_coefficients(u, count: int, n: int):
    """(a0 (n,), a (count, n), b (count, n)) in SI units from the unknowns ``u`` (um, urad):
    the layout ``[a_0; a_k; b_k]`` of every harmonic-balance problem."""
    c = jnp.reshape(u, (1 + 2 * count, n)) * LENGTH_SCALE
    return c[0], c[1:1 + count], c[1 + count:]


def pack_coefficients(a0, a, b):
    """The unknowns ``u`` (um, urad) from SI coefficients (a0 (n,), a (count, n), b (count, n))."""
    return jnp.concatenate([a0[None], a, b], axis=0).reshape(-1) / LENGTH_SCALE


class HarmonicBalance(AbstractPeriodicProblem):
    """Periodic orbits as zeros of the AFT harmonic-balance residual (module doc).

    Unknowns ``u``: the flattened (1 + 2 |K|, n) array ``[a_0; a_k (k in K); b_k (k in K)]``
    of the integrated coordinates x, in micrometres (microradians).

    Attributes (beyond the interface's):
        harmonics: the harmonic set K, indices of the fundamental (static).
        samples: AFT time samples per period (static).
        w_ref: reference frequency of the residual scaling (rad/s, static).
        steps_per_cycle: RK4 steps per period of the fastest excitation in
            :meth:`from_state` and :func:`march_with_rms` (static).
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
        at ``rpm_min``, :func:`jaxgear.analysis.periodic.shooting.steps_per_revolution`), at least ``samples``."""
        per_rev = steps_per_revolution(self.system, self.steps_per_cycle, self.ze0, self.rpm_min)
        return max(int(math.ceil(per_rev * self.revs)), self.samples)

    def coefficients(self, u):
        """(a0 (n,), a (K, n), b (K, n)) in SI units from ``u``."""
        return split_coefficients(u, len(self.harmonics), self.n)

    def pack(self, a0, a, b):
        """``u`` from SI coefficients (a0 (n,), a (K, n), b (K, n))."""
        return pack_coefficients(a0, a, b)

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
        form = with_spin(form, w1)               # a coupled train's gyroscopic term at this speed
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
        sh = shooting_like(self)
        _, _, period = self.at(lam)
        ts = jnp.arange(sh.segments) * (period / sh.segments)
        ys = jax.vmap(lambda t: self.state_at(u, lam, t))(ts)
        u_sh = (ys / sh._scale()).ravel()
        return monodromy_from_blocks(sh.linearise(u_sh, lam)[3])

    def step_rule(self) -> tuple[int, float | None]:
        """(steps per cycle, lowest speed or None) of its marching (see the interface)."""
        return self.steps_per_cycle, self.rpm_min

    def one_period(self, y0, lam):
        """(None, the state one period after y0 at t = 0): the RK4 period map of the default
        shooting problem (:func:`jaxgear.analysis.periodic.shooting.period_map`); the pass gives
        no coefficients (:meth:`from_state` takes them from the state)."""
        return None, period_map(self, y0, lam)

    def march_period(self, y0, lam):
        """RK4 (the sweep's integrator) over one period from y0 at t = 0, ``march_steps`` steps.

        Returns (starts, exc, y_end): the states at the ``march_steps`` step starts
        t_i = i tau / M (starts[0] = y0), shape (M, 2 n), their excitations, and y(tau).
        """
        system, w1, period = self.at(lam)
        train, form = prepare(self.model, system)
        form = with_spin(form, w1)
        steps = self.march_steps
        h = period / steps
        t = jnp.arange(2 * steps + 1) * (h / 2)
        ex = jax.vmap(lambda tt: excitation(self.model, train, tt, w1))(t)
        ys, stages = rk4_steps(self.model, form, ex, jnp.asarray(y0, float), h)
        starts = jnp.concatenate([jnp.asarray(y0, float)[None], ys[:-1]])
        return starts, stages[0], ys[-1]

    #: The former name of :meth:`march_period`.
    trajectory = march_period

    def from_state(self, y0, lam):
        starts, _, _ = self.march_period(y0, lam)
        return self.from_samples(starts)

    @property
    def sample_count(self) -> int:
        """The AFT grid: ``samples`` per period."""
        return self.samples

    def from_samples(self, y):
        """Unknowns of the orbit sampled uniformly over one period from t = 0: y (N, 2 n) or (N, n)
        (e.g. :meth:`jaxgear.analysis.periodic.shooting.Shooting.samples`, an unstable orbit included)."""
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
        z = jax.vmap(lambda yy, e: reported_at(self.model, form, yy, e))(y, exc)
        return jnp.arange(self.samples) * (period / self.samples), y, z

    def rms(self, u, lam):
        _, _, z = self.samples_at(u, lam)
        return jnp.sqrt(jnp.mean((z - jnp.mean(z, 0)) ** 2, axis=0))


def reported_at(model, form, y, exc):
    """The reported rows at state y: :func:`coordinates`, with a coupled form's bearing rows
    carrying their left-out modes' quasi-static part (:func:`reported_rows`)."""
    z = coordinates(form, y, exc)
    if form.feed_force is None:
        return z
    return reported_rows(form, z, mesh_forces(model, form, y, exc).force, exc.torque)


def step_speed(system, steps_per_cycle: int, parameter: str, rpm, rpm_min):
    """The lowest speed (rev/min) a problem's RK4 steps are raised for (``rpm`` when the
    parameter is not the speed and none is given), or None where nothing needs raising
    (then one compiled program serves every speed)."""
    if rpm_min is None and parameter != SPEED:
        rpm_min = rpm
    if rpm_min is None and isinstance(system, CoupledTrain):
        raise ParameterError(f"{system.name}: a coupled train's stiffest kept mode sets the RK4 step of"
                             " the marches; give rpm_min, the lowest speed the orbits will be solved at")
    if rpm_min is None:
        return None
    rpm_min = check_value(SPEED, rpm_min)
    if steps_per_revolution(system, int(steps_per_cycle), None, rpm_min) == \
            steps_per_revolution(system, int(steps_per_cycle)):
        return None
    return rpm_min


def _reference_frequency(model, system) -> float:
    """The highest natural frequency (rad/s) of the linearised train: the residual's scale."""
    train = as_train(system)
    if isinstance(train, CoupledTrain):
        form = train.modal_form(model.grounded)
        q = np.asarray(form.q)
        k = np.diag(np.asarray(form.modal_k)) + q.T @ (np.asarray(train.kbar)[:, None] * q)
        return float(np.sqrt(np.max(np.linalg.eigvalsh(k))))
    _, a, kx = mass_matrices(train, model.grounded)
    ev = np.linalg.eigvals(np.asarray(a) @ np.asarray(kx))
    return float(np.sqrt(np.max(np.abs(ev))))


def harmonic_balance(system, model: GearTrainModel, *, parameter: str = SPEED, rpm=None,
                     harmonics=None, ripple_harmonics: int = DEFAULT_RIPPLE_HARMONICS,
                     order: int = DEFAULT_ORDER, samples: int | None = None,
                     steps_per_cycle: int = 16, skip_silent: bool = True,
                     rpm_min: float | None = None) -> HarmonicBalance:
    """The harmonic-balance problem of ``system`` under ``model``.

    ``system`` may be a coupled train (:mod:`jaxgear.model.coupled`: its modal form with
    the gyroscopic term at the speed; the reported rows after the meshes are the bearing
    forces, N).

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
            where a stiff mode needs it (as :func:`jaxgear.analysis.periodic.shooting.shooting`;
            default ``rpm`` when the parameter is not the speed).
    """
    check_parameter(system, parameter)
    system = as_train(system)              # converted once, here: the problem holds the train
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
    rpm_min = step_speed(system, steps_per_cycle, parameter, rpm, rpm_min)
    return HarmonicBalance(model=model, system=as_arrays(system), parameter=parameter, rpm=rpm,
                           revs=period_revolutions(system), ze0=float(as_train(system).motor.ze),
                           harmonics=harmonics, samples=int(samples),
                           w_ref=_reference_frequency(model, system),
                           steps_per_cycle=int(steps_per_cycle), rpm_min=rpm_min)


# ---- marching (initial guesses, independent check) -----------------------------------------


@eqx.filter_jit
def _march(problem, y0, lam, periods):
    def one(y, _):
        starts, exc, y_end = problem.march_period(y, lam)
        return y_end, None

    y, _ = jax.lax.scan(one, y0, None, length=periods - 1) if periods > 1 else (y0, None)
    starts, exc, y_end = problem.march_period(y, lam)
    _, form = prepare(problem.model, problem.at(lam)[0])
    z = jax.vmap(lambda yy, e: reported_at(problem.model, form, yy, e))(starts, exc)
    return y_end, jnp.sqrt(jnp.mean((z - jnp.mean(z, 0)) ** 2, axis=0))


def march_with_rms(problem: HarmonicBalance, y0, lam, periods: int = 1):
    """Integrate ``periods`` fundamental periods from y0 at t = 0 with the sweep's RK4
    (:meth:`HarmonicBalance.march_period`, ``march_steps`` per period).

    Returns (y, rms): the state after the last period (again at the phase t = 0) and the
    rms about the mean of the reported coordinates over that last period (SI), both
    NumPy. An independent time-domain check of a harmonic-balance orbit.
    """
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ParameterError(f"periods = {periods!r}: need a positive integer")
    lam = check_value(problem.parameter, lam)
    y, r = _march(problem, jnp.asarray(y0, float), jnp.asarray(lam, float), int(periods))
    return np.asarray(y), np.asarray(r)


__all__ = ["LENGTH_SCALE", "DEFAULT_RIPPLE_HARMONICS", "DEFAULT_ORDER", "base_indices",
           "combination_harmonics", "check_harmonics", "default_samples", "split_coefficients",
           "pack_coefficients", "HarmonicBalance", "harmonic_balance", "march_with_rms"]
