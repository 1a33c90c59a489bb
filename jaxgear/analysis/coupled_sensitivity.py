"""Derivatives of a bearing-force objective of a coupled train with respect to its named
parameters (bearing stiffnesses and dampers, shaft diameters and element lengths,
materials, gears, meshes: :func:`jaxgear.model.coupled.paths.coupled_names`).

The objective is the linear response's (:func:`jaxgear.analysis.coupled_response.coupled_linear_response`:
every mesh in contact at kbar, every structure DOF, one complex solve per harmonic):

    J = mean over the speeds of  sum over the bearings B of (Fx_ms + Fy_ms)      (N^2)

the band mean of the radial mean-square force (about the mean, all harmonics; those at
one order added as complex first) of one bearing or of every bearing. It is smooth where
the rms is not (its square root has no derivative where a force vanishes). The gradient
is exact, by reverse-mode automatic differentiation through the assembly of the shafts,
the 3D mesh geometry and the complex solves; :func:`coupled_finite_differences` gives
central differences to check it (measured on paper-on-bearings, output_a over 8500-11000
rpm: 7e-8 to 1.5e-6 relative for a bearing stiffness, a shaft diameter, an element length
and a gear mass; ``tests/test_coupled_sensitivity.py`` holds them to 1e-5).

The nonlinear objectives of :mod:`jaxgear.analysis.sensitivity` (the steady response in
time, with backlash: rms, band-rms, band-peak, force-peak of any reported row, a mesh's
deflection in m or a bearing's force in N) run on a coupled train through
:class:`CoupledDesign`, which :func:`jaxgear.value_and_gradient` and
:func:`jaxgear.finite_differences` take for a coupled train by themselves; their
derivative goes through the modal basis (:func:`jaxgear.model.coupled.form.structure_modes`:
the kept subspace's derivative). Numerics only; SI units.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_speed
from ..model.coupled.paths import coupled_names, coupled_unit, get_coupled, set_coupled  # noqa: F401 (coupled_unit: this module's since it was built)
from ..model.coupled.train import CoupledTrain
from .coupled_response import coupled_linear_response

#: Relative step of the central differences (h = REL_STEP |p|).
REL_STEP = 1e-4

class CoupledDesign:
    """How named values become a coupled train: the ``design`` of
    :func:`jaxgear.value_and_gradient`, :func:`jaxgear.finite_differences` and
    :func:`jaxgear.elasticities` for a coupled train (the names of
    :func:`jaxgear.model.coupled.paths.coupled_names`, SI units). Those functions use it
    by themselves when given a coupled train and no design. ``batched = False``: the
    central differences run one design after another (a vmap over designs, each building
    its modal basis, deadlocked XLA's CPU thread pool: :func:`jaxgear.study.batch.sweep_batch`).
    ``fd_scale = 3``: the central differences step 3 times the torsional relative step
    (3e-4 at the default): the forward's own rounding (the shift-inverted modal basis,
    about 4e-10 of J, measured on paper-on-bearings) is 1e-5 of the difference at 1e-4 and
    1e-6 at 3e-4, where the truncation error is still below it."""

    batched = False
    fd_scale = 3.0

    def check(self, names) -> list[str]:
        """The names as a list (a comma string or a list); each is checked against the train
        when its value is read (:meth:`get`: unknown names are refused there, with a
        did-you-mean)."""
        out = [n.strip() for n in (names.split(",") if isinstance(names, str) else names)]
        if not out or not all(out):
            raise ParameterError(f"names = {names!r}: name at least one parameter (jaxgear config --names)")
        return out

    def get(self, train, name):
        """The value of ``name`` on ``train`` (a JAX scalar, SI)."""
        return get_coupled(train, name)

    def apply(self, train, values: dict):
        """``train`` with the named values set (traced values allowed)."""
        for n, v in values.items():
            train = set_coupled(train, n, v)
        return train


def bearing_force_objective(train: CoupledTrain, rpm, bearing: str | None = None):
    """The objective J(train) of the module docstring over the speeds ``rpm`` (rev/min),
    for ``bearing`` (a name) or every bearing (None); returns a function of a train."""
    if not isinstance(train, CoupledTrain):
        raise ParameterError("the bearing-force objective is of a coupled train (shafts on bearings)")
    rpm = np.atleast_1d(np.asarray(rpm, float))
    if rpm.size == 0:
        raise ParameterError("rpm: the objective needs at least one speed")
    for r in rpm:
        check_speed("rpm", float(r))
    names = [b.name for b in train.bearings]
    if bearing is not None and bearing not in names:
        raise ParameterError(f"--bearing {bearing!r}: not a bearing of {train.name} ({', '.join(names)})")
    pick = slice(None) if bearing is None else slice(names.index(bearing), names.index(bearing) + 1)

    def objective(t):
        p = coupled_linear_response(t, rpm).bearing_force_power()           # (S, B, 3) N^2
        return jnp.mean(jnp.sum(p[:, pick, 0] + p[:, pick, 1], axis=1))

    return objective


def _check(train, names):
    known = set(coupled_names(train))
    for n in names:
        if n not in known:
            get_coupled(train, n)             # raises with the name and a did-you-mean
    return [float(np.asarray(get_coupled(train, n))) for n in names]


def _apply(train, names, values):
    for n, v in zip(names, values):
        train = set_coupled(train, n, v)
    return train


def coupled_value_and_gradient(objective, train: CoupledTrain, names) -> tuple[float, dict]:
    """(J, {name: dJ/dp}) at ``train``, reverse mode; raises where J or a derivative is not
    finite."""
    names = list(names)
    p0 = _check(train, names)
    value, grad = jax.value_and_grad(lambda p: objective(_apply(train, names, p)))(
        [jnp.asarray(v, float) for v in p0])
    value, grad = float(value), {n: float(g) for n, g in zip(names, grad)}
    bad = [n for n, g in grad.items() if not np.isfinite(g)]
    if not np.isfinite(value) or bad:
        raise ParameterError(f"the objective ({value}) or its derivative in {', '.join(bad) or '-'} is not finite")
    return value, grad


def coupled_finite_differences(objective, train: CoupledTrain, names, rel_step: float = REL_STEP) -> dict:
    """Central differences ``(J(p + h) - J(p - h)) / 2h`` per name, ``h = rel_step |p|``
    (p = 0 is refused: a relative step cannot be taken there)."""
    names = list(names)
    out = {}
    for n, v in zip(names, _check(train, names)):
        if v == 0.0:
            raise ParameterError(f"{n} = 0: a relative step cannot be taken; check it at a nonzero value")
        h = rel_step * abs(v)
        up = float(objective(set_coupled(train, n, v + h)))
        down = float(objective(set_coupled(train, n, v - h)))
        out[n] = (up - down) / (2.0 * h)
    return out


def coupled_values(train: CoupledTrain, names) -> dict:
    """{name: value} (SI) of the named parameters."""
    return dict(zip(names, _check(train, list(names))))
