"""The import graph of the jaxgear package, read from the source (no import executed).

Every ``import`` and ``from ... import`` naming a jaxgear module, at the top of a module
or inside a function, becomes an edge ``importer -> imported`` (``from . import x`` points
at the submodule ``x`` where there is one, else at the package). Used by
``tests/test_architecture.py``, and runnable for a report:
``python tests/_imports.py`` prints the layers, the edges that break them, the cycles and
every import left inside a function with its reason.
"""

from __future__ import annotations

import ast
import dataclasses
import pathlib
import sys

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "jaxgear"

# The layers, lowest first: a module may import from its own layer or a lower one.
# (module-name prefix, rank, what it holds); the longest prefix decides.
LAYERS = [
    ("jaxgear._errors", 0, "base: errors and value checks"),
    ("jaxgear._runtime", 0, "base: JAX settings, the compilation cache"),
    ("jaxgear._text", 0, "base: messages (did you mean)"),
    ("jaxgear._progress", 0, "base: the progress bar"),
    ("jaxgear._version", 0, "base: the version"),
    ("jaxgear.model", 1, "the model: parameters, the gear-train graph, equations of motion"),
    ("jaxgear.contact", 2, "tooth contact: geometry, compliance, the contact solve, TE tables"),
    ("jaxgear.analysis", 3, "analyses: modes, sweeps, orbits, transients, sensitivities"),
    ("jaxgear.io", 4, "files and formats: TOML, overrides, speed ranges, JSON/CSV"),
    ("jaxgear.config", 4, "compatibility: re-exports jaxgear.io"),
    ("jaxgear.speeds", 4, "compatibility: re-exports jaxgear.io"),
    ("jaxgear.output", 4, "compatibility: re-exports jaxgear.io"),
    ("jaxgear.examples", 4, "the worked gear-train files"),
    ("jaxgear.plotting", 5, "every matplotlib figure"),
    ("jaxgear._plot_", 5, "compatibility: re-exports jaxgear.plotting"),
    ("jaxgear.study", 6, "design studies: specs, sampling, runs, stores, reports"),
    ("jaxgear.figures", 7, "the paper's figures: the runs behind them"),
    ("jaxgear.cli", 8, "the command line"),
    ("jaxgear", 9, "the public table (lazy imports by name)"),
]

# Third-party packages that are heavy to import or optional: a reason to import inside a
# function (lazy loading).
HEAVY = {"diffrax", "matplotlib", "xarray", "zarr", "scipy", "SALib", "dask", "distributed",
         "numba", "nbformat", "nbclient", "tomllib", "tomli", "difflib", "tqdm", "optax",
         "lineax", "optimistix", "equinox", "jax", "numpy"}


def modules() -> dict[str, pathlib.Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def rank(name: str) -> int:
    best = max((p for p, _, _ in LAYERS if name == p or name.startswith(p + ".")
                or (p.endswith("_") and name.startswith(p))), key=len)
    return next(r for p, r, _ in LAYERS if p == best)


@dataclasses.dataclass(frozen=True)
class Import:
    importer: str       # module name
    imported: str       # module name (a jaxgear module) or top-level package name
    line: int
    inner: bool         # inside a function
    internal: bool      # a jaxgear module
    comment: str        # the trailing comment of the statement's first line, if any


def _target(importer: str, is_package: bool, node: ast.ImportFrom) -> str | None:
    if node.level == 0:
        return node.module
    base = importer.split(".") if is_package else importer.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports() -> list[Import]:
    mods = modules()
    found = []
    for name, path in mods.items():
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        is_package = path.name == "__init__.py"

        def visit(node, inner):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                    visit(child, True)
                    continue
                targets = []
                if isinstance(child, ast.ImportFrom):
                    t = _target(name, is_package, child)
                    if t and (t == "jaxgear" or t.startswith("jaxgear.")):
                        for alias in child.names:
                            sub = f"{t}.{alias.name}"
                            targets.append(sub if sub in mods else t)
                    elif t:
                        targets.append(t)
                elif isinstance(child, ast.Import):
                    targets.extend(a.name for a in child.names)
                line = lines[child.lineno - 1] if targets else ""
                comment = line.split("#", 1)[1].strip() if "#" in line else ""
                for t in targets:
                    internal = t == "jaxgear" or t.startswith("jaxgear.")
                    if internal:
                        while t not in mods and "." in t:
                            t = t.rsplit(".", 1)[0]
                        if t == name:
                            continue
                    else:
                        t = t.split(".")[0]
                    found.append(Import(name, t, child.lineno, inner, internal, comment))
                visit(child, inner)

        visit(tree, False)
    return found


def cycles(edges: list[Import]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        if e.internal:
            graph.setdefault(e.importer, set()).add(e.imported)
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10_000)

    def connect(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return out


def upward(edges: list[Import]) -> list[Import]:
    """Imports of a module from a higher layer than the importer's."""
    return [e for e in edges if e.internal and e.importer != "jaxgear"
            and rank(e.imported) > rank(e.importer)]


def inner_reason(e: Import) -> str | None:
    """Why an import sits inside a function, or None where nothing says why."""
    if not e.internal:
        return f"lazy: {e.imported} (heavy or optional)" if e.imported in HEAVY else None
    if e.comment.startswith("lazy"):
        return e.comment
    return None


if __name__ == "__main__":
    edges = imports()
    internal = [e for e in edges if e.internal]
    inner = [e for e in internal if e.inner]
    print(f"{len(modules())} modules, {len(internal)} internal imports, {len(inner)} inside functions")
    for e in upward(edges):
        print(f"UPWARD {e.importer}:{e.line} -> {e.imported} ({rank(e.importer)} -> {rank(e.imported)})")
    for c in cycles(edges):
        print("CYCLE", " <-> ".join(c))
    for e in inner:
        print(f"inner {e.importer}:{e.line} -> {e.imported}: {inner_reason(e) or 'NO REASON'}")
