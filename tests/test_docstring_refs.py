"""Every cross-reference to a jaxgear object in the docstrings and the docs
(``:func:`jaxgear.simulate```, ``:mod:`jaxgear.analysis.sweep```, ...) names something that
exists: a module, or an attribute reached from one. A reference to a module that was
moved or renamed fails here instead of misleading a reader.
"""

import importlib
import pathlib
import re
import warnings

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROLE = re.compile(r":(?:mod|func|class|data|meth|attr|obj|exc):`~?(jaxgear(?:\.\w+)*)`")


def references():
    found = {}
    files = sorted((ROOT / "jaxgear").rglob("*.py")) + sorted((ROOT / "docs").rglob("*.md"))
    for path in files + [ROOT / "README.md"]:
        for k, line in enumerate(path.read_text().splitlines(), 1):
            for ref in ROLE.findall(line):
                found.setdefault(ref, f"{path.relative_to(ROOT)}:{k}")
    return found


def resolves(ref: str) -> bool:
    parts = ref.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for name in parts[cut:]:
            if hasattr(obj, name):
                obj = getattr(obj, name)
            elif name in getattr(obj, "__dataclass_fields__", {}):   # an equinox field
                obj = None
            else:
                return False
        return True
    return False


REFS = references()


def test_there_are_references_to_check():
    assert len(REFS) > 50


@pytest.mark.parametrize("ref", sorted(REFS))
def test_reference_resolves(ref):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)     # a deprecated name is stale too
        try:
            ok = resolves(ref)
        except DeprecationWarning as w:
            pytest.fail(f"{REFS[ref]}: {ref} is deprecated ({w})")
    assert ok, f"{REFS[ref]}: {ref} does not exist"


def test_a_stale_reference_is_seen():
    assert not resolves("jaxgear._sweep._blocks")
    assert resolves("jaxgear.analysis.sweep.sweep_continuation")
