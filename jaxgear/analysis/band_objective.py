"""Band objectives with a margin: the response over a speed band widened by a margin, as a
function of named design parameters, with its exact gradient, for :func:`jaxgear.minimise`.

* :func:`band_speeds`: the speeds (rev/min) of the widened band, evenly or geometrically
  spaced;
* :class:`BandObjective`: the band mean or smooth peak of an rms over those speeds,
  steady-state (time integration, both sweep branches, :func:`jaxgear.make_objective`) or
  linear (frequency domain, :func:`jaxgear.linear_response`).

The band margin (why and which)
-------------------------------
An objective over the band [lo, hi] only sees the response at speeds inside it. An
optimiser can lower it by moving a resonance (``60 f_n / order``) just past an edge, where
the peak no longer counts but still sits a few per cent from the operating range: a 3 %
error in a stiffness or an inertia, a torque that changes the mesh stiffness, or a speed
overshoot puts it back. The margin makes the objective see the response over
``[lo - margin, hi + margin]`` (rev/min) with the same weight as inside the band, so a
resonance must clear the edge by ``margin`` before it stops counting. We chose this over a
separate penalty on the resonance speeds because it needs no weight of its own, counts the
resonance by its real (nonlinear, both-branch) response, and also covers resonances that
no order formula names. A relative frequency tolerance ``eps`` at an edge ``n_e`` is a
margin of about ``eps n_e``; add the resonance's half-power width ``2 zeta n_e``. The grid
step must resolve that width too, or a peak can hide between two speeds.

Everything here is numerics: SI units (speeds in rev/min, as the rest of the package), no
files, plots or printing. Notebooks 03 and 04 use it (importable from
:mod:`jaxgear.analysis.optimise` too).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from ..model.excitation import rpm_to_rad_s
from ..model.graph import as_train
from ..model.mechanics import is_grounded
from .design import check_names, get_param, set_params
from .linear import _response
from .sensitivity import (GRADIENT_STEPS_PER_CYCLE, PEAK_EXPONENT, evaluate, gradient_model, gradient_windows,
                          make_objective, power_mean, response, value_and_gradient)
from .sweep import choose_windows


def band_speeds(band_rpm, step_rpm: float | None = None, margin_rpm: float = 0.0, *,
                rel_step: float | None = None) -> np.ndarray:
    """Speeds (rev/min) over ``[lo - margin, hi + margin]``, both ends included.

    Give one of ``step_rpm`` (evenly spaced, at most that far apart, rev/min) or
    ``rel_step`` (geometric: neighbours at most a fraction ``rel_step`` apart). A resonance
    is ``2 zeta`` wide (relative, half-power: about 4 % for the paper's gear modes), so a
    relative step of about ``zeta`` samples every peak within ``zeta / 2`` of its top,
    whatever its speed; an even step coarser than ``2 zeta n`` at a speed n can miss a
    peak between two speeds (and an optimiser that moves resonances will find the gap).

    Raises:
        ParameterError: lo >= hi, a step <= 0 (or both or none given), a negative margin,
            or lo - margin <= 0.
    """
    lo, hi = (float(v) for v in band_rpm)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ParameterError(f"band = ({lo!r}, {hi!r}) rev/min: need 0 < lo < hi")
    if (step_rpm is None) == (rel_step is None):
        raise ParameterError("band speeds: give one of step_rpm (rev/min) or rel_step (a fraction)")
    if step_rpm is not None and not (math.isfinite(float(step_rpm)) and step_rpm > 0):
        raise ParameterError(f"step = {step_rpm!r} rev/min: must be finite and positive")
    if rel_step is not None and not (math.isfinite(float(rel_step)) and 0 < rel_step < 1):
        raise ParameterError(f"rel_step = {rel_step!r}: must lie in (0, 1) (a fraction of the speed)")
    if not (math.isfinite(float(margin_rpm)) and margin_rpm >= 0):
        raise ParameterError(f"margin = {margin_rpm!r} rev/min: must be finite and >= 0")
    a, b = lo - margin_rpm, hi + margin_rpm
    if a <= 0:
        raise ParameterError(f"margin = {margin_rpm!r} rev/min: the band's lower edge {lo!r} rev/min"
                             " minus the margin must stay above 0")
    if rel_step is not None:
        n = int(math.ceil(math.log(b / a) / math.log1p(rel_step) - 1e-9)) + 1
        return np.geomspace(a, b, n)
    n = int(math.ceil((b - a) / step_rpm - 1e-9)) + 1
    return np.linspace(a, b, n)


def _reduce(x, kind, exponent):
    return jnp.mean(x) if kind == "band-rms" else power_mean(x, exponent)


@eqx.filter_jit
def _linear_value_and_grad(system, params, w1s, grounded, index, kind, exponent):
    def f(p):
        train = as_train(set_params(system, p))
        rms = jax.vmap(lambda w: _response(train, grounded, w).rms()[index])(w1s)
        return _reduce(rms, kind, exponent)

    return jax.value_and_grad(f)(params)


@eqx.filter_jit
def _linear_profile(system, w1s, grounded):
    train = as_train(system)
    return jax.vmap(lambda w: _response(train, grounded, w).rms())(w1s)


class BandObjective:
    """The response over a speed band widened by a margin, as a function of named parameters.

    ``J(params)`` = the band mean ("band-rms") or smooth peak ("band-peak", power mean
    with exponent p) of the rms of coordinate ``coordinate`` (q1 by default, m) over
    :attr:`speeds` = :func:`band_speeds` ``(band_rpm, step_rpm, margin_rpm, rel_step=...)``
    (rev/min; see there for choosing the step).

    Why the margin: over [lo, hi] alone an optimiser can win by moving a resonance
    (:func:`jaxgear.resonance_speeds`) just past an edge, where a few per cent of error in a
    stiffness or an inertia, or a speed overshoot, brings it back. Over
    ``[lo - margin, hi + margin]``, with the same weight as inside the band, a resonance
    counts until it has cleared the edge by ``margin``; no separate weight is needed and
    each resonance is counted by its real (nonlinear, both-branch) response. A frequency
    tolerance ``eps`` at an edge ``n_e`` is a margin of about ``eps n_e``; add the
    half-power width ``2 zeta n_e``. The optimiser will still put a resonance just outside
    what it evaluates: the margin makes that a safe distance from the band.

    ``steps_per_cycle``: RK4 steps per period of the fastest excitation (default 32,
    :func:`jaxgear.gradient_windows`; 16 halves the cost, at the price of a coarser
    smoothing-to-step ratio through separations: check such a choice against finite
    differences, :func:`jaxgear.finite_differences`).

    ``response`` selects how the rms at a speed is computed:

    * ``"steady"``: time integration of ``model`` (default the smoothed-backlash
      :func:`jaxgear.gradient_model`) from the steady states of continuation sweeps of the
      current design (``branch``: "up", "down" or "both"; rebuilt at every call, so the
      objective follows the branches as the design moves), Hann-weighted windows:
      :func:`jaxgear.make_objective` and :func:`jaxgear.value_and_gradient`. The windows
      are fixed at construction (one compilation for every design); ``ze_max`` keeps the
      steps per ripple period when Ze is a design variable.
    * ``"linear"``: the frequency-domain response with every mesh in contact
      (:func:`jaxgear.linear_response`, no backlash nonlinearity): fast, for whine, and an
      independent check.

    Call it (``J(params)`` -> float, m) or use :meth:`value_and_grad`; pass it to
    :func:`jaxgear.minimise`. The gradient is that of the branches the sweeps found (their start
    states are constants, as in :func:`jaxgear.make_objective`): it equals central
    differences at fixed starts, but where a small design change makes a rebuilt sweep land
    on another branch (near a jump) J itself jumps, and differences of ``J(params)``, which
    rebuild the sweeps, can differ from it by far more than the step error.
    """

    def __init__(self, system, names, band_rpm, *, step_rpm: float | None = None,
                 rel_step: float | None = None, margin_rpm: float = 0.0, kind: str = "band-rms",
                 response: str = "steady", model=None, branch: str = "both", coordinate: int = 0,
                 exponent: float | None = None, ze_max: float | None = None,
                 measure_revs: float | None = None, steps_per_cycle: int | None = None, dof=None):
        if kind not in ("band-rms", "band-peak"):
            raise ParameterError(f"kind = {kind!r}: choose band-rms or band-peak")
        if response not in ("steady", "linear"):
            raise ParameterError(f"response = {response!r}: choose steady or linear")
        self.system = system
        self.names = tuple(check_names(names))
        self.band_rpm = (float(band_rpm[0]), float(band_rpm[1]))
        self.margin_rpm = float(margin_rpm)
        self.speeds = band_speeds(band_rpm, step_rpm, margin_rpm, rel_step=rel_step)
        self.kind, self.response, self.branch = kind, response, branch
        self.coordinate = int(coordinate)
        self.exponent = float(PEAK_EXPONENT if exponent is None else exponent)
        if response == "linear":
            self._train = as_train(system)           # converted once, for every evaluation
            self._grounded = is_grounded(self._train, dof)
            self._w1s = jnp.asarray(rpm_to_rad_s(self.speeds))
            return
        self.model = gradient_model() if model is None else model
        wide = system if ze_max is None else eqx.tree_at(lambda s: s.motor.ze, system, float(ze_max))
        spc = GRADIENT_STEPS_PER_CYCLE if steps_per_cycle is None else int(steps_per_cycle)
        self.windows = gradient_windows(system, self.speeds, ze=ze_max, steps_per_cycle=spc)
        kw = {} if measure_revs is None else {"measure_revs": measure_revs}
        self.sweep_windows = choose_windows(wide, self.speeds, **kw)

    def design(self, params: dict):
        """The drivetrain at ``params`` ({name: value}, SI units)."""
        return set_params(self.system, params)

    def nominal(self) -> dict:
        """{name: float} of the system the objective was built on."""
        return {n: float(np.asarray(get_param(self.system, n))) for n in self.names}

    def _objective(self, s):
        return make_objective(self.kind, s, self.model, self.speeds, branch=self.branch,
                              coordinate=self.coordinate, exponent=self.exponent,
                              windows=self.windows, sweep_windows=self.sweep_windows)

    def value_and_grad(self, params: dict):
        """(J, {name: dJ/dp}) at ``params`` (floats, SI units)."""
        params = {n: params[n] for n in self.names}
        if self.response == "linear":
            v, g = _linear_value_and_grad(self._train, {n: jnp.asarray(float(params[n])) for n in self.names},
                                          self._w1s, self._grounded, self.coordinate, self.kind,
                                          self.exponent)
            return float(v), {n: float(g[n]) for n in self.names}
        s = self.design(params)
        return value_and_gradient(self._objective(s), s, list(self.names))

    def __call__(self, params: dict) -> float:
        """J at ``params`` (m)."""
        if self.response == "linear":
            return self.value_and_grad(params)[0]
        s = self.design({n: params[n] for n in self.names})
        return evaluate(self._objective(s), s)

    def profile(self, params: dict) -> np.ndarray:
        """The rms (m) of the coordinate at every speed of :attr:`speeds`: shape (S,) for the
        linear response, (branches, S) for the steady one (up first)."""
        s = self.design({n: params[n] for n in self.names})
        if self.response == "linear":
            return np.asarray(_linear_profile(s, self._w1s, self._grounded))[:, self.coordinate]
        r = np.asarray(response(self._objective(s), s).rms)[:, self.coordinate]
        return r.reshape(-1, self.speeds.size)

    def band_and_margin(self, params: dict) -> tuple[float, float]:
        """(J over the speeds inside the band alone, J over all :attr:`speeds`), floats (m),
        from one :meth:`profile`: the objective without and with its margin, for a scan.
        The first equals a margin-free objective where its grid is the inner part of this
        one (e.g. a margin that is a multiple of the step)."""
        x = np.atleast_2d(self.profile(params))
        lo, hi = self.band_rpm
        inside = (self.speeds >= lo - 1e-9) & (self.speeds <= hi + 1e-9)

        def reduce(a):
            return float(np.mean(a)) if self.kind == "band-rms" else float(
                np.mean(a ** self.exponent) ** (1.0 / self.exponent))

        return reduce(x[:, inside]), reduce(x)


__all__ = ["band_speeds", "BandObjective"]
