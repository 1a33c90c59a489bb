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

from .._errors import ParameterError, SolverError, _traced, check_positive, check_speed
from ..model.excitation import rpm_to_rad_s
from ..model.equations import (GearTrainModel, coordinates, dynamics, excitation, mesh_forces, prepare,
                               static_equilibrium)
from ..model.graph import as_train
from ..model.linear_form import apply_q, reported_rows, with_spin

#: Largest saved record :func:`simulate` accepts (bytes): samples x saved values x 8.
MAX_RECORD_BYTES = 2 * 1024**3
LENGTH_SCALE = 1e-6        # m per unit of the integrated deflections
RATE_SCALE = 1e-6 * 1e4    # m/s per unit of the integrated rates


class TimeHistory(eqx.Module):
    """A simulated time history (SI units; numpy float64 arrays, samples along axis 0).

    Attributes:
        t: times (s), shape (N,).
        q: coordinates: the mesh deflections q_j (m), then the twist of every shaft of
            the model (rad): (q1, q2[, xi]) for the paper's train; shape (N, C). A
            coupled train (:mod:`jaxgear.model.coupled`): the mesh deflections, then each
            bearing's force on the housing in x, y, z (N; ``names`` ``bearing.NAME.x``
            ..., :mod:`jaxgear.analysis.coupled_history` reads them).
        qd: their rates (m/s, rad/s), shape (N, C); a coupled train's: the meshes' only.
        force: mesh forces F_j (N), shape (N, meshes).
        relative: q_j - e_j (m), the argument of the backlash law, shape (N, meshes).
        half_backlash: b_j (m), shape (meshes,).
        mean_force: static mesh forces Fbar_j (N), shape (meshes,).
        shaft_torque: dynamic torque in every shaft of the model (N m), shape (N, shafts).
        names: names of the coordinates (meshes, then shafts).
        final_state: the integrated state (x, x') at the last sample, to continue from.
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
    shaft_torque: jnp.ndarray = None
    names: tuple = eqx.field(static=True, default=())
    final_state: jnp.ndarray = None

    @property
    def contact_state(self):
        """Per sample and mesh: +1 drive flank, 0 backlash, -1 coast flank (exact rule)."""
        b = np.asarray(self.half_backlash)
        rel = np.asarray(self.relative)
        return np.where(rel > b, 1, np.where(rel < -b, -1, 0))

    def window(self, start: float):
        """Boolean mask of the samples with t >= ``start`` (s)."""
        return self.t >= start


def _scale(n):
    return jnp.concatenate([jnp.full((n,), LENGTH_SCALE), jnp.full((n,), RATE_SCALE)])


def _scaled_field(t, ys, args):
    model, train, form, w1, loads = args
    s = _scale(form.n)
    return dynamics(model, form, ys * s, excitation(model, train, t, w1, loads)) / s


#: Saved samples per compiled solve: :func:`simulate` integrates a record of any length in
#: chunks of this many samples (the last one padded), so one compiled program serves every
#: speed, duration and sample rate of a model and train.
CHUNK_SAMPLES = 2048


@eqx.filter_jit
def _solve(model, system, w1, y0, t_start, dt, t_end, rtol, atol, max_steps, jump_ts):
    """One chunk: from (t_start, y0) the :data:`CHUNK_SAMPLES` samples t_start + i dt, the
    times past ``t_end`` held at ``t_end`` (no integration beyond it). The tolerances are
    arrays, so that runs at other tolerances use the same program (a Python float is a
    static argument of ``filter_jit``: one compilation per value)."""
    train, form = prepare(model, system)
    form = with_spin(form, w1)               # a coupled train's gyroscopic term at this speed
    s = _scale(form.n)
    ts = jnp.minimum(t_start + dt * jnp.arange(CHUNK_SAMPLES), t_end)
    controller = diffrax.PIDController(rtol=rtol, atol=atol, jump_ts=jump_ts)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(_scaled_field), diffrax.Tsit5(), t0=ts[0], t1=ts[-1], dt0=None,
        y0=y0 / s, args=(model, train, form, w1, train.excitation_loads()), saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller, max_steps=max_steps, throw=False,
    )
    ys = sol.ys * s

    def outputs(t, y):
        exc = excitation(model, train, t, w1)
        ms = mesh_forces(model, form, y, exc)
        z = reported_rows(form, coordinates(form, y, exc), ms.force, exc.torque)   # coupled: left-out modes
        zd = apply_q(form, y[form.n:]).at[:form.n_mesh].add(-eps_rate(model, train, t, w1))
        m = form.n_mesh
        ns = form.shaft_k.shape[0]                 # none on a coupled train
        tau = form.shaft_k * z[m:m + ns] + form.shaft_c * zd[m:m + ns]
        return z, zd, ms.force, ms.relative, tau

    z, zd, force, rel, tau = jax.vmap(outputs)(ts, ys)
    return z, zd, force, rel, tau, ys[-1], sol.result, sol.stats["num_accepted_steps"]


def eps_rate(model, train, t, w1):
    """Rates of the unloaded TE eps_j'(t) (m/s), one per mesh."""
    return jax.jvp(lambda tt: excitation(model, train, tt, w1).eps, (t,), (jnp.ones_like(t),))[1]


def check_result(result, what: str) -> None:
    """Raise :class:`SolverError` unless the diffrax ``result`` is success (any entry)."""
    ok = np.asarray(result == diffrax.RESULTS.successful)
    if not np.all(ok):
        maxed = np.asarray(result == diffrax.RESULTS.max_steps_reached)
        why = "it reached max_steps" if np.any(maxed) else "the solver failed"
        raise SolverError(f"{what} did not finish: {why} ({int(np.sum(~ok))} of {ok.size} runs);"
                          " raise max_steps, loosen rtol, or shorten the run")


def default_sample_rate(system, rpm: float) -> float:
    """Samples per second for saved histories: 64 per period of the fastest mesh, at least 20 kHz."""
    fm1 = max(as_train(system).mesh_orders) * rpm / 60.0
    return max(64.0 * fm1, 2.0e4)


def simulate(system, model: GearTrainModel, rpm: float, duration: float, *,
             y0=None, t0: float = 0.0, sample_rate_hz: float | None = None,
             rtol: float = 1e-8, atol: float = 1e-8, max_steps: int = 4_000_000) -> TimeHistory:
    """Integrate the model at a constant input speed.

    Args:
        system: the drivetrain, or a coupled train (drive-mode models nti, ntv; its
            gyroscopic term at ``rpm``; docs/coupled.md).
        model: the model (see :func:`jaxgear.make_model`).
        rpm: nominal input-shaft speed Omega1 (rev/min), > 0.
        duration: simulated time (s) after ``t0``, > 0.
        y0: initial state (x, x') in SI units, shape (2 n,); default the static
            equilibrium on the drive flank (:func:`static_equilibrium`).
        t0: start time (s); the excitations are phased from t = 0.
        sample_rate_hz: rate of the saved samples (Hz); default 64 per mesh period.
        rtol, atol: solver tolerances (atol in the scaled units: 1 = 1 um, 0.01 m/s).
        max_steps: solver step limit; reaching it raises :class:`SolverError` (after the
            run: the step count is not known before). Measured: train A, NTI, exact
            backlash, rtol 1e-8 takes about 44 steps per mesh period (7434 steps for
            0.1 s at 5000 rpm), so 4e6 steps last about 50 s at 5000 rpm.

    Returns:
        :class:`TimeHistory`.

    Raises:
        ParameterError: a bad value, or a record that cannot fit: ``duration x
            sample_rate_hz`` samples of every saved value (8 bytes each, see
            :func:`record_bytes`) above :data:`MAX_RECORD_BYTES` (2 GiB), refused before
            any work with the longest duration that fits.
    """
    check_speed("rpm", rpm)
    check_positive("duration", duration, "s")
    check_positive("rtol", rtol)
    check_positive("atol", atol)
    if sample_rate_hz is None:
        sample_rate_hz = default_sample_rate(system, float(rpm))
    check_positive("sample_rate_hz", sample_rate_hz, "Hz")
    prepared = prepare(model, system)        # the train and its form, built once and handed down
    train, form = prepared
    check_record_size(duration, rpm, sample_rate_hz, form.n, form.n_mesh)
    n = int(math.floor(duration * sample_rate_hz)) + 1
    if n < 2:
        raise ParameterError(f"duration = {duration} s holds fewer than 2 samples at {sample_rate_hz} Hz")
    ts = t0 + np.arange(n) / sample_rate_hz
    if y0 is None:
        y0 = static_equilibrium(model, prepared)
    y0 = jnp.asarray(y0, float)
    if y0.shape != (2 * form.n,):
        raise ParameterError(f"y0 has shape {y0.shape}: the {model.name} model of this train needs ({2 * form.n},)")
    if not np.all(np.isfinite(np.asarray(y0))):
        raise ParameterError(f"y0 = {np.asarray(y0)}: must be finite")
    jump_ts = _jump_times(prepared.train, float(ts[0]), float(ts[-1]))
    w1 = rpm_to_rad_s(jnp.asarray(rpm, float))
    dt, t_end = 1.0 / sample_rate_hz, float(ts[-1])
    # chunks of CHUNK_SAMPLES samples, each starting at the last sample of the one before
    parts, steps, y, start = [], 0, y0, 0
    while True:
        out = _solve(model, prepared, w1, y, jnp.asarray(float(ts[start])), jnp.asarray(dt),
                     jnp.asarray(t_end), jnp.asarray(float(rtol)), jnp.asarray(float(atol)), max_steps,
                     jump_ts)
        check_result(out[6], f"simulate at {rpm} rpm")
        steps += int(out[7])
        if steps > max_steps:
            raise SolverError(f"simulate at {rpm} rpm did not finish: it reached max_steps = {max_steps}"
                              " (raise max_steps, loosen rtol, or shorten the run)")
        first = 0 if start == 0 else 1              # the first sample is the last one kept
        stop = min(CHUNK_SAMPLES, n - start)
        parts.append([np.asarray(x)[first:stop] for x in out[:5]])
        y = out[5]                                  # the state at sample start + stop - 1
        if start + stop >= n:
            break
        start += CHUNK_SAMPLES - 1
    q, qd, force, rel, tau = (np.concatenate(cols) for cols in zip(*parts))
    y_end = y
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(qd)):
        raise SolverError(f"simulate at {rpm} rpm: the state became non-finite")
    a = _numpy
    return TimeHistory(t=a(ts), q=a(q), qd=a(qd), force=a(force), relative=a(rel),
                       half_backlash=a(train.half_backlash), mean_force=a(train.mean_mesh_forces()),
                       rpm=float(rpm), num_steps=int(steps), shaft_torque=a(tau),
                       names=train.coordinate_names(model.grounded), final_state=a(y_end))


def _numpy(x):
    """A result array as numpy float64 (the convention of every analysis result)."""
    return np.asarray(x, dtype=float)


def saved_values_per_sample(n_coordinates: int, n_meshes: int) -> int:
    """Numbers saved per sample: t, q, q', F, q - e, shaft torques, and the solver's state."""
    n_shafts = n_coordinates - n_meshes
    return 1 + 2 * n_coordinates + 2 * n_meshes + n_shafts + 2 * n_coordinates


def record_bytes(duration: float, sample_rate_hz: float, n_coordinates: int, n_meshes: int) -> float:
    """Bytes of the saved record of a :func:`simulate` run: samples x saved values x 8."""
    samples = math.floor(float(duration) * float(sample_rate_hz)) + 1.0 if duration * sample_rate_hz < 1e300 else math.inf
    return 8.0 * samples * saved_values_per_sample(n_coordinates, n_meshes)


def _bytes_text(b: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b / 1e3:.3g} kB"


def check_record_size(duration, rpm, sample_rate_hz, n_coordinates: int, n_meshes: int,
                      limit: float | None = None) -> None:
    """Raise :class:`ParameterError` when the saved record exceeds ``limit`` bytes
    (default :data:`MAX_RECORD_BYTES`), naming the duration, the limit and what fits."""
    limit = MAX_RECORD_BYTES if limit is None else limit
    need = record_bytes(duration, sample_rate_hz, n_coordinates, n_meshes)
    if need <= limit:
        return
    per = saved_values_per_sample(n_coordinates, n_meshes)
    samples = need / (8.0 * per)
    limit_text = f"{limit / 1024**3:g} GiB" if limit >= 1024**3 else _bytes_text(limit)
    fits = (limit / (8.0 * per) - 1) / sample_rate_hz
    if fits > 0:                        # 3 significant digits, rounded down: it does fit
        e = math.floor(math.log10(fits)) - 2
        fits = math.floor(fits / 10.0**e) * 10.0**e
    raise ParameterError(
        f"duration = {duration:g} s needs {samples:.3g} saved samples x {per} values"
        f" ({_bytes_text(need)}); the limit is {limit_text}"
        f" (jaxgear.analysis.simulate.MAX_RECORD_BYTES): at most {fits:.3g} s at {float(rpm):g} rpm"
        f" with sample_rate_hz = {sample_rate_hz:.4g} Hz (a lower sample rate fits more)")


def _jump_times(system, t0: float, t1: float):
    """Times where the motor torque is not smooth (start/end of the reversal), or None."""
    if _traced((system.motor.t_star, system.motor.ramp)):
        return None
    try:
        ts = float(np.asarray(system.motor.t_star))
        ramp = float(np.asarray(system.motor.ramp))
    except Exception:
        return None
    times = [t for t in (ts, ts + ramp) if np.isfinite(t) and t0 < t < t1]
    return jnp.asarray(sorted(set(times))) if times else None
