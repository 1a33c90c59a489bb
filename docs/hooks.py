"""MkDocs hook: the notebooks of ``notebooks/`` (top level) as pages of the site.

The notebooks live outside ``docs/`` (where they are run and tested); this hook adds each
``notebooks/NAME.ipynb`` to the site's files as ``notebooks/NAME.ipynb``, before
mkdocs-jupyter turns them into pages from their stored outputs. Nothing is copied into
``docs/``, so git keeps one copy of each notebook.
"""

from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"


@event_priority(100)          # before mkdocs-jupyter's on_files, which wraps the notebooks
def on_files(files, config):
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        files.append(File(f"notebooks/{path.name}", src_dir=str(ROOT), dest_dir=config["site_dir"],
                          use_directory_urls=config["use_directory_urls"]))
    return files
