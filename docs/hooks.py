"""MkDocs hooks: the notebooks of ``notebooks/`` (top level) as pages of the site, and
the docstrings' Sphinx roles dropped from the rendered API pages.

The notebooks live outside ``docs/`` (where they are run and tested); this hook adds each
``notebooks/NAME.ipynb`` to the site's files as ``notebooks/NAME.ipynb``, before
mkdocs-jupyter turns them into pages from their stored outputs. Nothing is copied into
``docs/``, so git keeps one copy of each notebook.
"""

import logging
import re
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"


#: Docstring slips that griffe warns about (and strict mode would fail on) in files this
#: site does not own, each with its fix; remove an entry once its fix is in.
#: - jaxgear/model/planetary.py, planetary_stage, "Raises:": the description's continuation
#:   lines need four more spaces of indent (griffe reads each as a new exception).
KNOWN_DOCSTRING_WARNINGS = (
    re.compile(r"jaxgear/model/planetary\.py:\d+: Failed to get 'exception: description' pair"),
)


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


#: a reST role before inline code in a rendered docstring (":func:`jaxgear.simulate`"):
#: the docstrings use Sphinx roles, rendered as Markdown they would show the role's name
_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj|const|term):(<code>)")


def on_page_content(html, page, config, files):
    """The API pages read ``:func:`name``` as the code ``name`` alone."""
    return _ROLE.sub(r"\1", html)
