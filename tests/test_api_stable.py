"""The public surface survives the reorganisation (issue 26): every name exported before
it, with the same kind and call signature, every module path the notebooks, docs and
benchmarks import from, and the ``--help`` of every command, word for word. A signature is
its parameters' names, kinds and defaults (type hints left out: making a hint truer changes
no call).

The record, ``tests/data/api_snapshot.json``, was written by ``tests/_api_snapshot.py``
from the package as it stood before the move (commit b6050c5). A name renamed for clarity
stays reachable under its old name (a deprecated alias, which warns); new names may be
added.
"""

import json
import pathlib
import warnings

import pytest

import _api_snapshot as snap

RECORD = json.loads((pathlib.Path(__file__).parent / "data" / "api_snapshot.json").read_text())


@pytest.fixture(scope="module")
def now():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return snap.public_api_of(list(RECORD["api"]))


@pytest.mark.parametrize("name", sorted(RECORD["api"]))
def test_public_name_kept(now, name):
    assert now[name] == RECORD["api"][name], name


def test_module_imports_kept():
    assert snap.module_imports() == RECORD["imports"]


@pytest.mark.parametrize("command", sorted(RECORD["cli"]))
def test_cli_help_unchanged(command):
    assert snap.cli_helps()[command] == RECORD["cli"][command]


def test_the_check_fails_on_a_change(now):
    # the comparison is not vacuous: a dropped default or a changed kind is seen
    changed = dict(RECORD["api"]["sweep_continuation"])
    changed["signature"] = changed["signature"].replace("direction", "way", 1)   # a renamed keyword
    assert changed != now["sweep_continuation"]
    assert {"kind": "module"} != now["simulate"]
