"""Linear frequency-domain response of any gear train: every mesh in contact, mean stiffness.

With every mesh on the drive flank and ``k_j = kbar_j``, the equations of motion
(:mod:`jaxgear.model.equations`) are linear and time-invariant in the integrated
coordinates x:

    x'' + (alpha I + A_R diag(c) Q) x' + A_R diag(k) Q x
        = b_m Te(t) - b_l T_load + A_R (diag(k) o(t) + diag(c) o'(t))

with the row offsets ``o = [e_j + eps_j; 0]`` (``e_j = q_sj - Fbar_j / kbar_j``, Eq. 7)
and ``q = Q x - eps``. Every excitation is a sum of harmonics (motor ripple at
k Ze w1, static deflection and unloaded TE at k w_mj), so the steady response is the
superposition of one complex solve per harmonic: no time stepping. Engineers use this
for whine; jaxgear also uses it as the independent check of the time integration, and
:func:`linear_sweep` evaluates it over a whole speed grid in one vectorised call.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..model.coupled.train import torsional_only
from .._errors import check_speed
from ..model.equations import make_model, static_coordinates
from ..model.excitation import rpm_to_rad_s
from ..model.graph import as_train
from ..model.linear_form import linear_form, stiffness_diagonal
from ..model.mechanics import is_grounded
from .windows import check_rpm_grid


class LinearResponse(eqx.Module):
    """Steady linear response as harmonics ``z(t) = mean + sum Re[Z_i exp(j w_i t)]``.

    Attributes:
        mean: static coordinates (mesh deflections m, shaft twists rad), shape (C,).
        frequencies: harmonic angular frequencies w_i (rad/s), shape (H,).
        amplitudes: complex amplitudes Z_i (m, rad), shape (H, C).
        sources: what drives each harmonic: 0 motor ripple, j + 1 mesh j.
    """

    mean: jnp.ndarray
    frequencies: jnp.ndarray
    amplitudes: jnp.ndarray
    sources: jnp.ndarray

    def __call__(self, t):
        """Coordinates at times ``t`` (s): shape (len(t), C)."""
        t = jnp.atleast_1d(t)
        phase = jnp.exp(1j * self.frequencies[None, :] * t[:, None])
        return self.mean[None, :] + jnp.real(phase @ self.amplitudes)

    def rms(self):
        """Long-time rms about the mean, ``sqrt(sum |Z_i|^2 / 2)``, per coordinate.

        Harmonics at the same frequency are added as complex numbers first.
        """
        w = self.frequencies
        same = jnp.isclose(w[:, None], w[None, :], rtol=1e-12, atol=0.0)
        summed = same.astype(self.amplitudes.dtype) @ self.amplitudes   # sum over equal freqs
        first = jnp.argmax(same, axis=1) == jnp.arange(w.shape[0])       # count each once
        power = jnp.where(first[:, None], jnp.abs(summed) ** 2, 0.0)
        return jnp.sqrt(jnp.sum(power, axis=0) / 2.0)


def _harmonic_table(train):
    """Static description of every harmonic: (source, mesh or -1, order factor, kind, index)."""
    out = []
    motor = train.motor
    for i in range(motor.ripple.shape[0]):
        out.append((0, -1, i + 1, "ripple", i))
    for j, m in enumerate(train.meshes):
        ex = m.excitation
        for i in range(ex.delta.shape[0]):
            out.append((j + 1, j, i + 1, "delta", i))
        for i in range(ex.upsilon.shape[0]):
            out.append((j + 1, j, i + 1, "upsilon", i))
    return out


def _response(train, grounded, w1):
    form = linear_form(train, grounded)
    k = stiffness_diagonal(train, grounded)
    c = jnp.concatenate([form.mesh_c, form.shaft_c])
    n_r, m = k.shape[0], form.n_mesh
    eye = jnp.eye(form.n)
    a_k = form.a_r @ (k[:, None] * form.q)
    a_c = form.a_r @ (c[:, None] * form.q)
    tbar = train.motor.torque
    freqs, rhs, eps_rows, srcs = [], [], [], []
    for src, j, order, kind, i in _harmonic_table(train):
        if kind == "ripple":
            # Tbar That_k sin(k we t + g_k) = Re[-j Tbar That_k e^{j g_k} e^{j k we t}]
            w = order * train.motor.ze * w1
            amp = -1j * tbar * train.motor.effective_ripple[i] * jnp.exp(1j * train.motor.ripple_phase[i])
            freqs.append(w)
            rhs.append(form.b_motor * amp)
            eps_rows.append(jnp.zeros(n_r, complex))
            srcs.append(0)
            continue
        mesh = train.meshes[j]
        ex = mesh.excitation
        w = order * train.mesh_orders[j] * w1
        shift = -order * 2 * jnp.pi * mesh.phase
        a, p = (ex.delta, ex.psi) if kind == "delta" else (ex.upsilon, ex.theta)
        o_hat = jnp.zeros(n_r, complex).at[j].set(a[i] * jnp.exp(1j * (p[i] + shift)))
        freqs.append(w)
        rhs.append(form.a_r @ ((k + 1j * w * c) * o_hat))
        eps_rows.append(o_hat if kind == "upsilon" else jnp.zeros(n_r, complex))
        srcs.append(src)
    mean = static_coordinates(make_model("3dof" if grounded else "nti"), train)
    if not freqs:
        return LinearResponse(mean=mean, frequencies=jnp.zeros(0), amplitudes=jnp.zeros((0, n_r), complex),
                              sources=jnp.zeros(0, int))
    freqs = jnp.stack(freqs)
    rhs = jnp.stack(rhs)
    eps_rows = jnp.stack(eps_rows)

    def solve(w, f, e):
        z = -(w ** 2) * eye + 1j * w * (form.alpha * eye + a_c) + a_k
        x = jnp.linalg.solve(z, f)
        return form.q @ x - e

    amps = jax.vmap(solve)(freqs, rhs, eps_rows)
    del m
    return LinearResponse(mean=mean, frequencies=freqs, amplitudes=amps, sources=jnp.asarray(srcs))


def linear_response(system, rpm, dof=None) -> LinearResponse:
    """Frequency-domain steady response of the linearised model at ``rpm`` (rev/min).

    Args:
        system: the drivetrain (steady drive: the reversal schedule is ignored).
        rpm: motor speed Omega1 (rev/min).
        dof: the load model: 2 / "drive" (the paper's NTI drive-mode model, Eq. 7) or
            3 / "general" (shafts to ground carry the load, k_j = kbar_j); default
            the drive-mode model when the train has a load body.

    Returns:
        :class:`LinearResponse` in the reported coordinates (mesh deflections q_j,
        including the flank offset b_j in ``mean``, then shaft twists).
    """
    torsional_only(system, "linear_response (torsional; coupled_linear_response for a coupled train)")
    check_speed("rpm", rpm)
    train = as_train(system)
    return _response(train, is_grounded(train, dof), rpm_to_rad_s(jnp.asarray(rpm, float)))


@eqx.filter_jit
def _rms_over(train, grounded, w1s):
    return jax.vmap(lambda w: _response(train, grounded, w).rms())(w1s)


def linear_sweep(system, rpm, dof=None) -> np.ndarray:
    """rms of every coordinate of the linear response over a speed grid, in one vectorised call.

    Args:
        rpm: speeds (rev/min), shape (S,).
        dof: load model, as in :func:`linear_response`.

    Returns:
        numpy array (S, C): rms about the mean (m for meshes, rad for shafts).
    """
    torsional_only(system, "linear_sweep (torsional; coupled_linear_response for a coupled train)")
    rpm = check_rpm_grid(rpm)
    train = as_train(system)
    g = is_grounded(train, dof)
    return np.asarray(_rms_over(train, g, rpm_to_rad_s(jnp.asarray(rpm))))
