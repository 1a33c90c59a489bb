"""Multi-frequency (torus) harmonic balance: each excitation source its own base frequency.

:class:`TorusBalance` balances the residual on a grid of the source phases (ripple, then
one per mesh) instead of one period's time grid, so its size does not grow with the length
of the fundamental period (a near incommensurate Ze against the mesh orders: the timing in
:mod:`jaxgear.analysis.periodic.harmonic`); :func:`combination_lattice` is its harmonic set.
"""

from __future__ import annotations

import itertools
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError
from ...model.equations import GearTrainModel, dynamics, excitation, prepare
from ...model.linear_form import with_spin
from ...model.graph import as_train
from .harmonic import (DEFAULT_ORDER, DEFAULT_RIPPLE_HARMONICS, LENGTH_SCALE, HarmonicBalance,
                       _reference_frequency, _silent, base_indices, default_samples, step_speed,
                       pack_coefficients, split_coefficients)
from .problem import SPEED, AbstractPeriodicProblem, as_arrays, check_parameter, check_value, period_revolutions
from .shooting import period_map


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
    rpm_min: float | None = eqx.field(static=True, default=None)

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
                               steps_per_cycle=self.steps_per_cycle, rpm_min=self.rpm_min)

    def coefficients(self, u):
        """(a0 (n,), a (L, n), b (L, n)) in SI units from ``u``."""
        return split_coefficients(u, len(self.lattice), self.n)

    def pack(self, a0, a, b):
        """``u`` from SI coefficients (a0 (n,), a (L, n), b (L, n))."""
        return pack_coefficients(a0, a, b)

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
        form = with_spin(form, w1)               # a coupled train's gyroscopic term at this speed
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

    def step_rule(self) -> tuple[int, float | None]:
        """(steps per cycle, lowest speed or None) of its marching (see the interface)."""
        return self.steps_per_cycle, self.rpm_min

    def one_period(self, y0, lam):
        """(None, the state one period after y0): as :meth:`HarmonicBalance.one_period`."""
        return None, period_map(self, y0, lam)

    def from_state(self, y0, lam):
        line = self.line()
        return self.from_line(line, line.from_state(y0, lam))

    @property
    def sample_count(self) -> int:
        """The AFT grid of the single-base line (:meth:`line`)."""
        return self.line().samples

    def from_samples(self, y):
        """Unknowns from the orbit sampled on the line's grid (:meth:`HarmonicBalance.from_samples`)."""
        line = self.line()
        return self.from_line(line, line.from_samples(y))

    def from_line(self, line, u_line):
        """The torus coefficients of the 1-D coefficients ``u_line`` of :meth:`line` (each 1-D
        harmonic on the first multi-index that maps to it)."""
        a0, a, b = line.coefficients(u_line)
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
                  skip_silent: bool = True, rpm_min: float | None = None) -> TorusBalance:
    """The torus balance of ``system`` (:class:`TorusBalance`).

    Args:
        lattice: explicit multi-indices (m, n_1, ...) (ripple, then one per mesh); default
            :func:`combination_lattice` (``ripple_harmonics``, ``order``).
        grid: phase-grid points per source; default the next power of two >=
            ``oversample`` max |k_i| on each axis (1 on an axis the lattice does not use).
            The exact backlash is non-smooth: on an impacting orbit a grid of 4 max|k_i|
            aliases (Fig. 2 upper branch, lattice (2, 2): q1 rms 1.7% low on (8, 16, 16),
            0.1% on (32, 16, 16)), hence the default 8.
        steps_per_cycle, rpm_min: the RK4 steps of the marches (:meth:`from_state`), raised
            at ``rpm_min`` (rev/min) for stiff modes as :func:`jaxgear.harmonic_balance`'s;
            a coupled train (:mod:`jaxgear.model.coupled`) needs it, since its kept modes
            reach the 20 kHz cutoff.
    """
    check_parameter(system, parameter)
    system = as_train(system)              # converted once, here: the problem holds the train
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
                        steps_per_cycle=int(steps_per_cycle),
                        rpm_min=step_speed(system, steps_per_cycle, parameter, rpm, rpm_min))


__all__ = ["source_orders", "combination_lattice", "check_lattice", "TorusBalance", "torus_balance"]
