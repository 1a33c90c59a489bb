"""The parts of a gear-train graph: rigid bodies, torsional shafts and gear meshes
(docs/model.md, sections 1-3), and the terms of a mesh's deflection.

Conventions (SI units: kg m^2, kg, m, N/m, N m/rad, rad):

* Each body's vibratory rotation ``phi_i`` (rad) is measured positive in the sense the
  mesh definitions give it: for a plain mesh ``q = r_a phi_a - r_b phi_b`` (driver a,
  driven b, each positive in its own direction of motion, paper Eq. 5); for a planet
  mesh (Lin & Parker) all members of the stage are positive in one absolute sense and

      sun-planet (external):  q = r_s phi_s + r_p phi_p - r_c cos(alpha) phi_c
      ring-planet (internal): q = r_r phi_r - r_p phi_p - r_c cos(alpha) phi_c

  with ``r_c cos(alpha) = r_s + r_p`` (external) or ``r_r - r_p`` (internal).
* A shaft's twist is ``phi_a - phi_b`` (``phi_a`` for a shaft to ``"ground"`` or
  ``"housing"``).

Two fixed references (docs/model.md 9, "Ground and housing"):

* :data:`GROUND` (``"ground"``): as a mesh member (a gear, a planetary stage's ring, sun
  or carrier) a member held rigidly; as the far end of a shaft, the load end of the
  general model (the vehicle, turning with the train at its nominal speed): it holds
  nothing still, and the drive-mode model drops the shaft, its balanced load torque on the
  [load] body taking the shaft's place.
* :data:`HOUSING` (``"housing"``): the stationary casing. As a mesh member the same as
  ``"ground"``, a member held rigidly; as the far end of a shaft, a support: the shaft holds
  its body at nominal speed zero (a kinematic constraint) and its stiffness and damping act
  on the body's vibratory rotation in both models (a ring gear on a torsional support, a
  torque arm).

:class:`jaxgear.model.graph.GearTrain` joins them into a train.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import (ParameterError, _concrete, check_finite, check_nonnegative, check_plausible,
                       check_positive)
from .leaves import _leaf
from .mesh_excitation import MeshExcitation
from .ranges import (BASE_RADIUS_WHY, HALF_BACKLASH_WHY, INERTIA_WHY, MAX_BASE_RADIUS_M, MAX_HALF_BACKLASH_M,
                     MAX_SHAFT_STIFFNESS, MIN_INERTIA_KGM2, SHAFT_STIFFNESS_WHY, check_tooth_ratio)

#: The load end of the general model (a shaft's far end) and a rigidly held mesh member.
GROUND = "ground"
#: The stationary casing: a shaft to it is a support (nominal speed zero, elastic in both
#: models); a mesh member named so is held rigidly, as with :data:`GROUND`.
HOUSING = "housing"
#: The names of the fixed frame: a mesh member named either turns neither nominally nor
#: in vibration; neither may name a body.
HELD = (GROUND, HOUSING)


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
    # numbers become array leaves (jaxgear.model.leaves._leaf): a float field is static under
    # jit, and trains differing only in a value would compile every integrator again
    inertia: float = eqx.field(converter=_leaf)
    mass: float = eqx.field(default=0.0, converter=_leaf)

    def __check_init__(self):
        check_positive(f"body.{self.name}.inertia", self.inertia, "kg m^2")
        check_plausible(f"body.{self.name}.inertia", self.inertia, MIN_INERTIA_KGM2, np.inf, "kg m^2",
                        INERTIA_WHY)
        check_nonnegative(f"body.{self.name}.mass", self.mass, "kg")


class Shaft(eqx.Module):
    """A torsional spring-damper between two bodies, or a body and ``"ground"`` or
    ``"housing"``.

    Attributes:
        name: unique name (static).
        bodies: (a, b) body names (static); b may be ``"ground"``: the load end (the
            vehicle) of the general model, dropped by the drive-mode model; or
            ``"housing"``: a support that holds a at nominal speed zero and acts on its
            vibration in both models (see the module doc).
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
        if self.bodies[0] in HELD:
            raise ParameterError(f"shaft.{self.name}.bodies = {list(self.bodies)}: put {self.bodies[0]!r}"
                                 " second")

    @property
    def to_ground(self) -> bool:
        """True for a shaft to ``"ground"``: the general model's load path."""
        return self.bodies[1] == GROUND

    @property
    def support(self) -> bool:
        """True for a shaft to ``"housing"``: a support of a body held at nominal speed zero."""
        return self.bodies[1] == HOUSING


class Mesh(eqx.Module):
    """A gear mesh between a driver and a driven body (paper Eqs. 3-4).

    Attributes:
        name: unique name (static).
        bodies: (driver, driven) body names (static). For a planet mesh: (sun or ring,
            planet); either may be ``"ground"`` or ``"housing"`` (a member held rigidly).
        teeth: (Z_a, Z_b) tooth counts (static).
        base_radius: base radii (r_a, r_b) (m), shape (2,).
        half_backlash: half of the total backlash along the line of action, b (m).
        excitation: stiffness, loaded static TE and unloaded TE series,
            :class:`jaxgear.MeshExcitation`.
        carrier: name of the carrier body of a planet mesh (static); None for a
            fixed-axis mesh. May be ``"ground"`` or ``"housing"`` (carrier held).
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


def _mesh_terms(m: Mesh, r, rc_cos):
    """(body, coefficient) pairs of a mesh deflection (before orientation); a member in
    :data:`HELD` is among them and is skipped by the caller.

    ``r`` = (r_a, r_b) base radii, ``rc_cos`` = r_c cos(alpha) of a planet mesh.
    """
    a, b = m.bodies
    if m.carrier is None:
        return [(a, r[0]), (b, -r[1])]
    return [(a, r[0]), (b, -r[1] if m.internal else r[1]), (m.carrier, -rc_cos)]


def _shaft_terms(s: Shaft):
    """(body, coefficient) pairs of a shaft twist ``phi_a - phi_b``, a fixed end left out."""
    a, b = s.bodies
    return [(a, 1.0)] if b in HELD else [(a, 1.0), (b, -1.0)]
