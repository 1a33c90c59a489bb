"""Linear matrices of the torsional model of any gear train (docs/model.md 3, paper Eq. 5).

In the integrated coordinates ``x = T phi`` (:mod:`jaxgear.model.linear_form`; for the
paper's train ``T = B = [[r1, -r2, 0], [0, r3, -r4], [0, 0, 1]]``, the last row only in
the general model) the linearised model about the loaded state is
``M x'' + C x' + K x = f`` with ``M = A^-1``, ``A = T J^-1 T^T``, ``K = Q^T diag(k) Q``
and ``C = alpha M + Q^T diag(c) Q`` (mesh dampers ``beta kbar_j``, shaft dampers).

Every function takes ``dof``: which load model. 2 or "drive": the drive-mode model
(balanced load, shafts to ground dropped); 3 or "general": the shafts to ground carry
the load; a :class:`GearTrainModel` gives its own; None: the drive-mode model when the
train has a load body, else the general one.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from .graph import as_train
from .linear_form import linear_form, mass_matrices, stiffness_diagonal


def is_grounded(system, dof=None) -> bool:
    """True for the general model, False for the drive-mode model (see the module doc)."""
    if dof is None:
        return as_train(system).load_body is None
    if isinstance(dof, (bool, np.bool_)):
        return bool(dof)
    if hasattr(dof, "grounded"):
        return bool(dof.grounded)
    if dof in (2, "drive", "2dof"):
        return False
    if dof in (3, "general", "3dof"):
        return True
    raise ParameterError(f"dof = {dof!r}: choose 2 / 'drive' (drive-mode model) or 3 / 'general'")


def coordinate_matrix(system, dof=None):
    """T: rotations (rad) to integrated coordinates (m, rad); shape (n, bodies)."""
    return linear_form(as_train(system), is_grounded(system, dof)).t_rows


def inverse_mass(system, dof=None):
    """A = T J^-1 T^T, the inverse mass matrix in the integrated coordinates."""
    form = linear_form(as_train(system), is_grounded(system, dof))
    return (form.t_rows / form.inertia[None, :]) @ form.t_rows.T


def stiffness_matrix(system, dof=None):
    """Mean stiffness K = Q^T diag(kbar_j, k_shaft) Q; diag(kbar_1, kbar_2[, kt]) for the paper."""
    train = as_train(system)
    g = is_grounded(system, dof)
    form = linear_form(train, g)
    k = stiffness_diagonal(train, g)
    return form.q.T @ (k[:, None] * form.q)


def damping_matrix(system, dof=None):
    """C = alpha M + Q^T diag(c) Q with c = (beta kbar_j, shaft dampers) (Eq. 5k)."""
    return linear_matrices(system, dof)[3]


def linear_matrices(system, dof=None):
    """(form, A, K, C): the :class:`LinearForm` and the matrices of :func:`inverse_mass`,
    :func:`stiffness_matrix` and :func:`damping_matrix`, from one build of the form."""
    train = as_train(system)
    form, a, k = mass_matrices(train, is_grounded(system, dof))
    c = jnp.concatenate([form.mesh_c, form.shaft_c])
    return form, a, k, train.alpha * jnp.linalg.inv(a) + form.q.T @ (c[:, None] * form.q)


def natural_frequencies_hz(system, dof=None):
    """Undamped natural frequencies (Hz) of the linearised model, ascending."""
    a = inverse_mass(system, dof)
    k = stiffness_matrix(system, dof)
    lch = jnp.linalg.cholesky(0.5 * (a + a.T))
    s = lch.T @ k @ lch
    return jnp.sqrt(jnp.linalg.eigvalsh(0.5 * (s + s.T))) / (2 * jnp.pi)


@eqx.filter_jit
def _mass_and_stiffness(system, dof):
    """(:func:`inverse_mass`, :func:`stiffness_matrix`) as one compiled program."""
    return inverse_mass(system, dof), stiffness_matrix(system, dof)


def lowest_mode_stiffness(build, k0: float, fd_hz: float, *, dof=3, iterations=60, rtol=1e-12):
    """The stiffness k (N m/rad) of one spring that puts the lowest mode of
    ``build(k)`` at ``fd_hz`` (Hz), or None if the fixed point did not converge.

    ``build(k)`` is the system with that spring at k. K is linear in k (K = K_c + k dK)
    and M does not depend on it, so two builds give both, and the fixed-point iteration
    ``k <- k (fd / f1)^2`` (converging because the driveline mode grows as sqrt(k) while
    the meshes are much stiffer) runs on small numpy matrices: no JAX dispatch per step.
    """
    (a, k1), (_, k2) = (_mass_and_stiffness(build(np.asarray(k, float)), dof)
                            for k in (k0, 2.0 * k0))    # arrays, not floats: one program
    a, k1 = np.asarray(a, float), np.asarray(k1, float)
    dk = (np.asarray(k2, float) - k1) / k0
    kc = k1 - k0 * dk
    lch = np.linalg.cholesky(0.5 * (a + a.T))

    def f1(k):
        m = lch.T @ (kc + k * dk) @ lch
        return float(np.sqrt(np.linalg.eigvalsh(0.5 * (m + m.T))[0])) / (2 * np.pi)

    k = float(k0)
    for _ in range(iterations):
        new = k * (fd_hz / f1(k)) ** 2
        if abs(new - k) <= rtol * k:
            return new
        k = new
    return None


def driveline_stiffness_for_frequency(system, fd_hz: float, *, iterations=60, rtol=1e-12) -> float:
    """The kt (N m/rad) that puts the lowest general-model mode of the paper's
    Drivetrain at ``fd_hz`` (docs/model.md 7), by :func:`lowest_mode_stiffness`."""
    if not np.isfinite(fd_hz) or fd_hz <= 0:
        raise ParameterError(f"fd = {fd_hz} Hz: must be finite and positive")
    kt = float(np.asarray(system.kt))
    out = lowest_mode_stiffness(lambda k: eqx.tree_at(lambda s: s.kt, system, k), kt, fd_hz,
                                iterations=iterations, rtol=rtol)
    if out is None:
        raise RuntimeError(f"kt for fd = {fd_hz} Hz did not converge")
    return out
