"""jaxgear: differentiable dynamics of electric-vehicle gear trains in JAX.

The model is Donmez & Kahraman (2024), written out in docs/model.md: a motor driving a
two-stage helical countershaft train (3 shafts, 4 gears, 2 meshes with backlash)
into the vehicle, and generalised there to any gear train as a graph of bodies, shafts
and meshes (:class:`GearTrain`), planetary stages included. SI units throughout. Importing jaxgear turns on 64-bit floats in
JAX (``jax_enable_x64``): the mesh deflections (um) ride on backlash and static
offsets a thousand times larger, and single precision loses them.

Importing jaxgear also turns on JAX's persistent compilation cache (see
:mod:`jaxgear._runtime`: where it lives, ``JAXGEAR_NO_CACHE=1`` to switch it off).

The public names below are loaded lazily (PEP 562): ``import jaxgear`` imports JAX and
nothing heavy; ``jaxgear.simulate`` (or ``from jaxgear import simulate``) imports the
module that defines it on first use, so diffrax, the LTCA contact code, the
sensitivity/design code and matplotlib load only when something needs them.

Result conventions: the results of analyses hold NumPy ``float64`` arrays (integer codes
for motion types), speeds ascending whatever order they were run in, per-speed arrays
shaped ``(speeds, ...)``, e.g. ``(speeds, meshes)`` (:class:`Modes`, :class:`Branch`,
:class:`SweepResult`, :func:`get_params`). Under ``jax.grad``/``jit`` a differentiable
analysis (:func:`modes`) returns the traced JAX values instead. Parameters and models
(:class:`Drivetrain`, :class:`GearTrain`, :class:`GearTrainModel`) are JAX pytrees.
"""

import importlib as _importlib

import jax as _jax

_jax.config.update("jax_enable_x64", True)

from . import _runtime as _runtime  # noqa: E402

_runtime.enable_compilation_cache()

from ._version import __version__  # noqa: E402,F401

# Public name -> "module:attribute" (module relative to this package; no ":attribute"
# means the module itself). To export a new name, add ONE line here: nothing else to
# edit (``__all__``, ``dir(jaxgear)`` and ``from jaxgear import NAME`` follow the table).
_EXPORTS = {
    # errors
    "ParameterError": "._errors:ParameterError",
    "SolverError": "._errors:SolverError",
    # force laws
    "AbstractBacklash": ".model.forcelaw:AbstractBacklash",
    "ExactBacklash": ".model.forcelaw:ExactBacklash",
    "SmoothBacklash": ".model.forcelaw:SmoothBacklash",
    # parameters, graph, presets
    "Drivetrain": ".model.drivetrain:Drivetrain",
    "MeshExcitation": ".model.mesh_excitation:MeshExcitation",
    "Motor": ".model.motor:Motor",
    "paper_ripple_map": ".model.motor:paper_ripple_map",
    "base_radius": ".model.drivetrain:base_radius",
    "GROUND": ".model.parts:GROUND",
    "HOUSING": ".model.parts:HOUSING",
    "Body": ".model.parts:Body",
    "GearTrain": ".model.graph:GearTrain",
    "Mesh": ".model.parts:Mesh",
    "Shaft": ".model.parts:Shaft",
    "as_train": ".model.graph:as_train",
    "paper_graph": ".model.graph:paper_graph",
    "planetary_stage": ".model.planetary:planetary_stage",
    "paper_train": ".model.presets:paper_train",
    # the coupled lateral-torsional-axial model (docs/coupled.md)
    "CoupledTrain": ".model.coupled.train:CoupledTrain",
    "ShaftLine": ".model.coupled.parts:ShaftLine",
    "Material": ".model.coupled.parts:Material",
    "Disc": ".model.coupled.parts:Disc",
    "Gear": ".model.coupled.parts:Gear",
    "Bearing": ".model.coupled.parts:Bearing",
    "GearMesh": ".model.coupled.parts:GearMesh",
    # equations of motion
    "AbstractStiffness": ".model.equations:AbstractStiffness",
    "GearTrainModel": ".model.equations:GearTrainModel",
    "MeanStiffness": ".model.equations:MeanStiffness",
    "TimeVaryingStiffness": ".model.equations:TimeVaryingStiffness",
    "make_model": ".model.equations:make_model",
    "mesh_state": ".model.equations:mesh_state",
    "static_equilibrium": ".model.equations:static_equilibrium",
    "vector_field": ".model.equations:vector_field",
    # linear analyses
    "Modes": ".analysis.modes:Modes",
    "modes": ".analysis.modes:modes",
    "LinearResponse": ".analysis.linear:LinearResponse",
    "linear_response": ".analysis.linear:linear_response",
    "linear_sweep": ".analysis.linear:linear_sweep",
    "CampbellResult": ".analysis.campbell:CampbellResult",
    "campbell": ".analysis.campbell:campbell",
    "CoupledModes": ".analysis.coupled_modes:CoupledModes",
    "coupled_modes": ".analysis.coupled_modes:coupled_modes",
    "CoupledStatic": ".analysis.coupled_static:CoupledStatic",
    "coupled_static": ".analysis.coupled_static:coupled_static",
    "CoupledCampbell": ".analysis.coupled_campbell:CoupledCampbell",
    "coupled_campbell": ".analysis.coupled_campbell:coupled_campbell",
    "CoupledResponse": ".analysis.coupled_response:CoupledResponse",
    "coupled_linear_response": ".analysis.coupled_response:coupled_linear_response",
    "BearingSpectrum": ".analysis.coupled_history:BearingSpectrum",
    "bearing_force_spectrum": ".analysis.coupled_history:bearing_force_spectrum",
    "set_coupled": ".model.coupled.paths:set_coupled",
    "get_coupled": ".model.coupled.paths:get_coupled",
    "coupled_names": ".model.coupled.paths:coupled_names",
    "example_train": ".examples:example_train",
    # metrics
    "motion_type": ".analysis.metrics:motion_type",
    "rms_about_mean": ".analysis.metrics:rms_about_mean",
    "steady_metrics": ".analysis.metrics:steady_metrics",
    # simulation, sweeps, transients (diffrax loads with simulate/transient)
    "TimeHistory": ".analysis.simulate:TimeHistory",
    "simulate": ".analysis.simulate:simulate",
    "SweepResult": ".analysis.sweep:SweepResult",
    "Branch": ".analysis.sweep:Branch",
    "Windows": ".analysis.sweep:Windows",
    "choose_windows": ".analysis.sweep:choose_windows",
    "coexistence": ".analysis.sweep:coexistence",
    "record_steady": ".analysis.sweep:record_steady",
    "sweep_continuation": ".analysis.sweep:sweep_continuation",
    "sweep_parallel": ".analysis.sweep:sweep_parallel",
    "Scenario": ".analysis.transient:Scenario",
    "TransientResult": ".analysis.transient:TransientResult",
    "drive_regen_drive": ".analysis.transient:drive_regen_drive",
    "reversal": ".analysis.transient:reversal",
    "run_transient": ".analysis.transient:run_transient",
    "steady_start": ".analysis.transient:steady_start",
    "transient_metrics": ".analysis.transient:transient_metrics",
    # tooth contact (LTCA) and TE import
    "GearPair": ".contact.ltca:GearPair",
    "Modifications": ".contact.ltca:Modifications",
    "ltca_excitation": ".contact.ltca:ltca_excitation",
    "paper_gear_pair": ".contact.ltca:paper_gear_pair",
    "paper_train_ltca": ".contact.ltca:paper_train_ltca",
    "solve_contact": ".contact.ltca:solve_contact",
    "with_ltca_excitations": ".contact.ltca:with_ltca_excitations",
    "calibrate_stiffness_scale": ".contact.ltca:calibrate_stiffness_scale",
    "calibrated_pair": ".contact.ltca:calibrated_pair",
    "AbstractHertz": ".contact.hertz:AbstractHertz",
    "LinearHertz": ".contact.hertz:LinearHertz",
    "WeberHertz": ".contact.hertz:WeberHertz",
    "AbstractFace": ".contact.face:AbstractFace",
    "CoupledSlices": ".contact.face:CoupledSlices",
    "IndependentSlices": ".contact.face:IndependentSlices",
    "read_excitation_csv": ".contact.te_import:read_excitation_csv",
    # sensitivities and design parameters
    "Objective": ".analysis.sensitivity:Objective",
    "make_objective": ".analysis.sensitivity:make_objective",
    "evaluate_objective": ".analysis.sensitivity:evaluate_objective",
    "value_and_gradient": ".analysis.sensitivity:value_and_gradient",
    "finite_differences": ".analysis.sensitivity:finite_differences",
    "elasticities": ".analysis.sensitivity:elasticities",
    "sensitivity_profile": ".analysis.sensitivity:sensitivity_profile",
    "gradient_model": ".analysis.sensitivity:gradient_model",
    "gradient_windows": ".analysis.sensitivity:gradient_windows",
    "steady_response": ".analysis.sensitivity:steady_response",
    "get_params": ".analysis.design:get_params",
    "set_params": ".analysis.design:set_params",
    "validate": ".model.validation:validate",
    "ContactDesign": ".analysis.design:ContactDesign",
    "GraphContactDesign": ".analysis.design:GraphContactDesign",
    "with_crown": ".analysis.design:with_crown",
    "reflected_inertia": ".analysis.design:reflected_inertia",
    "leaves_drive_flank": ".analysis.sensitivity:leaves_drive_flank",
    "check_profile": ".analysis.sensitivity:check_profile",
    # bounded design optimisation
    "minimise": ".analysis.optimise:minimise",
    "Budget": ".analysis.optimise:Budget",
    "OptimisationHistory": ".analysis.optimise:OptimisationHistory",
    "BandObjective": ".analysis.band_objective:BandObjective",
    "band_speeds": ".analysis.band_objective:band_speeds",
    "mesh_orders": ".analysis.optimise:mesh_orders",
    "mesh_order_penalty": ".analysis.optimise:mesh_order_penalty",
    "resonance_speeds": ".analysis.campbell:resonance_speeds",
    # periodic orbits, stability, continuation, folds
    "AbstractPeriodicProblem": ".analysis.periodic.problem:AbstractPeriodicProblem",
    "excitation_only": ".analysis.periodic.problem:excitation_only",
    "scale_excitation": ".analysis.periodic.problem:scale_excitation",
    "period_revolutions": ".analysis.periodic.problem:period_revolutions",
    "Shooting": ".analysis.periodic.shooting:Shooting",
    "shooting": ".analysis.periodic.shooting:shooting",
    "HarmonicBalance": ".analysis.periodic.harmonic:HarmonicBalance",
    "harmonic_balance": ".analysis.periodic.harmonic:harmonic_balance",
    "torus_balance": ".analysis.periodic.torus:torus_balance",
    "combination_harmonics": ".analysis.periodic.harmonic:combination_harmonics",
    "solve_hbm": ".analysis.periodic.newton:solve_hbm",
    "Orbit": ".analysis.periodic.orbit:Orbit",
    "OrbitBranch": ".analysis.periodic.continuation:OrbitBranch",
    "Bifurcation": ".analysis.periodic.continuation:Bifurcation",
    "periodic_orbit": ".analysis.periodic.orbit:periodic_orbit",
    "continue_orbits": ".analysis.periodic.continuation:continue_orbits",
    "switch_branch": ".analysis.periodic.continuation:switch_branch",
    "frequency_response": ".analysis.periodic.response:frequency_response",
    "FrequencyResponse": ".analysis.periodic.response:FrequencyResponse",
    "middle_orbit": ".analysis.periodic.response:middle_orbit",
    "march_periods": ".analysis.periodic.orbit:march_periods",
    "fold_gradient": ".analysis.periodic.folds:fold_gradient",
    "locate_fold": ".analysis.periodic.folds:locate_fold",
    "FoldCurve": ".analysis.periodic.folds:FoldCurve",
    "fold_curve": ".analysis.periodic.folds:fold_curve",
    # design studies (the "study" extra: xarray, zarr, scipy, SALib). Every name says
    # "study": a verb first for what acts (read, parse, sample, run, open, write), the
    # result's name for what a study yields (summaries, Sobol indices, report, figures)
    "StudySpec": ".study.spec:StudySpec",
    "read_study_spec": ".study.spec:read_spec",
    "parse_study_spec": ".study.spec:parse_spec",
    "sample_study_designs": ".study.sampling:sample_designs",
    "run_study": ".study.runner:run_study",
    "StudyRun": ".study.runner:StudyRun",
    "open_study": ".study.store:open_store",
    "study_summaries": ".study.report:summaries",
    "study_sobol_indices": ".study.report:sobol_indices",
    "study_report": ".study.report:report",
    "study_figures": ".study.report:figures",
    "write_study_report": ".study.report:write_report",
    # modules
    "config": ".config",
}

# Subpackages reachable as attributes (``jaxgear.analysis`` ...) without an explicit import.
_SUBMODULES = frozenset({"analysis", "model", "contact", "cli", "examples", "io", "output",
                         "plotting", "figures", "study"})

# Old public name -> its new name: renamed for clarity, still reachable under the old one
# with a DeprecationWarning (not in ``__all__``). To rename a public name, give the new
# name its line in _EXPORTS and move the old one here.
_DEPRECATED: dict[str, str] = {
    "march": "march_periods",
    "sample_designs": "sample_study_designs",
    "sobol_indices": "study_sobol_indices",
    "evaluate": "evaluate_objective",
    "rms": "rms_about_mean",
    "separation": "leaves_drive_flank",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """Import the module that defines public ``name`` on first use (PEP 562)."""
    if name in _DEPRECATED:
        import warnings

        new = _DEPRECATED[name]
        warnings.warn(f"jaxgear.{name} is deprecated: use jaxgear.{new}", DeprecationWarning,
                      stacklevel=2)
        return __getattr__(new)
    target = _EXPORTS.get(name)
    if target is None:
        if name in _SUBMODULES:
            return _importlib.import_module(f".{name}", __name__)
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module_name, _, attr = target.partition(":")
    module = _importlib.import_module(module_name, __name__)
    value = getattr(module, attr) if attr else module
    globals()[name] = value                      # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
