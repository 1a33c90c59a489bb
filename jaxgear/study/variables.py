"""The varied parameters of a study spec (its ``[vary]`` table): each name resolved on the
base train, its distribution checked (SI units) and kept as a :class:`Variable`; a
``scales = [...]`` entry makes a factor that multiplies every named parameter."""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass

import numpy as np

from .._errors import ParameterError
from ..model.paths import get_value, parameter_names, parameter_range, resolve_name
from .spec_checks import check_keys, fail, table_number

DISTRIBUTIONS = ("uniform", "normal", "truncnormal", "lognormal", "levels")
#: The sampler draws no normal value further than this many standard deviations from
#: the mean (:func:`jaxgear.study.sampling.sample_designs` clips the probabilities to
#: [U_CLIP, 1 - U_CLIP]); a normal law on a quantity that may be zero but not negative is
#: accepted when mean - NORMAL_REACH std >= 0. A quantity that must be > 0 (an inertia, a
#: stiffness, a backlash) takes no untruncated normal law at all.
NORMAL_REACH = 6.5
U_CLIP = 1e-10
_DIST_KEYS = {
    "uniform": {"low", "high", "tol"},
    "normal": {"mean", "std", "cv"},
    "truncnormal": {"mean", "std", "cv", "low", "high"},
    "lognormal": {"median", "sigma"},
    "levels": {"levels"},
}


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


def _targets(train, patterns, where):
    if not isinstance(patterns, list) or not patterns or not all(isinstance(p, str) for p in patterns):
        fail(where, f"scales = {patterns!r}: must be a non-empty list of parameter names")
    names = list(parameter_names(train))
    out = []
    for pat in patterns:
        if any(c in pat for c in "*?["):
            hit = [n for n in names if fnmatch.fnmatchcase(n, pat)]
            if not hit:
                fail(where, f"scales: {pat!r} matches no parameter of the base train"
                            " (`jaxgear config --names` lists them)")
        else:
            try:
                hit = [resolve_name(train, pat)]
            except ParameterError as err:
                fail(where, f"scales: {err}")
        out += [h for h in hit if h not in out]
    return tuple(out)


def _check_of(train, dotted):
    return parameter_range(train, dotted)[1]


def parse_variable(name, tbl, train, where) -> Variable:
    """The :class:`Variable` of the ``[vary]`` entry ``name = tbl`` on the base ``train``;
    ParameterError naming ``where``, the key and the value when it does not hold."""
    if not isinstance(tbl, dict):
        fail(where, f"must be a table such as {{ dist = \"uniform\", low = ..., high = ... }}, got {tbl!r}")
    dist = tbl.get("dist", "levels" if "levels" in tbl else None)
    if dist not in DISTRIBUTIONS:
        fail(where, f"dist = {dist!r}: choose {', '.join(DISTRIBUTIONS)}")
    check_keys(tbl, _DIST_KEYS[dist] | {"dist", "scales"}, where)
    if "scales" in tbl:
        if name in parameter_names(train):
            fail(where, f"a factor (scales = ...) needs a name of its own, not the parameter {name!r}")
        targets = _targets(train, tbl["scales"], where)
        target_base = tuple(float(np.asarray(get_value(train, t))) for t in targets)
        checks = {_check_of(train, t) for t in targets}
        check = "positive" if "positive" in checks else "nonnegative" if "nonnegative" in checks else "finite"
        base, unit, label = 1.0, "-", f"factor {name} (on {', '.join(targets[:3])}{', ...' if len(targets) > 3 else ''})"
    else:
        try:
            dotted = resolve_name(train, name)
            unit, check = parameter_range(train, dotted)
        except ParameterError as err:
            fail(where, str(err))
        targets, target_base = (), ()
        base = float(np.asarray(get_value(train, dotted)))
        label = name
    args = {}
    if dist == "levels":
        levels = tbl.get("levels")
        if (not isinstance(levels, list) or not levels
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in levels)):
            fail(where, f"levels = {levels!r}: must be a non-empty list of finite numbers")
        args["levels"] = [float(v) for v in levels]
        lo = min(args["levels"])
        hi = max(args["levels"])
    elif dist == "uniform":
        if "tol" in tbl:
            if "low" in tbl or "high" in tbl:
                fail(where, "give low/high or tol, not both")
            tol = table_number(tbl, "tol", where, positive=True)
            lo, hi = base - tol * abs(base), base + tol * abs(base)
        else:
            lo, hi = table_number(tbl, "low", where), table_number(tbl, "high", where)
        if not lo < hi:
            fail(where, f"uniform needs low < high, got low = {lo!r}, high = {hi!r}")
        args.update(low=lo, high=hi)
    elif dist in ("normal", "truncnormal"):
        mean = table_number(tbl, "mean", where, default=base)
        if "std" in tbl and "cv" in tbl:
            fail(where, "give std or cv, not both")
        if "cv" in tbl:
            std = table_number(tbl, "cv", where) * abs(mean)
            key, val = "cv", tbl["cv"]
        else:
            std = table_number(tbl, "std", where)
            key, val = "std", std
        if not std > 0:
            fail(where, f"{key} = {val!r}: the standard deviation must be > 0")
        args.update(mean=mean, std=std)
        lo, hi = -math.inf, math.inf
        if dist == "truncnormal":
            lo = table_number(tbl, "low", where, default=-math.inf) if "low" in tbl else -math.inf
            hi = table_number(tbl, "high", where) if "high" in tbl else math.inf
            if not lo < hi:
                fail(where, f"truncnormal needs low < high, got low = {lo!r}, high = {hi!r}")
            args.update(low=lo, high=hi)
    else:                                   # lognormal
        median = table_number(tbl, "median", where, default=base)
        if not median > 0:
            fail(where, f"median = {median!r}: a lognormal needs median > 0")
        sigma = table_number(tbl, "sigma", where)
        if not sigma > 0:
            fail(where, f"sigma = {sigma!r}: the standard deviation of the log must be > 0")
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
            fail(where, f"{dist} can put {label} {at}, but it must be {floor}: {fix}")
    return Variable(name=name, unit=unit, dist=dist, args=args, base=base,
                    targets=targets, target_base=target_base)
