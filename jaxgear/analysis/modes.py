"""Linearised modal analysis: both meshes in drive-side contact, mean stiffness.

The linear model about the static equilibrium is ``M x'' + C x' + K x = f`` with
``M = (B J^-1 B^T)^-1``, ``K = diag(kbar_1, kbar_2[, kt])`` and Rayleigh damping
``C = alpha M + beta K`` (paper Eqs. 5-7 with ``k_j(t) = kbar_j``).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from ..model.mechanics import damping_matrix, inverse_mass, stiffness_matrix
from ..model.params import Drivetrain


class Modes(eqx.Module):
    """Natural modes of the linearised model.

    Attributes:
        frequencies_hz: undamped natural frequencies f_n (Hz), ascending, shape (n,).
        shapes: mode shapes as columns in the model coordinates (q1, q2[, xi]),
            each scaled so that its q1 entry is 1; shape (n, n).
        damping_ratios: modal damping ratios zeta_i = phi_i^T C phi_i / (2 w_i m_i).
            Exact for the Rayleigh damping of the model, which is classical.
    """

    frequencies_hz: jnp.ndarray
    shapes: jnp.ndarray
    damping_ratios: jnp.ndarray

    def to_dict(self) -> dict:
        """Plain-Python form: ``{"frequencies_hz", "mode_shapes", "damping_ratios"}``."""
        return {
            "frequencies_hz": np.asarray(self.frequencies_hz).tolist(),
            "mode_shapes": np.asarray(self.shapes).T.tolist(),
            "damping_ratios": np.asarray(self.damping_ratios).tolist(),
        }


def modes(system: Drivetrain, dof: int = 2) -> Modes:
    """Modal analysis of the linearised 2-DOF (Eq. 7) or 3-DOF (Eq. 5) model.

    Args:
        system: the drivetrain.
        dof: 2 for the drive-mode model (q1, q2), 3 for the general model (q1, q2, xi).

    Returns:
        :class:`Modes` with frequencies (Hz), shapes (q1 entry = 1) and damping ratios.
        Differentiable with respect to every leaf of ``system``.
    """
    a = inverse_mass(system, dof)
    k = stiffness_matrix(system, dof)
    ks = jnp.sqrt(jnp.diag(k))
    s = ks[:, None] * a * ks[None, :]
    s = 0.5 * (s + s.T)
    w2, v = jnp.linalg.eigh(s)
    w = jnp.sqrt(w2)
    phi = v / ks[:, None]                      # A K phi = w^2 phi, phi^T K phi = 1
    c = damping_matrix(system, dof)
    zeta = w * jnp.einsum("in,ij,jn->n", phi, c, phi) / 2.0
    shapes = phi / phi[0:1, :]
    return Modes(frequencies_hz=w / (2 * jnp.pi), shapes=shapes, damping_ratios=zeta)


def driveline_stiffness_for_frequency(system: Drivetrain, fd_hz: float, *, iterations=60,
                                      rtol=1e-12) -> float:
    """The kt (N m/rad) that puts the lowest 3-DOF mode at ``fd_hz`` (MODEL.md 7).

    Fixed-point iteration ``kt <- kt (fd / f1)^2``, which converges because the
    driveline mode frequency grows as sqrt(kt) while the meshes are much stiffer.
    """
    if not np.isfinite(fd_hz) or fd_hz <= 0:
        raise ParameterError(f"fd = {fd_hz} Hz: must be finite and positive")
    kt = float(np.asarray(system.kt))
    for _ in range(iterations):
        f1 = float(modes(eqx.tree_at(lambda s: s.kt, system, kt), dof=3).frequencies_hz[0])
        new = kt * (fd_hz / f1) ** 2
        if abs(new - kt) <= rtol * kt:
            return new
        kt = new
    raise RuntimeError(f"kt for fd = {fd_hz} Hz did not converge (last kt = {kt} N m/rad)")


