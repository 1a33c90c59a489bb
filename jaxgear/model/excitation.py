"""Excitations as functions of time at a nominal input speed (paper Eqs. 1, 3, 9, 10).

All functions are pure and return SI values; ``w1`` is the nominal input-shaft speed
(rad/s). Derivatives in time are taken by forward-mode differentiation, so each
series is written once.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .mesh_excitation import MeshExcitation
from .motor import Motor


def rpm_to_rad_s(rpm):
    """Shaft speed in rev/min to rad/s."""
    return 2 * jnp.pi * rpm / 60.0


def fourier_series(t, w, amplitudes, phases):
    """``sum_k a_k cos(k w t + p_k)``, k = 1..K (Eq. 3).

    The direct form; the model uses :func:`mesh_signals`, and the tests check the two
    against each other (with the derivatives of this one taken by autodiff).
    """
    k = jnp.arange(1, amplitudes.shape[0] + 1, dtype=float)
    return jnp.sum(amplitudes * jnp.cos(k * w * t + phases))


def mesh_stiffness(mesh: MeshExcitation, t, wm):
    """Time-varying mesh stiffness k_j(t) (N/m), Eq. (3b)."""
    return mesh.kbar + fourier_series(t, wm, mesh.kappa, mesh.phi)


def static_deflection(mesh: MeshExcitation, t, wm):
    """Loaded static deflection q_sj(t) (m), Eq. (3c)."""
    return mesh.dbar + fourier_series(t, wm, mesh.delta, mesh.psi)


def unloaded_te(mesh: MeshExcitation, t, wm):
    """Unloaded static transmission error eps_j(t) (m), Eq. (3d)."""
    return fourier_series(t, wm, mesh.upsilon, mesh.theta)


class MeshSignals(eqx.Module):
    """A mesh's excitation signals and their time derivatives at one instant (SI).

    Attributes:
        k, k_rate: mesh stiffness k(t) (N/m) and k'(t) (N/(m s)), Eq. (3b).
        qs, qs_rate: static deflection q_s(t) (m) and q_s'(t) (m/s), Eq. (3c).
        eps, eps_rate: eps(t) (m) and eps'(t) (m/s) of the unloaded TE, Eq. (3d).
    """

    k: jnp.ndarray
    k_rate: jnp.ndarray
    qs: jnp.ndarray
    qs_rate: jnp.ndarray
    eps: jnp.ndarray
    eps_rate: jnp.ndarray


def _series(amplitudes, phases, c, s, kw):
    """Value, rate and acceleration of sum_k a_k cos(k w t + p_k) from cos/sin(k w t).

    ``c``, ``s``, ``kw`` carry the harmonics on their last axis; any leading axes (a grid
    of instants) are kept.
    """
    n = amplitudes.shape[0]
    if n == 0:
        z = jnp.zeros(c.shape[:-1], c.dtype)
        return z, z, z
    al = amplitudes * jnp.cos(phases)
    be = -amplitudes * jnp.sin(phases)
    c, s, kw = c[..., :n], s[..., :n], kw[..., :n]
    value = jnp.sum(al * c + be * s, axis=-1)
    rate = jnp.sum(kw * (be * c - al * s), axis=-1)
    accel = -jnp.sum(kw ** 2 * (al * c + be * s), axis=-1)
    return value, rate, accel


def harmonic_count(mesh: MeshExcitation) -> int:
    """Number of harmonics K that the three series of a mesh share (at least 1)."""
    return max(mesh.kappa.shape[0], mesh.delta.shape[0], mesh.upsilon.shape[0], 1)


def mesh_angles(mesh: MeshExcitation, t, wm, phase=0.0):
    """(rates k wm (rad/s), angles k (wm t - 2 pi phase) (rad)), k = 1..K, of a mesh's series."""
    ks = jnp.arange(1, harmonic_count(mesh) + 1, dtype=float)
    kw = ks * wm
    return kw, kw * t - ks * (2 * jnp.pi * phase)


def mesh_signals_from(mesh: MeshExcitation, c, s, kw) -> MeshSignals:
    """A mesh's signals from the cosines ``c`` and sines ``s`` of its angles
    (:func:`mesh_angles`, harmonics on the last axis) and their rates ``kw`` (rad/s)."""
    k, k_rate, _ = _series(mesh.kappa, mesh.phi, c, s, kw)
    qs, qs_rate, _ = _series(mesh.delta, mesh.psi, c, s, kw)
    eps, eps_rate, _ = _series(mesh.upsilon, mesh.theta, c, s, kw)
    return MeshSignals(k=mesh.kbar + k, k_rate=k_rate, qs=mesh.dbar + qs, qs_rate=qs_rate,
                       eps=eps, eps_rate=eps_rate)


def mesh_signals(mesh: MeshExcitation, t, wm, phase=0.0) -> MeshSignals:
    """All excitation signals of one mesh at time t (s), mesh frequency wm (rad/s).

    One vector of cosines and sines of k (wm t - 2 pi phase) serves the three series
    of Eq. (3); ``phase`` is the mesh phase in mesh periods (planet meshes, Parker &
    Lin 2004). The derivatives are the series differentiated term by term.
    """
    kw, arg = mesh_angles(mesh, t, wm, phase)
    return mesh_signals_from(mesh, jnp.cos(arg), jnp.sin(arg), kw)


def mesh_frequencies(system, w1):
    """Mesh frequencies w_mj = order_j w1 (rad/s): (Z1 w1, Z1 Z3 / Z2 w1) for the paper."""
    return jnp.stack([o * w1 for o in system.mesh_orders])


def mean_torque(motor: Motor, t):
    """Mean motor torque T(t) (N m): drive, then regen after t* (Eq. 10), optionally ramped."""
    ramp = jnp.asarray(motor.ramp, float)
    safe = jnp.where(ramp > 0, ramp, 1.0)
    frac = jnp.where(
        ramp > 0,
        jnp.clip((t - motor.t_star) / safe, 0.0, 1.0),
        jnp.where(t >= motor.t_star, 1.0, 0.0),
    )
    return motor.torque + (motor.regen_torque - motor.torque) * frac


def ripple_angles(motor: Motor, t, w1):
    """(rates k Ze w1 (rad/s), angles k Ze w1 t + gamma_k (rad)) of the ripple harmonics."""
    k = jnp.arange(1, motor.ripple.shape[0] + 1, dtype=float)
    rate = k * (motor.ze * w1)
    return rate, rate * t + motor.ripple_phase


def motor_torque_from(motor: Motor, t, sines):
    """Te(t) from the sines of the ripple angles (:func:`ripple_angles`, harmonics last)."""
    mean = mean_torque(motor, t)
    ratios = motor.ripple_at(mean)
    return mean * (1.0 + jnp.sum(ratios * sines, axis=-1))


def motor_torque(motor: Motor, t, w1):
    """Motor torque Te(t) = T(t) (1 + sum_k That_k sin(k Ze w1 t + gamma_k)) (N m), Eqs. (1), (10).

    With a ripple map (``motor.ripple_map_torque``/``ripple_map_ratio``) That_1 is the
    map at |T(t)| (:meth:`Motor.ripple_at`); the higher harmonics keep ``motor.ripple``.
    """
    _, arg = ripple_angles(motor, t, w1)
    return motor_torque_from(motor, t, jnp.sin(arg))


def with_rates(f, t):
    """(f(t), f'(t), f''(t)) of a scalar- or array-valued function of time."""
    def first(tt):
        return jax.jvp(f, (tt,), (jnp.ones_like(tt),))

    (value, rate), (_, accel) = jax.jvp(first, (t,), (jnp.ones_like(t),))
    return value, rate, accel
