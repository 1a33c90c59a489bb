"""Fuzzed input: gear-train files, --set and --rpm values, valid and broken (hypothesis).

Every generated input must either run (exit 0, and then finite, positive natural
frequencies) or be refused with exit status 2 and exactly one line on stderr,
``jaxgear COMMAND: error: ...``, that names the field the input broke; never a
traceback. The files start from the shipped examples, the paper's graph and the paper's
form, then take one to three mutations: a key dropped, an unknown key with a near-miss
name, a value of the wrong type, NaN / inf / negative / zero / huge / tiny numbers, unit
slips (x 1e-6 ... x 1e6), wrong teeth, bad mesh or shaft endpoints, odd names.

Cheap and reproducible: commands that do not integrate (``modes --json`` and ``config``
on the files, ``modes`` with ``--set``, ``campbell`` and ``sweep`` with ``--rpm``, the
sweep's own work stubbed out after its options are read), in-process through
:func:`jaxgear.cli.main`, a fixed derandomized seed and a bounded number of examples.
Each test prints how many inputs it generated and how many ran or were refused.
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

import jaxgear as jg
from jaxgear import config as cfg
from jaxgear.cli import main
from jaxgear.examples import example_names, example_toml
from jaxgear.model.graph import paper_graph
from jaxgear.model.paths import SHORT_NAMES as DOTTED_SHORT_NAMES
from jaxgear.model.paths import get_value, parameter_names

FUZZ = settings(derandomize=True, deadline=None, database=None, print_blob=True,
                phases=(Phase.explicit, Phase.generate),     # no shrinking: the input is printed
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])

#: The documents the file mutations start from: the shipped examples, the paper's graph
#: (train B, with excitation tables that carry unloaded TE) and the paper's form.
BASES = {name: example_toml(name) for name in example_names()}
BASES["paper-graph-B"] = cfg.paper_graph_toml("B", 200.0)
BASES["paper-form"] = cfg.to_toml(cfg.system_to_dict(jg.paper_train("A", 70.0)))
DOCS = {name: tomllib.loads(text) for name, text in BASES.items()}


# ---- TOML text of a document (tomllib reads, nothing in the standard library writes) ------------
def _key(k) -> str:
    k = str(k)
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def _is_table_list(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def to_toml(doc: dict) -> str:
    lines = []

    def body(table: dict, prefix: str):
        subs = []
        for k, v in table.items():
            if isinstance(v, dict) and prefix:
                subs.append((k, v))
            elif isinstance(v, dict) or _is_table_list(v):
                continue                      # top level: written below
            else:
                lines.append(f"{_key(k)} = {_value(v)}")
        for k, v in subs:
            lines.append(f"[{prefix}.{_key(k)}]")
            body(v, f"{prefix}.{_key(k)}")

    body(doc, "")
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{_key(k)}]")
            body(v, _key(k))
        elif _is_table_list(v):
            for item in v:
                lines.append(f"[[{_key(k)}]]")
                body(item, _key(k))
    return "\n".join(lines) + "\n"


def test_the_writer_reads_back():
    for name, doc in DOCS.items():
        assert tomllib.loads(to_toml(doc)) == doc, name


# ---- mutations -----------------------------------------------------------------------------------
def _nodes(doc):
    """(path, value) of every table entry below the top (paths of keys and list indices)."""
    out = []

    def walk(node, path):
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for k, v in items:
            out.append((path + (k,), v))
            if isinstance(v, (dict, list)):
                walk(v, path + (k,))

    walk(doc, ())
    return out


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def _names_on(doc, path) -> set:
    """Words an error about ``path`` may name it by: its keys, the names of the entries on
    the way (``m1`` of ``[[mesh]]``), and the old text of a string it held."""
    words = {str(k) for k in path if isinstance(k, str)}
    node = doc
    for k in path:
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            words.add(node["name"])
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            break
    if isinstance(node, dict) and isinstance(node.get("name"), str):
        words.add(node["name"])
    if isinstance(node, str):
        words.add(node)
    if isinstance(node, list):
        words |= {x for x in node if isinstance(x, str)}
    words |= {alias for w, alias in ALIASES.items() if w in words}
    return {w for w in words if w}


#: Keys of the paper's form and the names its checks (the Drivetrain's fields) give them.
ALIASES = {"base_radius_m": "radii", "mesh1": "mesh.m1", "mesh2": "mesh.m2"}


def _near_miss(key: str, k: int) -> str:
    """A typo of ``key``: a letter dropped, doubled or swapped, or a plural."""
    if not key:
        return "x"
    i = k % len(key)
    kind = k % 4
    if kind == 0 and len(key) > 1:
        return key[:i] + key[i + 1:]
    if kind == 1:
        return key[:i] + key[i] + key[i:]
    if kind == 2 and len(key) > 1:
        j = min(i + 1, len(key) - 1)
        s = list(key)
        s[i], s[j] = s[j], s[i]
        return "".join(s) if "".join(s) != key else key + "s"
    return key + "s"


def _entries(doc, *kinds):
    """The [[kind]] entries of ``doc`` that are still tables."""
    return [e for k in kinds if isinstance(doc.get(k), list) for e in doc[k] if isinstance(e, dict)]


SPECIALS = [math.nan, math.inf, -math.inf, 0.0, -1.0, -0.0, 1e300, -1e300, 1e-300, 5e-324]
ODD_TEXT = ["", " ", "ground", "x\ny", "m1", "g1", "pinion", "wheel", "stage.p1", "é", "a\tb", "-"]


@st.composite
def mutated_document(draw):
    base = draw(st.sampled_from(sorted(DOCS)))
    doc = copy.deepcopy(DOCS[base])
    words = set()
    kinds = []
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2, 3]))):
        nodes = _nodes(doc)
        if not nodes:
            break
        path, value = draw(st.sampled_from(nodes))
        parent = _get(doc, path[:-1])
        key = path[-1]
        words |= _names_on(doc, path)
        kind = draw(st.sampled_from(["drop", "unknown", "type", "special", "slip", "teeth", "ends", "text",
                                     "int", "list", "scale", "scale", "scale"]))
        kinds.append(kind)
        if kind == "drop":
            if isinstance(value, (dict, list)):     # a whole entry: the train's structure errors
                words |= {"gear train", "body.", "mesh.", "shaft.", "motor.", "load."}
            del parent[key]
        elif kind == "unknown":
            target = parent if isinstance(parent, dict) else doc
            name = _near_miss(str(key), draw(st.integers(0, 40)))
            target[name] = draw(st.sampled_from([1.0, "x", [1.0], True]))
            words.add(name)
        elif kind == "type":
            parent[key] = draw(st.sampled_from(["x", True, [], {}, [[1.0]], {"a": 1.0}, 1, [True], ["a", 2]]))
        elif kind == "scale":                         # a design change: mostly still valid
            factor = draw(st.floats(0.9, 1.1))
            if isinstance(value, float):
                parent[key] = value * factor
            elif isinstance(value, list) and value and all(isinstance(x, float) for x in value):
                i = draw(st.integers(0, len(value) - 1))
                value[i] = value[i] * factor
        elif kind == "special" or kind == "slip":
            factor = draw(st.sampled_from([1e-6, 1e-3, 1e3, 1e6, -1.0]))
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                parent[key] = (draw(st.sampled_from(SPECIALS)) if kind == "special" else value * factor)
            elif isinstance(value, list) and value and all(isinstance(x, (int, float)) for x in value):
                i = draw(st.integers(0, len(value) - 1))
                value[i] = draw(st.sampled_from(SPECIALS)) if kind == "special" else value[i] * factor
            else:
                parent[key] = draw(st.sampled_from(SPECIALS))
        elif kind == "teeth":
            entry = draw(st.sampled_from(_entries(doc, "mesh", "planetary") or [doc]))
            words |= {str(entry.get("name", ""))} | {"teeth", "gears"}
            for k in ("teeth", "teeth_sun", "teeth_planet", "teeth_ring"):
                if k in entry:
                    v = entry[k]
                    new = draw(st.integers(-3, 120))
                    if isinstance(v, list) and v:
                        v[draw(st.integers(0, len(v) - 1))] = new
                    else:
                        entry[k] = new
            teeth = doc.get("gears", {}).get("teeth") if isinstance(doc.get("gears"), dict) else None
            if isinstance(teeth, list) and teeth:
                teeth[draw(st.integers(0, len(teeth) - 1))] = draw(st.integers(-3, 120))
        elif kind == "ends":
            entries = _entries(doc, "mesh", "shaft")
            if entries:
                entry = draw(st.sampled_from(entries))
                words |= {str(entry.get("name", "")), "bodies"}
                ends = entry.get("bodies")
                new = draw(st.sampled_from(ODD_TEXT + ["nobody"]))
                if isinstance(ends, list) and ends:
                    ends[draw(st.integers(0, len(ends) - 1))] = new
                    words.add(new)
                    words |= {x for x in ends if isinstance(x, str)}
                else:
                    entry["bodies"] = [new, new]
        elif kind == "text":
            parent[key] = draw(st.sampled_from(ODD_TEXT))
        elif kind == "int":
            parent[key] = draw(st.sampled_from([0, -1, 2, 10 ** 30]))
        elif kind == "list":
            parent[key] = draw(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64),
                                        min_size=0, max_size=4))
    return base, doc, words, kinds


def _check_refusal(command: str, code: int, out: str, err: str, words) -> None:
    """Exit 2, nothing on stdout, one line ``jaxgear COMMAND: error: ...`` naming one of ``words``."""
    assert code == 2, (code, err)
    assert out == "", out
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith(f"jaxgear {command}: error: "), err
    if words:
        assert any(w in err for w in words), (sorted(words), err)


@pytest.fixture(autouse=True)
def _paper_train_once(monkeypatch):
    """The paper's train is built once per (train, torque, damping) here: its kt solve is
    most of the time of a refused --set or --rpm (paper_train is a pure function of them)."""
    import functools

    import jaxgear.cli.common as common

    monkeypatch.setattr(common, "paper_train", functools.lru_cache(maxsize=None)(common.paper_train))


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _report(capsys, what: str, counts: dict) -> None:
    with capsys.disabled():
        print(f"\n[fuzz] {what}: {sum(counts.values())} inputs, "
              + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ", 0 tracebacks")


# ---- the tests -----------------------------------------------------------------------------------
FILE_EXAMPLES = 100


def test_fuzzed_gear_train_files(capsys, tmp_path):
    """A mutated file either runs (``modes --json`` gives finite positive frequencies, and
    ``config --config F`` writes a file that reads back) or both commands refuse it: exit 2,
    one line naming the field."""
    counts = {"ran": 0, "refused": 0}
    path = tmp_path / "fuzz.toml"

    @settings(FUZZ, max_examples=FILE_EXAMPLES)
    @given(mutated_document())
    def one(case):
        base, doc, words, kinds = case
        path.write_text(to_toml(doc))
        code, out, err = _run(capsys, "modes", "--config", str(path), "--json")
        if code == 0:
            f = np.asarray(json.loads(out)["frequencies_hz"])
            assert f.size and np.all(np.isfinite(f)) and np.all(f > 0), (base, kinds, f)
            code2, text, err2 = _run(capsys, "config", "--config", str(path))
            assert code2 == 0, err2
            cfg.parse_config(text)
            counts["ran"] += 1
            event("ran")
        else:
            _check_refusal("modes", code, out, err, words)
            code2, out2, err2 = _run(capsys, "config", "--config", str(path))
            assert (code2, err2) == (2, err.replace("jaxgear modes:", "jaxgear config:", 1)), (err, err2)
            counts["refused"] += 1
            event("refused")

    one()
    assert counts["ran"] + counts["refused"] == FILE_EXAMPLES
    assert counts["ran"] > 0 and counts["refused"] > 0
    _report(capsys, "gear-train files", counts)


SET_EXAMPLES = 50
_PAPER = jg.paper_train("A", 200.0)
_THREE = cfg.parse_config(example_toml("three-stage"))
#: Names and values of each train: (dotted and short names, their current values).
def _values(train, names):
    out = {}
    for n in names:
        try:
            out[n] = float(np.asarray(get_value(train, n)))
        except jg.ParameterError:             # fd: a frequency, not a leaf
            out[n] = 45.0
    return out


_NAMES = {False: _values(paper_graph(_PAPER), list(parameter_names(paper_graph(_PAPER))) + list(cfg.SHORT_NAMES)),
          True: _values(_THREE, list(parameter_names(_THREE)) + ["fd", "torque", "ripple", "ze", "alpha"])}
NUMBERS = st.one_of(st.sampled_from(SPECIALS + [0.5, 2.0, 12.0, 200.0, 1e-4, 3e8, 170e3, 45.0]),
                    st.floats(allow_nan=True, allow_infinity=True, width=64))
BAD_TEXT = ["abc", "", "1e", "0x10", "1,5", "nan", "-inf", "1_000", " 3 ", "4e5"]


@st.composite
def set_assignment(draw, graph: bool):
    names = _NAMES[graph]
    name = draw(st.one_of(st.sampled_from(sorted(names)), st.sampled_from(sorted(names)),
                          st.builds(_near_miss, st.sampled_from(sorted(names)), st.integers(0, 40)),
                          st.sampled_from(["", "x", "mesh.m9.kbar", "body..inertia", "motor.ripple.9", "fd"])))
    near = names.get(name, 1.0) * draw(st.floats(0.8, 1.25))
    value = draw(st.one_of(st.just(repr(near)), st.just(repr(near)), NUMBERS.map(repr), st.sampled_from(BAD_TEXT)))
    form = draw(st.sampled_from(["{n}={v}"] * 4 + ["{n}", "={v}", "{n}=={v}", " {n} = {v} "]))
    return name, form.format(n=name, v=value)


def test_fuzzed_set_values(capsys, tmp_path):
    """``--set NAME=VALUE`` on the paper's train and on a graph file: runs, or exit 2 with one
    line naming --set, the name or the field it stands for."""
    counts = {"ran": 0, "refused": 0}
    three = tmp_path / "three.toml"
    three.write_text(example_toml("three-stage"))

    @settings(FUZZ, max_examples=SET_EXAMPLES)
    @given(st.booleans().flatmap(lambda graph: st.tuples(st.just(graph), set_assignment(graph))))
    def one(drawn):
        graph, (name, item) = drawn
        argv = ["modes", "--json", "--set", item] + (["--config", str(three)] if graph else [])
        code, out, err = _run(capsys, *argv)
        if code == 0:
            f = np.asarray(json.loads(out)["frequencies_hz"])
            assert np.all(np.isfinite(f)) and np.all(f > 0), (item, f)
            counts["ran"] += 1
        else:
            words = {"--set", name} if name else {"--set"}
            target = DOTTED_SHORT_NAMES.get(name) or cfg.SHORT_NAMES.get(name, (None, None))[1]
            if isinstance(target, str):
                words |= {target, target.rsplit(".", 1)[-1]}
            if "." in name:
                words.add(name.rsplit(".", 2)[-2] if name.rsplit(".", 1)[-1].isdigit() else name.rsplit(".", 1)[-1])
            _check_refusal("modes", code, out, err, words)
            counts["refused"] += 1

    one()
    assert counts["ran"] > 0 and counts["refused"] > 0
    _report(capsys, "--set assignments", counts)


RPM_EXAMPLES = 60


@st.composite
def rpm_text(draw):
    num = st.one_of(st.integers(-100, 200_000).map(str), NUMBERS.map(lambda x: f"{x:g}"),
                    st.sampled_from(["", " ", "abc", "1e9", "nan", "inf", "-0", "4e3", "٣٠٠٠"]))
    kind = draw(st.sampled_from(["grid", "list", "span", "one", "text"]))
    if kind == "grid":
        return ":".join(draw(st.lists(num, min_size=2, max_size=4)))
    if kind == "list":
        return ",".join(draw(st.lists(num, min_size=1, max_size=5)))
    if kind == "span":
        return f"{draw(num)}:{draw(num)}"
    if kind == "one":
        return draw(num)
    return draw(st.text(alphabet="0123456789.:,-+e inf", max_size=12))


class _Ran(Exception):
    """The sweep read its options and started its work (stubbed here)."""


def test_fuzzed_rpm_values(capsys, monkeypatch):
    """``--rpm`` of sweep (a grid or a list; the sweep's work stubbed out) and campbell (a
    span): runs, or exit 2 with one line naming --rpm."""
    import jaxgear.analysis.sweep as sweep

    def started(*a, **k):
        raise _Ran

    monkeypatch.setattr(sweep, "choose_windows", started)
    counts = {"ran": 0, "refused": 0}

    @settings(FUZZ, max_examples=RPM_EXAMPLES)
    @given(rpm_text(), st.sampled_from(["sweep", "campbell"]))
    def one(text, command):
        try:
            code, out, err = _run(capsys, command, "--json", "--rpm", text)
        except _Ran:
            capsys.readouterr()
            assert command == "sweep"
            counts["ran"] += 1
            return
        if code == 0:
            assert command == "campbell" and json.loads(out)["frequencies_hz"]
            counts["ran"] += 1
        else:
            _check_refusal(command, code, out, err, {"--rpm"})
            counts["refused"] += 1

    one()
    assert counts["ran"] > 0 and counts["refused"] > 0
    _report(capsys, "--rpm values", counts)


@pytest.mark.parametrize("text", ["-x", "-inf", "-nan", "-", "-1e3:5", "-4000,5000"])
def test_rpm_values_that_look_like_options(capsys, text):
    """A value after --rpm that starts with '-' reaches the speed parser (one line naming
    --rpm), not argparse's usage text."""
    code, out, err = _run(capsys, "campbell", "--rpm", text)
    _check_refusal("campbell", code, out, err, {"--rpm"})


# ---- what the fuzzing found, pinned ----------------------------------------------------------
def _edit(text, old, new):
    assert old in text
    return text.replace(old, new, 1)


PAPER_GRAPH = cfg.paper_graph_toml("A", 200.0)
FOUND = [
    # [[body]] given as a number: TypeError ('int' object is not iterable)
    ("body as a number", 'body = 1\n[motor]\nbody = "g1"\ntorque = 200.0\n[damping]\nalpha = 1.0\nbeta = 0.0\n',
     [], "body = 1: must be an array of tables"),
    # a list where [source] expects a damping name: TypeError (unhashable type: 'list')
    ("source.damping list", _edit(PAPER_GRAPH, 'damping = "steady"', 'damping = ["steady"]'), [],
     "source.damping = ['steady']"),
    # a name with a line break: a two-line message
    ("name with a line break", _edit(PAPER_GRAPH, 'name = "driveline"', 'name = "drive\\nline"'), [],
     "shaft[1].name = 'drive\\nline': must be a name"),
    # the motor's gear meshing with ground: NaN speed ratios ('cannot convert NaN to integer ratio')
    ("motor body held", _edit(PAPER_GRAPH, 'bodies = ["g1", "g23"]', 'bodies = ["g1", "ground"]'), [],
     "motor.body = 'g1': it cannot turn"),
    # fd far above the gear modes / near zero: ZeroDivisionError in the fixed point
    ("fd huge", PAPER_GRAPH, ["--set", "fd=1.1454159802388476e+16"], "fd = 1.1454159802388476e+16 Hz: above"),
    ("fd tiny", PAPER_GRAPH, ["--set", "fd=1e-300"], "fd = 1e-300 Hz: below 0.001 Hz"),
    # a denormal inertia, a huge shaft stiffness: infinite / NaN frequencies with exit 0
    ("inertia denormal", PAPER_GRAPH, ["--set", "I1=5e-324"], "body.g1.inertia = 5e-324 kg m^2: below"),
    ("stiffness 1e300", PAPER_GRAPH, ["--set", "kt=1e300", "--model", "3dof"],
     "shaft.driveline.stiffness = 1e+300 N m/rad: above"),
]


@pytest.mark.parametrize("what, text, argv, start", FOUND, ids=[f[0] for f in FOUND])
def test_what_the_fuzzing_found(capsys, tmp_path, what, text, argv, start):
    f = tmp_path / "found.toml"
    f.write_text(text)
    code, out, err = _run(capsys, "modes", "--json", "--config", str(f), *argv)
    _check_refusal("modes", code, out, err, set())
    assert err.startswith(f"jaxgear modes: error: {start}"), err
