"""jaxgear: differentiable dynamics of electric-vehicle gear trains in JAX.

The model is Donmez & Kahraman (2024), written out in docs/model.md: a motor driving a
two-stage helical countershaft train (3 shafts, 4 gears, 2 meshes with backlash)
into the vehicle, and generalised there to any gear train as a graph of bodies, shafts
and meshes (:class:`GearTrain`), planetary stages included. SI units throughout. Importing jaxgear turns on 64-bit floats in
JAX (``jax_enable_x64``): the mesh deflections (um) ride on backlash and static
offsets a thousand times larger, and single precision loses them.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)

from ._errors import ParameterError as ParameterError  # noqa: E402
from ._errors import SolverError as SolverError  # noqa: E402
from .model.forcelaw import AbstractBacklash as AbstractBacklash  # noqa: E402
from .model.forcelaw import ExactBacklash as ExactBacklash  # noqa: E402
from .model.forcelaw import SmoothBacklash as SmoothBacklash  # noqa: E402
from .analysis.linear import LinearResponse as LinearResponse  # noqa: E402
from .analysis.linear import linear_response as linear_response  # noqa: E402
from .analysis.metrics import motion_type as motion_type  # noqa: E402
from .analysis.metrics import rms as rms  # noqa: E402
from .analysis.metrics import steady_metrics as steady_metrics  # noqa: E402
from .model.equations import AbstractStiffness as AbstractStiffness  # noqa: E402
from .model.equations import GearTrainModel as GearTrainModel  # noqa: E402
from .model.equations import MeanStiffness as MeanStiffness  # noqa: E402
from .model.equations import TimeVaryingStiffness as TimeVaryingStiffness  # noqa: E402
from .model.equations import make_model as make_model  # noqa: E402
from .model.equations import mesh_state as mesh_state  # noqa: E402
from .model.equations import static_equilibrium as static_equilibrium  # noqa: E402
from .model.equations import vector_field as vector_field  # noqa: E402
from .analysis.modes import Modes as Modes  # noqa: E402
from .analysis.modes import modes as modes  # noqa: E402
from .model.params import Drivetrain as Drivetrain  # noqa: E402
from .model.graph import GROUND as GROUND  # noqa: E402
from .model.graph import Body as Body  # noqa: E402
from .model.graph import GearTrain as GearTrain  # noqa: E402
from .model.graph import Mesh as Mesh  # noqa: E402
from .model.graph import Shaft as Shaft  # noqa: E402
from .model.graph import as_train as as_train  # noqa: E402
from .model.graph import paper_graph as paper_graph  # noqa: E402
from .model.planetary import planetary_stage as planetary_stage  # noqa: E402
from .analysis.linear import linear_sweep as linear_sweep  # noqa: E402
from .analysis.campbell import CampbellResult as CampbellResult  # noqa: E402
from .analysis.campbell import campbell as campbell  # noqa: E402
from .model.params import MeshExcitation as MeshExcitation  # noqa: E402
from .model.params import Motor as Motor  # noqa: E402
from .model.params import base_radius as base_radius  # noqa: E402
from .analysis.simulate import TimeHistory as TimeHistory  # noqa: E402
from .analysis.simulate import simulate as simulate  # noqa: E402
from .analysis.sweep import SweepResult as SweepResult  # noqa: E402
from .analysis.sweep import Branch as Branch  # noqa: E402
from .analysis.sweep import Windows as Windows  # noqa: E402
from .analysis.sweep import choose_windows as choose_windows  # noqa: E402
from .analysis.sweep import coexistence as coexistence  # noqa: E402
from .analysis.sweep import record_steady as record_steady  # noqa: E402
from .analysis.sweep import sweep_continuation as sweep_continuation  # noqa: E402
from .analysis.sweep import sweep_parallel as sweep_parallel  # noqa: E402
from .model.presets import paper_train as paper_train  # noqa: E402
from .analysis.transient import Scenario as Scenario  # noqa: E402
from .analysis.transient import TransientResult as TransientResult  # noqa: E402
from .analysis.transient import drive_regen_drive as drive_regen_drive  # noqa: E402
from .analysis.transient import reversal as reversal  # noqa: E402
from .analysis.transient import run_transient as run_transient  # noqa: E402
from .analysis.transient import steady_start as steady_start  # noqa: E402
from .analysis.transient import transient_metrics as transient_metrics  # noqa: E402
from .contact.ltca import GearPair as GearPair  # noqa: E402
from .contact.ltca import Modifications as Modifications  # noqa: E402
from .contact.ltca import ltca_excitation as ltca_excitation  # noqa: E402
from .contact.ltca import paper_gear_pair as paper_gear_pair  # noqa: E402
from .contact.ltca import paper_train_ltca as paper_train_ltca  # noqa: E402
from .contact.ltca import solve_contact as solve_contact  # noqa: E402
from .contact.ltca import with_ltca_excitations as with_ltca_excitations  # noqa: E402
from .contact.te_import import read_excitation_csv as read_excitation_csv  # noqa: E402
from .analysis.sensitivity import Objective as Objective  # noqa: E402
from .analysis.sensitivity import make_objective as make_objective  # noqa: E402
from .analysis.sensitivity import evaluate as evaluate  # noqa: E402
from .analysis.sensitivity import value_and_gradient as value_and_gradient  # noqa: E402
from .analysis.sensitivity import finite_differences as finite_differences  # noqa: E402
from .analysis.sensitivity import elasticities as elasticities  # noqa: E402
from .analysis.sensitivity import sensitivity_profile as sensitivity_profile  # noqa: E402
from .analysis.sensitivity import gradient_model as gradient_model  # noqa: E402
from .analysis.sensitivity import gradient_windows as gradient_windows  # noqa: E402
from .analysis.sensitivity import steady_response as steady_response  # noqa: E402
from .analysis.design import get_params as get_params  # noqa: E402
from .analysis.design import set_params as set_params  # noqa: E402
from .analysis.design import with_crown as with_crown  # noqa: E402
from . import config as config  # noqa: E402

__version__ = "0.1.0"
