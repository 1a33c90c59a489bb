"""The excitation of one gear mesh as Fourier series tables (paper Eqs. 3b-3d, docs/model.md 4).

:class:`MeshExcitation` holds the mean mesh stiffness, the loaded static transmission
error and the unloaded transmission error of a mesh as K-term Fourier series in the mesh
angle (SI units: N/m, m, rad), and the load they were computed at;
:mod:`jaxgear.model.excitation` evaluates them in time.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, _fmt, check_finite, check_plausible, check_positive
from .leaves import _as_array, _leaf
from .ranges import KBAR_RANGE, MAX_STATIC_DEFLECTION_M, MAX_TRANSMISSION_ERROR_M, _check_same_length


class MeshExcitation(eqx.Module):
    """Quasi-static excitation of one gear mesh, as K-term Fourier series (Eq. 3b-3d).

    ``k(t)   = kbar + sum_k kappa_k cos(k w_m t + phi_k)``   (N/m)
    ``q_s(t) = dbar + sum_k delta_k cos(k w_m t + psi_k)``   (m)
    ``eps(t) =        sum_k upsilon_k cos(k w_m t + theta_k)`` (m)

    Attributes:
        kbar: mean mesh stiffness (N/m).
        kappa, phi: stiffness harmonic amplitudes (N/m) and phases (rad).
        dbar: mean loaded static deflection (m).
        delta, psi: static-deflection harmonic amplitudes (m) and phases (rad).
        upsilon, theta: unloaded transmission-error harmonics (m) and phases (rad).
        load: the static mesh force Fbar_j (N) at which the series were computed
            (Eq. 9: k = Fbar / q_s). It fixes e_j = q_s - Fbar_j / k_j whatever the
            motor does, so a reversal to regen keeps the same e_j on the coast flank
            (docs/model.md 4). None: take it from the drivetrain's mean drive torque.
    """

    kbar: float
    kappa: jnp.ndarray
    phi: jnp.ndarray
    dbar: float
    delta: jnp.ndarray
    psi: jnp.ndarray
    upsilon: jnp.ndarray
    theta: jnp.ndarray
    load: float | None
    name: str = eqx.field(static=True, default="mesh")

    def __init__(self, kbar, kappa, phi, dbar, delta, psi, upsilon=None, theta=None, load=None,
                 name="mesh"):
        n = np.shape(kappa)[0] if np.ndim(kappa) == 1 else None
        if upsilon is None:
            upsilon = np.zeros(n if n is not None else 0)
        if theta is None:
            theta = np.zeros(np.shape(upsilon))
        self.name = name
        self.kbar = _leaf(kbar)
        self.kappa = _as_array(kappa)
        self.phi = _as_array(phi)
        self.dbar = _leaf(dbar)
        self.delta = _as_array(delta)
        self.psi = _as_array(psi)
        self.upsilon = _as_array(upsilon)
        self.theta = _as_array(theta)
        self.load = _leaf(load)

    def __check_init__(self):
        p = self.name
        check_positive(f"{p}.kbar", self.kbar, "N/m")
        check_plausible(f"{p}.kbar", self.kbar, *KBAR_RANGE, "N/m",
                        "0.1 to 1e7 N/um; steel gears have 10-30 N/um per mm of face width;"
                        " is the unit N/m? (N/um x 1e6)")
        if self.load is not None:
            check_positive(f"{p}.load", self.load, "N")
        check_positive(f"{p}.dbar", self.dbar, "m")
        check_plausible(f"{p}.dbar", self.dbar, 0.0, MAX_STATIC_DEFLECTION_M, "m",
                        "loaded teeth deflect some um (the paper: 4-22 um); is the unit m? (um x 1e-6)")
        for field in ("kappa", "phi", "delta", "psi", "upsilon", "theta"):
            check_finite(f"{p}.{field}", getattr(self, field))
        ups = _concrete(self.upsilon)
        if ups is not None:
            check_plausible(f"{p}.upsilon", ups, -MAX_TRANSMISSION_ERROR_M, MAX_TRANSMISSION_ERROR_M, "m",
                            "no gear has an unloaded transmission error of a millimetre; is the"
                            " unit m? (um x 1e-6)")
        if _concrete(self.kappa) is not None:
            _check_same_length(
                [(f"{p}.kappa", self.kappa), (f"{p}.phi", self.phi)]
            )
            _check_same_length([(f"{p}.delta", self.delta), (f"{p}.psi", self.psi)])
            _check_same_length([(f"{p}.upsilon", self.upsilon), (f"{p}.theta", self.theta)])
        kbar, kappa = _concrete(self.kbar), _concrete(self.kappa)
        if kbar is not None and kappa is not None and np.sum(np.abs(kappa)) >= float(kbar):
            raise ParameterError(
                f"{p}.kappa = {_fmt(kappa)} N/m: the stiffness harmonics may"
                f" not add up to kbar = {float(kbar)!r} N/m (k(t) would reach zero)"
            )
        dbar, delta = _concrete(self.dbar), _concrete(self.delta)
        if dbar is not None and delta is not None and np.sum(np.abs(delta)) >= float(dbar):
            raise ParameterError(
                f"{p}.delta = {_fmt(delta)} m: the deflection harmonics may"
                f" not add up to dbar = {float(dbar)!r} m"
            )
        load = None if self.load is None else _concrete(self.load)
        if load is not None and kbar is not None and float(load) / float(kbar) > MAX_STATIC_DEFLECTION_M:
            raise ParameterError(
                f"{p}.load = {float(load)!r} N: at kbar = {float(kbar)!r} N/m the teeth deflect"
                f" {float(load) / float(kbar) * 1e6:.4g} um, above the"
                f" {MAX_STATIC_DEFLECTION_M * 1e6:g} um of the linear tooth-stiffness model"
                " (docs/model.md, Validity ranges)")
