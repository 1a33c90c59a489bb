"""Static view of jaxgear's public names (generated from ``_EXPORTS`` in __init__.py by
``python tests/test_public_stub.py``; tests/test_public_stub.py checks the two agree).
At run time the names load lazily on first use (PEP 562); see __init__.py."""

__version__: str

from ._errors import ParameterError as ParameterError
from ._errors import SolverError as SolverError
from .model.forcelaw import AbstractBacklash as AbstractBacklash
from .model.forcelaw import ExactBacklash as ExactBacklash
from .model.forcelaw import SmoothBacklash as SmoothBacklash
from .model.drivetrain import Drivetrain as Drivetrain
from .model.mesh_excitation import MeshExcitation as MeshExcitation
from .model.motor import Motor as Motor
from .model.motor import paper_ripple_map as paper_ripple_map
from .model.drivetrain import base_radius as base_radius
from .model.parts import GROUND as GROUND
from .model.parts import HOUSING as HOUSING
from .model.parts import Body as Body
from .model.graph import GearTrain as GearTrain
from .model.parts import Mesh as Mesh
from .model.parts import Shaft as Shaft
from .model.graph import as_train as as_train
from .model.graph import paper_graph as paper_graph
from .model.planetary import planetary_stage as planetary_stage
from .model.presets import paper_train as paper_train
from .model.coupled.train import CoupledTrain as CoupledTrain
from .model.coupled.parts import ShaftLine as ShaftLine
from .model.coupled.parts import Material as Material
from .model.coupled.parts import Disc as Disc
from .model.coupled.parts import Gear as Gear
from .model.coupled.parts import Bearing as Bearing
from .model.coupled.parts import GearMesh as GearMesh
from .model.equations import AbstractStiffness as AbstractStiffness
from .model.equations import GearTrainModel as GearTrainModel
from .model.equations import MeanStiffness as MeanStiffness
from .model.equations import TimeVaryingStiffness as TimeVaryingStiffness
from .model.equations import make_model as make_model
from .model.equations import mesh_state as mesh_state
from .model.equations import static_equilibrium as static_equilibrium
from .model.equations import vector_field as vector_field
from .analysis.modes import Modes as Modes
from .analysis.modes import modes as modes
from .analysis.linear import LinearResponse as LinearResponse
from .analysis.linear import linear_response as linear_response
from .analysis.linear import linear_sweep as linear_sweep
from .analysis.campbell import CampbellResult as CampbellResult
from .analysis.campbell import campbell as campbell
from .analysis.coupled_modes import CoupledModes as CoupledModes
from .analysis.coupled_modes import coupled_modes as coupled_modes
from .analysis.coupled_static import CoupledStatic as CoupledStatic
from .analysis.coupled_static import coupled_static as coupled_static
from .analysis.coupled_campbell import CoupledCampbell as CoupledCampbell
from .analysis.coupled_campbell import coupled_campbell as coupled_campbell
from .analysis.coupled_response import CoupledResponse as CoupledResponse
from .analysis.coupled_response import coupled_linear_response as coupled_linear_response
from .analysis.coupled_history import BearingSpectrum as BearingSpectrum
from .analysis.coupled_history import bearing_force_spectrum as bearing_force_spectrum
from .model.coupled.paths import set_coupled as set_coupled
from .model.coupled.paths import get_coupled as get_coupled
from .model.coupled.paths import coupled_names as coupled_names
from .examples import example_train as example_train
from .analysis.metrics import motion_type as motion_type
from .analysis.metrics import rms_about_mean as rms_about_mean
from .analysis.metrics import steady_metrics as steady_metrics
from .analysis.simulate import TimeHistory as TimeHistory
from .analysis.simulate import simulate as simulate
from .analysis.sweep import SweepResult as SweepResult
from .analysis.sweep import Branch as Branch
from .analysis.sweep import Windows as Windows
from .analysis.sweep import choose_windows as choose_windows
from .analysis.sweep import coexistence as coexistence
from .analysis.sweep import record_steady as record_steady
from .analysis.sweep import sweep_continuation as sweep_continuation
from .analysis.sweep import sweep_parallel as sweep_parallel
from .analysis.transient import Scenario as Scenario
from .analysis.transient import TransientResult as TransientResult
from .analysis.transient import drive_regen_drive as drive_regen_drive
from .analysis.transient import reversal as reversal
from .analysis.transient import run_transient as run_transient
from .analysis.transient import steady_start as steady_start
from .analysis.transient import transient_metrics as transient_metrics
from .contact.ltca import GearPair as GearPair
from .contact.ltca import Modifications as Modifications
from .contact.ltca import ltca_excitation as ltca_excitation
from .contact.ltca import paper_gear_pair as paper_gear_pair
from .contact.ltca import paper_train_ltca as paper_train_ltca
from .contact.ltca import solve_contact as solve_contact
from .contact.ltca import with_ltca_excitations as with_ltca_excitations
from .contact.ltca import calibrate_stiffness_scale as calibrate_stiffness_scale
from .contact.ltca import calibrated_pair as calibrated_pair
from .contact.hertz import AbstractHertz as AbstractHertz
from .contact.hertz import LinearHertz as LinearHertz
from .contact.hertz import WeberHertz as WeberHertz
from .contact.face import AbstractFace as AbstractFace
from .contact.face import CoupledSlices as CoupledSlices
from .contact.face import IndependentSlices as IndependentSlices
from .contact.te_import import read_excitation_csv as read_excitation_csv
from .analysis.sensitivity import Objective as Objective
from .analysis.sensitivity import make_objective as make_objective
from .analysis.sensitivity import evaluate_objective as evaluate_objective
from .analysis.sensitivity import value_and_gradient as value_and_gradient
from .analysis.sensitivity import finite_differences as finite_differences
from .analysis.sensitivity import elasticities as elasticities
from .analysis.sensitivity import sensitivity_profile as sensitivity_profile
from .analysis.sensitivity import gradient_model as gradient_model
from .analysis.sensitivity import gradient_windows as gradient_windows
from .analysis.sensitivity import steady_response as steady_response
from .analysis.design import get_params as get_params
from .analysis.design import set_params as set_params
from .model.validation import validate as validate
from .analysis.design import ContactDesign as ContactDesign
from .analysis.design import GraphContactDesign as GraphContactDesign
from .analysis.design import with_crown as with_crown
from .analysis.design import reflected_inertia as reflected_inertia
from .analysis.sensitivity import leaves_drive_flank as leaves_drive_flank
from .analysis.sensitivity import check_profile as check_profile
from .analysis.optimise import minimise as minimise
from .analysis.optimise import Budget as Budget
from .analysis.optimise import OptimisationHistory as OptimisationHistory
from .analysis.band_objective import BandObjective as BandObjective
from .analysis.band_objective import band_speeds as band_speeds
from .analysis.optimise import mesh_orders as mesh_orders
from .analysis.optimise import mesh_order_penalty as mesh_order_penalty
from .analysis.campbell import resonance_speeds as resonance_speeds
from .analysis.periodic.problem import AbstractPeriodicProblem as AbstractPeriodicProblem
from .analysis.periodic.problem import excitation_only as excitation_only
from .analysis.periodic.problem import scale_excitation as scale_excitation
from .analysis.periodic.problem import period_revolutions as period_revolutions
from .analysis.periodic.shooting import Shooting as Shooting
from .analysis.periodic.shooting import shooting as shooting
from .analysis.periodic.harmonic import HarmonicBalance as HarmonicBalance
from .analysis.periodic.harmonic import harmonic_balance as harmonic_balance
from .analysis.periodic.torus import torus_balance as torus_balance
from .analysis.periodic.harmonic import combination_harmonics as combination_harmonics
from .analysis.periodic.newton import solve_hbm as solve_hbm
from .analysis.periodic.orbit import Orbit as Orbit
from .analysis.periodic.continuation import OrbitBranch as OrbitBranch
from .analysis.periodic.continuation import Bifurcation as Bifurcation
from .analysis.periodic.orbit import periodic_orbit as periodic_orbit
from .analysis.periodic.continuation import continue_orbits as continue_orbits
from .analysis.periodic.continuation import switch_branch as switch_branch
from .analysis.periodic.response import frequency_response as frequency_response
from .analysis.periodic.response import FrequencyResponse as FrequencyResponse
from .analysis.periodic.response import middle_orbit as middle_orbit
from .analysis.periodic.orbit import march_periods as march_periods
from .analysis.periodic.folds import fold_gradient as fold_gradient
from .analysis.periodic.folds import locate_fold as locate_fold
from .analysis.periodic.folds import FoldCurve as FoldCurve
from .analysis.periodic.folds import fold_curve as fold_curve
from .study.spec import StudySpec as StudySpec
from .study.spec import read_spec as read_study_spec
from .study.spec import parse_spec as parse_study_spec
from .study.sampling import sample_designs as sample_study_designs
from .study.runner import run_study as run_study
from .study.runner import StudyRun as StudyRun
from .study.store import open_store as open_study
from .study.report import summaries as study_summaries
from .study.report import sobol_indices as study_sobol_indices
from .study.report import report as study_report
from .study.report import figures as study_figures
from .study.report import write_report as write_study_report
from . import config as config

__all__ = [
    'AbstractBacklash',
    'AbstractFace',
    'AbstractHertz',
    'AbstractPeriodicProblem',
    'AbstractStiffness',
    'BandObjective',
    'Bearing',
    'BearingSpectrum',
    'Bifurcation',
    'Body',
    'Branch',
    'Budget',
    'CampbellResult',
    'ContactDesign',
    'CoupledCampbell',
    'CoupledModes',
    'CoupledResponse',
    'CoupledSlices',
    'CoupledStatic',
    'CoupledTrain',
    'Disc',
    'Drivetrain',
    'ExactBacklash',
    'FoldCurve',
    'FrequencyResponse',
    'GROUND',
    'Gear',
    'GearMesh',
    'GearPair',
    'GearTrain',
    'GearTrainModel',
    'GraphContactDesign',
    'HOUSING',
    'HarmonicBalance',
    'IndependentSlices',
    'LinearHertz',
    'LinearResponse',
    'Material',
    'MeanStiffness',
    'Mesh',
    'MeshExcitation',
    'Modes',
    'Modifications',
    'Motor',
    'Objective',
    'OptimisationHistory',
    'Orbit',
    'OrbitBranch',
    'ParameterError',
    'Scenario',
    'Shaft',
    'ShaftLine',
    'Shooting',
    'SmoothBacklash',
    'SolverError',
    'StudyRun',
    'StudySpec',
    'SweepResult',
    'TimeHistory',
    'TimeVaryingStiffness',
    'TransientResult',
    'WeberHertz',
    'Windows',
    'as_train',
    'band_speeds',
    'base_radius',
    'bearing_force_spectrum',
    'calibrate_stiffness_scale',
    'calibrated_pair',
    'campbell',
    'check_profile',
    'choose_windows',
    'coexistence',
    'combination_harmonics',
    'config',
    'continue_orbits',
    'coupled_campbell',
    'coupled_linear_response',
    'coupled_modes',
    'coupled_names',
    'coupled_static',
    'drive_regen_drive',
    'elasticities',
    'evaluate_objective',
    'example_train',
    'excitation_only',
    'finite_differences',
    'fold_curve',
    'fold_gradient',
    'frequency_response',
    'get_coupled',
    'get_params',
    'gradient_model',
    'gradient_windows',
    'harmonic_balance',
    'leaves_drive_flank',
    'linear_response',
    'linear_sweep',
    'locate_fold',
    'ltca_excitation',
    'make_model',
    'make_objective',
    'march_periods',
    'mesh_order_penalty',
    'mesh_orders',
    'mesh_state',
    'middle_orbit',
    'minimise',
    'modes',
    'motion_type',
    'open_study',
    'paper_gear_pair',
    'paper_graph',
    'paper_ripple_map',
    'paper_train',
    'paper_train_ltca',
    'parse_study_spec',
    'period_revolutions',
    'periodic_orbit',
    'planetary_stage',
    'read_excitation_csv',
    'read_study_spec',
    'record_steady',
    'reflected_inertia',
    'resonance_speeds',
    'reversal',
    'rms_about_mean',
    'run_study',
    'run_transient',
    'sample_study_designs',
    'scale_excitation',
    'sensitivity_profile',
    'set_coupled',
    'set_params',
    'shooting',
    'simulate',
    'solve_contact',
    'solve_hbm',
    'static_equilibrium',
    'steady_metrics',
    'steady_response',
    'steady_start',
    'study_figures',
    'study_report',
    'study_sobol_indices',
    'study_summaries',
    'sweep_continuation',
    'sweep_parallel',
    'switch_branch',
    'torus_balance',
    'transient_metrics',
    'validate',
    'value_and_gradient',
    'vector_field',
    'with_crown',
    'with_ltca_excitations',
    'write_study_report',
]
