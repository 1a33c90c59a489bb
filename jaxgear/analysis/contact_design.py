"""Tooth modifications as design parameters: the mesh excitations from the tooth contact
model (LTCA), for the paper's train (:class:`ContactDesign`) and for a graph train
(:class:`GraphContactDesign`), differentiable from the micro-geometry through the load
sharing and the dynamics."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete
from ..contact.face import AbstractFace, CoupledSlices
from ..contact.ltca import DEFINITIONS, paper_gear_pair, with_ltca_excitations
from ..model.graph import GearTrain
from ..model.params import Drivetrain
from .parameters import PARAMETERS, check_names, get_param, set_params


# ---- tooth modifications through the contact model ---------------------------------
#: Tooth-modification parameters of :class:`ContactDesign` (m): name -> (field, mesh index).
CONTACT_PARAMETERS = {f"{short}{j + 1}": (field, j) for j in range(2) for short, field in (
    ("profile_crown", "profile_crown_m"), ("lead_crown", "lead_crown_m"), ("tip_relief", "tip_relief_m"))}
#: Table names that the contact model overrides, so a ContactDesign refuses them.
_CONTACT_OVERRIDES = ("k1", "k2", "crown")


class ContactDesign(eqx.Module):
    """Design map in which both meshes' excitations come from the tooth contact model.

    The physical counterpart of the crown scale: the names of :data:`CONTACT_PARAMETERS`
    (``profile_crown1``, ``lead_crown2``, ``tip_relief1``, ..., in m, the pair's combined
    modification of mesh 1 or 2) and every name of :data:`PARAMETERS` but k1, k2 and
    crown (which the contact model sets). ``apply`` sets the named values and then
    recomputes both meshes with :func:`jaxgear.with_ltca_excitations` at the system's
    drive torque, so an objective of ``apply(system, values)`` is differentiable from
    the micro-geometry through the load sharing and the dynamics.

    Attributes:
        modifications: (mesh 1, mesh 2) :class:`jaxgear.Modifications`, the nominal design.
        definition: the contact model's split of the loaded TE ("tangent", default, or
            "secant").
        pairs: (mesh 1, mesh 2) :class:`jaxgear.GearPair`; default Table 1's (built here,
            outside any trace, so that their static line counts are known).
        face: the face model, :class:`jaxgear.CoupledSlices` (default) or
            :class:`jaxgear.IndependentSlices`.
    """

    modifications: tuple
    pairs: tuple
    face: object
    definition: str = eqx.field(static=True)

    def __init__(self, modifications, definition: str = "tangent", pairs=None, face=None):
        if definition not in DEFINITIONS:
            raise ParameterError(f"definition = {definition!r}: choose {' or '.join(DEFINITIONS)}")
        face = CoupledSlices() if face is None else face
        if not isinstance(face, AbstractFace):
            raise ParameterError(f"face = {face!r}: give CoupledSlices() or IndependentSlices()")
        self.modifications = tuple(modifications)
        self.pairs = (paper_gear_pair(1), paper_gear_pair(2)) if pairs is None else tuple(pairs)
        self.face = face
        self.definition = definition

    def check(self, names) -> list[str]:
        """``names`` as a list of known, unrepeated names; else :class:`ParameterError`."""
        if isinstance(names, str):
            names = [n.strip() for n in names.split(",") if n.strip()]
        names = list(names)
        table = [n for n in names if n not in CONTACT_PARAMETERS]
        bad = [n for n in table if n in _CONTACT_OVERRIDES]
        if bad:
            raise ParameterError(f"{bad[0]}: with the excitations from the tooth contact model it is"
                                 f" not a free parameter; use {', '.join(CONTACT_PARAMETERS)}")
        unknown = [n for n in table if n not in PARAMETERS]
        if unknown:
            known = [n for n in PARAMETERS if n not in _CONTACT_OVERRIDES] + list(CONTACT_PARAMETERS)
            raise ParameterError(f"parameter {unknown[0]!r} is unknown (known with the contact model:"
                                 f" {', '.join(known)})")
        if not names:
            check_names(names)
        if len(set(names)) != len(names):
            raise ParameterError(f"parameters {names}: a name is repeated")
        return names

    def get(self, system: Drivetrain, name: str):
        """Value of ``name`` (SI units)."""
        if name in CONTACT_PARAMETERS:
            field, j = CONTACT_PARAMETERS[name]
            return jnp.asarray(getattr(self.modifications[j], field), float)
        return get_param(system, self.check([name])[0])

    def apply(self, system: Drivetrain, values: dict) -> Drivetrain:
        """``system`` with ``values`` set and both meshes from the contact model."""
        mods = list(self.modifications)
        table = {}
        for n, v in values.items():
            if n not in CONTACT_PARAMETERS:
                table[n] = v
                continue
            field, j = CONTACT_PARAMETERS[n]
            c = _concrete(v)
            if c is not None and not (np.all(np.isfinite(c)) and np.all(c >= 0)):
                raise ParameterError(f"{n} = {float(c)!r} m: a modification must be finite and >= 0")
            mods[j] = eqx.tree_at(lambda m, f=field: getattr(m, f), mods[j], jnp.asarray(v, float))
        if table:
            self.check(list(table))
            system = set_params(system, table)
        return with_ltca_excitations(system, tuple(mods), pairs=self.pairs, definition=self.definition,
                                     face=self.face)


#: Modification fields a graph mesh's tooth table offers as parameters (m):
#: ``mesh.NAME.profile_crown_m`` and so on (:class:`GraphContactDesign`).
MODIFICATION_FIELDS = ("profile_crown_m", "lead_crown_m", "tip_relief_m")
#: Fields of a graph mesh's excitation, which the contact model sets.
_EXCITATION_FIELDS = ("kbar", "kappa", "phi", "dbar", "delta", "psi", "upsilon", "theta")


def mesh_modification(name: str):
    """``(mesh, field)`` of a dotted modification name ``mesh.NAME.FIELD`` (FIELD in
    :data:`MODIFICATION_FIELDS`; NAME may hold dots), else None."""
    if not isinstance(name, str) or not name.startswith("mesh.") or name.count(".") < 2:
        return None
    mesh, field = name[len("mesh."):].rsplit(".", 1)
    return (mesh, field) if field in MODIFICATION_FIELDS else None


def is_modification(name: str) -> bool:
    """Whether ``name`` is a tooth modification of the contact model (m, >= 0): a
    :data:`CONTACT_PARAMETERS` name or a graph mesh's ``mesh.NAME.lead_crown_m`` etc."""
    return name in CONTACT_PARAMETERS or mesh_modification(name) is not None


class GraphContactDesign(eqx.Module):
    """:class:`ContactDesign` for a graph train: every mesh from the contact model.

    Parameters: each mesh's modifications by dotted name, ``mesh.NAME.profile_crown_m``,
    ``mesh.NAME.lead_crown_m``, ``mesh.NAME.tip_relief_m`` (m, the pair's combined
    modification), and every dotted graph name (``body.NAME.inertia``, ``ze``, ...) but
    the meshes' excitations (``mesh.NAME.kbar``, ...), which the contact model sets.
    ``apply`` sets the values and recomputes every mesh with
    :func:`jaxgear.with_ltca_excitations` at the train's drive torque.

    Attributes:
        modifications: {mesh name: :class:`jaxgear.Modifications`}, the nominal design
            (every mesh of the train).
        pairs: {mesh name: :class:`jaxgear.GearPair`} (calibrated or not), every mesh.
        face, definition: as :class:`ContactDesign`.
    """

    modifications: dict
    pairs: dict
    face: object
    definition: str = eqx.field(static=True)

    def __init__(self, modifications: dict, pairs: dict, definition: str = "tangent", face=None):
        if definition not in DEFINITIONS:
            raise ParameterError(f"definition = {definition!r}: choose {' or '.join(DEFINITIONS)}")
        face = CoupledSlices() if face is None else face
        if not isinstance(face, AbstractFace):
            raise ParameterError(f"face = {face!r}: give CoupledSlices() or IndependentSlices()")
        if set(modifications) != set(pairs):
            raise ParameterError(f"modifications for {sorted(modifications)} but pairs for {sorted(pairs)}:"
                                 " give both for every mesh")
        self.modifications = dict(modifications)
        self.pairs = dict(pairs)
        self.face = face
        self.definition = definition

    def check(self, names) -> list[str]:
        """``names`` as a list of known, unrepeated names; else :class:`ParameterError`."""
        names = check_names(names)
        for n in names:
            mod = mesh_modification(n)
            if mod is not None:
                if mod[0] not in self.pairs:
                    raise ParameterError(f"{n}: no mesh {mod[0]!r} (meshes: {', '.join(self.pairs)})")
                continue
            if n.startswith("mesh.") and n.rsplit(".", 1)[-1] in _EXCITATION_FIELDS:
                raise ParameterError(f"{n}: with the excitations from the tooth contact model it is not a"
                                     " free parameter; use mesh.NAME." + ", mesh.NAME.".join(MODIFICATION_FIELDS))
        return names

    def get(self, system: GearTrain, name: str):
        """Value of ``name`` (SI units)."""
        mod = mesh_modification(name)
        if mod is not None:
            self.check([name])
            return jnp.asarray(getattr(self.modifications[mod[0]], mod[1]), float)
        return get_param(system, self.check([name])[0])

    def apply(self, system: GearTrain, values: dict) -> GearTrain:
        """``system`` with ``values`` set and every mesh from the contact model."""
        mods = dict(self.modifications)
        table = {}
        for n, v in values.items():
            mod = mesh_modification(n)
            if mod is None:
                table[n] = v
                continue
            c = _concrete(v)
            if c is not None and not (np.all(np.isfinite(c)) and np.all(c >= 0)):
                raise ParameterError(f"{n} = {float(c)!r} m: a modification must be finite and >= 0")
            mesh, field = mod
            mods[mesh] = eqx.tree_at(lambda m, f=field: getattr(m, f), mods[mesh], jnp.asarray(v, float))
        if table:
            self.check(list(table))
            system = set_params(system, table)
        return with_ltca_excitations(system, mods, pairs=self.pairs, definition=self.definition,
                                     face=self.face)
