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
"""

from __future__ import annotations

import difflib
import fnmatch
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._errors import ParameterError
from .. import config as cfg
from ..analysis.sensitivity import OBJECTIVES
from ..examples import example_toml
from ..model.equations import make_model
from ..model.graph import as_train
from ..model.paths import _lookup, _paths, get_value, parameter_names, resolve_name
from ..model.presets import DAMPING, paper_train
from ..speeds import parse_rpm

METHODS = ("mc", "lhs", "sobol", "grid")
DISTRIBUTIONS = ("uniform", "normal", "truncnormal", "lognormal", "levels")
MODELS = ("nti", "ntv", "3dof")
#: The sampler draws no normal value further than this many standard deviations from
#: the mean (:func:`jaxgear.study.sampling.sample_designs` clips the probabilities to
#: [U_CLIP, 1 - U_CLIP]); a normal law on a quantity that may be zero but not negative is
#: accepted when mean - NORMAL_REACH std >= 0. A quantity that must be > 0 (an inertia, a
#: stiffness, a backlash) takes no untruncated normal law at all.
NORMAL_REACH = 6.5
U_CLIP = 1e-10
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
_DIST_KEYS = {
    "uniform": {"low", "high", "tol"},
    "normal": {"mean", "std", "cv"},
    "truncnormal": {"mean", "std", "cv", "low", "high"},
    "lognormal": {"median", "sigma"},
    "levels": {"levels"},
}
_OBJECTIVE_KEYS = {"kind", "coordinate", "branch"}


@dataclass(frozen=True)
class Variable:
    """One varied parameter: its name, distribution and (for a factor) its targets.

    Attributes:
        name: the ``--set`` name (dotted or short) or, for a factor, a free name.
        unit: SI unit ("-" for a factor).
        dist: one of :data:`DISTRIBUTIONS`.
        args: the distribution's numbers, resolved (``low``/``high``, ``mean``/``std``,
            ``mu``/``sigma`` of the log, or ``levels``), SI units.
        base: the value in the base train (1 for a factor).
        targets: for a factor, the dotted names it multiplies; else ().
        target_base: the base values of the targets.
    """

    name: str
    unit: str
    dist: str
    args: dict
    base: float
    targets: tuple = ()
    target_base: tuple = ()

    def describe(self) -> dict:
        d = {"name": self.name, "unit": self.unit, "dist": self.dist, **self.args, "base": self.base}
        if self.targets:
            d["scales"] = list(self.targets)
        return d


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


def _fail(where, msg):
    raise ParameterError(f"{where}: {msg}")


def _check_keys(tbl, allowed, where):
    if not isinstance(tbl, dict):
        _fail(where, f"must be a table, got {tbl!r}")
    unknown = sorted(set(tbl) - set(allowed))
    if unknown:
        hints = [difflib.get_close_matches(k, list(allowed), n=1) for k in unknown]
        said = ", ".join(f"{k!r}" + (f" (did you mean {h[0]!r}?)" if h else "") for k, h in zip(unknown, hints))
        _fail(where, f"unknown key {said}; known: {', '.join(sorted(allowed))}")


def _number(tbl, key, where, *, positive=False, integer=False, default=None):
    if key not in tbl:
        if default is None:
            _fail(where, f"{key} is missing")
        return default
    v = tbl[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        _fail(where, f"{key} = {v!r}: must be a number")
    if not math.isfinite(v):
        _fail(where, f"{key} = {v!r}: must be finite")
    if integer and (not float(v).is_integer()):
        _fail(where, f"{key} = {v!r}: must be a whole number")
    if positive and not v > 0:
        _fail(where, f"{key} = {v!r}: must be > 0")
    return int(v) if integer else float(v)


def _base(tbl, where, root):
    """(train, title, source text) of the [base] table."""
    _check_keys(tbl, _SECTIONS["base"], where)
    kinds = [k for k in ("train", "config", "example") if k in tbl]
    if len(kinds) > 1:
        _fail(where, f"give one of train, config, example; got {', '.join(kinds)}")
    damping = tbl.get("damping")
    if damping is not None and damping not in DAMPING:
        _fail(where, f"damping = {damping!r}: choose {', '.join(sorted(DAMPING))}")
    if "torque" in tbl and kinds and kinds[0] != "train":
        _fail(where, f"torque goes with train, not {kinds[0]} (set it with set = [\"torque=...\"])")
    kind = kinds[0] if kinds else "train"
    if kind == "train":
        name = tbl.get("train", "A")
        if name not in ("A", "B", "C"):
            _fail(where, f"train = {name!r}: choose A, B or C (the paper's Table 3)")
        torque = _number(tbl, "torque", where, default=200.0)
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
                _fail(where, str(err))
            title = f"example {tbl['example']}"
            system = cfg.parse_config(text, where=f"example {tbl['example']}")
        if damping is not None:
            alpha, beta = DAMPING[damping]
            system = cfg.apply_overrides(system, [f"alpha={alpha}", f"beta={beta}"])
    sets = tbl.get("set", [])
    if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
        _fail(where, f"set = {sets!r}: must be a list of \"NAME=VALUE\" strings")
    return system, title, sets


def _targets(train, patterns, where):
    if not isinstance(patterns, list) or not patterns or not all(isinstance(p, str) for p in patterns):
        _fail(where, f"scales = {patterns!r}: must be a non-empty list of parameter names")
    names = list(parameter_names(train))
    out = []
    for pat in patterns:
        if any(c in pat for c in "*?["):
            hit = [n for n in names if fnmatch.fnmatchcase(n, pat)]
            if not hit:
                _fail(where, f"scales: {pat!r} matches no parameter of the base train"
                             " (`jaxgear config --names` lists them)")
        else:
            try:
                hit = [resolve_name(train, pat)]
            except ParameterError as err:
                _fail(where, f"scales: {err}")
        out += [h for h in hit if h not in out]
    return tuple(out)


def _check_of(train, dotted):
    return _lookup(_paths(train), dotted)[1].check


def _variable(name, tbl, train, where) -> Variable:
    if not isinstance(tbl, dict):
        _fail(where, f"must be a table such as {{ dist = \"uniform\", low = ..., high = ... }}, got {tbl!r}")
    dist = tbl.get("dist", "levels" if "levels" in tbl else None)
    if dist not in DISTRIBUTIONS:
        _fail(where, f"dist = {dist!r}: choose {', '.join(DISTRIBUTIONS)}")
    _check_keys(tbl, _DIST_KEYS[dist] | {"dist", "scales"}, where)
    if "scales" in tbl:
        if name in parameter_names(train):
            _fail(where, f"a factor (scales = ...) needs a name of its own, not the parameter {name!r}")
        targets = _targets(train, tbl["scales"], where)
        target_base = tuple(float(np.asarray(get_value(train, t))) for t in targets)
        checks = {_check_of(train, t) for t in targets}
        check = "positive" if "positive" in checks else "nonnegative" if "nonnegative" in checks else "finite"
        base, unit, label = 1.0, "-", f"factor {name} (on {', '.join(targets[:3])}{', ...' if len(targets) > 3 else ''})"
    else:
        try:
            dotted, path = _lookup(_paths(train), name)
        except ParameterError as err:
            _fail(where, str(err))
        targets, target_base = (), ()
        check, unit = path.check, path.unit
        base = float(np.asarray(get_value(train, dotted)))
        label = name
    args = {}
    if dist == "levels":
        levels = tbl.get("levels")
        if (not isinstance(levels, list) or not levels
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in levels)):
            _fail(where, f"levels = {levels!r}: must be a non-empty list of finite numbers")
        args["levels"] = [float(v) for v in levels]
        lo = min(args["levels"])
        hi = max(args["levels"])
    elif dist == "uniform":
        if "tol" in tbl:
            if "low" in tbl or "high" in tbl:
                _fail(where, "give low/high or tol, not both")
            tol = _number(tbl, "tol", where, positive=True)
            lo, hi = base - tol * abs(base), base + tol * abs(base)
        else:
            lo, hi = _number(tbl, "low", where), _number(tbl, "high", where)
        if not lo < hi:
            _fail(where, f"uniform needs low < high, got low = {lo!r}, high = {hi!r}")
        args.update(low=lo, high=hi)
    elif dist in ("normal", "truncnormal"):
        mean = _number(tbl, "mean", where, default=base)
        if "std" in tbl and "cv" in tbl:
            _fail(where, "give std or cv, not both")
        if "cv" in tbl:
            std = _number(tbl, "cv", where) * abs(mean)
            key, val = "cv", tbl["cv"]
        else:
            std = _number(tbl, "std", where)
            key, val = "std", std
        if not std > 0:
            _fail(where, f"{key} = {val!r}: the standard deviation must be > 0")
        args.update(mean=mean, std=std)
        lo, hi = -math.inf, math.inf
        if dist == "truncnormal":
            lo = _number(tbl, "low", where, default=-math.inf) if "low" in tbl else -math.inf
            hi = _number(tbl, "high", where) if "high" in tbl else math.inf
            if not lo < hi:
                _fail(where, f"truncnormal needs low < high, got low = {lo!r}, high = {hi!r}")
            args.update(low=lo, high=hi)
    else:                                   # lognormal
        median = _number(tbl, "median", where, default=base)
        if not median > 0:
            _fail(where, f"median = {median!r}: a lognormal needs median > 0")
        sigma = _number(tbl, "sigma", where)
        if not sigma > 0:
            _fail(where, f"sigma = {sigma!r}: the standard deviation of the log must be > 0")
        args.update(mu=math.log(median), sigma=sigma)
        lo, hi = 0.0, math.inf
    floor = {"positive": "> 0", "nonnegative": ">= 0"}.get(check)
    if floor is not None:
        bad = lo <= 0 if check == "positive" else lo < 0
        if dist == "normal" and check == "nonnegative":
            # zero is a valid value (a ripple, a damping, a harmonic amplitude): a normal
            # law is taken where the sampler cannot reach below zero (NORMAL_REACH std)
            bad = args["mean"] - NORMAL_REACH * args["std"] < 0
            lo = args["mean"] - NORMAL_REACH * args["std"]
        if dist == "lognormal":
            bad = False                     # (0, inf)
        if bad:
            fix = ("use truncnormal with low " + floor + " or lognormal" if dist == "normal"
                   else f"raise low to {floor}")
            at = "below zero" if lo == -math.inf else f"at {lo:g} {unit}"
            _fail(where, f"{dist} can put {label} {at}, but it must be {floor}: {fix}")
    return Variable(name=name, unit=unit, dist=dist, args=args, base=base,
                    targets=targets, target_base=target_base)


def parse_spec(raw: dict, where: str = "study spec", root=".") -> StudySpec:
    """Check a spec (a dict as read from TOML); a :class:`StudySpec`.

    Args:
        raw: the spec.
        where: how errors name it (the file's path).
        root: folder that a relative ``[base] config`` path is relative to.
    """
    if not isinstance(raw, dict):
        _fail(where, "must be a table")
    _check_keys(raw, _SECTIONS, where)
    for sec in ("vary", "sampling", "analysis"):
        if sec not in raw:
            _fail(where, f"the [{sec}] table is missing")
    for sec, allowed in _SECTIONS.items():
        if allowed is not None and sec in raw:
            _check_keys(raw[sec], allowed, f"{where} [{sec}]")
        for key in _REQUIRED.get(sec, ()):
            if key not in raw.get(sec, {}):
                _fail(f"{where} [{sec}]", f"{key} is missing")

    # analysis first: ze and ripple belong to the base
    an, w = raw["analysis"], f"{where} [analysis]"
    if an["kind"] != "sweep":
        _fail(w, f"kind = {an['kind']!r}: the study analysis is \"sweep\" (up/down continuation)")
    try:
        rpm = parse_rpm(an["rpm"], "rpm")
    except ParameterError as err:
        _fail(w, str(err))
    model = an.get("model", "nti")
    if model not in MODELS:
        _fail(w, f"model = {model!r}: choose {', '.join(MODELS)}")
    backlash = an.get("backlash", "exact")
    if backlash not in ("exact", "smooth"):
        _fail(w, f"backlash = {backlash!r}: choose exact or smooth")
    width = _number(an, "width", w, positive=True) if "width" in an else None
    if width is not None and backlash != "smooth":
        _fail(w, "width goes with backlash = \"smooth\"")
    direction = an.get("direction", "both")
    if direction not in ("up", "down", "both"):
        _fail(w, f"direction = {direction!r}: choose up, down or both")
    directions = ("up", "down") if direction == "both" else (direction,)
    spc = _number(an, "steps_per_cycle", w, positive=True, integer=True, default=16)
    if spc < 4:
        _fail(w, f"steps_per_cycle = {spc}: need at least 4")
    measure = _number(an, "measure_revs", w, positive=True) if "measure_revs" in an else None
    band = an.get("band")
    if band is None:
        band = (float(rpm[0]), float(rpm[-1]))
    else:
        if (not isinstance(band, list) or len(band) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in band)):
            _fail(w, f"band = {band!r}: write [low, high] in rev/min")
        band = (float(band[0]), float(band[1]))
        if not band[0] < band[1] or band[1] < rpm[0] or band[0] > rpm[-1]:
            _fail(w, f"band = {list(band)} rev/min: need low < high inside the speeds"
                     f" {rpm[0]:g}-{rpm[-1]:g} rev/min")
    objective = None
    if "objective" in an:
        ob, wo = an["objective"], f"{where} [analysis.objective]"
        _check_keys(ob, _OBJECTIVE_KEYS, wo)
        kind = ob.get("kind")
        if kind not in OBJECTIVES or kind == "rms":
            _fail(wo, f"kind = {kind!r}: choose band-rms, band-peak or force-peak (over the speeds)")
        coordinate = _number(ob, "coordinate", wo, integer=True, default=0)
        branch = ob.get("branch", "up")
        if branch not in ("up", "down", "equilibrium"):
            _fail(wo, f"branch = {branch!r}: choose up, down or equilibrium")
        objective = {"kind": kind, "coordinate": coordinate, "branch": branch}

    folds = an.get("folds", False)
    if isinstance(folds, bool):
        folds = 4 if folds else 0
    elif not isinstance(folds, int) or not 1 <= folds <= 16:
        _fail(w, f"folds = {folds!r}: true, false, or the most folds kept per design (1..16)")
    if folds and model == "3dof":
        _fail(w, "folds: the periodic orbits of the study are those of the drive-mode models (nti, ntv)")

    # base
    system, title, sets = _base(raw.get("base", {}), f"{where} [base]", root)
    extra = []
    if "ze" in an:
        extra.append(f"ze={_number(an, 'ze', w, positive=True)}")
    if "ripple" in an:
        extra.append(f"ripple={_number(an, 'ripple', w)}")
    try:
        system = cfg.apply_overrides(system, sets + extra)
    except ParameterError as err:
        _fail(f"{where} [base] set", str(err))
    train = as_train(system)

    # vary
    vary = raw["vary"]
    if not isinstance(vary, dict) or not vary:
        _fail(f"{where} [vary]", "name at least one parameter to vary")
    variables = [_variable(name, tbl, train, f"{where} [vary] {name}") for name, tbl in vary.items()]
    dotted = {}
    for v in variables:
        for t in (v.targets or (resolve_name(train, v.name),)):
            if t in dotted:
                _fail(f"{where} [vary]", f"{v.name} and {dotted[t]} both set {t}")
            dotted[t] = v.name

    # sampling
    sm, w = raw["sampling"], f"{where} [sampling]"
    method = sm["method"]
    if method not in METHODS:
        _fail(w, f"method = {method!r}: choose {', '.join(METHODS)}")
    levels = [v.name for v in variables if v.dist == "levels"]
    if method == "grid" and len(levels) != len(variables):
        _fail(w, "method = \"grid\" needs levels = [...] for every parameter; not: "
                 + ", ".join(v.name for v in variables if v.dist != "levels"))
    if method != "grid" and levels:
        _fail(w, f"levels ({', '.join(levels)}) go with method = \"grid\"; give a distribution instead")
    samples = _number(sm, "samples", w, positive=True, integer=True)
    seed = _number(sm, "seed", w, integer=True, default=0)
    if seed < 0:
        _fail(w, f"seed = {seed}: must be >= 0")
    second = sm.get("second_order", False)
    if not isinstance(second, bool):
        _fail(w, f"second_order = {second!r}: true or false")
    if method == "sobol" and samples & (samples - 1):
        _fail(w, f"samples = {samples}: Sobol/Saltelli sampling needs a power of 2 (e.g. {1 << samples.bit_length()})")
    run = raw.get("run", {})
    batch = _number(run, "batch", f"{where} [run]", positive=True, integer=True, default=16)
    spec = StudySpec(raw=raw, base=train, title=title, variables=variables, method=method,
                     samples=samples, seed=seed, rpm=rpm, band=band, directions=directions,
                     model=model, backlash=backlash, width=width, steps_per_cycle=spc,
                     measure_revs=measure, objective=objective, folds=folds, second_order=second, batch=batch,
                     source=where)
    if spec.designs > MAX_DESIGNS:
        _fail(w, f"{spec.designs} designs; at most {MAX_DESIGNS}")
    if objective is not None:
        n = len(train.coordinate_names(model == "3dof")) if objective["kind"] != "force-peak" else len(train.meshes)
        if not 0 <= objective["coordinate"] < n:
            _fail(f"{where} [analysis.objective]", f"coordinate = {objective['coordinate']}: choose 0..{n - 1}")
    spec.base_text = cfg.graph_to_toml(train)
    return spec
