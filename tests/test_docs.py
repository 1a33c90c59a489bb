"""The documentation site (``mkdocs.yml``, ``docs/``): it builds in strict mode, and the
checks MkDocs cannot make itself: every public name has a reference entry, every notebook
is in the nav, every figure of the gallery exists.

``mkdocs build --strict`` fails on any warning: a link to a missing page or anchor, an
``::: jaxgear...`` reference that does not resolve, a page left out of the nav, a missing
snippet (``benchmarks/README.md`` is included into ``docs/benchmarks.md``).
"""

import importlib
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import yaml

import jaxgear as jg

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

#: ``::: jaxgear.module.name`` directives of the API reference pages
DIRECTIVE = re.compile(r"^:::\s+(jaxgear[\w.]*)\s*$", re.M)


def _resolve(path: str):
    """The object of a dotted path: the longest importable module, then attributes (a
    deprecated public name resolves quietly to its new name's object, as the site's hook
    documents it)."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ModuleNotFoundError:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            for attr in parts[k:]:
                obj = getattr(obj, attr)
        return obj
    raise ImportError(path)


def _nav_entries(nav):
    """Every page path of the nav, nested sections flattened."""
    for item in nav:
        if isinstance(item, str):
            yield item
        elif isinstance(item, dict):
            for value in item.values():
                yield from _nav_entries(value) if isinstance(value, list) else [value]


def test_site_builds_strict(tmp_path):
    """``mkdocs build --strict``: no broken link or anchor, no unresolved API reference,
    no page outside the nav (about 10 s on two cores, most of it the API pages)."""
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    site = tmp_path / "site"
    assert (site / "index.html").is_file()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = site / "notebooks" / nb.stem / "index.html"
        assert page.is_file(), page
        assert "jp-OutputArea" in page.read_text(), f"{nb.name}: rendered without its outputs"
    api = (site / "api" / "dynamics" / "index.html").read_text()
    assert "sweep_continuation" in api and "doc-signature" in api   # mkdocstrings rendered the code


def test_every_public_name_is_in_the_api_reference():
    """Each name of ``jaxgear.__all__`` is documented by a ``::: PATH`` directive in
    ``docs/api/`` whose object is the public one: a new export without docs fails here."""
    documented = {}
    for page in sorted((DOCS / "api").glob("*.md")):
        for path in DIRECTIVE.findall(page.read_text()):
            documented[id(_resolve(path))] = path
    missing = [name for name in jg.__all__ if id(getattr(jg, name)) not in documented]
    assert not missing, f"exported but not in docs/api/*.md (add a '::: jaxgear.MODULE.NAME' line): {missing}"


def test_every_notebook_is_in_the_nav():
    nav = set(_nav_entries(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]))
    notebooks = sorted((ROOT / "notebooks").glob("*.ipynb"))
    assert notebooks
    missing = [nb.name for nb in notebooks if f"notebooks/{nb.name}" not in nav]
    assert not missing, f"notebooks not in the nav of mkdocs.yml: {missing}"


def test_every_gallery_figure_exists_and_every_figure_is_shown():
    text = (DOCS / "gallery.md").read_text()
    shown = re.findall(r"!\[[^\]]*\]\((figures/[^)]+)\)", text)
    assert len(shown) >= 15
    assert [p for p in shown if not (DOCS / p).is_file()] == []
    on_disk = {f"figures/{p.name}" for p in (DOCS / "figures").glob("*.png")}
    assert on_disk - set(shown) == set(), "figures in docs/figures/ that the gallery does not show"


def test_the_guide_cites_only_public_names():
    """``jaxgear.NAME`` in any page (tests/test_startup.py checks README.md and docs/*.md;
    this covers the folders below docs/ too) is exported or a layer, outside the
    reference's ``:::`` directives, which name defining modules."""
    layers = {"analysis", "contact", "figures", "model", "study"}
    for page in sorted(DOCS.rglob("*.md")):
        text = DIRECTIVE.sub("", page.read_text())
        cited = set(re.findall(r"\bjaxgear\.([A-Za-z_][A-Za-z0-9_]*)", text))
        assert cited <= set(jg.__all__) | layers, (page.relative_to(ROOT), sorted(cited - set(jg.__all__) - layers))


def test_readme_is_short_and_starts_with_the_two_commands():
    """The README is the one screen a visitor reads: its first command lines are the two
    that CI and the getting-started page quote, and it stays under 150 lines."""
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 150
    commands = [line for line in lines if line.startswith("pip install")]
    assert commands[:2] == [
        "pip install -e . && jaxgear sweep --train A --torque 200 --ripple 0.3 --ze 12 --rpm 4000:20000:100"
        " --direction both --out out/fig2",
        'pip install -e ".[test]" && python -m pytest -q',
    ]
    links = re.findall(r"\]\(((?:docs|benchmarks)/[^)#]+)", "\n".join(lines))
    assert [p for p in links if not (ROOT / p).exists()] == []
