"""The contact model applied to whole drivetrains: every mesh's excitation from its teeth.

:func:`with_ltca_excitations` replaces the mesh excitations of the paper's
:class:`~jaxgear.model.params.Drivetrain` or of a graph :class:`jaxgear.GearTrain`
(each mesh from its own :class:`GearPair`, or its ``[mesh.tooth]`` table) by the contact
model's at the system's static mesh forces; :func:`paper_train_ltca` builds the paper's
train so at any torque.
"""

from __future__ import annotations

import equinox as eqx

from .._errors import ParameterError, _concrete, check_finite
from ..model.graph import GearTrain
from ..model.params import Drivetrain, Motor
from ..model.presets import DRIVELINE_FREQUENCY_HZ, paper_train, with_driveline_frequency
from .geometry import paper_gear_pair
from .modifications import Modifications, table3_modifications
from .series import ltca_excitation
from .tooth_tables import mesh_pairs


def _as_mods(modifications):
    if modifications is None:
        return (Modifications(), Modifications())
    if isinstance(modifications, str):
        return table3_modifications(modifications)
    mods = tuple(modifications)
    if len(mods) != 2 or not all(isinstance(m, Modifications) for m in mods):
        raise ParameterError("modifications must be a train name or a pair of Modifications"
                             " (mesh 1, mesh 2)")
    return mods


def with_ltca_excitations(system: Drivetrain, modifications=None, *, pairs=None,
                          harmonics: int = 3, **solver) -> Drivetrain:
    """``system`` with both meshes' excitations from the contact model.

    The mesh forces are the system's static ones at its mean drive torque,
    ``Fbar_1 = T / r1`` and ``Fbar_2 = T r2 / (r1 r3)`` (docs/model.md 4).

    Args:
        system: the drivetrain; its motor torque sets the load.
        modifications: a Table 3 train name ("A", "B", "C"), a pair of
            :class:`Modifications` (mesh 1, mesh 2), or None (unmodified).
        pairs: (mesh 1, mesh 2) :class:`GearPair`; default Table 1's. For a
            :class:`jaxgear.GearTrain`: one GearPair per mesh (a sequence in mesh order
            or a dict by mesh name), and ``modifications`` likewise (default none);
            default each mesh's ``[mesh.tooth]`` table (pair and modifications).
        harmonics: Fourier terms K.
        solver: options of :func:`solve_contact`.

    Returns:
        The :class:`Drivetrain`, differentiable with respect to the modifications and
        the torque.
    """
    if isinstance(system, GearTrain):
        return _graph_with_ltca(system, modifications, pairs, harmonics, solver)
    mods = _as_mods(modifications)
    pairs = (paper_gear_pair(1), paper_gear_pair(2)) if pairs is None else tuple(pairs)
    fbar = system.mean_mesh_forces()
    meshes = tuple(ltca_excitation(pairs[j], mods[j], fbar[j], harmonics=harmonics,
                                   name=f"mesh{j + 1}", **solver) for j in range(2))
    return eqx.tree_at(lambda s: s.meshes, system, meshes)


def _per_mesh(train, what, value, default):
    names = train.mesh_names
    if value is None:
        if default is None:
            raise ParameterError(f"{what}: a graph train needs one per mesh ({', '.join(names)})")
        return [default] * len(names)
    if isinstance(value, dict):
        unknown = [k for k in value if k not in names]
        if unknown:
            raise ParameterError(f"{what}: unknown mesh {unknown[0]!r} (meshes: {', '.join(names)})")
        if default is None and len(value) != len(names):
            missing = [n for n in names if n not in value]
            raise ParameterError(f"{what}: no entry for mesh {missing[0]!r}")
        return [value.get(n, default) for n in names]
    value = list(value)
    if len(value) != len(names):
        raise ParameterError(f"{what}: need {len(names)} entries (meshes {', '.join(names)}), got {len(value)}")
    return value


def _graph_with_ltca(train, modifications, pairs, harmonics, solver):
    """Every mesh of a graph train from the contact model, each from its own geometry
    (``pairs``, or each mesh's ``[mesh.tooth]`` table when ``pairs`` is None); an
    internal (ring-planet) mesh takes an internal GearPair (``internal=True``)."""
    if pairs is None:
        table_pairs, table_mods, missing = mesh_pairs(train)
        if missing:
            raise ParameterError(f"pairs: mesh {missing[0]!r} has neither a GearPair in pairs= nor a"
                                 " [mesh.tooth] table (docs/model.md 11)")
        pairs = table_pairs
        if modifications is None:
            modifications = table_mods
    pairs = _per_mesh(train, "pairs", pairs, None)
    mods = _per_mesh(train, "modifications", modifications, Modifications())
    for mesh, pair in zip(train.meshes, pairs):
        if bool(pair.internal) != bool(mesh.internal):
            raise ParameterError(f"pairs: mesh {mesh.name!r} is {'an internal' if mesh.internal else 'an external'}"
                                 f" mesh but its GearPair has internal = {bool(pair.internal)}")
    fbar = train.mean_mesh_forces()
    meshes = tuple(eqx.tree_at(lambda m: m.excitation, mesh,
                               ltca_excitation(pairs[j], mods[j], fbar[j], harmonics=harmonics,
                                               name=mesh.name, **solver))
                   for j, mesh in enumerate(train.meshes))
    return eqx.tree_at(lambda s: s.meshes, train, meshes)


def paper_train_ltca(train: str = "A", torque: float = 200.0, *, modifications=None,
                     damping: str = "steady", ripple: float = 0.0, ze: float = 12.0,
                     fd_hz: float | None = None, harmonics: int = 3, **solver) -> Drivetrain:
    """The paper's drivetrain with excitations from the contact model, at any torque.

    Args:
        train: "A", "B" or "C": Table 3's modifications unless ``modifications`` is given.
        torque: mean motor torque (N m), non-zero.
        modifications: a pair of :class:`Modifications` overriding the train's.
        damping, ripple, ze, fd_hz: as :func:`jaxgear.paper_train` (fd default 45 Hz).
        harmonics, solver: as :func:`with_ltca_excitations`.
    """
    check_finite("torque", torque, "N m")
    tq = _concrete(torque)
    if tq is not None and float(tq) == 0.0:
        raise ParameterError("torque = 0.0 N m: the contact model needs a non-zero load")
    mods = table3_modifications(train) if modifications is None else _as_mods(modifications)
    base = paper_train("A", 200.0, damping=damping, ripple=ripple, ze=ze)
    motor = Motor(torque=torque, ripple=base.motor.ripple, ze=base.motor.ze,
                  ripple_phase=base.motor.ripple_phase)
    system = eqx.tree_at(lambda s: s.motor, base, motor)
    system = with_ltca_excitations(system, mods, harmonics=harmonics, **solver)
    return with_driveline_frequency(system, DRIVELINE_FREQUENCY_HZ if fd_hz is None else fd_hz)



__all__ = ["with_ltca_excitations", "paper_train_ltca"]
