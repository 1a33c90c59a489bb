"""Derivatives of an objective with respect to named design parameters: its value, exact
gradients (reverse or forward mode through the integrator), central differences to check
them, and elasticities. SI units; the names are those of :mod:`jaxgear.analysis.design`
(or a contact design's, :class:`jaxgear.analysis.design.ContactDesign`)."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..model.coupled.train import CoupledTrain
from .._errors import ParameterError, SolverError
from ..model.forcelaw import ExactBacklash
from ..model.graph import GearTrain, as_train
from ..model.params import Drivetrain
from .contact_design import is_modification
from .coupled_sensitivity import CoupledDesign
from .objectives import Objective, Response
from .parameters import check_names, get_param, set_params


# ---- named values -> a system --------------------------------------------------------
def _design(design, system):
    """``design``, or for a coupled train given none its names
    (:class:`jaxgear.analysis.coupled_sensitivity.CoupledDesign`)."""
    if design is None and isinstance(system, CoupledTrain):
        return CoupledDesign()
    return design


def _apply(design, system, values):
    """``system`` with the named ``values``: :func:`set_params`, or ``design.apply``
    (e.g. :class:`jaxgear.analysis.design.ContactDesign`)."""
    return set_params(system, values) if design is None else design.apply(system, values)


def _names(design, names) -> list[str]:
    return check_names(names) if design is None else design.check(names)


def _get(design, system, name):
    return get_param(system, name) if design is None else design.get(system, name)


def _entrance(design, system):
    """The train the runs take: the paper's Drivetrain converted to its :class:`GearTrain`
    once, here, at the entrance (its parameter names, ``I1``, ``ripple``, ``crown``, ...,
    resolve on the graph, :mod:`jaxgear.model.paths`), so the compiled program does not
    convert it again per run; a design (:class:`jaxgear.analysis.design.ContactDesign`)
    maps its values onto the system as given (a coupled train: its
    :class:`jaxgear.analysis.coupled_sensitivity.CoupledDesign`, from :func:`_design`)."""
    return as_train(system) if design is None else system


# ---- derivatives -------------------------------------------------------------------
@eqx.filter_jit
def _value(objective, system):
    return objective(system)


@eqx.filter_jit
def _value_and_grad_reverse(objective, system, p0, design=None):
    return jax.value_and_grad(lambda p: objective(_apply(design, system, p)))(p0)


@eqx.filter_jit
def _value_and_grad_forward(objective, system, p0, design=None):
    def f(p):
        v = objective(_apply(design, system, p))
        return v, v
    g, v = jax.jacfwd(f, has_aux=True)(p0)
    return v, g


@eqx.filter_jit
def _values_batch(objective, system, batch, design=None):
    return jax.vmap(lambda p: objective(_apply(design, system, p)))(batch)


@eqx.filter_jit
def _response(objective, system):
    return objective.response(system)


def response(objective: Objective, system: Drivetrain | GearTrain) -> Response:
    """The :class:`Response` (per-start statistics) of ``objective``'s runs at ``system`` (jitted)."""
    return _response(objective, as_train(system))


def _check_finite(what: str, value, gradient=None):
    """Raise :class:`SolverError` when a value or a derivative came out non-finite."""
    if not np.isfinite(value):
        raise SolverError(f"{what}: the objective is {value} (the integration became non-finite;"
                          " a smaller step, steps_per_cycle, may help)")
    bad = [n for n, g in (gradient or {}).items() if not np.isfinite(g)]
    if bad:
        raise SolverError(f"{what}: the derivative with respect to {', '.join(bad)} is non-finite")


def evaluate_objective(objective: Objective, system: Drivetrain | GearTrain) -> float:
    """The objective's value at ``system`` (compiled once per objective structure).

    Raises:
        SolverError: the value is not finite.
    """
    v = float(_value(objective, as_train(system)))
    _check_finite(objective.kind, v)
    return v


def value_and_gradient(objective: Objective, system: Drivetrain | GearTrain, names, *, mode: str = "reverse",
                       strict: bool = True, design=None):
    """Objective value and its derivatives with respect to the named parameters.

    Args:
        objective: from :func:`make_objective`.
        system: where to differentiate.
        names: parameter names (:data:`jaxgear.analysis.design.PARAMETERS`), a list or a
            comma string.
        mode: "reverse" (``jax.value_and_grad``: one backward pass for any number of
            parameters) or "forward" (``jax.jacfwd``: one tangent per parameter).
        strict: with the exact backlash law, refuse (ParameterError) unless the run
            keeps both meshes in contact (see :func:`exact_is_smooth`).
        design: how named values become a system: None for :func:`set_params` (the
            Table names), or a :class:`jaxgear.analysis.design.ContactDesign` (excitations from
            the tooth contact model, with the modifications as parameters).

    Returns:
        (value, {name: dJ/dp}) as floats, SI units.

    Raises:
        ParameterError: unknown names or modes; the exact law across a separation.
        SolverError: the value or a derivative is not finite.
    """
    design = _design(design, system)
    names = _names(design, names)
    if mode not in ("reverse", "forward"):
        raise ParameterError(f"mode = {mode!r}: choose reverse or forward")
    train = _entrance(design, system)
    if strict and isinstance(objective.model.backlash, ExactBacklash):
        ok, why = exact_is_smooth(objective, train)
        if not ok:
            raise ParameterError("the exact backlash law is not differentiable here: " + why
                                 + "; use the smoothed law (gradient_model) or strict=False")
    if "kt" in names and not objective.model.grounded:
        raise ParameterError("kt: the driveline stiffness enters the 3-DOF model only"
                             " (make_model('3dof', ...)); in the 2-DOF models dJ/dkt = 0")
    p0 = {n: _get(design, system, n) for n in names}          # on the system given: its names
    fn = _value_and_grad_reverse if mode == "reverse" else _value_and_grad_forward
    v, g = fn(objective, train, p0, design)
    v, g = float(v), {n: float(g[n]) for n in names}
    _check_finite(objective.kind, v, g)
    return v, g


def exact_is_smooth(objective: Objective, system: Drivetrain | GearTrain, margin: float = 0.0):
    """Whether every run of ``objective`` stays on the drive flanks of both meshes.

    There the exact dead-zone law is linear (``g = x - b``, ``h = 1``) and the
    objective is as smooth as the excitations, so forward (or reverse) mode gives
    its derivative. Checked on the measuring window's minimum of ``q_j - e_j``
    against ``b_j + margin`` (m). Returns (ok, reason).
    """
    r = _response(objective, as_train(system))
    gap = np.asarray(r.min_relative) - np.asarray(system.half_backlash)[None, :] - margin
    if np.all(gap > 0):
        return True, "no separation"
    bad = np.argwhere(gap <= 0)
    i, j = bad[0]
    return False, (f"mesh {j + 1} separates at {float(objective.starts.rpm[i]):g} rpm"
                   f" ({bad.shape[0]} run/mesh pairs)")


#: Default central-difference steps: relative to |p| unless listed here (absolute).
FD_ABSOLUTE = {"ze": 1e-4, "ripple_phase": 1e-4, "crown": 1e-4}
#: Absolute central-difference step (m) of the contact model's modifications, at rel_step 1e-4.
#: 0.01 nm: with the tangent split a slice entering contact bends the response sharply (the
#: slope of Weber's line contact vanishes only as 1/ln(1/f)), and a 1 nm step straddles such
#: bends (measured: 50-70% off on train B at 6000-7000 rpm, 7e-5 with 0.01 nm).
FD_MODIFICATION_M = 1e-11


def finite_difference_steps(system: Drivetrain | GearTrain, names, rel_step: float = 1e-4, *, design=None) -> dict:
    """Central-difference step per parameter: ``rel_step |p|`` or :data:`FD_ABSOLUTE`.

    The ripple ratio uses ``rel_step max(|That|, 0.01)``; the contact model's
    modifications (:class:`jaxgear.analysis.design.ContactDesign`) an absolute
    :data:`FD_MODIFICATION_M` (they may be 0).
    """
    design = _design(design, system)
    rel_step = getattr(design, "fd_scale", 1.0) * rel_step
    out = {}
    for n in _names(design, names):
        if n in FD_ABSOLUTE:
            out[n] = FD_ABSOLUTE[n] * rel_step / 1e-4
        elif is_modification(n):
            out[n] = FD_MODIFICATION_M * rel_step / 1e-4
        else:
            v = abs(float(np.asarray(_get(design, system, n))))
            out[n] = rel_step * (max(v, 0.01) if n == "ripple" else v)
            if out[n] == 0.0:
                raise ParameterError(f"{n} = 0: give an absolute finite-difference step")
    return out


def check_finite_difference_steps(system: Drivetrain | GearTrain, names, steps: dict | None = None, *, rel_step: float = 1e-4,
                                  design=None):
    """The steps and base values of :func:`finite_differences` for ``names``, checked before
    any run: a modification of the contact model must exceed its step (it cannot go
    negative). Returns (steps, values), each {name: float} (SI).

    Raises:
        ParameterError: naming the modification, its value and its step (m).
    """
    design = _design(design, system)
    names = _names(design, names)
    steps = steps or finite_difference_steps(system, names, rel_step, design=design)
    p0 = {n: float(np.asarray(_get(design, system, n))) for n in names}
    for n in names:
        if is_modification(n) and p0[n] <= steps[n]:
            raise ParameterError(f"{n} = {p0[n]:g} m: a central difference needs the modification"
                                 f" above its step {steps[n]:g} m (it cannot go negative)")
    return steps, p0


def _central_differences(batched, objective, system, names, steps, rel_step, design):
    """``(f(p + h e_n) - f(p - h e_n)) / 2h`` per name, all 2 n designs in one ``batched`` call.

    A modification of the contact model must exceed its step (it cannot go negative).
    """
    names = _names(design, names)
    steps, p0 = check_finite_difference_steps(system, names, steps, rel_step=rel_step, design=design)
    rows = [{m: p0[m] + (sgn * steps[n] if m == n else 0.0) for m in names}
            for n in names for sgn in (1.0, -1.0)]
    batch = {m: jnp.asarray([r[m] for r in rows]) for m in names}
    if not getattr(design, "batched", True):            # one design after another
        train = _entrance(design, system)
        vals = np.asarray([float(_value(objective, _apply(design, train, r))) for r in rows])
    else:
        vals = np.asarray(batched(objective, _entrance(design, system), batch, design))
    return {n: (vals[2 * i] - vals[2 * i + 1]) / (2 * steps[n]) for i, n in enumerate(names)}


def finite_differences(objective: Objective, system: Drivetrain | GearTrain, names, steps: dict | None = None,
                       *, rel_step: float = 1e-4, design=None) -> dict:
    """Central differences ``(J(p + h) - J(p - h)) / 2h`` per named parameter.

    All 2 n perturbed systems run in one vmapped call. ``design`` as in
    :func:`value_and_gradient`. Returns {name: dJ/dp}.
    """
    design = _design(design, system)
    fd = _central_differences(_values_batch, objective, system, names, steps, rel_step, design)
    return {n: float(v) for n, v in fd.items()}


def elasticities(value: float, gradient: dict, system: Drivetrain | GearTrain, *, design=None) -> dict:
    """``d ln J / d ln p = (p / J) dJ/dp`` per parameter (0 where p = 0)."""
    design = _design(design, system)
    return {n: float(np.asarray(_get(design, system, n))) * g / value for n, g in gradient.items()}


#: The former name of :func:`evaluate_objective` (``jaxgear.evaluate`` warns and returns it).
evaluate = evaluate_objective
