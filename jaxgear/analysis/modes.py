"""Linearised modal analysis of any gear train: every mesh in drive-side contact, mean stiffness.

The linear model about the static equilibrium is ``M x'' + C x' + K x = f`` in the
integrated coordinates (:mod:`jaxgear.model.mechanics`): ``M = (T J^-1 T^T)^-1``,
``K = Q^T diag(kbar_j, k_shaft) Q`` and ``C = alpha M + Q^T diag(c) Q`` (paper Eqs. 5-7
with ``k_j(t) = kbar_j``; for the paper's train ``K = diag(kbar_1, kbar_2[, kt])`` and
``C = alpha M + beta K``). Shapes are reported in the mesh/shaft coordinates and by body.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import _traced
from ..model.coupled.train import torsional_only
from ..model.graph import as_train
from ..model.linear_form import mass_matrices
from ..model.mechanics import driveline_stiffness_for_frequency, is_grounded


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


def _first_nonzero_scale(xp, v):
    """Scale columns so that the first entry of clear size is 1 (``xp``: NumPy or jax.numpy)."""
    big = xp.abs(v) > 1e-9 * xp.max(xp.abs(v), axis=0, keepdims=True)
    first = xp.argmax(big, axis=0)
    return v / v[first, xp.arange(v.shape[1])][None, :]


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
    inputs = _modal_inputs(train, g)
    if _traced(inputs):
        fields = _modal_arrays(jnp, **inputs)
    else:   # concrete: NumPy's LAPACK, with no JAX linear-algebra program to lower and load
        fields = _modal_arrays(np, **{k: np.asarray(v, dtype=np.float64) for k, v in inputs.items()})
    return Modes(**fields, names=train.coordinate_names(g), bodies=train.body_names)


@eqx.filter_jit
def _modal_inputs(train, g) -> dict:
    """The matrices :func:`_modal_arrays` needs, as one compiled program (a fresh process
    loads it from the compilation cache instead of dispatching ~100 small operations); it
    holds no linear algebra, whose first lowering costs a fresh process 0.2 s (JAX loads
    SciPy's LAPACK for it)."""
    form, a, k = mass_matrices(train, g)
    return {"a": a, "k": k, "q": form.q, "t_rows": form.t_rows, "inertia": form.inertia,
            "c": jnp.concatenate([form.mesh_c, form.shaft_c]), "alpha": jnp.asarray(train.alpha, float)}


def _modal_arrays(xp, a, k, q, t_rows, inertia, c, alpha) -> dict:
    """The arrays of :func:`modes` with the array namespace ``xp`` (NumPy for concrete
    parameters, ``jax.numpy`` under a transformation): ``A K phi = w^2 phi`` with
    ``phi^T M phi = 1``, so that ``zeta = (alpha + (Q phi)^T diag(c) (Q phi)) / (2 w)``
    (``C = alpha M + Q^T diag(c) Q``, paper Eq. 5k)."""
    lch = xp.linalg.cholesky(0.5 * (a + a.T))
    s = lch.T @ k @ lch
    w2, psi = xp.linalg.eigh(0.5 * (s + s.T))
    w = xp.sqrt(w2)
    phi = lch @ psi                               # A K phi = w^2 phi, phi^T M phi = 1
    z = q @ phi
    zeta = (alpha + xp.einsum("rn,r,rn->n", z, c, z)) / (2.0 * w)
    bodies = (t_rows.T @ xp.linalg.solve(a, phi)) / inertia[:, None]
    i = xp.argmax(xp.abs(bodies), axis=0)
    bodies = bodies / bodies[i, xp.arange(bodies.shape[1])][None, :]
    return {"frequencies_hz": w / (2 * np.pi), "shapes": _first_nonzero_scale(xp, z),
            "damping_ratios": zeta, "body_shapes": bodies}


__all__ = ["Modes", "modes", "driveline_stiffness_for_frequency"]
