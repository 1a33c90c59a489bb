"""The study spec: a TOML file that says which designs to run and what to measure.

Read with :func:`read_spec` (a file) or :func:`parse_spec` (a dict), checked whole
before any work starts: an unknown key, an unknown parameter name, a negative standard
deviation, a distribution that can put a positive quantity (an inertia, a stiffness, a
backlash) at or below zero, an empty speed band each raise :class:`ParameterError`
naming the section, the key and the value. ``docs/study.md`` documents every key;
the short form::

    [base]
    train = "A"                  # or config = "mine.toml", or example = "single-stage"
    torque = 200                 # N m (with train)
    set = ["ripple=0.3"]         # optional --set overrides of the base (SI units)
    [vary]
    I1 = { dist = "uniform", low = 0.010, high = 0.015 }         # kg m^2
    ripple = { dist = "normal", mean = 0.3, std = 0.03 }
    te = { dist = "uniform", tol = 0.2, scales = ["mesh.*.delta.*"] }  # a factor
    [sampling]
    method = "lhs"               # "mc", "lhs", "sobol", "grid"
    samples = 64
    seed = 1
    [analysis]
    kind = "sweep"
    rpm = "5000:9000:100"        # rev/min
    ze = 12
    model = "nti"
    direction = "both"
    [run]
    batch = 16

Distributions (SI units of the parameter; ``mean``/``median`` default to the base value):

==============  =============================================  =========================
dist            keys                                           values
==============  =============================================  =========================
uniform         ``low``, ``high``, or ``tol`` (relative)       [low, high]
normal          ``mean``, ``std`` or ``cv`` (std / |mean|)     the real line
truncnormal     ``mean``, ``std``/``cv``, ``low``, ``high``    [low, high]
lognormal       ``median``, ``sigma`` (std of the log)         (0, inf)
levels          ``levels = [...]`` (``method = "grid"``)       the levels given
==============  =============================================  =========================

A ``scales = [NAME, ...]`` entry makes the parameter a dimensionless *factor* that
multiplies the base value of every named parameter (``*`` matches any part of a dotted
name: ``mesh.*.delta.*`` is every loaded-TE harmonic amplitude of every mesh); its
``mean``/``median`` default to 1.

The ``[vary]`` table is read by :mod:`jaxgear.study.variables` (one :class:`Variable` per
parameter); the checks every table goes through are in :mod:`jaxgear.study.spec_checks`.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import config as cfg
from .._errors import ParameterError
from ..analysis.sensitivity import OBJECTIVES
from ..examples import example_toml
from ..io.rotor_writer import rotor_to_toml
from ..model.coupled.train import CoupledTrain
from ..model.equations import make_model
from ..model.graph import as_train
from ..model.paths import resolve_name
from ..model.presets import DAMPING, paper_train
from ..io.speeds import parse_rpm
from .spec_checks import check_keys, fail, table_number
from .variables import DISTRIBUTIONS, NORMAL_REACH, U_CLIP, Variable, parse_variable

__all__ = ["DISTRIBUTIONS", "MAX_DESIGNS", "METHODS", "MODELS", "NORMAL_REACH", "U_CLIP", "StudySpec", "Variable",
           "parse_spec", "read_spec"]

METHODS = ("mc", "lhs", "sobol", "grid")
MODELS = ("nti", "ntv", "3dof")
#: Most designs one study may hold.
MAX_DESIGNS = 10_000_000

_SECTIONS = {
    "base": {"train", "torque", "config", "example", "damping", "set"},
    "vary": None,                       # parameter names
    "sampling": {"method", "samples", "seed", "second_order"},
    "analysis": {"kind", "rpm", "ze", "ripple", "model", "backlash", "width", "direction",
                 "band", "steps_per_cycle", "measure_revs", "objective", "folds"},
    "run": {"batch"},
}
_REQUIRED = {"base": (), "vary": (), "sampling": ("method", "samples"), "analysis": ("kind", "rpm")}
_OBJECTIVE_KEYS = {"kind", "coordinate", "branch"}


@dataclass
class StudySpec:
    """A checked study spec (see the module docstring).

    Attributes:
        raw: the spec as read (a dict, for the store's attributes).
        base: the base train (:class:`jaxgear.GearTrain`, the overrides applied).
        title: what the base is, e.g. "train A, 200 N m".
        variables: the varied parameters, in the order of the ``param`` dimension.
        method, samples, seed, second_order: the sampling.
        rpm: the speed grid (rev/min), ascending.
        band: (lo, hi) rev/min of the report's band (default the grid's ends).
        directions: ("up", "down"), ("up",) or ("down",).
        model, backlash, width, steps_per_cycle, measure_revs: the analysis.
        objective: None or {"kind", "coordinate", "branch"} for an objective and gradient.
        folds: 0, or the most fold speeds kept per design of the ripple-only periodic
            orbits over the band (:func:`jaxgear.study.batch.design_folds`).
        batch: designs per batch.
    """

    raw: dict
    base: object
    title: str
    variables: list
    method: str
    samples: int
    seed: int
    rpm: np.ndarray
    band: tuple
    directions: tuple
    model: str = "nti"
    backlash: str = "exact"
    width: float | None = None
    steps_per_cycle: int = 16
    measure_revs: float | None = None
    objective: dict | None = None
    folds: int = 0
    second_order: bool = False
    batch: int = 16
    source: str = ""
    base_text: str = field(default="", repr=False)

    @property
    def names(self) -> list:
        return [v.name for v in self.variables]

    @property
    def designs(self) -> int:
        """How many designs the sampling makes."""
        p = len(self.variables)
        if self.method == "sobol":
            return self.samples * (2 * p + 2 if self.second_order else p + 2)
        if self.method == "grid":
            return int(np.prod([len(v.args["levels"]) for v in self.variables]))
        return self.samples

    def fingerprint(self) -> str:
        """A hash of everything that decides the results: the spec (as parsed, not its
        text: comments and layout do not count) and the base train, written out."""
        text = json.dumps(self.raw, sort_keys=True, default=str) + "\n" + self.base_text
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def make_model(self):
        return make_model(self.model, self.backlash, width=self.width)


# ---- reading -----------------------------------------------------------------------
def read_spec(path) -> StudySpec:
    """Read and check the study spec at ``path`` (a TOML file)."""
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"study spec {path}: no such file")
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"study spec {path}: not valid TOML: {err}") from None
    return parse_spec(raw, where=str(path), root=p.parent)


def _base(tbl, where, root):
    """(train, title, source text) of the [base] table."""
    check_keys(tbl, _SECTIONS["base"], where)
    kinds = [k for k in ("train", "config", "example") if k in tbl]
    if len(kinds) > 1:
        fail(where, f"give one of train, config, example; got {', '.join(kinds)}")
    damping = tbl.get("damping")
    if damping is not None and damping not in DAMPING:
        fail(where, f"damping = {damping!r}: choose {', '.join(sorted(DAMPING))}")
    if "torque" in tbl and kinds and kinds[0] != "train":
        fail(where, f"torque goes with train, not {kinds[0]} (set it with set = [\"torque=...\"])")
    kind = kinds[0] if kinds else "train"
    if kind == "train":
        name = tbl.get("train", "A")
        if name not in ("A", "B", "C"):
            fail(where, f"train = {name!r}: choose A, B or C (the paper's Table 3)")
        torque = table_number(tbl, "torque", where, default=200.0)
        system = paper_train(name, torque, damping=damping or "steady")
        title = f"train {name}, {torque:g} N m"
    else:
        if kind == "config":
            path = Path(tbl["config"])
            path = path if path.is_absolute() else Path(root) / path
            title = f"config {path.name}"
            system = cfg.read_config(path)
        else:
            try:
                text = example_toml(tbl["example"])
            except ParameterError as err:
                fail(where, str(err))
            title = f"example {tbl['example']}"
            system = cfg.parse_config(text, where=f"example {tbl['example']}")
        if damping is not None:
            alpha, beta = DAMPING[damping]
            system = cfg.apply_overrides(system, [f"alpha={alpha}", f"beta={beta}"])
    sets = tbl.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
        fail(where, f"set = {sets!r}: must be a list of \"NAME=VALUE\" strings")
    return system, title, sets


def parse_spec(raw: dict, where: str = "study spec", root=".") -> StudySpec:
    """Check a spec (a dict as read from TOML); a :class:`StudySpec`.

    Args:
        raw: the spec.
        where: how errors name it (the file's path).
        root: folder that a relative ``[base] config`` path is relative to.
    """
    if not isinstance(raw, dict):
        fail(where, "must be a table")
    check_keys(raw, _SECTIONS, where)
    for sec in ("vary", "sampling", "analysis"):
        if sec not in raw:
            fail(where, f"the [{sec}] table is missing")
    for sec, allowed in _SECTIONS.items():
        if allowed is not None and sec in raw:
            check_keys(raw[sec], allowed, f"{where} [{sec}]")
        for key in _REQUIRED.get(sec, ()):
            if key not in raw.get(sec, {}):
                fail(f"{where} [{sec}]", f"{key} is missing")

    # analysis first: ze and ripple belong to the base
    an, w = raw["analysis"], f"{where} [analysis]"
    if an["kind"] != "sweep":
        fail(w, f"kind = {an['kind']!r}: the study analysis is \"sweep\" (up/down continuation)")
    try:
        rpm = parse_rpm(an["rpm"], "rpm")
    except ParameterError as err:
        fail(w, str(err))
    model = an.get("model", "nti")
    if model not in MODELS:
        fail(w, f"model = {model!r}: choose {', '.join(MODELS)}")
    backlash = an.get("backlash", "exact")
    if backlash not in ("exact", "smooth"):
        fail(w, f"backlash = {backlash!r}: choose exact or smooth")
    width = table_number(an, "width", w, positive=True) if "width" in an else None
    if width is not None and backlash != "smooth":
        fail(w, "width goes with backlash = \"smooth\"")
    direction = an.get("direction", "both")
    if direction not in ("up", "down", "both"):
        fail(w, f"direction = {direction!r}: choose up, down or both")
    directions = ("up", "down") if direction == "both" else (direction,)
    spc = table_number(an, "steps_per_cycle", w, positive=True, integer=True, default=16)
    if spc < 4:
        fail(w, f"steps_per_cycle = {spc}: need at least 4")
    measure = table_number(an, "measure_revs", w, positive=True) if "measure_revs" in an else None
    band = an.get("band")
    if band is None:
        band = (float(rpm[0]), float(rpm[-1]))
    else:
        if (not isinstance(band, list) or len(band) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in band)):
            fail(w, f"band = {band!r}: write [low, high] in rev/min")
        band = (float(band[0]), float(band[1]))
        if not band[0] < band[1] or band[1] < rpm[0] or band[0] > rpm[-1]:
            fail(w, f"band = {list(band)} rev/min: need low < high inside the speeds"
                    f" {rpm[0]:g}-{rpm[-1]:g} rev/min")
    objective = None
    if "objective" in an:
        ob, wo = an["objective"], f"{where} [analysis.objective]"
        check_keys(ob, _OBJECTIVE_KEYS, wo)
        kind = ob.get("kind")
        if kind not in OBJECTIVES or kind == "rms":
            fail(wo, f"kind = {kind!r}: choose band-rms, band-peak or force-peak (over the speeds)")
        coordinate = table_number(ob, "coordinate", wo, integer=True, default=0)
        branch = ob.get("branch", "up")
        if branch not in ("up", "down", "equilibrium"):
            fail(wo, f"branch = {branch!r}: choose up, down or equilibrium")
        objective = {"kind": kind, "coordinate": coordinate, "branch": branch}

    folds = an.get("folds", False)
    if isinstance(folds, bool):
        folds = 4 if folds else 0
    elif not isinstance(folds, int) or not 1 <= folds <= 16:
        fail(w, f"folds = {folds!r}: true, false, or the most folds kept per design (1..16)")
    if folds and model == "3dof":
        fail(w, "folds: the periodic orbits of the study are those of the drive-mode models (nti, ntv)")

    # base
    system, title, sets = _base(raw.get("base", {}), f"{where} [base]", root)
    extra = []
    if "ze" in an:
        extra.append(f"ze={table_number(an, 'ze', w, positive=True)}")
    if "ripple" in an:
        extra.append(f"ripple={table_number(an, 'ripple', w)}")
    try:
        system = cfg.apply_overrides(system, sets + extra)
    except ParameterError as err:
        fail(f"{where} [base] set", str(err))
    train = as_train(system)

    # vary
    vary = raw["vary"]
    if not isinstance(vary, dict) or not vary:
        fail(f"{where} [vary]", "name at least one parameter to vary")
    variables = [parse_variable(name, tbl, train, f"{where} [vary] {name}") for name, tbl in vary.items()]
    dotted = {}
    for v in variables:
        for t in (v.targets or (resolve_name(train, v.name),)):
            if t in dotted:
                fail(f"{where} [vary]", f"{v.name} and {dotted[t]} both set {t}")
            dotted[t] = v.name

    # sampling
    sm, w = raw["sampling"], f"{where} [sampling]"
    method = sm["method"]
    if method not in METHODS:
        fail(w, f"method = {method!r}: choose {', '.join(METHODS)}")
    levels = [v.name for v in variables if v.dist == "levels"]
    if method == "grid" and len(levels) != len(variables):
        fail(w, "method = \"grid\" needs levels = [...] for every parameter; not: "
                + ", ".join(v.name for v in variables if v.dist != "levels"))
    if method != "grid" and levels:
        fail(w, f"levels ({', '.join(levels)}) go with method = \"grid\"; give a distribution instead")
    samples = table_number(sm, "samples", w, positive=True, integer=True)
    seed = table_number(sm, "seed", w, integer=True, default=0)
    if seed < 0:
        fail(w, f"seed = {seed}: must be >= 0")
    second = sm.get("second_order", False)
    if not isinstance(second, bool):
        fail(w, f"second_order = {second!r}: true or false")
    if method == "sobol" and samples & (samples - 1):
        fail(w, f"samples = {samples}: Sobol/Saltelli sampling needs a power of 2 (e.g. {1 << samples.bit_length()})")
    run = raw.get("run", {})
    batch = table_number(run, "batch", f"{where} [run]", positive=True, integer=True, default=16)
    spec = StudySpec(raw=raw, base=train, title=title, variables=variables, method=method,
                     samples=samples, seed=seed, rpm=rpm, band=band, directions=directions,
                     model=model, backlash=backlash, width=width, steps_per_cycle=spc,
                     measure_revs=measure, objective=objective, folds=folds, second_order=second, batch=batch,
                     source=where)
    if spec.designs > MAX_DESIGNS:
        fail(w, f"{spec.designs} designs; at most {MAX_DESIGNS}")
    if objective is not None:
        n = len(train.coordinate_names(model == "3dof")) if objective["kind"] != "force-peak" else len(train.meshes)
        if not 0 <= objective["coordinate"] < n:
            fail(f"{where} [analysis.objective]", f"coordinate = {objective['coordinate']}: choose 0..{n - 1}")
    if isinstance(train, CoupledTrain):
        spec.base_text = rotor_to_toml(train)
    else:
        spec.base_text = cfg.graph_to_toml(train)
    return spec
