"""Drivetrains as graphs of bodies, shafts and gear meshes (docs/model.md, sections 1-3).

A :class:`GearTrain` is a set of rigid **bodies** (inertia about the axis), torsional
**shafts** (stiffness and damping between two bodies, or between a body and
``"ground"``), gear **meshes** between two bodies, a **motor** torque on one body and
an optional **load** body that takes the balanced mean output torque (the drive-mode
model). Planetary stages (Lin & Parker 1999, purely rotational) are meshes whose planet
is carried by a carrier body: the carrier's rotation enters the mesh deflection
through the carrier radius and the pressure angle.

Conventions (SI units: kg m^2, kg, m, N/m, N m/rad, rad):

* Each body's vibratory rotation ``phi_i`` (rad) is measured positive in the sense the
  mesh definitions give it: for a plain mesh ``q = r_a phi_a - r_b phi_b`` (driver a,
  driven b, each positive in its own direction of motion, paper Eq. 5); for a planet
  mesh (Lin & Parker) all members of the stage are positive in one absolute sense and

      sun-planet (external):  q = r_s phi_s + r_p phi_p - r_c cos(alpha) phi_c
      ring-planet (internal): q = r_r phi_r - r_p phi_p - r_c cos(alpha) phi_c

  with ``r_c cos(alpha) = r_s + r_p`` (external) or ``r_r - r_p`` (internal).
* A shaft's twist is ``phi_a - phi_b`` (``phi_a`` for a shaft to ground).
* Every mesh is oriented so that its mean load is positive: if the static analysis
  at a positive motor torque puts a mesh on the negative flank, its deflection is
  taken with the opposite sign (``Mesh`` rows of :meth:`GearTrain.rows` carry the
  sign). Drive-flank contact is then ``q > b`` for every mesh.

The structure (which bodies move, the speed ratios, mesh orders, orientation and the
independent coordinates) depends on the tooth counts and the topology only, so it is
computed once, in numpy, from static fields; the leaves (inertias, radii, stiffnesses,
excitations) stay differentiable.
"""

from __future__ import annotations

import contextvars
from fractions import Fraction
from math import gcd

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import (ParameterError, _concrete, check_finite, check_nonnegative, check_plausible,
                       check_positive)
from .params import (BASE_RADIUS_WHY, HALF_BACKLASH_WHY, INERTIA_WHY, MAX_BASE_RADIUS_M, MAX_HALF_BACKLASH_M,
                     MAX_SHAFT_STIFFNESS, MIN_INERTIA_KGM2, SHAFT_STIFFNESS_WHY, MeshExcitation, Motor, _leaf,
                     check_motor_loads, check_tooth_ratio)

GROUND = "ground"

#: True while :func:`paper_graph` converts a Drivetrain: a view of an object that was
#: checked where it arrived, which the analyses may have moved on purpose (the steady
#: coast-flank start of a regen-to-drive transient), so the motor-load check is not
#: repeated; :func:`jaxgear.model.params.validate` of the graph still runs it.
_CONVERTING = contextvars.ContextVar("jaxgear_converting_paper_graph", default=False)


def _f(x):
    return jnp.asarray(x, dtype=float)


def _tooth_value(v):
    """A hashable copy of one tooth-table value: float, tuple of floats or string."""
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)) or getattr(v, "ndim", 0) > 0:
        return tuple(float(x) for x in np.asarray(v, dtype=float).ravel())
    return float(v)


def _tooth_tuple(table):
    """Converter of :attr:`Mesh.tooth`: None, or a dict / pairs -> tuple of (key, value)."""
    if table is None:
        return None
    items = table.items() if isinstance(table, dict) else table
    try:
        return tuple((str(k), _tooth_value(v)) for k, v in items)
    except (TypeError, ValueError) as err:
        raise ParameterError(f"mesh tooth table {table!r}: need (key, value) pairs with numbers,"
                             f" lists of numbers or strings as values ({err})") from None


class Body(eqx.Module):
    """A rigid body turning about its axis.

    Attributes:
        name: unique name (static).
        inertia: polar moment of inertia about the axis (kg m^2).
        mass: mass (kg); only used for planets, whose orbit adds ``mass r_c^2`` to
            their carrier's inertia.
    """

    name: str = eqx.field(static=True)
    # numbers become array leaves (jaxgear.model.params._leaf): a float field is static under
    # jit, and trains differing only in a value would compile every integrator again
    inertia: float = eqx.field(converter=_leaf)
    mass: float = eqx.field(default=0.0, converter=_leaf)

    def __check_init__(self):
        check_positive(f"body.{self.name}.inertia", self.inertia, "kg m^2")
        check_plausible(f"body.{self.name}.inertia", self.inertia, MIN_INERTIA_KGM2, np.inf, "kg m^2",
                        INERTIA_WHY)
        check_nonnegative(f"body.{self.name}.mass", self.mass, "kg")


class Shaft(eqx.Module):
    """A torsional spring-damper between two bodies, or a body and ``"ground"``.

    Attributes:
        name: unique name (static).
        bodies: (a, b) body names (static); b may be ``"ground"``.
        stiffness: torsional stiffness (N m/rad).
        damping: torsional damping (N m s/rad); None: Rayleigh ``beta * stiffness``.
    """

    name: str = eqx.field(static=True)
    bodies: tuple = eqx.field(static=True)
    stiffness: float = eqx.field(converter=_leaf)
    damping: float | None = eqx.field(default=None, converter=_leaf)

    def __check_init__(self):
        check_positive(f"shaft.{self.name}.stiffness", self.stiffness, "N m/rad")
        check_plausible(f"shaft.{self.name}.stiffness", self.stiffness, 0.0, MAX_SHAFT_STIFFNESS, "N m/rad",
                        SHAFT_STIFFNESS_WHY)
        if self.damping is not None:
            check_nonnegative(f"shaft.{self.name}.damping", self.damping, "N m s/rad")
        if len(self.bodies) != 2 or self.bodies[0] == self.bodies[1]:
            raise ParameterError(f"shaft.{self.name}.bodies = {list(self.bodies)}: need two different bodies")
        if self.bodies[0] == GROUND:
            raise ParameterError(f"shaft.{self.name}.bodies = {list(self.bodies)}: put 'ground' second")


class Mesh(eqx.Module):
    """A gear mesh between a driver and a driven body (paper Eqs. 3-4).

    Attributes:
        name: unique name (static).
        bodies: (driver, driven) body names (static). For a planet mesh: (sun or ring,
            planet); either may be ``"ground"`` (a held member).
        teeth: (Z_a, Z_b) tooth counts (static).
        base_radius: base radii (r_a, r_b) (m), shape (2,).
        half_backlash: half of the total backlash along the line of action, b (m).
        excitation: stiffness, loaded static TE and unloaded TE series,
            :class:`jaxgear.MeshExcitation`.
        carrier: name of the carrier body of a planet mesh (static); None for a
            fixed-axis mesh. May be ``"ground"`` (carrier held).
        carrier_radius: radius of the planet centres r_c (m); planet meshes only.
        pressure_angle: operating transverse pressure angle alpha (rad); planet meshes.
        internal: True for a ring (internal gear) mesh (static).
        phase: mesh phase gamma as a fraction of one mesh period: the excitation is
            evaluated at the mesh angle ``w_m t - 2 pi gamma`` (Parker & Lin 2004).
        tooth: the mesh's tooth table (static), or None: a tuple of (key, value) pairs
            as the ``[mesh.tooth]`` table of a graph file holds it (a dict is converted;
            values are floats, tuples of floats (pinion, gear) or strings). SI keys:
            ``module_m``, ``pressure_angle_rad``, ``helix_angle_rad``, ``tip_radius_m``,
            ``root_radius_m``, ``tooth_thickness_m``, ``face_width_m``,
            ``center_distance_m``, ``bore_radius_m``, ``young_pa``, ``poisson``,
            ``stiffness_scale`` (the geometry and material of
            :class:`jaxgear.contact.ltca.GearPair`; the teeth are :attr:`teeth`) and the
            micro-geometry ``profile_crown_m``, ``lead_crown_m``, ``tip_relief_m``,
            ``tip_relief_length_m``, ``tip_relief_shape`` (of
            :class:`jaxgear.contact.ltca.Modifications`). The dynamics do not read it: the
            tooth contact model does (:func:`jaxgear.contact.tooth_tables.mesh_pairs`
            builds each mesh's GearPair and Modifications from it, for
            :func:`jaxgear.contact.ltca.with_ltca_excitations`); the full schema is
            :data:`jaxgear.config.TOOTH_KEYS`. When it has ``module_m`` and
            ``pressure_angle_rad`` its base radii ``module_m Z cos(pressure_angle_rad) / 2``
            must equal :attr:`base_radius` to 1e-4 relative. Its (pinion, gear) pairs
            follow :attr:`bodies`: [ring, planet] on an internal mesh, whose ring tip
            radius is the inner one (the contact model's internal pair).
    """

    name: str = eqx.field(static=True)
    bodies: tuple = eqx.field(static=True)
    teeth: tuple = eqx.field(static=True)
    base_radius: jnp.ndarray
    half_backlash: float = eqx.field(converter=_leaf)
    excitation: MeshExcitation
    carrier: str | None = eqx.field(static=True, default=None)
    carrier_radius: float = eqx.field(default=0.0, converter=_leaf)
    pressure_angle: float = eqx.field(default=0.0, converter=_leaf)
    internal: bool = eqx.field(static=True, default=False)
    phase: float = eqx.field(default=0.0, converter=_leaf)
    tooth: tuple | None = eqx.field(static=True, default=None, converter=_tooth_tuple)

    @property
    def tooth_table(self) -> dict | None:
        """:attr:`tooth` as a dict (key -> value), or None when the mesh has none."""
        return None if self.tooth is None else dict(self.tooth)

    def __check_init__(self):
        p = f"mesh.{self.name}"
        if len(self.bodies) != 2 or self.bodies[0] == self.bodies[1]:
            raise ParameterError(f"{p}.bodies = {list(self.bodies)}: need a driver and a driven body")
        if len(self.teeth) != 2 or min(self.teeth) <= 0:
            raise ParameterError(f"{p}.teeth = {list(self.teeth)}: need two positive tooth counts")
        if np.shape(self.base_radius) != (2,):
            raise ParameterError(f"{p}.base_radius_m: need two radii, got shape {np.shape(self.base_radius)}")
        check_positive(f"{p}.base_radius_m", self.base_radius, "m")
        check_plausible(f"{p}.base_radius_m", self.base_radius, 0.0, MAX_BASE_RADIUS_M, "m", BASE_RADIUS_WHY)
        check_tooth_ratio(p, self.teeth, self.base_radius)
        if self.tooth is not None:
            self._check_tooth(p)
        check_positive(f"{p}.half_backlash", self.half_backlash, "m")
        check_plausible(f"{p}.half_backlash", self.half_backlash, 0.0, MAX_HALF_BACKLASH_M, "m",
                        HALF_BACKLASH_WHY)
        check_finite(f"{p}.phase", self.phase)
        if self.carrier is not None:
            check_positive(f"{p}.carrier_radius_m", self.carrier_radius, "m")
            check_plausible(f"{p}.carrier_radius_m", self.carrier_radius, 0.0, MAX_BASE_RADIUS_M, "m",
                            BASE_RADIUS_WHY)
            check_finite(f"{p}.pressure_angle_rad", self.pressure_angle, "rad")
            r = _concrete(self.base_radius)
            rc, a = _concrete(self.carrier_radius), _concrete(self.pressure_angle)
            if r is not None and rc is not None and a is not None:
                want = r[0] - r[1] if self.internal else r[0] + r[1]
                got = float(rc) * np.cos(float(a))
                if abs(got - want) > 1e-3 * want:
                    raise ParameterError(
                        f"{p}: carrier_radius_m cos(pressure_angle_rad) = {got:.6g} m must equal"
                        f" {'r_ring - r_planet' if self.internal else 'r_sun + r_planet'} = {want:.6g} m"
                        " (base radii); check the geometry")
        elif self.internal:
            raise ParameterError(f"{p}.internal = true needs a carrier (a planet mesh)")

    def _check_tooth(self, p: str) -> None:
        """The tooth table against the mesh: base radii consistent."""
        table = dict(self.tooth)
        m, a = table.get("module_m"), table.get("pressure_angle_rad")
        r = _concrete(self.base_radius)
        if not isinstance(m, float) or not isinstance(a, float) or r is None or np.shape(r) != (2,):
            return
        want = m * np.asarray(self.teeth, dtype=float) * np.cos(a) / 2
        if np.any(np.abs(want - r) > 1e-4 * np.abs(r)):
            raise ParameterError(
                f"{p}.tooth: base radii module_m Z cos(pressure_angle_rad) / 2 ="
                f" [{want[0]:.7g}, {want[1]:.7g}] m (module_m = {m:.7g} m, pressure_angle_rad ="
                f" {a:.7g} rad, teeth = {list(self.teeth)}) do not match {p}.base_radius_m ="
                f" [{float(r[0]):.7g}, {float(r[1]):.7g}] m (need 1e-4 relative)")


class _Structure(eqx.Module):
    """Static structure of a train: computed from topology and tooth counts only."""

    bodies: tuple = eqx.field(static=True)        # names of the moving bodies
    speed: tuple = eqx.field(static=True)         # nominal speed of each body / motor speed
    orientation: tuple = eqx.field(static=True)   # +1/-1 per mesh
    orders: tuple = eqx.field(static=True)        # mesh orders (Fraction) per motor revolution
    rows_free: tuple = eqx.field(static=True)     # independent rows, drive-mode model
    rows_grounded: tuple = eqx.field(static=True)  # independent rows, general model


class GearTrain(eqx.Module):
    """A drivetrain as a graph of bodies, shafts and meshes.

    Attributes:
        bodies: tuple of :class:`Body`.
        meshes: tuple of :class:`Mesh`.
        shafts: tuple of :class:`Shaft`.
        motor: :class:`jaxgear.Motor` (mean torque, ripple at order ze, reversal).
        motor_body: name of the body the motor drives (static).
        load_body: body that takes the balanced mean output torque in the drive-mode
            model (static); None when only a shaft to ground carries the load.
        alpha: Rayleigh mass-proportional damping (1/s).
        beta: Rayleigh stiffness-proportional damping (s): mesh damper
            ``c_j = beta kbar_j`` in contact, shaft damper ``beta k`` unless given.
        name: a label for reports (static).

    Building checks the motor's mean torques against the meshes
    (:func:`jaxgear.model.params.check_motor_loads`, with the static forces of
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
        """The shafts of the model: all of them (general model) or those between bodies."""
        return tuple(s for s in self.shafts if grounded or s.bodies[1] != GROUND)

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
        return any(s.bodies[1] == GROUND for s in self.shafts)

    # ---- quantities the analyses use ------------------------------------------------
    @property
    def excitations(self):
        return tuple(m.excitation for m in self.meshes)

    @property
    def half_backlash(self):
        """b_j (m), one per mesh."""
        return jnp.stack([_f(m.half_backlash) for m in self.meshes])

    @property
    def kbar(self):
        """Mean mesh stiffnesses kbar_j (N/m)."""
        return jnp.stack([_f(m.excitation.kbar) for m in self.meshes])

    @property
    def dbar(self):
        """Mean loaded static deflections dbar_j (m)."""
        return jnp.stack([_f(m.excitation.dbar) for m in self.meshes])

    @property
    def mesh_orders(self):
        """Mesh frequency per motor revolution, one per mesh (floats)."""
        return tuple(float(o) for o in self.structure.orders)

    def fundamental_order(self, ze=None) -> Fraction:
        """w_f / w_motor = GCD of every mesh order and Ze over the rationals (docs/model.md 8)."""
        ze = float(np.asarray(self.motor.ze if ze is None else ze))
        return rational_gcd(list(self.structure.orders) + [Fraction(ze).limit_denominator(1000)])

    def speed_ratio(self, body: str) -> float:
        """Nominal speed of ``body`` per unit motor speed (signed in the body's own sense)."""
        return self.structure.speed[self.structure.bodies.index(body)]

    def inertias(self):
        """Inertia of each moving body (kg m^2), planets' orbital mass added to carriers."""
        extra = {b.name: 0.0 for b in self.bodies}
        masses = {b.name: b.mass for b in self.bodies}
        seen = set()
        for m in self.meshes:
            if m.carrier is not None and m.carrier != GROUND:
                planet = m.bodies[1]
                if planet in seen or planet == GROUND:
                    continue
                seen.add(planet)
                extra[m.carrier] = extra[m.carrier] + masses[planet] * m.carrier_radius ** 2
        return jnp.stack([_f(b.inertia) + extra[b.name] for b in self.bodies])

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
                if i != GROUND:
                    row[idx[i]] = row[idx[i]] + sign * v
            out.append(jnp.stack([_f(r) for r in row]))
        for s in self.shafts_for(grounded):
            row = np.zeros(nb)
            row[idx[s.bodies[0]]] = 1.0
            if s.bodies[1] != GROUND:
                row[idx[s.bodies[1]]] = -1.0
            out.append(jnp.asarray(row))
        return jnp.stack(out)

    def shaft_stiffness(self, grounded: bool):
        sh = self.shafts_for(grounded)
        return jnp.stack([_f(s.stiffness) for s in sh]) if sh else jnp.zeros(0)

    def shaft_damping(self, grounded: bool):
        sh = self.shafts_for(grounded)
        if not sh:
            return jnp.zeros(0)
        return jnp.stack([self.beta * _f(s.stiffness) if s.damping is None else _f(s.damping)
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
        from .linear_form import static_forces

        return static_forces(self, grounded, t)[: len(self.meshes)]

    def excitation_loads(self):
        """Mesh force (N) at which each mesh's series hold (``MeshExcitation.load``)."""
        need = any(m.excitation.load is None for m in self.meshes)
        drive = self.mean_mesh_forces() if need else None
        return jnp.stack([drive[j] if m.excitation.load is None else _f(m.excitation.load)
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
            if b != GROUND:
                row[idx[b]] += sign * v
        rows.append(row)
        k.append(float(kb))
    for s in train.shafts_for(grounded):
        ks = _concrete(s.stiffness)
        if ks is None:
            return None
        row = np.zeros(nb)
        row[idx[s.bodies[0]]] = 1.0
        if s.bodies[1] != GROUND:
            row[idx[s.bodies[1]]] = -1.0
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


def _mesh_terms(m: Mesh, r, rc_cos):
    """(body, coefficient) pairs of a mesh deflection (before orientation).

    ``r`` = (r_a, r_b) base radii, ``rc_cos`` = r_c cos(alpha) of a planet mesh.
    """
    a, b = m.bodies
    if m.carrier is None:
        return [(a, r[0]), (b, -r[1])]
    return [(a, r[0]), (b, -r[1] if m.internal else r[1]), (m.carrier, -rc_cos)]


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


def rational_gcd(fracs) -> Fraction:
    """GCD of rationals: the largest g with every f / g an integer."""
    den = 1
    for f in fracs:
        den = den * f.denominator // gcd(den, f.denominator)
    g = 0
    for f in fracs:
        g = gcd(g, int(f * den))
    return Fraction(g, den)


# ---- structure ---------------------------------------------------------------------------
def _analyse(train: GearTrain) -> _Structure:
    """Check the graph and compute its static structure (ParameterError on a bad graph)."""
    names = [b.name for b in train.bodies]
    where = "gear train"
    for kind, items in (("body", train.bodies), ("mesh", train.meshes), ("shaft", train.shafts)):
        seen = set()
        for it in items:
            if it.name in seen:
                raise ParameterError(f"{kind} name {it.name!r} is used twice")
            if it.name == GROUND:
                raise ParameterError(f"{kind} name 'ground' is reserved for the fixed frame")
            seen.add(it.name)
    if not train.bodies:
        raise ParameterError(f"{where}: no [[body]]")
    if not train.meshes and not train.shafts:
        raise ParameterError(f"{where}: no [[mesh]] or [[shaft]] joins the bodies")
    known = set(names) | {GROUND}
    for m in train.meshes:
        for b in m.bodies + ((m.carrier,) if m.carrier is not None else ()):
            if b not in known:
                raise ParameterError(f"mesh.{m.name}: unknown body {b!r} (bodies: {', '.join(names)})")
    for s in train.shafts:
        for b in s.bodies:
            if b not in known:
                raise ParameterError(f"shaft.{s.name}: unknown body {b!r} (bodies: {', '.join(names)})")
    if train.motor_body not in names:
        raise ParameterError(f"motor.body = {train.motor_body!r}: not a body (bodies: {', '.join(names)})")
    if train.load_body is not None and train.load_body not in names:
        raise ParameterError(f"load.body = {train.load_body!r}: not a body (bodies: {', '.join(names)})")
    if train.load_body is None and not any(s.bodies[1] == GROUND for s in train.shafts):
        raise ParameterError(f"{where}: nothing carries the load: give a [load] body or a shaft to ground")
    connected = set()
    for m in train.meshes:
        connected |= set(m.bodies) | ({m.carrier} if m.carrier else set())
    for s in train.shafts:
        connected |= set(s.bodies)
    for n in names:
        if n not in connected:
            raise ParameterError(f"body.{n}: connected to nothing (no mesh or shaft names it)")

    # kinematics from tooth counts: pseudo-radii proportional to Z
    nb = len(names)
    idx = {n: i for i, n in enumerate(names)}

    def pseudo(m):
        r = [float(m.teeth[0]), float(m.teeth[1])]
        return _mesh_terms(m, r, (r[0] - r[1]) if m.internal else (r[0] + r[1]))

    kin, joins = [], []
    for m in train.meshes:
        row = np.zeros(nb)
        for b, v in pseudo(m):
            if b != GROUND:
                row[idx[b]] += v
        kin.append(row)
        joins.append(f"mesh.{m.name}")
    for s in train.shafts:
        if s.bodies[1] != GROUND:
            row = np.zeros(nb)
            row[idx[s.bodies[0]]], row[idx[s.bodies[1]]] = 1.0, -1.0
            kin.append(row)
            joins.append(f"shaft.{s.name}")
    kin = np.array(kin).reshape(-1, nb)
    null = _null_space(kin)
    if null.shape[1] == 0:
        # the first mesh or shaft (in file order) after which nothing can turn
        last = next(i for i in range(1, kin.shape[0] + 1) if _null_space(kin[:i]).shape[1] == 0)
        raise ParameterError(f"{where}: the train cannot turn: with {joins[last - 1]} its meshes and shafts"
                             " over-constrain the kinematics (check the tooth counts around each loop"
                             " and the bodies each mesh and shaft joins)")
    if null.shape[1] > 1:
        apart = _apart_from(train, train.motor_body)
        free = (f": bodies {', '.join(apart)} do not turn with the motor's body {train.motor_body!r}"
                " (join them to it by a mesh or shaft)" if apart else
                ": hold a member (name 'ground'), e.g. a planetary stage's ring or carrier")
        raise ParameterError(f"{where}: the train has {null.shape[1]} independent motions{free}; one"
                             " motion must remain")
    if abs(null[idx[train.motor_body], 0]) < 1e-9 * np.max(np.abs(null[:, 0])):
        held = [m.name for m in train.meshes if GROUND in m.bodies + (m.carrier,)]
        raise ParameterError(f"motor.body = {train.motor_body!r}: it cannot turn: the train's one motion"
                             " leaves the motor's body still"
                             + (f" (held through {', '.join(held)}, to ground)" if held else ""))
    u = null[:, 0] / null[idx[train.motor_body], 0]
    if train.load_body is not None and abs(u[idx[train.load_body]]) < 1e-12:
        raise ParameterError(f"load.body = {train.load_body!r}: it does not turn with the motor")
    speed = tuple(float(x) for x in u)

    def rel(b, carrier):
        ub = 0.0 if b == GROUND else u[idx[b]]
        uc = 0.0 if carrier in (None, GROUND) else u[idx[carrier]]
        return ub - uc

    orders = []
    for m in train.meshes:
        o = Fraction(m.teeth[0]) * Fraction(abs(rel(m.bodies[0], m.carrier))).limit_denominator(10 ** 6)
        if o == 0:
            o = Fraction(m.teeth[1]) * Fraction(abs(rel(m.bodies[1], m.carrier))).limit_denominator(10 ** 6)
        if o == 0:
            raise ParameterError(f"mesh.{m.name}: its gears do not turn relative to each other")
        orders.append(o)

    # orientation: the sign of each mesh's static force at a positive motor torque
    orient = _static_signs(train, kin, idx, pseudo)
    rows_free = _independent_rows(train, idx, pseudo, grounded=False)
    rows_grounded = _independent_rows(train, idx, pseudo, grounded=True)
    return _Structure(bodies=tuple(names), speed=speed, orientation=orient, orders=tuple(orders),
                      rows_free=rows_free, rows_grounded=rows_grounded)


def _apart_from(train, body: str) -> list:
    """The bodies no chain of meshes and shafts between bodies joins to ``body``."""
    links = {b.name: set() for b in train.bodies}
    for m in train.meshes:
        members = [b for b in m.bodies + ((m.carrier,) if m.carrier else ()) if b != GROUND]
        for a in members:
            links[a] |= set(members) - {a}
    for s in train.shafts:
        if s.bodies[1] != GROUND:
            links[s.bodies[0]].add(s.bodies[1])
            links[s.bodies[1]].add(s.bodies[0])
    seen, todo = {body}, [body]
    while todo:
        for b in links[todo.pop()] - seen:
            seen.add(b)
            todo.append(b)
    return [b.name for b in train.bodies if b.name not in seen]


def _null_space(a, rtol=1e-10):
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, s, vt = np.linalg.svd(a)
    tol = rtol * (s[0] if s.size else 1.0)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


def _pseudo_rows(train, idx, pseudo, grounded, signs=None):
    nb = len(idx)
    rows = []
    for j, m in enumerate(train.meshes):
        row = np.zeros(nb)
        for b, v in pseudo(m):
            if b != GROUND:
                row[idx[b]] += v
        rows.append(row * (1.0 if signs is None else signs[j]))
    for s in train.shafts:
        if grounded or s.bodies[1] != GROUND:
            row = np.zeros(nb)
            row[idx[s.bodies[0]]] = 1.0
            if s.bodies[1] != GROUND:
                row[idx[s.bodies[1]]] = -1.0
            rows.append(row)
    return np.array(rows).reshape(-1, nb)


def _independent_rows(train, idx, pseudo, grounded):
    """Greedy choice of linearly independent rows of [meshes; shafts] (indices)."""
    r = _pseudo_rows(train, idx, pseudo, grounded)
    chosen, basis = [], np.zeros((0, r.shape[1]))
    for i in range(r.shape[0]):
        trial = np.vstack([basis, r[i]])
        if np.linalg.matrix_rank(trial, tol=1e-9 * max(1.0, np.abs(trial).max())) > basis.shape[0]:
            chosen.append(i)
            basis = trial
    need = len(idx) - (0 if grounded else 1)
    if grounded and len(chosen) < need:
        if not train.has_ground_shaft():
            return tuple(chosen)          # the general model is unavailable; refused when used
        raise ParameterError("gear train: the general model leaves a free rotation; add a shaft to ground")
    return tuple(chosen)


def _static_signs(train, kin, idx, pseudo):
    """+1/-1 per mesh: the sign of its static force at a positive motor torque."""
    grounded = train.load_body is None
    r = _pseudo_rows(train, idx, pseudo, grounded)
    nb = len(idx)
    k = np.ones(r.shape[0])
    kmat = r.T @ (k[:, None] * r)
    f = np.zeros(nb)
    f[idx[train.motor_body]] = 1.0
    if not grounded:
        u = _null_space(kin)[:, 0]
        u = u / u[idx[train.motor_body]]
        f[idx[train.load_body]] -= 1.0 / u[idx[train.load_body]]
    phi = np.linalg.lstsq(kmat, f, rcond=None)[0]
    forces = k * (r @ phi)
    signs = []
    for j, m in enumerate(train.meshes):
        fj = forces[j]
        if abs(fj) < 1e-9 * max(1.0, np.abs(forces).max()):
            raise ParameterError(f"mesh.{m.name}: carries no mean load from the motor")
        signs.append(1.0 if fj > 0 else -1.0)
    return tuple(signs)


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
    r = system.radii
    hb = system.half_backlash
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
    """``system`` as a :class:`GearTrain` (the paper's Drivetrain is converted)."""
    if isinstance(system, GearTrain):
        return system
    from .params import Drivetrain

    if isinstance(system, Drivetrain):
        return paper_graph(system)
    raise TypeError(f"expected a GearTrain or Drivetrain, got {type(system).__name__}")
