"""The public surface of jaxgear as data: every exported name with its kind and call
signature, the module paths that notebooks, docs and benchmarks import from, and the
``--help`` text of every command. ``tests/test_api_stable.py`` compares it with the
record in ``tests/data/api_snapshot.json``, taken before the package was reorganised
(issue 26), so that moving code cannot silently drop or change a public name.

Regenerate the record only for a deliberate change of the public surface:
``python tests/_api_snapshot.py > tests/data/api_snapshot.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import inspect
import io
import json
import os
import re

# Module paths imported by the notebooks, the docs and the benchmarks (public API: what a
# notebook or the README uses).
MODULE_IMPORTS = [
    "jaxgear._runtime:cache_status", "jaxgear._runtime:compile_seconds",
    "jaxgear.analysis:sensitivity", "jaxgear.analysis:sweep",
    "jaxgear.analysis.continuation:_linearise",
    "jaxgear.analysis.design:get_params", "jaxgear.analysis.design:set_params",
    "jaxgear.analysis.sweep:BLOCKS_PER_REV", "jaxgear.analysis.sweep:sweep_table",
    "jaxgear.cli:main", "jaxgear.config:apply_overrides",
    "jaxgear.model.equations:prepare", "jaxgear.model.equations:static_coordinates",
    "jaxgear.model.equations:static_equilibrium", "jaxgear.study.batch:sweep_batch",
    "jaxgear.study.runner:run_study", "jaxgear.study.runner:study_windows",
    "jaxgear.study.sampling:sample_designs", "jaxgear.study.spec:parse_spec",
]

_ADDRESS = re.compile(r" at 0x[0-9a-f]+")


def _signature(obj) -> str | None:
    """The call signature: parameter names, kinds and defaults. Annotations are left out: a
    type hint made truer (``Drivetrain`` -> ``Drivetrain | GearTrain``) changes no call."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    bare = sig.replace(parameters=[q.replace(annotation=inspect.Parameter.empty)
                                   for q in sig.parameters.values()],
                       return_annotation=inspect.Signature.empty)
    return _ADDRESS.sub("", str(bare))


def public_api() -> dict:
    """name -> {"kind": ..., "signature": ...} for every name in ``jaxgear.__all__``."""
    import jaxgear

    return public_api_of(jaxgear.__all__)


def public_api_of(names) -> dict:
    """name -> {"kind": ..., "signature": ...} for the top-level names ``names``."""
    import jaxgear

    table = {}
    for name in names:
        obj = getattr(jaxgear, name)
        kind = ("module" if inspect.ismodule(obj) else "class" if inspect.isclass(obj)
                else "function" if callable(obj) else type(obj).__name__)
        entry = {"kind": kind}
        if kind in ("class", "function"):
            entry["signature"] = _signature(obj)
        table[name] = entry
    return table


def _subcommands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()):
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _subcommands(sub, prefix + (name,))


def cli_helps() -> dict:
    """"jaxgear CMD ..." -> the ``--help`` text of that command (80 columns)."""
    from jaxgear.cli.app import _parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "80"
    try:
        helps = {}
        for path, parser in _subcommands(_parser()):
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                parser.print_help()
            helps[" ".join(("jaxgear",) + path)] = out.getvalue()
        return helps
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def module_imports() -> dict:
    """"module:name" -> whether ``from module import name`` works."""
    found = {}
    for spec in MODULE_IMPORTS:
        module, name = spec.split(":")
        try:
            getattr(importlib.import_module(module), name)
            found[spec] = True
        except (ImportError, AttributeError):
            found[spec] = False
    return found


def snapshot() -> dict:
    return {"api": public_api(), "cli": cli_helps(), "imports": module_imports()}


if __name__ == "__main__":
    print(json.dumps(snapshot(), indent=1, sort_keys=True))
