"""Linearised modal analysis of any gear train: every mesh in drive-side contact, mean stiffness.

The linear model about the static equilibrium is ``M x'' + C x' + K x = f`` in the
integrated coordinates (:mod:`jaxgear.model.mechanics`): ``M = (T J^-1 T^T)^-1``,
``K = Q^T diag(kbar_j, k_shaft) Q`` and ``C = alpha M + Q^T diag(c) Q`` (paper Eqs. 5-7
with ``k_j(t) = kbar_j``; for the paper's train ``K = diag(kbar_1, kbar_2[, kt])`` and
``C = alpha M + beta K``). Shapes are reported in the mesh/shaft coordinates and by body.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..model.coupled.train import torsional_only
from ..model.graph import as_train
from ..model.mechanics import (driveline_stiffness_for_frequency, is_grounded, linear_matrices)


class Modes(eqx.Module):
    """Natural modes of the linearised model.

    Like every analysis result of jaxgear, the fields are NumPy ``float64`` arrays when
    :func:`modes` runs on concrete parameters; under ``jax.grad``/``jit``/``vmap`` they are
    the JAX values being traced, so the modes stay differentiable.

    Attributes:
        frequencies_hz: undamped natural frequencies f_n (Hz), ascending, shape (n,).
        shapes: mode shapes as columns in the coordinates ``names`` (mesh deflections,
            then shaft twists: (q1, q2[, xi]) for the paper's train), each scaled so that
            its first entry is 1 (or its largest, where the first is zero); shape (C, n).
        body_shapes: the same modes as body rotations (rad), columns scaled to a largest
            entry of +1; for the drive-mode model with zero total angular momentum
            (no rigid rotation in them); shape (bodies, n).
        damping_ratios: modal damping ratios zeta_i = phi_i^T C phi_i / (2 w_i m_i).
        names: coordinate names; bodies: body names (static).
    """

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    damping_ratios: np.ndarray
    body_shapes: np.ndarray = None
    names: tuple = eqx.field(static=True, default=())
    bodies: tuple = eqx.field(static=True, default=())

    def to_dict(self) -> dict:
        """Plain-Python form: frequencies_hz, mode_shapes (per mode, by coordinate),
        body_shapes (per mode, by body), damping_ratios, coordinates, bodies."""
        out = {
            "frequencies_hz": np.asarray(self.frequencies_hz).tolist(),
            "mode_shapes": np.round(np.asarray(self.shapes).T, 12).tolist(),
            "damping_ratios": np.asarray(self.damping_ratios).tolist(),
            "coordinates": list(self.names),
        }
        if self.body_shapes is not None:
            out["body_shapes"] = np.round(np.asarray(self.body_shapes).T, 12).tolist()
            out["bodies"] = list(self.bodies)
        return out


def _first_nonzero_scale(v):
    """Scale columns so that the first entry of clear size is 1."""
    big = jnp.abs(v) > 1e-9 * jnp.max(jnp.abs(v), axis=0, keepdims=True)
    first = jnp.argmax(big, axis=0)
    return v / v[first, jnp.arange(v.shape[1])][None, :]


def modes(system, dof=None) -> Modes:
    """Modal analysis of the linearised drive-mode (Eqs. 6-7) or general (Eq. 5) model.

    Args:
        system: a :class:`jaxgear.GearTrain` or the paper's Drivetrain.
        dof: the load model (see :mod:`jaxgear.model.mechanics`): 2 / "drive" or
            3 / "general", or a model; default the drive-mode model when the train has
            a load body.

    Returns:
        :class:`Modes`: frequencies (Hz), shapes, body shapes and damping ratios, as
        NumPy float64 arrays (JAX values under a transformation). Differentiable with
        respect to every leaf of ``system``.
    """
    torsional_only(system, "modes (torsional; coupled_modes for a coupled train)")
    train = as_train(system)
    g = is_grounded(train, dof)
    fields = _modal_arrays(train, g)
    if not any(isinstance(v, jax.core.Tracer) for v in fields.values()):
        fields = {k: np.asarray(v, dtype=np.float64) for k, v in fields.items()}
    return Modes(**fields, names=train.coordinate_names(g), bodies=train.body_names)


@eqx.filter_jit
def _modal_arrays(train, g) -> dict:
    """The arrays of :func:`modes` for a :class:`GearTrain` (one compiled program: a fresh
    process loads it from the compilation cache instead of dispatching ~100 small ops)."""
    form, a, k, c = linear_matrices(train, g)                # the form built once
    lch = jnp.linalg.cholesky(0.5 * (a + a.T))
    s = lch.T @ k @ lch
    w2, psi = jnp.linalg.eigh(0.5 * (s + s.T))
    w = jnp.sqrt(w2)
    phi = lch @ psi                               # A K phi = w^2 phi, phi^T M phi = 1
    zeta = jnp.einsum("in,ij,jn->n", phi, c, phi) / (2.0 * w)
    z = form.q @ phi
    bodies = (form.t_rows.T @ jnp.linalg.solve(a, phi)) / form.inertia[:, None]
    i = jnp.argmax(jnp.abs(bodies), axis=0)
    bodies = bodies / bodies[i, jnp.arange(bodies.shape[1])][None, :]
    return {"frequencies_hz": w / (2 * jnp.pi), "shapes": _first_nonzero_scale(z),
            "damping_ratios": zeta, "body_shapes": bodies}


__all__ = ["Modes", "modes", "driveline_stiffness_for_frequency"]
