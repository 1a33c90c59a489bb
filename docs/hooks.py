"""MkDocs hooks of the documentation site (``mkdocs.yml``, ``hooks:``).

- The notebooks of ``notebooks/`` (top level, where they are run and tested) become pages:
  each ``notebooks/NAME.ipynb`` is added to the site's files as ``notebooks/NAME.ipynb``
  before mkdocs-jupyter renders it from its stored outputs. Nothing is copied into
  ``docs/``, so git keeps one copy of each notebook.
- The API reference names public names: ``::: jaxgear.NAME`` on a page of ``docs/api/``
  is documented where the ``_EXPORTS`` table of ``jaxgear/__init__.py`` says NAME is
  defined, under the heading NAME. When code moves or a name is renamed (the old name in
  ``_DEPRECATED``), the pages follow the table and need no edit.
- The docstrings' Sphinx roles (``:func:`name```) are dropped from the rendered pages:
  the code ``name`` reads alone.
"""

import ast
import logging
import re
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"

#: Docstring slips that griffe warns about (and strict mode would fail on), as patterns of
#: its messages to let pass while their fix is pending; none now: fix the docstring instead.
KNOWN_DOCSTRING_WARNINGS: tuple = ()


def _not_known(record: logging.LogRecord) -> bool:
    return not any(p.search(record.getMessage()) for p in KNOWN_DOCSTRING_WARNINGS)


def on_startup(command, dirty):
    logging.getLogger("mkdocs.plugins.griffe").addFilter(_not_known)


@event_priority(100)          # before mkdocs-jupyter's on_files, which wraps the notebooks
def on_files(files, config):
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        files.append(File(f"notebooks/{path.name}", src_dir=str(ROOT), dest_dir=config["site_dir"],
                          use_directory_urls=config["use_directory_urls"]))
    return files


def public_names(init: Path = ROOT / "jaxgear" / "__init__.py") -> dict[str, tuple[str, str]]:
    """Public name -> (its current name, the dotted path of its definition), read from
    the ``_EXPORTS`` and ``_DEPRECATED`` tables of ``jaxgear/__init__.py`` without
    importing jaxgear; a deprecated name gives its new name and that name's definition."""
    tables = {"_DEPRECATED": {}}
    for node in ast.parse(init.read_text()).body:
        target = node.target if isinstance(node, ast.AnnAssign) else (
            node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else None)
        if isinstance(target, ast.Name) and target.id in ("_EXPORTS", "_DEPRECATED"):
            tables[target.id] = ast.literal_eval(node.value)
    names = {}
    for name, where in tables["_EXPORTS"].items():
        module, _, attr = where.partition(":")
        names[name] = (name, "jaxgear" + module + ("." + attr if attr else ""))
    for old, new in tables["_DEPRECATED"].items():
        names.setdefault(old, names[new])
    return names


#: ``::: jaxgear.NAME`` alone on its line (no options block of its own after it)
_PUBLIC = re.compile(r"^::: jaxgear\.(\w+)[ \t]*\n(?![ \t]+options:)", re.M)


def on_page_markdown(markdown, page, config, files):
    """``::: jaxgear.NAME`` -> ``::: <its defining module>.<attr>``, headed NAME."""
    if not page.file.src_uri.startswith("api/"):
        return markdown
    names = public_names()

    def resolve(m):
        if m.group(1) not in names:
            return m.group(0)           # not an export: mkdocstrings reports it if it is missing
        name, path = names[m.group(1)]
        return f"::: {path}\n    options:\n      heading: {name}\n      toc_label: {name}\n\n"

    return _PUBLIC.sub(resolve, markdown)


#: a reST role before inline code in a rendered docstring (":func:`jaxgear.simulate`"):
#: the docstrings use Sphinx roles, rendered as Markdown they would show the role's name
_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj|const|term):(<code>)")


def on_page_content(html, page, config, files):
    """The API pages read ``:func:`name``` as the code ``name`` alone."""
    return _ROLE.sub(r"\1", html)
