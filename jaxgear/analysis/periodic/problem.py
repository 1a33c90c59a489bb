"""Periodic steady states: the problem interface that every periodic-orbit method implements.

The interface (:class:`AbstractPeriodicProblem`) declares everything the solvers need
(the Newton corrector, :mod:`.orbit`, :mod:`.continuation`, :mod:`.response`,
:mod:`.folds`); the methods (:mod:`.shooting`, :mod:`.harmonic`, :mod:`.torus`) implement
it, and nothing here imports them. The module also holds what every method shares: the
continuation parameter, the fundamental period and the excitations that set it.

A periodic problem is a residual ``F(u, lam) = 0`` (a JAX function, differentiable in
both arguments) whose zeros are the periodic orbits of one gear train at the value
``lam`` of one continuation parameter: the input speed (``"rpm"``, rev/min) or any
named design parameter (:func:`jaxgear.analysis.design.set_param`: ``ripple``,
``torque``, ``I1``, a dotted graph name such as ``body.g1.inertia``, ...), in SI units.

The period is the forcing's fundamental period (docs/model.md 10):
``tau_f = 2 pi / (w1 GCD(orders))`` with the GCD over the rationals of every mesh order
and the ripple order Ze (:meth:`GearTrain.fundamental_order`); for the paper's train
with Ze = 12 it is 20.5 input revolutions (246 ripple cycles, 410 and 165 mesh cycles).

Ze as a continuous parameter: the period holds the ripple's cycle count (``tau_f`` in
revolutions scales as ``Ze0 / Ze``), so derivatives and continuation in ``ze`` move the
ripple frequency with the period, and only the mesh excitations drift in phase over the
period. That is exact for a ripple-only excitation and otherwise as small as the mesh
excitation's share of the response (docs/model.md 10).
"""

from __future__ import annotations

import abc
import math
from fractions import Fraction

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, check_speed
from ...model.equations import GearTrainModel, TimeVaryingStiffness, coordinate_count
from ...model.excitation import rpm_to_rad_s
from ...model.coupled.train import CoupledTrain
from ...model.graph import GearTrain, as_train, rational_gcd
from ...model.paths import resolve_name
from ..design import check_names as design_check_names
from ..design import set_param

#: Parameter name of the input speed (rev/min).
SPEED = "rpm"


def excited_orders(system, model: GearTrainModel | None = None) -> list:
    """The base orders (per input revolution, exact fractions) of the excitations that are on:
    mesh j when it has a static-deflection or unloaded-TE harmonic (or, for a time-varying
    stiffness model, a stiffness harmonic); the ripple order Ze when a ripple harmonic is on.
    With ``model`` None every mesh order and Ze count."""
    train = as_train(system)
    orders = list(train.exact_mesh_orders)
    ze = Fraction(float(np.asarray(train.motor.ze))).limit_denominator(1000)
    if model is None:
        return orders + [ze]
    tv = isinstance(model.stiffness, TimeVaryingStiffness)
    out = []
    for order, mesh in zip(orders, train.meshes):
        ex = mesh.excitation
        amps = [ex.delta, ex.upsilon] + ([ex.kappa] if tv else [])
        if any(np.any(np.asarray(a) != 0) for a in amps):
            out.append(order)
    if np.any(np.asarray(train.motor.effective_ripple) != 0):
        out.append(ze)
    return out


EXCITATIONS = ("all", "ripple", "mesh")


def excitation_only(system, which: str = "all"):
    """``system`` with only some of its excitations: "all" (as given), "ripple" (every mesh
    harmonic, kappa, delta and upsilon, set to zero: the motor ripple alone, so the period is
    the ripple period) or "mesh" (the ripple set to zero). Returns a :class:`GearTrain`.

    With the paper's TE tables the Fig. 2 jump region is a ripple resonance modulated by a
    weak mesh combination tone one fundamental harmonic away (orders 20 - 330/41 = 11.95 and
    Ze = 12): the 20.5-revolution branches end at limits, canard-like families at one speed,
    instead of folding (docs/model.md 10, :func:`jaxgear.analysis.periodic.response.frequency_response`);
    the S-curve with its folds is the one of "ripple".
    """
    if which not in EXCITATIONS:
        raise ParameterError(f"excitation = {which!r}: choose one of {', '.join(EXCITATIONS)}")
    if which == "all":
        return as_train(system)
    return scale_excitation(system, mesh=0.0 if which == "ripple" else 1.0,
                            ripple=0.0 if which == "mesh" else 1.0)


def scale_excitation(system, mesh=1.0, ripple=1.0):
    """``system`` (as a :class:`GearTrain`) with every mesh harmonic (kappa, delta, upsilon)
    scaled by ``mesh`` and the ripple by ``ripple`` (traceable; e.g. a homotopy from a
    ripple-only orbit to the orbit with the full TE tables)."""
    train = as_train(system)
    meshes = []
    for mesh_ in train.meshes:
        ex = mesh_.excitation
        ex = eqx.tree_at(lambda e: (e.kappa, e.delta, e.upsilon), ex,
                         (ex.kappa * mesh, ex.delta * mesh, ex.upsilon * mesh))
        meshes.append(eqx.tree_at(lambda m: m.excitation, mesh_, ex))
    train = eqx.tree_at(lambda t: t.meshes, train, tuple(meshes))
    train = eqx.tree_at(lambda t: t.motor.ripple, train, jnp.asarray(train.motor.ripple) * ripple)
    if train.motor.ripple_map_ratio is not None:       # a torque-ripple map scales alike
        train = eqx.tree_at(lambda t: t.motor.ripple_map_ratio, train,
                            jnp.asarray(train.motor.ripple_map_ratio) * ripple)
    return train


def period_revolutions(system, model: GearTrainModel | None = None) -> float:
    """Fundamental period tau_f in input revolutions: 1 / GCD over the rationals of the
    :func:`excited_orders` (20.5 for the paper's train at Ze = 12 with its TE tables; one
    ripple period, 1 / Ze, for a ripple-only excitation)."""
    orders = excited_orders(system, model)
    if not orders:
        raise ParameterError("the train has no periodic excitation (no ripple and no mesh harmonics):"
                             " its steady state is the static equilibrium")
    order = rational_gcd(orders)
    if order <= 0:
        raise ParameterError("the excitation orders have no common period (fundamental order 0)")
    return float(1 / order)


def check_names(system, names) -> list:
    """``names`` if every one is a design parameter of ``system``: on a :class:`GearTrain` any
    dotted or short name of :mod:`jaxgear.model.paths` (``torque``, ``I1``, ``mesh.m1.kbar``, ...),
    and ``crown`` (the Table 3 family, on the paper's two meshes), on the paper's Drivetrain
    the names of :func:`jaxgear.analysis.design.check_names`. ParameterError naming the
    first unknown one otherwise."""
    names = [names] if isinstance(names, str) else list(names)
    if isinstance(system, (GearTrain, CoupledTrain)):
        dotted = [n if n == "crown" else resolve_name(system, n) for n in names]
        if len(set(dotted)) != len(dotted):
            raise ParameterError(f"parameters {names}: two names stand for the same parameter")
        return names
    return design_check_names(names)


def check_parameter(system, name: str) -> str:
    """``name`` if it is ``"rpm"`` or a design parameter of ``system`` (:func:`check_names`)."""
    if name == SPEED:
        return name
    check_names(system, [name])
    return name


def apply_parameter(system, name: str, value, rpm=None):
    """(system, w1 rad/s) at the parameter value ``value`` (traceable).

    ``name == "rpm"``: ``value`` is the input speed (rev/min) and the system is unchanged;
    otherwise the named parameter is set (:func:`jaxgear.analysis.design.set_param`)
    and the speed is ``rpm`` (rev/min).
    """
    if name == SPEED:
        return system, rpm_to_rad_s(value)
    if rpm is None:
        raise ParameterError(f"continuation in {name!r} needs the speed rpm")
    return set_param(system, name, value), rpm_to_rad_s(rpm)


class AbstractPeriodicProblem(eqx.Module):
    """Interface: the periodic orbits of ``system`` under ``model`` as zeros of a residual.

    Final subclasses (:class:`jaxgear.analysis.periodic.shooting.Shooting`,
    :class:`jaxgear.analysis.periodic.harmonic.HarmonicBalance`,
    :class:`jaxgear.analysis.periodic.torus.TorusBalance`) choose the unknowns ``u`` (a
    flat float64 vector of ``size`` entries); everything else (Newton, continuation,
    bifurcations, fold gradients, the frequency response) works on this interface and
    asks nothing else of a problem. Abstract: ``size``, ``residual``, ``state``,
    ``from_state``, ``rms``, ``monodromy``. With a default a method may replace:
    ``linearise`` (forward mode), ``linearise_with_monodromy``. Optional, for what
    needs them (they raise ParameterError by default): ``one_period`` (marching from a
    state: :func:`jaxgear.analysis.periodic.orbit.periodic_orbit` without ``u0``,
    :func:`jaxgear.march_periods`), ``sample_count``/``from_samples`` (the middle
    branch of :func:`jaxgear.frequency_response`), ``doubled``
    (:func:`jaxgear.switch_branch`).

    Attributes:
        model: the equations (:func:`jaxgear.make_model`).
        system: the gear train, SI units: a :class:`GearTrain` (the paper's Drivetrain is
            converted once, when the problem is made; its parameter names, ``I1``,
            ``ripple``, ``crown``, ..., resolve on the converted train).
        parameter: "rpm" or a design-parameter name (see the module doc).
        rpm: input speed (rev/min) when the parameter is not the speed.
        revs: nominal fundamental period in input revolutions (:func:`period_revolutions`).
        ze0: the ripple order Ze at which ``revs`` holds (see the module doc).
    """

    model: GearTrainModel
    system: object
    parameter: str = eqx.field(static=True)
    rpm: float | None = eqx.field(static=True)
    revs: float = eqx.field(static=True)
    ze0: float = eqx.field(static=True)

    def at(self, lam):
        """(system, w1 rad/s, period s) at the parameter value ``lam`` (traceable)."""
        system, w1 = apply_parameter(self.system, self.parameter, lam, self.rpm)
        period = 2 * jnp.pi * self.revs * self.ze0 / jnp.asarray(as_train(system).motor.ze, float) / w1
        return system, w1, period

    @property
    def n(self) -> int:
        """Integrated coordinates n (the state has 2 n entries)."""
        return coordinate_count(self.model, self.system)

    @property
    @abc.abstractmethod
    def size(self) -> int:
        """Number of unknowns in ``u``."""

    @abc.abstractmethod
    def residual(self, u, lam):
        """F(u, lam), shape (size,); zero on a periodic orbit (scaled to O(1) per unknown)."""

    @abc.abstractmethod
    def state(self, u, lam):
        """The state y = (x, x') at t = 0 (SI), shape (2 n,), of the orbit ``u``."""

    @abc.abstractmethod
    def from_state(self, y0, lam):
        """Unknowns ``u`` of the orbit through the state y0 at t = 0 (an initial guess)."""

    @abc.abstractmethod
    def rms(self, u, lam):
        """rms about the mean over one period of the reported coordinates (mesh
        deflections q_j m, shaft twists rad), shape (C,)."""

    @abc.abstractmethod
    def monodromy(self, u, lam):
        """Monodromy matrix of the orbit (2 n, 2 n): the Jacobian of the period map at
        :meth:`state`; its eigenvalues are the Floquet multipliers.
        (:func:`jaxgear.analysis.periodic.shooting.monodromy_at` gives the RK4 period map's.)"""

    def linearise(self, u, lam):
        """(F, dF/du (size, size), dF/dlam (size,)) at (u, lam); forward mode by default."""
        f = lambda uu, ll: self.residual(uu, ll)
        r = f(u, lam)
        fu = jax.jacfwd(f, 0)(u, lam)
        fl = jax.jvp(lambda ll: f(u, ll), (lam,), (jnp.ones_like(lam),))[1]
        return r, fu, fl

    def linearise_with_monodromy(self, u, lam):
        """(F, dF/du, dF/dlam, monodromy) at (u, lam): what each continuation step evaluates;
        the monodromy a matrix (2 n, 2 n) or its factors (M, 2 n, 2 n), product J_{M-1} ... J_0.
        By default :meth:`linearise` and :meth:`monodromy`; a method that has the monodromy
        from the same derivatives (shooting: the product of its segment Jacobians) says so here."""
        r, fu, fl = self.linearise(u, lam)[:3]
        return r, fu, fl, self.monodromy(u, lam)

    def step_rule(self) -> tuple[int, float | None]:
        """(RK4 steps per period of the fastest excitation, the lowest speed rev/min those
        steps are raised for, or None): the rule by which this problem's orbits are marched
        and by which a shooting problem of the same train is made for them
        (:func:`jaxgear.analysis.periodic.shooting.shooting_like`). 16 and None by default,
        the sweeps' rule; a method with its own says so here."""
        return 16, None

    def one_period(self, y0, lam):
        """One fundamental period of the train's RK4 period map (the sweep's integrator) from the
        state y0 at t = 0: (u, y1), y1 the state one period later and u this problem's unknowns
        of the trajectory from y0 where the pass gives them (shooting: the states at the segment
        starts), else None. Marching from a state needs it; by default a problem has none."""
        raise ParameterError(f"{type(self).__name__} has no period map to march with (one_period):"
                             " give the unknowns u0")

    @property
    def sample_count(self) -> int:
        """How many uniform samples over one period from t = 0 :meth:`from_samples` reads."""
        raise ParameterError(f"{type(self).__name__} takes no sampled orbit (sample_count)")

    def from_samples(self, y):
        """Unknowns of an orbit from its states y (N, 2 n) at the times t_i = i tau / N,
        N = :attr:`sample_count` (e.g. interpolated from another problem's orbit)."""
        raise ParameterError(f"{type(self).__name__} takes no sampled orbit (from_samples)")

    def doubled(self) -> "AbstractPeriodicProblem":
        """The same problem over twice the period (for the period-doubled branch)."""
        raise ParameterError("switch_branch needs a shooting problem (jaxgear.shooting)")

    def with_system(self, system) -> "AbstractPeriodicProblem":
        """The same problem on another (e.g. perturbed or traced) system (converted to its
        :class:`GearTrain` if it is the paper's Drivetrain)."""
        return eqx.tree_at(lambda p: p.system, self, as_arrays(as_train(system)))


def as_arrays(system):
    """``system`` with its Python-float leaves as 0-d arrays: ``eqx.filter_jit`` holds Python
    scalars static, so a changed inertia or ripple would otherwise compile again."""
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x, float) if isinstance(x, float) else x, system)


def check_value(name: str, value) -> float:
    """A parameter value as a finite float (the speed also within the speed limit)."""
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} = {value!r}: must be finite")
    if name == SPEED:
        check_speed("rpm", np.asarray([v]))
    return v


__all__ = ["SPEED", "check_names", "EXCITATIONS", "excitation_only", "scale_excitation", "excited_orders", "period_revolutions", "check_parameter", "apply_parameter",
           "AbstractPeriodicProblem", "check_value", "as_arrays"]
