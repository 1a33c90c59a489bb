"""Per-mesh tooth tables: a graph mesh's ``[mesh.tooth]`` table <-> GearPair + Modifications.

A :class:`jaxgear.model.graph.Mesh` may carry its tooth geometry and micro-geometry as
a static table (:attr:`~jaxgear.model.graph.Mesh.tooth`, written in a graph file as
``[mesh.tooth]`` right after its ``[[mesh]]`` entry; keys and units:
:data:`jaxgear.config.TOOTH_KEYS`, SI throughout). This module turns such a table into
the :class:`~jaxgear.contact.geometry.GearPair` and
:class:`~jaxgear.contact.modifications.Modifications` of the tooth contact model and back:

* :func:`pair_from_table` (teeth from the mesh, the rest from the table);
* :func:`table_from_pair`, its inverse (floats and lists, SI);
* :func:`mesh_pairs`, every mesh of a train at once, for
  :func:`jaxgear.contact.trains.with_ltca_excitations`::

      pairs, mods, missing = mesh_pairs(train)
      train = with_ltca_excitations(train, mods, pairs=pairs)   # when missing == []

Building a GearPair checks the geometry (tip above base circle, contact ratio above
1, no interference, ...); errors name the mesh: ``mesh 'm1': ...``.

The table's (pinion, gear) pairs follow the mesh's bodies: ``[driver, driven]`` of an
external mesh, ``[ring, planet]`` of an internal (ring-planet) mesh, whose ring tip
radius is its inner radius and root radius its outer one. The GearPair of an internal
mesh takes the planet as its pinion: ``pair_from_table`` and ``table_from_pair`` swap
the order.
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .geometry import GearPair
from .modifications import Modifications

#: Keys of the table that are GearPair arguments (in GearPair's order), and Modifications'.
PAIR_KEYS = ("module_m", "pressure_angle_rad", "helix_angle_rad", "tip_radius_m", "root_radius_m",
             "tooth_thickness_m", "face_width_m", "center_distance_m", "bore_radius_m", "young_pa",
             "poisson", "stiffness_scale")
MODIFICATION_KEYS = ("profile_crown_m", "lead_crown_m", "tip_relief_m", "tip_relief_length_m",
                     "tip_relief_shape")
_PAIRS = ("tip_radius_m", "root_radius_m", "tooth_thickness_m", "bore_radius_m")
_REQUIRED = ("module_m", "pressure_angle_rad", "helix_angle_rad", "tip_radius_m", "root_radius_m",
             "tooth_thickness_m", "face_width_m", "center_distance_m")


def _as_dict(table) -> dict:
    if table is None:
        raise ParameterError("no tooth table")
    return dict(table.items() if isinstance(table, dict) else table)


def _swap(table: dict) -> dict:
    return {k: ([v[1], v[0]] if k in _PAIRS else v) for k, v in table.items()}


def pair_from_table(teeth, table, internal: bool = False) -> tuple[GearPair, Modifications]:
    """The (GearPair, Modifications) of a tooth table.

    Args:
        teeth: the mesh's tooth counts in the order of its bodies: (driver, driven), or
            (ring, planet) for an internal mesh.
        table: the tooth table, a dict or (key, value) pairs (:attr:`Mesh.tooth`), SI
            keys of :data:`jaxgear.config.TOOTH_KEYS`. Absent optional keys take the
            defaults of GearPair (bores at half the root radii, steel, scale 1) and
            Modifications (no crown or relief, linear relief over the single-pair zone).
        internal: a ring-planet mesh: the table's pairs are [ring, planet] and the
            GearPair is (planet, ring) with ``internal=True``.

    Raises:
        ParameterError: unknown or missing keys, or a geometry GearPair refuses.
    """
    t = _as_dict(table)
    unknown = [k for k in t if k not in PAIR_KEYS + MODIFICATION_KEYS]
    if unknown:
        raise ParameterError(f"tooth table: unknown key {unknown[0]!r} (known: "
                             f"{', '.join(PAIR_KEYS + MODIFICATION_KEYS)})")
    missing = [k for k in _REQUIRED if k not in t]
    if missing:
        raise ParameterError(f"tooth table: missing key {missing[0]!r}")
    teeth = tuple(int(z) for z in teeth)
    if internal:
        t, teeth = _swap(t), teeth[::-1]
    kw = {}
    for k in PAIR_KEYS:
        if k in t:
            kw[k] = np.asarray(t[k], dtype=float) if k in _PAIRS else float(t[k])
    pair = GearPair(teeth=teeth, internal=bool(internal), **kw)
    mkw = {k: (t[k] if k == "tip_relief_shape" else float(t[k])) for k in MODIFICATION_KEYS if k in t}
    return pair, Modifications(**mkw)


def table_from_pair(pair: GearPair, mods: Modifications | None = None) -> dict:
    """The tooth table of ``pair`` and ``mods`` (the inverse of :func:`pair_from_table`):
    every GearPair argument but the teeth and every Modifications field (SI; floats,
    lists of two floats for the (pinion, gear) pairs, or (ring, planet) for an internal
    pair, a string for the relief shape; ``tip_relief_length_m`` only when set).
    Concrete values only."""
    mods = Modifications() if mods is None else mods
    out = {}
    for k in PAIR_KEYS:
        v = np.asarray(getattr(pair, k), dtype=float)
        out[k] = [float(x) for x in v.ravel()] if k in _PAIRS else float(v)
    for k in MODIFICATION_KEYS:
        v = getattr(mods, k)
        if k == "tip_relief_shape":
            out[k] = str(v)
        elif v is not None:
            out[k] = float(np.asarray(v, dtype=float))
    return _swap(out) if pair.internal else out


def mesh_pairs(train) -> tuple[dict, dict, list]:
    """Per mesh of ``train`` (a :class:`jaxgear.GearTrain`) the contact model's inputs.

    Returns:
        ``(pairs, modifications, missing)``: dicts by mesh name of the
        :class:`GearPair` and :class:`Modifications` built from each mesh's tooth table
        (:func:`pair_from_table` with the mesh's teeth), and the names of the meshes
        without a table, in mesh order. With ``missing`` empty, ``pairs`` and
        ``modifications`` go straight to
        ``with_ltca_excitations(train, modifications, pairs=pairs)``.

    Raises:
        ParameterError: prefixed ``mesh 'NAME': `` when a table does not build.
    """
    pairs, mods, missing = {}, {}, []
    for mesh in train.meshes:
        table = getattr(mesh, "tooth", None)
        if table is None:
            missing.append(mesh.name)
            continue
        try:
            pairs[mesh.name], mods[mesh.name] = pair_from_table(mesh.teeth, table, mesh.internal)
        except ParameterError as err:
            raise ParameterError(f"mesh {mesh.name!r}: {err}") from None
    return pairs, mods, missing
