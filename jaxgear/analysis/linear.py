"""Linear frequency-domain response: all meshes in contact, mean stiffness.

With both meshes on the drive flank and ``k_j = kbar_j``, Eqs. (5)-(7) are linear and
time-invariant in ``x = (q1 - b1, q2 - b2[, xi])``:

    x'' + (alpha I + A C_m) x' + A K x = B J^-1 T(t) + A (K e + C_m e') - alpha eps' - eps''

with ``A = B J^-1 B^T``, ``K = diag(kbar[, kt])``, ``C_m = beta K``. Every excitation
is a sum of harmonics (motor ripple at k Ze w1, static deflection and unloaded TE at
k w_mj), so the steady response is the superposition of one complex solve per
harmonic: no time stepping. Engineers use this for whine; jaxgear also uses it as the
independent check of the time integration.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from .._errors import check_positive
from ..model.excitation import mesh_frequencies, rpm_to_rad_s
from ..model.mechanics import coordinate_matrix, inverse_mass, stiffness_matrix
from ..model.params import Drivetrain


class LinearResponse(eqx.Module):
    """Steady linear response as harmonics ``x(t) = mean + sum Re[X_i exp(j w_i t)]``.

    Attributes:
        mean: static coordinates (q1, q2[, xi]) (m[, rad]), shape (n,).
        frequencies: harmonic angular frequencies w_i (rad/s), shape (H,).
        amplitudes: complex amplitudes X_i (m[, rad]), shape (H, n).
        sources: what drives each harmonic: 0 motor ripple, 1 mesh 1, 2 mesh 2.
    """

    mean: jnp.ndarray
    frequencies: jnp.ndarray
    amplitudes: jnp.ndarray
    sources: jnp.ndarray

    def __call__(self, t):
        """Coordinates at times ``t`` (s): shape (len(t), n)."""
        t = jnp.atleast_1d(t)
        phase = jnp.exp(1j * self.frequencies[None, :] * t[:, None])
        return self.mean[None, :] + jnp.real(phase @ self.amplitudes)

    def rms(self):
        """Long-time rms about the mean, ``sqrt(sum |X_i|^2 / 2)``, per coordinate.

        Harmonics at the same frequency are added as complex numbers first.
        """
        w = self.frequencies
        same = jnp.isclose(w[:, None], w[None, :], rtol=1e-12, atol=0.0)
        summed = same.astype(self.amplitudes.dtype) @ self.amplitudes   # sum over equal freqs
        first = jnp.argmax(same, axis=1) == jnp.arange(w.shape[0])       # count each once
        power = jnp.where(first[:, None], jnp.abs(summed) ** 2, 0.0)
        return jnp.sqrt(jnp.sum(power, axis=0) / 2.0)


def linear_response(system: Drivetrain, rpm, dof: int = 2) -> LinearResponse:
    """Frequency-domain steady response of the linearised model at ``rpm`` (rev/min).

    Args:
        system: the drivetrain (steady drive: the reversal schedule is ignored).
        rpm: input speed Omega1 (rev/min).
        dof: 2 (NTI drive-mode model, Eq. 7) or 3 (general model with k_j = kbar_j).

    Returns:
        :class:`LinearResponse`; ``q_j = x_j + b_j`` is added into ``mean``.
    """
    check_positive("rpm", rpm, "rev/min")
    w1 = rpm_to_rad_s(jnp.asarray(rpm, float))
    n = dof
    bmat = coordinate_matrix(system, n)
    a = inverse_mass(system, n)
    k = stiffness_matrix(system, n)
    cm = system.beta * k
    eye = jnp.eye(n)
    jinv_b = bmat / system.inertias[None, :]          # B J^-1, shape (n, 3)
    motor = system.motor
    tbar = motor.torque
    pad = (lambda v: jnp.concatenate([v, jnp.zeros(1, v.dtype)])) if n == 3 else (lambda v: v)

    # static part: A K x0 = B J^-1 [Tbar, 0, -Tout] + A K ebar
    t_load = jnp.stack([tbar, 0.0 * tbar, -system.output_torque() if n == 2 else 0.0 * tbar])
    ebar = pad(system.dbar - system.excitation_loads() / system.kbar)
    x0 = jnp.linalg.solve(a @ k, jinv_b @ t_load + a @ k @ ebar)
    mean = x0 + pad(system.half_backlash)

    freqs, rhs, srcs = [], [], []
    # motor ripple: Tbar That_k sin(k we t + g_k) = Re[-j Tbar That_k e^{j g_k} e^{j k we t}]
    kk = jnp.arange(1, motor.ripple.shape[0] + 1, dtype=float)
    amp = -1j * tbar * motor.ripple * jnp.exp(1j * motor.ripple_phase)
    for i in range(motor.ripple.shape[0]):
        freqs.append(kk[i] * motor.ze * w1)
        rhs.append(jinv_b[:, 0] * amp[i])
        srcs.append(0)
    wm = mesh_frequencies(system, w1)
    for j, mesh in enumerate(system.meshes):
        unit = jnp.zeros(n).at[j].set(1.0)
        for i in range(mesh.delta.shape[0]):
            w = (i + 1) * wm[j]
            e_hat = mesh.delta[i] * jnp.exp(1j * mesh.psi[i]) * unit
            freqs.append(w)
            rhs.append(a @ (k @ e_hat + 1j * w * (cm @ e_hat)))
            srcs.append(j + 1)
        for i in range(mesh.upsilon.shape[0]):
            w = (i + 1) * wm[j]
            eps_hat = mesh.upsilon[i] * jnp.exp(1j * mesh.theta[i]) * unit
            freqs.append(w)
            rhs.append(-(1j * w * system.alpha - w ** 2) * eps_hat)
            srcs.append(j + 1)
    freqs = jnp.stack(freqs)
    rhs = jnp.stack(rhs)

    def solve(w, f):
        z = -(w ** 2) * eye + 1j * w * (system.alpha * eye + a @ cm) + a @ k
        return jnp.linalg.solve(z, f)

    amps = jnp.stack([solve(freqs[i], rhs[i]) for i in range(freqs.shape[0])])
    return LinearResponse(mean=mean, frequencies=freqs, amplitudes=amps,
                          sources=jnp.asarray(srcs))
