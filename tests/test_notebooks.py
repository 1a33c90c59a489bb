"""The notebooks in notebooks/ run from top to bottom (on reduced sizes: JAXGEAR_NB_FAST=1).

The committed notebooks carry the outputs of a full run; here each is executed on a copy
with small grids and few iterations, so a notebook that no longer runs against the
package fails the tests. Nothing is written back.
"""

import ast
import os
import re
from pathlib import Path

import ipykernel  # noqa: F401  (the test extras: a missing one is an error, not a skip)
import jupyter_client
import nbclient
import nbformat
import pytest

import jaxgear as jg

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def test_there_are_seven_notebooks():
    assert [p.name[:2] for p in NOTEBOOKS] == ["01", "02", "03", "04", "05", "06", "07"]


#: What a notebook may import: the public package and the libraries a user has anyway.
ALLOWED_IMPORTS = {"os", "time", "numpy", "matplotlib", "matplotlib.pyplot", "jax", "jax.numpy",
                   "optax", "jaxgear"}


def _code(path):
    nb = nbformat.read(path, as_version=4)
    lines = "\n".join(c.source for c in nb.cells if c.cell_type == "code").splitlines()
    return "\n".join(line for line in lines if not line.lstrip().startswith(("%", "!")))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_uses_the_public_api_only(path):
    """A notebook is a how-to on the public API: it imports jaxgear as a whole (no
    ``jaxgear.analysis`` or private module) and every ``jg.NAME`` it uses is exported."""
    tree = ast.parse(_code(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mods = [node.module or ""]
        else:
            continue
        for m in mods:
            assert m in ALLOWED_IMPORTS, f"{path.name} imports {m}"
    used = set(re.findall(r"\bjg\.([A-Za-z_][A-Za-z0-9_]*)", _code(path)))
    assert used, path.name
    assert not (used - set(jg.__all__)), f"{path.name} uses non-public {sorted(used - set(jg.__all__))}"


@pytest.fixture(scope="module")
def kernel():
    """One kernel for every notebook of the module, started with the reduced sizes
    (JAXGEAR_NB_FAST=1): each notebook runs after ``%reset -f`` (its own imports bring back
    what it uses), and the programs one compiled serve the next, as they would for a user
    running them one after the other. Starting a kernel and importing JAX and jaxgear in it
    took about 7 s per notebook."""
    km = jupyter_client.KernelManager(kernel_name="python3")
    km.start_kernel(env={**os.environ, "JAXGEAR_NB_FAST": "1"}, cwd=str(NOTEBOOKS[0].parent))
    yield km
    km.shutdown_kernel(now=True)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, kernel):
    """Every cell runs without an error, on the reduced sizes (the kernel says it ran with
    FAST set), from an empty namespace, and the committed notebook is left as it was."""
    before = path.read_bytes()
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell('%reset -f\nimport matplotlib.pyplot\nmatplotlib.pyplot.close("all")'))
    nb.cells.append(nbformat.v4.new_code_cell('print("reduced sizes:", FAST)'))
    client = nbclient.NotebookClient(nb, km=kernel, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, errors
    said = "".join(o.get("text", "") for o in nb.cells[-1].get("outputs", []))
    assert said.strip() == "reduced sizes: True", said
    assert path.read_bytes() == before
