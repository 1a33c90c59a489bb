"""Time simulation of any model with diffrax (adaptive Tsit5).

Exact backlash: the dead-zone force is continuous with a slope jump at ``|q - e| = b``,
and the contact-only mesh damper makes the force jump there by ``c (q' - e')``.
Steps are adaptive (PID control on the local error), so a step that straddles a
contact change is rejected and shortened until the error estimate passes; no event
location is used. ``tests/test_simulate.py`` shows the accuracy: the rms of an
impacting motion changes by less than 1e-4 (relative) when rtol is cut 100x.

The integrated state is scaled, ``y = (x / 1 um, x' / (1 um * 1e4 1/s))``, so that
one absolute tolerance suits deflections, rates and the driveline twist alike.
"""

from __future__ import annotations

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError, check_positive
from ..model.excitation import rpm_to_rad_s
from ..model.equations import GearTrainModel, mesh_state, static_equilibrium, vector_field
from ..model.params import Drivetrain

LENGTH_SCALE = 1e-6        # m per unit of the integrated deflections
RATE_SCALE = 1e-6 * 1e4    # m/s per unit of the integrated rates


class TimeHistory(eqx.Module):
    """A simulated time history (SI units).

    Attributes:
        t: times (s), shape (N,).
        q: coordinates (q1, q2[, xi]) (m, m[, rad]), shape (N, dof).
        qd: their rates (m/s[, rad/s]), shape (N, dof).
        force: mesh forces F_1, F_2 (N), shape (N, 2).
        relative: q_j - e_j (m), the argument of the backlash law, shape (N, 2).
        half_backlash: b_j (m), shape (2,).
        mean_force: static mesh forces Fbar_j (N), shape (2,).
        rpm: input speed (rev/min).
        num_steps: accepted solver steps.
    """

    t: jnp.ndarray
    q: jnp.ndarray
    qd: jnp.ndarray
    force: jnp.ndarray
    relative: jnp.ndarray
    half_backlash: jnp.ndarray
    mean_force: jnp.ndarray
    rpm: float
    num_steps: int

    @property
    def contact_state(self):
        """Per sample and mesh: +1 drive flank, 0 backlash, -1 coast flank (exact rule)."""
        b = self.half_backlash
        rel = self.relative
        return jnp.where(rel > b, 1, jnp.where(rel < -b, -1, 0))

    def window(self, start: float):
        """Boolean mask of the samples with t >= ``start`` (s)."""
        return self.t >= start


def _scale(dof):
    return jnp.concatenate([jnp.full((dof,), LENGTH_SCALE), jnp.full((dof,), RATE_SCALE)])


def _scaled_field(t, ys, args):
    model = args[0]
    s = _scale(model.dof)
    return vector_field(t, ys * s, args) / s


@eqx.filter_jit
def _solve(model, system, w1, y0, ts, rtol, atol, max_steps, jump_ts):
    s = _scale(model.dof)
    controller = diffrax.PIDController(rtol=rtol, atol=atol, jump_ts=jump_ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(_scaled_field), diffrax.Tsit5(), t0=ts[0], t1=ts[-1], dt0=None,
        y0=y0 / s, args=(model, system, w1), saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller, max_steps=max_steps, throw=False,
    )
    ys = sol.ys * s
    n = model.dof
    ms = jax.vmap(lambda t, y: mesh_state(model, system, t, y[:2], y[n:n + 2], w1))(ts, ys)
    return ys, ms.force, ms.relative, sol.result, sol.stats["num_accepted_steps"]


def check_result(result, what: str) -> None:
    """Raise :class:`SolverError` unless the diffrax ``result`` is success (any entry)."""
    ok = np.asarray(result == diffrax.RESULTS.successful)
    if not np.all(ok):
        maxed = np.asarray(result == diffrax.RESULTS.max_steps_reached)
        why = "it reached max_steps" if np.any(maxed) else "the solver failed"
        raise SolverError(f"{what} did not finish: {why} ({int(np.sum(~ok))} of {ok.size} runs);"
                          " raise max_steps, loosen rtol, or shorten the run")


def default_sample_rate(system: Drivetrain, rpm: float) -> float:
    """Samples per second for saved histories: 64 per mesh-1 period, at least 20 kHz."""
    fm1 = system.mesh_orders[0] * rpm / 60.0
    return max(64.0 * fm1, 2.0e4)


def simulate(system: Drivetrain, model: GearTrainModel, rpm: float, duration: float, *,
             y0=None, t0: float = 0.0, sample_rate_hz: float | None = None,
             rtol: float = 1e-8, atol: float = 1e-8, max_steps: int = 4_000_000) -> TimeHistory:
    """Integrate the model at a constant input speed.

    Args:
        system: the drivetrain.
        model: the model (see :func:`jaxgear.make_model`).
        rpm: nominal input-shaft speed Omega1 (rev/min), > 0.
        duration: simulated time (s) after ``t0``, > 0.
        y0: initial state (x, x') in SI units, shape (2 dof,); default the static
            equilibrium on the drive flank (:func:`static_equilibrium`).
        t0: start time (s); the excitations are phased from t = 0.
        sample_rate_hz: rate of the saved samples (Hz); default 64 per mesh period.
        rtol, atol: solver tolerances (atol in the scaled units: 1 = 1 um, 0.01 m/s).
        max_steps: solver step limit; reaching it raises :class:`SolverError`.

    Returns:
        :class:`TimeHistory`.
    """
    check_positive("rpm", rpm, "rev/min")
    check_positive("duration", duration, "s")
    if sample_rate_hz is None:
        sample_rate_hz = default_sample_rate(system, float(rpm))
    check_positive("sample_rate_hz", sample_rate_hz, "Hz")
    n = int(math.floor(duration * sample_rate_hz)) + 1
    if n < 2:
        raise ParameterError(f"duration = {duration} s holds fewer than 2 samples at {sample_rate_hz} Hz")
    ts = t0 + jnp.arange(n) / sample_rate_hz
    if y0 is None:
        y0 = static_equilibrium(model, system)
    y0 = jnp.asarray(y0, float)
    if y0.shape != (2 * model.dof,):
        raise ParameterError(f"y0 has shape {y0.shape}: the {model.name or model.dof} model needs ({2 * model.dof},)")
    if not np.all(np.isfinite(np.asarray(y0))):
        raise ParameterError(f"y0 = {np.asarray(y0)}: must be finite")
    jump_ts = _jump_times(system, float(ts[0]), float(ts[-1]))
    ys, force, rel, result, steps = _solve(model, system, rpm_to_rad_s(jnp.asarray(rpm, float)), y0,
                                           ts, rtol, atol, max_steps, jump_ts)
    check_result(result, f"simulate at {rpm} rpm")
    if not np.all(np.isfinite(np.asarray(ys))):
        raise SolverError(f"simulate at {rpm} rpm: the state became non-finite")
    d = model.dof
    return TimeHistory(t=ts, q=ys[:, :d], qd=ys[:, d:], force=force, relative=rel,
                       half_backlash=system.half_backlash, mean_force=system.mean_mesh_forces(),
                       rpm=float(rpm), num_steps=int(steps))


def _jump_times(system: Drivetrain, t0: float, t1: float):
    """Times where the motor torque is not smooth (start/end of the reversal), or None."""
    try:
        ts = float(np.asarray(system.motor.t_star))
        ramp = float(np.asarray(system.motor.ramp))
    except Exception:
        return None
    times = [t for t in (ts, ts + ramp) if np.isfinite(t) and t0 < t < t1]
    return jnp.asarray(sorted(set(times))) if times else None
