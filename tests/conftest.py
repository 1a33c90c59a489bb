"""Shared fixtures (the paper's systems, built once per session) and the rules of the run.

Compiled programs are shared across test modules: a train's numbers are array leaves
(jaxgear.model.params._leaf), so trains A, B and C, other torques and inertias, and the
examples all run the programs that the first of them compiled. They are released only
when the process holds many memory mappings (see :func:`_release_compiled_programs`).

The compilation cache on disk (jaxgear's default folder, docs in the README's
"Compilation cache") is shared by the test processes of one run: both pytest-xdist
workers, the CLI subprocesses and the notebook kernels inherit the same environment.
``JAXGEAR_EXPLAIN_CACHE_MISSES=1`` makes JAX say why it traced a function again (a
changed static value, a weak type): the way to find a compilation that a test repeats.
"""

import gc
import os

import jax
import pytest

import jaxgear as jg

if os.environ.get("JAXGEAR_EXPLAIN_CACHE_MISSES"):
    jax.config.update("jax_explain_cache_misses", True)

#: Memory mappings at which the compiled programs are released (vm.max_map_count is 65530
#: by default: past it the process dies with a segmentation fault).
MAX_MAPPINGS = 30_000


def _mappings() -> int:
    """Memory mappings of this process (0 where /proc is not there)."""
    try:
        with open("/proc/self/maps", "rb") as f:
            return sum(1 for _ in f)
    except OSError:
        return 0


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Release every compiled program after a test module once the process holds
    :data:`MAX_MAPPINGS` memory mappings.

    Each loaded XLA program holds memory mappings of its code; the whole suite in one
    process passes the kernel's vm.max_map_count (65530 here) and the process dies with
    a segmentation fault (measured: three orbit tests leave 3145 mappings, 667 after
    clearing). Clearing after every module instead compiled the same programs again in
    the next one; where /proc is missing the caches are cleared after every module.
    """
    yield
    n = _mappings()
    if n == 0 or n > MAX_MAPPINGS:
        jax.clear_caches()
        gc.collect()


@pytest.fixture(scope="session")
def train_a200():
    return jg.paper_train("A", 200.0)


@pytest.fixture(scope="session")
def train_a70():
    return jg.paper_train("A", 70.0)
