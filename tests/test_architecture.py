"""The house rules of the package (issue 26; docs/architecture.md), read from the source:
no import cycle between modules, no import from a higher layer, an import inside a
function only for a reason written beside it, and modules of a readable size.

The import graph is parsed, not executed (``tests/_imports.py``): imports inside functions
count as much as those at the top, because moving an import into a function hides a cycle
without removing it.
"""

import pytest

import _imports as graph

EDGES = graph.imports()
MAX_LINES = 520          # "files under about 500 lines"


def test_every_module_has_a_layer():
    unplaced = [m for m in graph.modules() if m != "jaxgear" and graph.rank(m) == 9]
    assert not unplaced, f"modules outside every layer of tests/_imports.py LAYERS: {unplaced}"


def test_no_import_cycle():
    assert graph.cycles(EDGES) == []


def test_imports_point_down():
    bad = [f"{e.importer}:{e.line} imports {e.imported} (layer {graph.rank(e.importer)} -> "
           f"{graph.rank(e.imported)})" for e in graph.upward(EDGES)]
    assert not bad, "\n".join(bad)


def test_imports_inside_functions_say_why():
    # The command line loads each command's analyses when the command runs (``jaxgear
    # --help`` and the other commands do not pay for them): that is its reason, once for
    # the layer. Elsewhere an import inside a function carries "# lazy: why" beside it.
    bad = [f"{e.importer}:{e.line} -> {e.imported}" for e in EDGES
           if e.inner and e.internal and graph.rank(e.importer) < 8
           and graph.inner_reason(e) is None]
    assert not bad, "imports inside functions with no reason:\n" + "\n".join(bad)


def test_modules_are_readable_sizes():
    sizes = {m: len(p.read_text().splitlines()) for m, p in graph.modules().items()}
    big = {m: n for m, n in sizes.items() if n > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"


def test_the_checks_see_a_cycle_and_an_upward_import():
    fake = [graph.Import("jaxgear.model.a", "jaxgear.model.b", 1, True, True, ""),
            graph.Import("jaxgear.model.b", "jaxgear.model.a", 1, False, True, ""),
            graph.Import("jaxgear.model.b", "jaxgear.cli.app", 2, False, True, "")]
    assert graph.cycles(fake) == [["jaxgear.model.a", "jaxgear.model.b"]]
    assert [e.imported for e in graph.upward(fake)] == ["jaxgear.cli.app"]
    assert graph.inner_reason(fake[0]) is None


@pytest.mark.parametrize("name,layer", [("jaxgear.model.graph", 1), ("jaxgear.cli.app", 8),
                                        ("jaxgear._plot_orbits", 5), ("jaxgear.io.speeds", 4),
                                        ("jaxgear._errors", 0)])
def test_layer_of_a_module(name, layer):
    assert graph.rank(name) == layer
