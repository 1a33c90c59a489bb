"""Gear trains on flexible shafts and bearings: coupled lateral-torsional-axial models
(docs/coupled.md).

A :class:`CoupledTrain` holds shafts of Timoshenko elements (:class:`ShaftLine`), rigid
discs and gears on their nodes, bearings to the housing and gear meshes in three
dimensions; :meth:`CoupledTrain.matrices` gives the linear model's M, K, C and G.
"""

from .beam import NODE_DOFS as NODE_DOFS
from .beam import element_matrices as element_matrices
from .beam import shear_coefficient as shear_coefficient
from .mesh_geometry import line_of_action as line_of_action
from .parts import BEARING_TERMS as BEARING_TERMS
from .parts import HOUSING as HOUSING
from .parts import Bearing as Bearing
from .parts import Disc as Disc
from .parts import Gear as Gear
from .parts import GearMesh as GearMesh
from .parts import Material as Material
from .parts import ShaftLine as ShaftLine
from .train import CoupledTrain as CoupledTrain
