"""The whole frequency response in one call: every branch of periodic orbits over a band.

One continuation from one end of the band gives the whole S-curve of a resonance when the
branch folds smoothly (the ripple-only Fig. 2 region, a single mesh under TE). With the
paper's TE tables the 20.5-revolution branches do not fold: each ends at a *limit*, a
canard-like family at one speed (docs/model.md 10), so no single branch crosses the band.
:func:`frequency_response` then traces

1. the branch from ``start`` (the lower one of an up sweep),
2. the branch from ``stop`` backwards (the upper one),
3. the middle (unstable) branch, started half-way between the two limits by a homotopy in
   the mesh excitation from the middle orbit of the ripple-only S-curve
   (:func:`jaxgear.analysis.periodic.problem.scale_excitation`), continued both ways while it stays
   between the limits (the band where the stable branches coexist; beyond it the middle
   branch folds onto near copies of itself shifted by ripple periods, docs/model.md 10),

each with ``on_stall="end"`` of :func:`jaxgear.analysis.periodic.continuation.continue_orbits`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, SolverError
from ..._runtime import compile_seconds
from .continuation import LIMIT, continue_orbits
from .orbit import Orbit, periodic_orbit
from .problem import AbstractPeriodicProblem, check_value, excitation_only, excited_orders, scale_excitation
from .shooting import shooting

#: Labels of the branches, in the order :func:`frequency_response` traces them.
LABELS = ("from start", "from stop", "middle, towards stop", "middle, towards start")


@dataclass
class FrequencyResponse:
    """Every branch found over a band (NumPy, SI).

    Attributes:
        parameter: "rpm" or the design parameter; start, stop: the band.
        branches: :class:`jaxgear.analysis.periodic.continuation.OrbitBranch` list, in the order traced.
        labels: one of :data:`LABELS` per branch.
        notes: what was not traced and why (e.g. no middle orbit to start from).
        timing_s: {"total", "compile"} (s).
    """

    parameter: str
    start: float
    stop: float
    branches: list
    labels: list
    notes: list = field(default_factory=list)
    timing_s: dict = field(default_factory=dict)

    def bifurcations(self):
        """``(label, Bifurcation)`` of every branch, limits included."""
        return [(lab, b) for lab, br in zip(self.labels, self.branches) for b in br.bifurcations]

    def limits(self):
        """``(label, value)`` where a branch ended at a limit."""
        return [(lab, b.value) for lab, b in self.bifurcations() if b.kind == LIMIT]


def _seed_unknowns(problem: AbstractPeriodicProblem, ripple, orbit, value):
    """Unknowns of ``problem`` for the ripple-only orbit (of the problem ``ripple``) repeated over
    ``problem``'s longer period: its states sampled on its RK4 grid, interpolated periodically
    at the times ``problem`` needs (its :attr:`~AbstractPeriodicProblem.sample_count` uniform
    times: segment starts, or the harmonic-balance grid). Nothing is integrated over the long
    period, where an unstable orbit would be lost."""
    lam = jnp.asarray(value, float)
    t_r, y_r = (np.asarray(a) for a in ripple.samples(jnp.asarray(orbit.u), lam))
    period_r = float(t_r[1] - t_r[0]) * t_r.size
    _, _, period = problem.at(lam)
    period = float(period)
    tt = np.r_[t_r, period_r]
    yy = np.vstack([y_r, y_r[:1]])

    def at(times):
        tau = np.mod(times, period_r)
        return np.stack([np.interp(tau, tt, yy[:, j]) for j in range(yy.shape[1])], axis=1)

    n = int(problem.sample_count)
    return np.asarray(problem.from_samples(jnp.asarray(at(np.arange(n) * (period / n)))))


def _homotopy(problem: AbstractPeriodicProblem, u, value, tol, first_step=0.5, min_step=1.0 / 64, report=None):
    """The orbit of ``problem`` at ``value`` from the unknowns ``u`` of its orbit with the mesh
    excitation off, by Newton at mesh-excitation scales s from 0 to 1 (steps halved on failure)."""
    base = problem.system
    s, h = 0.0, first_step
    orbit = periodic_orbit(problem.with_system(scale_excitation(base, mesh=0.0)), value, u0=u, tol=tol)
    u = orbit.u
    while s < 1.0:
        trial = min(1.0, s + h)
        try:
            orbit = periodic_orbit(problem.with_system(scale_excitation(base, mesh=trial)), value, u0=u, tol=tol)
        except SolverError:
            h *= 0.5
            if h < min_step:
                raise SolverError(f"middle orbit at {problem.parameter} = {value:g}: the homotopy in the mesh"
                                  f" excitation failed at the scale {s + 2 * h:g} (steps down to"
                                  f" {min_step:g})") from None
            continue
        s, u = trial, orbit.u
        h = min(2 * h, 1.0)
        if report is not None:
            report(s)
    return orbit


def middle_orbit(problem: AbstractPeriodicProblem, value, lo, hi, *, tol: float = 1e-9, progress=None) -> Orbit | None:
    """The unstable (middle) orbit at ``value`` with every excitation on, continued in the mesh
    excitation from the unstable orbit of the ripple-only train's branch over [lo, hi]; None if
    that branch has no unstable orbit at ``value``.

    ``progress``: callable(stage, count, value) or None: the ripple-only branch's points, then
    each mesh-excitation scale reached by the homotopy."""
    train = excitation_only(problem.system, "ripple")
    if not excited_orders(train, problem.model):
        return None
    # the steps of ``problem``'s own rule (more steps per cycle, or raised for stiff modes)
    spc, rpm_min = problem.step_rule()
    ripple = shooting(train, problem.model, parameter=problem.parameter, rpm=problem.rpm,
                      steps_per_cycle=spc, rpm_min=rpm_min)
    march = max(2, math.ceil(5.0 / ripple.revs))
    first = periodic_orbit(ripple, lo, march=march, tol=tol)
    branch = continue_orbits(ripple, lo, hi, orbit=first, tol=tol, detect=False,
                             progress=None if progress is None else (lambda n, v: progress("ripple only", n, v)))
    picks = [i for i in branch.at(value) if not (branch.stable[i] and branch.stable[i + 1])]
    if not picks:
        return None
    i = picks[0]
    seed = periodic_orbit(ripple, value, u0=branch.u[i] if not branch.stable[i] else branch.u[i + 1],
                          tol=tol)
    if seed.stable:
        return None
    orbit = _homotopy(problem, _seed_unknowns(problem, ripple, seed, value), value, tol,
                      report=None if progress is None else (lambda sc: progress("homotopy in the TE tables", sc, value)))
    return None if orbit.stable else orbit


def frequency_response(problem: AbstractPeriodicProblem, start, stop, *, middle: bool = True,
                       stall_points: int = 30, progress=None, tol: float = 1e-9, march: int = 2,
                       **kwargs) -> FrequencyResponse:
    """Every branch of periodic orbits over the band from ``start`` to ``stop`` (see the module doc).

    Args:
        problem: a shooting or harmonic-balance problem (its parameter is continued).
        start, stop: the band (rpm: rev/min).
        middle: trace the middle branch when the two end branches end at limits.
        stall_points: points within 1e-4 lam_scale that end a branch at a limit.
        progress: callable(label, points, value) after every point, or None.
        tol: Newton tolerance (scaled residual); march: periods marched to the first orbit
            at each end.
        kwargs: passed to :func:`jaxgear.analysis.periodic.continuation.continue_orbits`.

    Returns:
        :class:`FrequencyResponse`: one branch when the branch from ``start`` crosses the band,
        else two (from each end) and the middle ones found between their limits.
    """
    t0, c0 = time.perf_counter(), compile_seconds()
    a, b = check_value(problem.parameter, start), check_value(problem.parameter, stop)
    if a == b:
        raise ParameterError(f"{problem.parameter} range {a:g}:{b:g} is empty")
    lo, hi = min(a, b), max(a, b)

    def run(label, first, end, orbit, bounds=(lo, hi)):
        report = None if progress is None else (lambda n, v: progress(label, n, v))
        return continue_orbits(problem, first, end, orbit=orbit, on_stall="end", stall_points=stall_points,
                               progress=report, tol=tol, bounds=bounds, **kwargs)

    branches, labels, notes = [], [], []
    first = run(LABELS[0], a, b, periodic_orbit(problem, a, march=march, tol=tol))
    branches.append(first)
    labels.append(LABELS[0])
    if first.end == LIMIT:
        last = run(LABELS[1], b, a, periodic_orbit(problem, b, march=march, tol=tol))
        branches.append(last)
        labels.append(LABELS[1])
        if middle and last.end == LIMIT:
            va, vb = first.bifurcations[-1].value, last.bifurcations[-1].value
            seed_at = 0.5 * (va + vb)
            seed_report = None if progress is None else (
                lambda stage, n, v: progress(f"middle seed: {stage}", n, v))
            orbit = middle_orbit(problem, seed_at, lo, hi, tol=tol, progress=seed_report)
            if orbit is None:
                notes.append(f"no middle branch: the ripple-only branch has no unstable orbit at"
                             f" {problem.parameter} = {seed_at:g} (between the limits {va:g} and {vb:g})")
            else:
                band = (min(va, vb), max(va, vb))
                for label, end in ((LABELS[2], b), (LABELS[3], a)):
                    branches.append(run(label, seed_at, end, orbit, bounds=band))
                    labels.append(label)
        elif middle:
            notes.append("no middle branch: the branch from stop left the band")
    return FrequencyResponse(parameter=problem.parameter, start=a, stop=b, branches=branches, labels=labels,
                             notes=notes,
                             timing_s={"total": time.perf_counter() - t0, "compile": compile_seconds() - c0})


__all__ = ["FrequencyResponse", "frequency_response", "middle_orbit", "LABELS"]
