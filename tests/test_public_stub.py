"""``jaxgear/__init__.pyi`` tells static tools (type checkers, IDEs, the API docs) the
public names that ``jaxgear/__init__.py`` loads lazily at run time. It must say exactly
what the runtime table ``_EXPORTS`` says: the same names, from the same modules.

After a change of the table, rewrite the stub with ``python tests/test_public_stub.py``.
"""

import ast
import pathlib

import jaxgear

STUB = pathlib.Path(jaxgear.__file__).with_suffix(".pyi")

HEADER = '''"""Static view of jaxgear's public names (generated from ``_EXPORTS`` in __init__.py by
``python tests/test_public_stub.py``; tests/test_public_stub.py checks the two agree).
At run time the names load lazily on first use (PEP 562); see __init__.py."""

'''


def stub_text() -> str:
    lines = [HEADER.rstrip("\n"), "", "__version__: str", ""]
    for name, target in jaxgear._EXPORTS.items():
        module, _, attr = target.partition(":")
        if attr:
            lines.append(f"from {module} import {attr} as {name}")
        else:
            parent, _, leaf = module.rpartition(".")
            lines.append(f"from {parent or '.'} import {leaf} as {name}")
    lines += ["", "__all__ = ["] + [f"    {n!r}," for n in sorted(jaxgear._EXPORTS)] + ["]", ""]
    return "\n".join(lines)


def stub_table(text: str) -> dict:
    table = {}
    for node in ast.parse(text).body:
        if isinstance(node, ast.ImportFrom):
            module = "." * node.level + (node.module or "")
            for a in node.names:
                if module == ".":
                    table[a.asname] = f".{a.name}"
                else:
                    table[a.asname] = f"{module}:{a.name}"
    return table


def test_stub_matches_the_runtime_table():
    assert stub_table(STUB.read_text()) == jaxgear._EXPORTS


def test_stub_all_is_the_runtime_all():
    tree = ast.parse(STUB.read_text())
    (all_node,) = [n for n in tree.body if isinstance(n, ast.Assign)
                   and n.targets[0].id == "__all__"]
    assert ast.literal_eval(all_node.value) == jaxgear.__all__


def test_every_stub_import_resolves():
    for name in stub_table(STUB.read_text()):
        assert getattr(jaxgear, name) is not None


if __name__ == "__main__":
    STUB.write_text(stub_text())
    print(f"wrote {STUB}")
