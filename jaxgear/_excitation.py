"""Excitations as functions of time at a nominal input speed (paper Eqs. 1, 3, 9, 10).

All functions are pure and return SI values; ``w1`` is the nominal input-shaft speed
(rad/s). Derivatives in time are taken by forward-mode differentiation, so each
series is written once.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._params import Drivetrain, MeshExcitation, Motor


def rpm_to_rad_s(rpm):
    """Shaft speed in rev/min to rad/s."""
    return 2 * jnp.pi * rpm / 60.0


def fourier_series(t, w, amplitudes, phases):
    """``sum_k a_k cos(k w t + p_k)``, k = 1..K (Eq. 3)."""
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


def mesh_frequencies(system: Drivetrain, w1):
    """Mesh frequencies (w_m1, w_m2) = (Z1 w1, Z1 Z3 / Z2 w1) (rad/s)."""
    o1, o2 = system.mesh_orders
    return jnp.stack([o1 * w1, o2 * w1])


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


def motor_torque(motor: Motor, t, w1):
    """Motor torque Te(t) = T(t) (1 + sum_k That_k sin(k Ze w1 t + gamma_k)) (N m), Eqs. (1), (10)."""
    we = motor.ze * w1
    k = jnp.arange(1, motor.ripple.shape[0] + 1, dtype=float)
    ripple = jnp.sum(motor.ripple * jnp.sin(k * we * t + motor.ripple_phase))
    return mean_torque(motor, t) * (1.0 + ripple)


def with_rates(f, t):
    """(f(t), f'(t), f''(t)) of a scalar- or array-valued function of time."""
    def first(tt):
        return jax.jvp(f, (tt,), (jnp.ones_like(tt),))

    (value, rate), (_, accel) = jax.jvp(first, (t,), (jnp.ones_like(t),))
    return value, rate, accel
