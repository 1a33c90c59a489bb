"""Sensitivity profiles along the speed axis: the rms of q_j at every speed of a grid and
its derivatives (forward mode, one objective per speed), and the checks of such a
profile against central differences, run by run."""

from __future__ import annotations

import equinox as eqx
import jax
import numpy as np

from .._errors import ParameterError
from ..model.equations import GearTrainModel
from ..model.graph import GearTrain, as_train
from ..model.params import Drivetrain
from .derivatives import _apply, _central_differences, _response
from .objective_starts import starts_from_equilibrium, starts_from_sweep
from .objectives import Objective, gradient_windows
from .parameters import check_names, get_param, set_params
from .windows import Windows, check_rpm_grid, choose_windows


def sensitivity_profile(system: Drivetrain | GearTrain, model: GearTrainModel, rpm, names, *,
                        coordinate: int = 0, branch: str = "up", windows: Windows | None = None,
                        mode: str = "forward"):
    """rms of q_j at every speed and its derivatives, one objective per speed.

    The Fig. 2 curve's sensitivity along the speed axis: a vector-valued objective
    (the S rms values) differentiated by forward mode (one tangent per parameter:
    cheap for a few parameters and many speeds).

    Returns (rms (S,), {name: d rms / dp (S,)}, the :class:`Objective` whose
    ``response`` gives the rms; pass it to :func:`profile_finite_differences`).
    """
    names = check_names(names)
    rpm = check_rpm_grid(rpm)
    p0 = {n: get_param(system, n) for n in names}           # on the system given: its names
    system = as_train(system)                               # converted once, here
    windows = windows or gradient_windows(system, rpm)
    if branch == "equilibrium":
        starts = starts_from_equilibrium(system, model, rpm)
    else:
        starts = starts_from_sweep(system, model, rpm, branch, windows=choose_windows(system, rpm))
    obj = Objective(kind="band-rms", model=model, starts=starts, windows=windows,
                    index=int(coordinate))
    rms, jac = _profile(obj, system, p0, mode)
    return np.asarray(rms), {n: np.asarray(jac[n]) for n in names}, obj


@eqx.filter_jit
def _profile(obj, system, p0, mode):
    def f(p):
        r = obj.response(set_params(system, p)).rms[:, obj.index]
        return r, r
    jac = jax.jacfwd(f, has_aux=True) if mode == "forward" else jax.jacrev(f, has_aux=True)
    g, v = jac(p0)
    return v, g


@eqx.filter_jit
def _rms_batch(objective, system, batch, design=None):
    return jax.vmap(lambda p: objective.response(_apply(design, system, p)).rms[:, objective.index])(batch)


def profile_finite_differences(objective: Objective, system: Drivetrain | GearTrain, names, steps: dict | None = None,
                               *, rel_step: float = 1e-4, design=None) -> dict:
    """Central differences of the rms of q_j at every start of ``objective`` (the profile of
    :func:`sensitivity_profile`). Returns {name: d rms / dp, shape (S,)}."""
    return _central_differences(_rms_batch, objective, system, names, steps, rel_step, design)


# ---- checks of a profile ------------------------------------------------------------
def leaves_drive_flank(objective: Objective, system: Drivetrain | GearTrain) -> np.ndarray:
    """Whether mesh j leaves its drive flank in run i of ``objective``: the measuring window's
    minimum of ``q_j - e_j`` is below ``b_j`` (m). NumPy bool, shape (S, meshes).

    (Formerly ``separation``: the mesh separates from its drive flank into the backlash;
    not the tooth separation of the contact model, :func:`jaxgear.contact.ltca.separation`.)"""
    r = _response(objective, as_train(system))
    return np.asarray(r.min_relative) < np.asarray(system.half_backlash)[None, :]


def check_profile(objective: Objective, system: Drivetrain | GearTrain, names, gradient: dict, *, at=None,
                  rel_step: float = 1e-4, threshold: float = 1e-3) -> dict:
    """Automatic derivatives of a :func:`sensitivity_profile` against central differences.

    Args:
        objective, gradient: the objective and {name: d rms / dp (S,)} that
            :func:`sensitivity_profile` returned.
        names: the parameters to check.
        at: speeds (rev/min) to check, every branch at each; default every run.
        rel_step: the finite-difference step (:func:`finite_difference_steps`).
        threshold: derivatives whose scaled size ``|dJ/dp| u / J`` (u = |p|, or 1 for
            ze, ripple_phase, crown and p = 0) is below it are not compared (NaN).

    Returns:
        dict of NumPy arrays over the checked runs: ``rpm`` (rev/min), ``branch`` (names),
        ``separates`` (mesh 1 leaves its drive flank), ``relative_difference``
        {name: |AD - FD| / |FD|} and ``worst`` (the largest, float).
    """
    names = check_names(names)
    for n in names:
        get_param(system, n)                  # refused on the system given (e.g. a dotted name)
    system = as_train(system)                 # converted once, here
    idx = np.arange(objective.starts.size)
    if at is not None:
        want = np.atleast_1d(np.asarray(at, float))
        idx = idx[np.isin(np.asarray(objective.starts.rpm), want)]
        if idx.size == 0:
            raise ParameterError(f"at = {want.tolist()!r} rev/min: none of these speeds is in the profile")
    sub = Objective(kind=objective.kind, model=objective.model, starts=objective.starts.select(idx),
                    windows=objective.windows, index=objective.index, exponent=objective.exponent,
                    temperature=objective.temperature, checkpoint=objective.checkpoint)
    fd = profile_finite_differences(sub, system, names, rel_step=rel_step)
    rms = np.asarray(_response(sub, system).rms)[:, objective.index]
    rel = {}
    for n in names:
        p = abs(float(np.asarray(get_param(system, n))))
        u = 1.0 if (p == 0 or n in ("ze", "ripple_phase", "crown")) else p
        ad, f = np.asarray(gradient[n])[idx], np.asarray(fd[n])
        significant = np.abs(f) * u / rms > threshold
        rel[n] = np.where(significant, np.abs(ad - f) / np.where(significant, np.abs(f), 1.0), np.nan)
    worst = max([float(np.nanmax(r)) for r in rel.values() if np.any(np.isfinite(r))], default=0.0)
    return {"rpm": np.asarray(sub.starts.rpm, float), "branch": sub.starts.labels,
            "separates": leaves_drive_flank(sub, system)[:, 0], "relative_difference": rel, "worst": worst}


#: The former name of :func:`leaves_drive_flank` (``jaxgear.separation`` warns and returns it).
separation = leaves_drive_flank
