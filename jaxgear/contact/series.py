"""Fourier series of a contact solution: the mesh excitation (Eqs. 3b-3d) it gives.

:func:`fourier_coefficients` of uniform samples over one mesh cycle in docs/model.md's
convention (mean, amplitudes, phases), :func:`excitation_from_contact`, the
:class:`jaxgear.MeshExcitation` of a :class:`~jaxgear.contact.solve.ContactSolution`'s
``k``, ``q_s`` and ``eps``, and :func:`ltca_excitation`, the solve and the series in one.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .._errors import ParameterError
from ..model.params import MeshExcitation
from .geometry import GearPair
from .modifications import Modifications
from .solve import ContactSolution, solve_contact


def _safe_abs_angle(x):
    r2 = jnp.real(x) ** 2 + jnp.imag(x) ** 2
    nz = r2 > 0
    r2s = jnp.where(nz, r2, 1.0)
    amp = jnp.where(nz, jnp.sqrt(r2s), 0.0)
    re = jnp.where(nz, jnp.real(x), 1.0)
    im = jnp.where(nz, jnp.imag(x), 0.0)
    return amp, jnp.where(nz, jnp.arctan2(im, re), 0.0)


def fourier_coefficients(samples, harmonics: int = 3):
    """Mean, amplitudes and phases of ``x(rho) = a_0 + sum_k a_k cos(2 pi k rho + p_k)``.

    Args:
        samples: x at rho = i / N, i = 0..N-1, shape (N,) (one period, uniform).
        harmonics: K (static), K <= (N - 1) // 2.

    Returns:
        (a_0, a, p): a and p of shape (K,); amplitudes >= 0, phases in (-pi, pi].
    """
    x = jnp.asarray(samples)
    n = x.shape[-1]
    if not 0 <= harmonics <= (n - 1) // 2:
        raise ParameterError(f"harmonics = {harmonics}: {n} samples resolve at most {(n - 1) // 2}")
    spec = jnp.fft.rfft(x) / n
    amp, ph = _safe_abs_angle(spec[1:harmonics + 1])
    return jnp.real(spec[0]), 2 * amp, ph


@jax.jit
def _three_series_spectra(k, qs, eps):
    n = k.shape[-1]
    return tuple(jnp.fft.rfft(x) / n for x in (k, qs, eps))


def excitation_from_contact(sol: ContactSolution, harmonics: int = 3,
                            name: str = "mesh") -> MeshExcitation:
    """The :class:`MeshExcitation` (Eqs. 3b-3d) of a contact solution's k, q_s and eps."""
    n = sol.stiffness.shape[-1]
    if not 0 <= harmonics <= (n - 1) // 2:
        raise ParameterError(f"harmonics = {harmonics}: {n} samples resolve at most {(n - 1) // 2}")
    series = []
    for spec in _three_series_spectra(sol.stiffness, sol.deflection, sol.unloaded_te):
        amp, ph = _safe_abs_angle(spec[1:harmonics + 1])
        series.append((jnp.real(spec[0]), 2 * amp, ph))
    (kbar, kappa, phi), (dbar, delta, psi), (_, ups, theta) = series
    return MeshExcitation(kbar=kbar, kappa=kappa, phi=phi, dbar=dbar, delta=delta, psi=psi,
                          upsilon=ups, theta=theta, load=sol.force, name=name)


def ltca_excitation(pair: GearPair, mods: Modifications, force, *, harmonics: int = 3,
                    name: str = "mesh", **solver) -> MeshExcitation:
    """Mesh excitation of ``pair`` with ``mods`` at transverse mesh force ``force`` (N).

    ``solver`` goes to :func:`solve_contact`. Differentiable with respect to
    ``mods`` and ``force``.
    """
    return excitation_from_contact(solve_contact(pair, mods, force, **solver), harmonics, name)



__all__ = ["fourier_coefficients", "excitation_from_contact", "ltca_excitation"]
