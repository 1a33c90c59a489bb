"""Drivetrains as graphs of bodies, shafts and gear meshes (docs/model.md, sections 1-3).

A :class:`GearTrain` is a set of rigid **bodies** (inertia about the axis), torsional
**shafts** (stiffness and damping between two bodies, between a body and ``"ground"``,
the load end of the general model, or between a body and ``"housing"``, a support that
holds the body at nominal speed zero in both models), gear **meshes** between two
bodies, a **motor** torque on one body and an optional **load** body that takes the
balanced mean output torque (the drive-mode model). Planetary stages (Lin & Parker 1999,
purely rotational) are meshes whose planet is carried by a carrier body: the carrier's
rotation enters the mesh deflection through the carrier radius and the pressure angle.

Every mesh is oriented so that its mean load is positive: if the static analysis at a
positive motor torque puts a mesh on the negative flank, its deflection is taken with
the opposite sign (``Mesh`` rows of :meth:`GearTrain.rows` carry the sign). Drive-flank
contact is then ``q > b`` for every mesh.

The structure (which bodies move, the speed ratios, mesh orders, orientation and the
independent coordinates) depends on the tooth counts and the topology only, so it is
computed once, in numpy, from static fields; the leaves (inertias, radii, stiffnesses,
excitations) stay differentiable.

This module holds :class:`GearTrain`, the labels of its meshes (:func:`mesh_labels`) and
the paper's train as a graph (:func:`paper_graph`, :func:`as_train`). The parts
(:class:`Body`, :class:`Shaft`, :class:`Mesh`, with the sign conventions of the mesh
deflections and shaft twists) are in :mod:`jaxgear.model.parts`, the structure in
:mod:`jaxgear.model.structure`, the matrices of the equations of motion in
:mod:`jaxgear.model.linear_form`; the parts are re-exported here.
"""

from __future__ import annotations

import contextvars
from fractions import Fraction

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete, _traced, check_nonnegative
from .coupled.train import CoupledTrain
from .drivetrain import Drivetrain
from .leaves import _as_array, _leaf
from .linear_form import static_forces
from .motor import Motor, check_motor_loads
from .parts import GROUND, HELD, Body, Mesh, Shaft, _mesh_terms, _shaft_terms
from .parts import HOUSING  # noqa: F401  (re-exported beside GROUND, as the parts are)
from .rational import rational_gcd
from .structure import _analyse, _Structure

# Names this module held before the parts, the structure and the ranges had modules of
# their own: re-exported so that ``from jaxgear.model.graph import ...`` keeps working.
from .mesh_excitation import MeshExcitation  # noqa: F401
from .parts import _tooth_tuple, _tooth_value  # noqa: F401
from .ranges import (BASE_RADIUS_WHY, HALF_BACKLASH_WHY, INERTIA_WHY, MAX_BASE_RADIUS_M,  # noqa: F401
                     MAX_HALF_BACKLASH_M, MAX_SHAFT_STIFFNESS, MIN_INERTIA_KGM2, SHAFT_STIFFNESS_WHY,
                     check_tooth_ratio)
from .structure import _apart_from, _independent_rows, _null_space, _pseudo_rows, _static_signs  # noqa: F401

_f = _as_array          # the old name here of jaxgear.model.leaves._as_array

#: True while :func:`paper_graph` converts a Drivetrain: a view of an object that was
#: checked where it arrived, which the analyses may have moved on purpose (the steady
#: coast-flank start of a regen-to-drive transient), so the motor-load check is not
#: repeated; :func:`jaxgear.model.validation.validate` of the graph still runs it.
_CONVERTING = contextvars.ContextVar("jaxgear_converting_paper_graph", default=False)


class GearTrain(eqx.Module):
    """A drivetrain as a graph of bodies, shafts and meshes.

    Attributes:
        bodies: tuple of :class:`Body`.
        meshes: tuple of :class:`Mesh`.
        shafts: tuple of :class:`Shaft`: between bodies, to ``"ground"`` (the load end:
            general model only) or to ``"housing"`` (a support: both models).
        motor: :class:`jaxgear.Motor` (mean torque, ripple at order ze, reversal).
        motor_body: name of the body the motor drives (static).
        load_body: body that takes the balanced mean output torque in the drive-mode
            model (static); None when only a shaft to ground carries the load.
        alpha: Rayleigh mass-proportional damping (1/s).
        beta: Rayleigh stiffness-proportional damping (s): mesh damper
            ``c_j = beta kbar_j`` in contact, shaft damper ``beta k`` unless given.
        name: a label for reports (static).

    Building checks the motor's mean torques against the meshes
    (:func:`jaxgear.model.motor.check_motor_loads`, with the static forces of
    :meth:`mean_mesh_forces`): within 0.5x-2x the ``load`` of each mesh whose
    excitation gives one, and no static deflection ``Fbar_j / kbar_j`` above 100 um
    (docs/model.md, Validity ranges).
    """

    bodies: tuple
    meshes: tuple
    shafts: tuple
    motor: Motor
    motor_body: str = eqx.field(static=True)
    load_body: str | None = eqx.field(static=True)
    alpha: float
    beta: float
    name: str = eqx.field(static=True)
    structure: _Structure

    def __init__(self, bodies, meshes, shafts, motor, motor_body, load_body=None, alpha=0.0,
                 beta=0.0, name="gear train", structure=None):
        self.bodies = tuple(bodies)
        self.meshes = tuple(meshes)
        self.shafts = tuple(shafts)
        self.motor = motor
        self.motor_body = motor_body
        self.load_body = load_body
        self.alpha = _leaf(alpha)
        self.beta = _leaf(beta)
        self.name = name
        self.structure = _analyse(self) if structure is None else structure

    def __check_init__(self):
        check_nonnegative("damping.alpha", self.alpha, "1/s")
        check_nonnegative("damping.beta", self.beta, "s")
        if self.meshes and not _CONVERTING.get():
            unit = _unit_mesh_forces(self)
            if unit is not None:
                check_motor_loads(self.motor, unit, [(f"mesh.{m.name}", m.excitation) for m in self.meshes])

    # ---- names and lookups ----------------------------------------------------------
    @property
    def body_names(self):
        return tuple(b.name for b in self.bodies)

    @property
    def mesh_names(self):
        return tuple(m.name for m in self.meshes)

    @property
    def shaft_names(self):
        return tuple(s.name for s in self.shafts)

    def shafts_for(self, grounded: bool):
        """The shafts of the model: all of them (general model), or all but those to
        ``"ground"`` (drive-mode model: the balanced load replaces the load path; the
        supports to ``"housing"`` stay)."""
        return tuple(s for s in self.shafts if grounded or not s.to_ground)

    def coordinate_names(self, grounded: bool):
        """Names of the output coordinates: mesh deflections (m), then shaft twists (rad)."""
        return self.mesh_names + tuple(s.name for s in self.shafts_for(grounded))

    def mesh_labels(self, symbol: str = "q") -> tuple[str, ...]:
        """Label of ``symbol`` (q deflection, F force, ...) for each mesh, as the CLI's CSV
        and JSON columns and the plots name it: :func:`mesh_labels` of :attr:`mesh_names`
        (``q1, q2`` for the paper's meshes m1, m2; ``q_NAME`` for other names)."""
        return mesh_labels(self.mesh_names, symbol)

    def coordinate_labels(self, grounded: bool) -> tuple[str, ...]:
        """Labels of the output coordinates (:meth:`coordinate_names`): the meshes'
        deflections by :meth:`mesh_labels` (q1, q2 or q_NAME), then the shafts by name."""
        return self.mesh_labels("q") + tuple(s.name for s in self.shafts_for(grounded))

    @property
    def load_shaft(self) -> str | None:
        """The shaft that carries the load to ground (the vehicle): the driveline.

        Among the shafts to ground, the one on the [load] body; else the one whose body
        turns slowest with the motor (the output of a reduction); the first of equals.
        None when no shaft goes to ground. The transient's driveline twist xi is this
        shaft's twist (the paper's shaft "driveline", g4 to the vehicle)."""
        grounds = [s for s in self.shafts if s.bodies[1] == GROUND]
        if not grounds:
            return None
        on_load = [s for s in grounds if s.bodies[0] == self.load_body]
        if on_load:
            return on_load[0].name
        return min(grounds, key=lambda s: abs(self.speed_ratio(s.bodies[0]))).name

    def has_ground_shaft(self) -> bool:
        """True when a shaft goes to ``"ground"`` (the general model's load path; a support
        to ``"housing"`` is not one)."""
        return any(s.to_ground for s in self.shafts)

    # ---- quantities the analyses use ------------------------------------------------
    @property
    def excitations(self):
        return tuple(m.excitation for m in self.meshes)

    @property
    def half_backlash(self):
        """b_j (m), one per mesh."""
        b = [m.half_backlash for m in self.meshes]
        if _traced(b):
            return jnp.stack([_as_array(v) for v in b])
        return _as_array(np.array([np.asarray(v, dtype=np.float64) for v in b]))   # no program dispatched

    @property
    def kbar(self):
        """Mean mesh stiffnesses kbar_j (N/m)."""
        return jnp.stack([_as_array(m.excitation.kbar) for m in self.meshes])

    @property
    def dbar(self):
        """Mean loaded static deflections dbar_j (m)."""
        return jnp.stack([_as_array(m.excitation.dbar) for m in self.meshes])

    @property
    def mesh_orders(self):
        """Mesh frequency per motor revolution, one per mesh (floats)."""
        return tuple(float(o) for o in self.structure.orders)

    @property
    def exact_mesh_orders(self) -> tuple:
        """Each mesh's tooth order per motor revolution as an exact fraction (the coupled
        train offers the same)."""
        return tuple(self.structure.orders)

    def fundamental_order(self, ze=None) -> Fraction:
        """w_f / w_motor = GCD of every mesh order and Ze over the rationals (docs/model.md 8)."""
        ze = float(np.asarray(self.motor.ze if ze is None else ze))
        return rational_gcd(list(self.exact_mesh_orders) + [Fraction(ze).limit_denominator(1000)])

    def speed_ratio(self, body: str) -> float:
        """Nominal speed of ``body`` per unit motor speed (signed in the body's own sense)."""
        return self.structure.speed[self.structure.bodies.index(body)]

    def inertias(self):
        """Inertia of each moving body (kg m^2), planets' orbital mass added to carriers."""
        extra = {b.name: 0.0 for b in self.bodies}
        masses = {b.name: b.mass for b in self.bodies}
        seen = set()
        for m in self.meshes:
            if m.carrier is not None and m.carrier not in HELD:
                planet = m.bodies[1]
                if planet in seen or planet in HELD:
                    continue
                seen.add(planet)
                extra[m.carrier] = extra[m.carrier] + masses[planet] * m.carrier_radius ** 2
        return jnp.stack([_as_array(b.inertia) + extra[b.name] for b in self.bodies])

    def rows(self, grounded: bool):
        """Rows of the linear functionals: mesh deflections (m) then shaft twists (rad).

        Returns an array (meshes + shafts, bodies): ``[q; twist] = R phi``.
        """
        idx = {n: i for i, n in enumerate(self.body_names)}
        nb = len(self.bodies)
        out = []
        for m, sign in zip(self.meshes, self.structure.orientation):
            row = [0.0 * m.base_radius[0]] * nb
            for i, v in _mesh_terms(m, m.base_radius, m.carrier_radius * jnp.cos(m.pressure_angle)):
                if i not in HELD:
                    row[idx[i]] = row[idx[i]] + sign * v
            out.append(jnp.stack([_as_array(r) for r in row]))
        for s in self.shafts_for(grounded):
            row = np.zeros(nb)
            for b, v in _shaft_terms(s):
                row[idx[b]] = v
            out.append(jnp.asarray(row))
        return jnp.stack(out)

    def shaft_stiffness(self, grounded: bool):
        sh = self.shafts_for(grounded)
        return jnp.stack([_as_array(s.stiffness) for s in sh]) if sh else jnp.zeros(0)

    def shaft_damping(self, grounded: bool):
        sh = self.shafts_for(grounded)
        if not sh:
            return jnp.zeros(0)
        return jnp.stack([self.beta * _as_array(s.stiffness) if s.damping is None else _as_array(s.damping)
                          for s in sh])

    def output_torque(self, torque=None):
        """Balanced mean torque on the load body (N m): ``T u_motor / u_load``, power balance."""
        if self.load_body is None:
            raise ParameterError(f"{self.name}: no [load] body: the drive-mode model needs one"
                                 " (use the general model, where a shaft to ground carries the load)")
        t = self.motor.torque if torque is None else torque
        return t / self.speed_ratio(self.load_body)

    def mean_mesh_forces(self, torque=None, grounded: bool | None = None):
        """Static mesh forces Fbar_j (N) at the mean motor torque (all meshes in contact).

        Linear in the torque; statically determinate trains give the torque balance
        (``T/r1``, ``T r2/(r1 r3)`` for the paper's train), planetary stages share the
        load by their mean stiffnesses.
        """
        t = self.motor.torque if torque is None else torque
        if grounded is None:
            grounded = self.load_body is None
        return static_forces(self, grounded, t)[: len(self.meshes)]

    def excitation_loads(self):
        """Mesh force (N) at which each mesh's series hold (``MeshExcitation.load``)."""
        need = any(m.excitation.load is None for m in self.meshes)
        drive = self.mean_mesh_forces() if need else None
        return jnp.stack([drive[j] if m.excitation.load is None else _as_array(m.excitation.load)
                          for j, m in enumerate(self.meshes)])


def _unit_mesh_forces(train: GearTrain):
    """Static mesh forces per N m of mean motor torque (N per N m), in numpy, or None
    when a leaf they need is a tracer.

    The same statics as :meth:`GearTrain.mean_mesh_forces` (all meshes in contact with
    their mean stiffness; drive-mode model when the train has a load body, else the
    shafts to ground carry the load), solved as ``R^T diag(k) R phi = f`` without JAX
    so that building a train stays cheap. Positive on each mesh's oriented flank.
    """
    grounded = train.load_body is None
    idx = {n: i for i, n in enumerate(train.body_names)}
    nb = len(idx)
    rows, k = [], []
    for m, sign in zip(train.meshes, train.structure.orientation):
        r, kb = _concrete(m.base_radius), _concrete(m.excitation.kbar)
        rc, a = _concrete(m.carrier_radius), _concrete(m.pressure_angle)
        if r is None or kb is None or rc is None or a is None:
            return None
        row = np.zeros(nb)
        for b, v in _mesh_terms(m, r, float(rc) * np.cos(float(a))):
            if b not in HELD:
                row[idx[b]] += sign * v
        rows.append(row)
        k.append(float(kb))
    for s in train.shafts_for(grounded):
        ks = _concrete(s.stiffness)
        if ks is None:
            return None
        row = np.zeros(nb)
        for b, v in _shaft_terms(s):
            row[idx[b]] = v
        rows.append(row)
        k.append(float(ks))
    rmat, k = np.array(rows).reshape(-1, nb), np.array(k)
    if not (np.all(np.isfinite(rmat)) and np.all(np.isfinite(k)) and np.all(k > 0)):
        return None                         # the parts' own checks name the bad value
    f = np.zeros(nb)
    f[idx[train.motor_body]] = 1.0
    if not grounded:
        f[idx[train.load_body]] -= 1.0 / train.speed_ratio(train.load_body)
    phi = np.linalg.lstsq(rmat.T @ (k[:, None] * rmat), f, rcond=None)[0]
    return (k * (rmat @ phi))[: len(train.meshes)]


def mesh_labels(names, symbol: str = "q") -> tuple[str, ...]:
    """Label of quantity ``symbol`` of each mesh, from the mesh names in order.

    Meshes named ``m1, m2, ...`` in order (the paper's train, docs/model.md 2, and the
    worked examples) keep the paper's symbols ``q1, q2`` (``F1, F2`` for ``symbol="F"``);
    any other set of names gives ``q_NAME``, as the shafts are named by theirs
    (``twist_NAME``). One rule for every CSV and JSON column the command line writes
    and the plots: ``up_rms_q1_um`` on the paper's train, ``up_rms_q_stage.sp1_um`` on a
    planetary stage.

    Args:
        names: the mesh names, in the train's order (:attr:`GearTrain.mesh_names`, or the
            first entries of :attr:`jaxgear.TimeHistory.names`).
        symbol: the quantity's symbol ("q", "F", "rel", "rms_q", ...).

    Returns:
        One label per mesh.
    """
    names = tuple(names)
    if names == tuple(f"m{j}" for j in range(1, len(names) + 1)):
        return tuple(f"{symbol}{j}" for j in range(1, len(names) + 1))
    return tuple(f"{symbol}_{n}" for n in names)


# ---- the paper's train as a graph ----------------------------------------------------------
#: Body, mesh and shaft names of the paper's train (Fig. 1): motor + g1, countershaft
#: g2 + g3 (one body), output gear g4, driveline shaft from g4 to the vehicle.
PAPER_BODIES = ("g1", "g23", "g4")
PAPER_MESHES = ("m1", "m2")
PAPER_SHAFT = "driveline"

_PAPER_STRUCTURES: dict = {}


def paper_graph(system) -> GearTrain:
    """The paper's :class:`jaxgear.Drivetrain` as a :class:`GearTrain` (docs/model.md 1).

    Bodies g1 (I1), g23 (I23), g4 (I4); meshes m1 = g1-g23 (r1, r2, b1) and
    m2 = g23-g4 (r3, r4, b2); shaft "driveline" from g4 to ground (kt, damping
    ``beta kt``); motor on g1, balanced load on g4. Every leaf of ``system`` maps to
    a leaf of the graph, so gradients pass through; works under ``jit``. The
    conversion does not repeat the motor-load check of ``Drivetrain`` (see
    ``_CONVERTING``); ``validate(paper_graph(system))`` does.
    """
    r, hb = system.radii, system.half_backlash
    if not _traced((r, hb)):
        r, hb = np.asarray(r), np.asarray(hb)       # host slices: no program dispatched
    z = system.teeth
    bodies = (Body("g1", system.I1), Body("g23", system.I23), Body("g4", system.I4))
    meshes = (Mesh("m1", ("g1", "g23"), (z[0], z[1]), r[0:2], hb[0], system.meshes[0]),
              Mesh("m2", ("g23", "g4"), (z[2], z[3]), r[2:4], hb[1], system.meshes[1]))
    shafts = (Shaft(PAPER_SHAFT, ("g4", GROUND), system.kt),)
    structure = _PAPER_STRUCTURES.get(z)
    token = _CONVERTING.set(True)
    try:
        train = GearTrain(bodies, meshes, shafts, system.motor, "g1", "g4", system.alpha, system.beta,
                          name="paper train", structure=structure)
    finally:
        _CONVERTING.reset(token)
    _PAPER_STRUCTURES.setdefault(z, train.structure)
    return train


def as_train(system) -> GearTrain:
    """``system`` as a :class:`GearTrain` (the paper's Drivetrain is converted); a coupled
    train (:class:`jaxgear.model.coupled.CoupledTrain`) is returned as it is: it offers
    the same interface to the analyses of the torsional form (docs/coupled.md, section 8)."""
    if isinstance(system, (GearTrain, CoupledTrain)):
        return system
    if isinstance(system, Drivetrain):
        return paper_graph(system)
    raise TypeError(f"expected a GearTrain or Drivetrain, got {type(system).__name__}")
