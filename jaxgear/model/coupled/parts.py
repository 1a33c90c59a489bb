"""The parts of a coupled lateral-torsional-axial gear train (docs/coupled.md, section 1):
materials, shafts of Timoshenko elements, rigid discs and gears on nodes, bearings to the
housing and gear meshes in three dimensions.

Conventions (SI units: m, kg, kg m^2, Pa, N/m, N m/rad, N s/m, rad):

* Every shaft's axis is parallel to the housing's z axis, at ``position = (x, y)``; its
  nodes sit at axial positions ``stations`` (m, ascending, from the shaft's own origin
  ``z0``). A node has the six degrees of freedom of :data:`jaxgear.model.coupled.beam.NODE_DOFS`
  (x, y, z, tx, ty, phi), all absolute (housing axes), ``phi`` counter-clockwise seen from +z.
* A bearing joins a node to the housing, which does not move. A shaft needs at least one
  bearing (its lateral motion is otherwise free).
* A mesh joins two gears, the first the **driver** in drive mode (nearer the motor); its
  line of action follows from the positions of the two shafts, the transverse pressure
  angle, the base helix angle and the hand (:mod:`jaxgear.model.coupled.mesh_geometry`).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, _concrete, check_finite, check_interval, check_nonnegative, check_positive
from ..leaves import _as_array, _leaf
from ..mesh_excitation import MeshExcitation
from ..parts import HOUSING  # noqa: F401  (the casing: one name for the torsional and the coupled model)


class Material(eqx.Module):
    """An isotropic shaft material.

    Attributes:
        name: a label (static).
        density: rho (kg/m^3).
        young: Young's modulus E (Pa).
        shear: shear modulus G (Pa); Poisson's ratio is ``E / (2 G) - 1``.
    """

    name: str = eqx.field(static=True)
    density: float = eqx.field(converter=_leaf)
    young: float = eqx.field(converter=_leaf)
    shear: float = eqx.field(converter=_leaf)

    def __check_init__(self):
        p = f"material.{self.name}"
        check_positive(f"{p}.density", self.density, "kg/m^3")
        check_positive(f"{p}.young", self.young, "Pa")
        check_positive(f"{p}.shear", self.shear, "Pa")
        e, g = _concrete(self.young), _concrete(self.shear)
        if e is not None and g is not None:
            nu = float(e) / (2.0 * float(g)) - 1.0
            if not -1.0 < nu < 0.5:
                raise ParameterError(f"{p}: young = {float(e)!r} Pa and shear = {float(g)!r} Pa give"
                                     f" Poisson's ratio {nu:.4g}, outside (-1, 0.5): E and G do not"
                                     " belong to one isotropic material")


class ShaftLine(eqx.Module):
    """A shaft of Timoshenko elements between its nodes (:mod:`jaxgear.model.coupled.beam`).

    Attributes:
        name: unique name (static).
        stations: node positions along the axis from the shaft's origin (m), ascending;
            element e joins node e and node e + 1.
        outer_diameter, inner_diameter: per element (m); inner 0 for a solid shaft.
        material: one :class:`Material` for every element, or a tuple of one per element.
        position: (x, y) of the axis in the housing (m).
        z0: axial position of the shaft's origin in the housing (m).
    """

    name: str = eqx.field(static=True)
    stations: jnp.ndarray = eqx.field(converter=_as_array)
    outer_diameter: jnp.ndarray = eqx.field(converter=_as_array)
    inner_diameter: jnp.ndarray = eqx.field(converter=_as_array)
    material: object
    position: jnp.ndarray = eqx.field(converter=_as_array)
    z0: float = eqx.field(default=0.0, converter=_leaf)

    def __check_init__(self):
        p = f"rotor.{self.name}"
        st = _concrete(self.stations)
        if st is not None:
            if st.ndim != 1 or st.size < 2:
                raise ParameterError(f"{p}.stations = {st.tolist()!r} m: a shaft needs at least two"
                                     " node positions (one element)")
            check_finite(f"{p}.stations", st, "m")
            steps = np.diff(st)
            if np.any(steps <= 0):
                i = int(np.argmax(steps <= 0))
                raise ParameterError(f"{p}.stations = {st.tolist()!r} m: must ascend strictly"
                                     f" (element {i} from {st[i]!r} to {st[i + 1]!r} m has no length)")
        n_el = int(np.shape(self.stations)[0]) - 1
        for field in ("outer_diameter", "inner_diameter"):
            shape = np.shape(getattr(self, field))
            if shape != (n_el,):
                raise ParameterError(f"{p}.{field} has shape {shape}: need one value per element"
                                     f" ({n_el}, from {n_el + 1} stations)")
        check_positive(f"{p}.outer_diameter", self.outer_diameter, "m")
        check_nonnegative(f"{p}.inner_diameter", self.inner_diameter, "m")
        do, di = _concrete(self.outer_diameter), _concrete(self.inner_diameter)
        if do is not None and di is not None and np.any(di >= do):
            i = int(np.argmax(di >= do))
            raise ParameterError(f"{p}.inner_diameter[{i}] = {di[i]!r} m: must be below the outer"
                                 f" diameter {do[i]!r} m")
        if np.shape(self.position) != (2,):
            raise ParameterError(f"{p}.position has shape {np.shape(self.position)}: need (x, y) in m")
        check_finite(f"{p}.position", self.position, "m")
        check_finite(f"{p}.z0", self.z0, "m")
        mats = self.materials()
        if len(mats) != n_el:
            raise ParameterError(f"{p}.material: {len(mats)} materials for {n_el} elements")

    @property
    def n_nodes(self) -> int:
        return int(np.shape(self.stations)[0])

    def materials(self) -> tuple:
        """One :class:`Material` per element."""
        n_el = self.n_nodes - 1
        return tuple(self.material) if isinstance(self.material, (tuple, list)) else (self.material,) * n_el


class Disc(eqx.Module):
    """A rigid body on a shaft node (a rotor lamination stack, a coupling, a flange).

    Attributes:
        name: unique name (static). rotor: its shaft (static). node: node index (static).
        mass: m (kg). polar: polar inertia about the axis Ip (kg m^2).
        diametral: inertia about a diameter Id (kg m^2).
    """

    name: str = eqx.field(static=True)
    rotor: str = eqx.field(static=True)
    node: int = eqx.field(static=True)
    mass: float = eqx.field(converter=_leaf)
    polar: float = eqx.field(converter=_leaf)
    diametral: float = eqx.field(converter=_leaf)

    def __check_init__(self):
        _check_body(self, "disc")


class Gear(eqx.Module):
    """A gear: a rigid body on a shaft node with teeth.

    Attributes:
        name, rotor, node, mass, polar, diametral: as :class:`Disc`.
        teeth: number of teeth Z (static).
        base_radius: r_b (m).
        internal: True for a ring (internal teeth: the gear it meshes with turns inside it,
            in the same sense; :mod:`jaxgear.model.coupled.mesh_geometry`) (static).
    """

    name: str = eqx.field(static=True)
    rotor: str = eqx.field(static=True)
    node: int = eqx.field(static=True)
    mass: float = eqx.field(converter=_leaf)
    polar: float = eqx.field(converter=_leaf)
    diametral: float = eqx.field(converter=_leaf)
    teeth: int = eqx.field(static=True)
    base_radius: float = eqx.field(converter=_leaf)
    internal: bool = eqx.field(default=False, static=True)

    def __check_init__(self):
        _check_body(self, "gear")
        if not isinstance(self.teeth, (int, np.integer)) or isinstance(self.teeth, bool) or self.teeth < 1:
            raise ParameterError(f"gear.{self.name}.teeth = {self.teeth!r}: need a whole number of teeth >= 1")
        check_positive(f"gear.{self.name}.base_radius", self.base_radius, "m")
        if not isinstance(self.internal, (bool, np.bool_)):
            raise ParameterError(f"gear.{self.name}.internal = {self.internal!r}: need true (a ring) or false")


def _check_body(b, kind):
    p = f"{kind}.{b.name}"
    check_positive(f"{p}.mass", b.mass, "kg")
    check_positive(f"{p}.polar", b.polar, "kg m^2")
    check_positive(f"{p}.diametral", b.diametral, "kg m^2")
    if not isinstance(b.node, (int, np.integer)) or isinstance(b.node, bool) or b.node < 0:
        raise ParameterError(f"{p}.node = {b.node!r}: need a node index >= 0 of shaft {b.rotor!r}")


#: The stiffness (and damping) names of a bearing, their places in its 6x6 matrix over the
#: node's (x, y, z, tx, ty, phi) and their units.
BEARING_TERMS = {"xx": ((0, 0), "N/m"), "yy": ((1, 1), "N/m"), "xy": ((0, 1), "N/m"),
                 "yx": ((1, 0), "N/m"), "zz": ((2, 2), "N/m"), "tilt": (((3, 3), (4, 4)), "N m/rad"),
                 "torsion": ((5, 5), "N m/rad")}


class Bearing(eqx.Module):
    """A support from a shaft node to the housing: ``f = -K u - C u'`` on the node's
    (x, y, z, tx, ty, phi).

    Attributes:
        name: unique name (static). rotor: its shaft (static). node: node index (static).
        stiffness: K, shape (6, 6) (N/m, N, N m/rad); a rolling bearing has radial
            ``xx``, ``yy`` (and cross ``xy``, ``yx``), axial ``zz`` and tilting terms;
            ``torsion`` (5, 5) holds a body to the housing about the axis (a ring gear on
            a torsional support). See :meth:`from_terms`.
        damping: C, shape (6, 6) (N s/m, N s, N m s/rad).
    """

    name: str = eqx.field(static=True)
    rotor: str = eqx.field(static=True)
    node: int = eqx.field(static=True)
    stiffness: jnp.ndarray = eqx.field(converter=_as_array)
    damping: jnp.ndarray = eqx.field(converter=_as_array)

    def __check_init__(self):
        p = f"bearing.{self.name}"
        for field in ("stiffness", "damping"):
            if np.shape(getattr(self, field)) != (6, 6):
                raise ParameterError(f"{p}.{field} has shape {np.shape(getattr(self, field))}: need 6 x 6"
                                     " over the node's (x, y, z, tx, ty, phi)")
            check_finite(f"{p}.{field}", getattr(self, field))
        if not isinstance(self.node, (int, np.integer)) or isinstance(self.node, bool) or self.node < 0:
            raise ParameterError(f"{p}.node = {self.node!r}: need a node index >= 0 of shaft {self.rotor!r}")
        for field in ("stiffness", "damping"):
            a = _concrete(getattr(self, field))
            if a is None:
                continue
            d = np.diag(a)
            if np.any(d < 0):
                i = int(np.argmax(d < 0))
                raise ParameterError(f"{p}.{field}: the diagonal term {i} ({('x', 'y', 'z', 'tx', 'ty', 'phi')[i]})"
                                     f" = {float(d[i])!r} is negative; a support pushes back")
            if not np.any(d > 0) and field == "stiffness":
                raise ParameterError(f"{p}.stiffness is zero: a bearing with no stiffness holds nothing")

    @staticmethod
    def from_terms(name, rotor, node, stiffness=None, damping=None):
        """A bearing from named terms: ``stiffness={"xx": 1e8, "yy": 1e8, "zz": 1e7, "tilt": 0}``
        (keys of :data:`BEARING_TERMS`; absent terms 0), the same for damping."""
        return Bearing(name, rotor, node, _matrix(stiffness or {}, f"bearing.{name}.stiffness"),
                       _matrix(damping or {}, f"bearing.{name}.damping"))


def _matrix(terms, where):
    k = jnp.zeros((6, 6))
    for key, value in terms.items():
        if key not in BEARING_TERMS:
            raise ParameterError(f"unknown term {where}.{key} (known: {', '.join(BEARING_TERMS)})")
        idx, unit = BEARING_TERMS[key]
        if key in ("xx", "yy", "zz", "tilt", "torsion"):
            check_nonnegative(f"{where}.{key}", value, unit)
        else:
            check_finite(f"{where}.{key}", value, unit)
        for i, j in (idx if isinstance(idx[0], tuple) else (idx,)):
            k = k.at[i, j].set(value)
    return k


HANDS = ("right", "left")


class GearMesh(eqx.Module):
    """A gear mesh between two gears on different shafts, in three dimensions.

    Attributes:
        name: unique name (static).
        gears: (driver, driven) gear names (static); the driver is nearer the motor.
        excitation: :class:`jaxgear.model.mesh_excitation.MeshExcitation` (mean stiffness
            kbar along the transverse line of action, N/m; the TE series).
        half_backlash: b (m), along the transverse line of action.
        pressure_angle: transverse operating pressure angle alpha_t (rad).
        helix_angle: base helix angle beta_b (rad), 0 for spur gears.
        hand: "right" or "left", the hand of the driver's helix (static; no effect on spur
            gears).
        phase: mesh phase as a fraction of one mesh period (the excitation is delayed by
            it), as :attr:`jaxgear.Mesh.phase`.
    """

    name: str = eqx.field(static=True)
    gears: tuple = eqx.field(static=True)
    excitation: MeshExcitation
    half_backlash: float = eqx.field(converter=_leaf)
    pressure_angle: float = eqx.field(converter=_leaf)
    helix_angle: float = eqx.field(default=0.0, converter=_leaf)
    hand: str = eqx.field(default="right", static=True)
    phase: float = eqx.field(default=0.0, converter=_leaf)

    def __check_init__(self):
        p = f"mesh.{self.name}"
        if len(self.gears) != 2 or self.gears[0] == self.gears[1]:
            raise ParameterError(f"{p}.gears = {list(self.gears)!r}: need two different gears"
                                 " [driver, driven]")
        check_nonnegative(f"{p}.half_backlash", self.half_backlash, "m")
        check_interval(f"{p}.pressure_angle_rad", self.pressure_angle, 0.0, 0.8, "rad",
                       "0 to about 45 deg; is the angle in degrees?")
        check_interval(f"{p}.helix_angle_rad", self.helix_angle, 0.0, 0.8, "rad",
                       "base helix angles lie below about 45 deg; is the angle in degrees?")
        if self.hand not in HANDS:
            raise ParameterError(f"{p}.hand = {self.hand!r}: need one of {', '.join(HANDS)}")
        check_finite(f"{p}.phase", self.phase)

    @property
    def kbar(self):
        return self.excitation.kbar

    def force_components(self, driver_radius, driven_radius):
        """Per newton of transverse mesh force F (along the transverse line of action):
        the tangential part cos(alpha_t), the radial (separating) part sin(alpha_t), the
        axial thrust tan(beta_b) (N/N) and the thrust's tilting moments about the driver's
        and the driven gear's centres, tan(beta_b) r_b (N m/N)
        (:mod:`jaxgear.model.coupled.mesh_geometry`)."""
        t = jnp.tan(self.helix_angle)
        return {"tangential": jnp.cos(self.pressure_angle), "radial": jnp.sin(self.pressure_angle),
                "axial": t, "tilting_moment_driver": t * driver_radius,
                "tilting_moment_driven": t * driven_radius}
