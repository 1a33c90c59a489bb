"""Shared fixtures: the paper's systems, built once per session."""

import gc
import os

import jax
import pytest

import jaxgear as jg

if os.environ.get("JAXGEAR_EXPLAIN_CACHE_MISSES"):
    # why each function was traced again (a changed static value, a weak type, ...): for
    # finding the compilations a test repeats; see tests/README.md
    jax.config.update("jax_explain_cache_misses", True)


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Release every compiled program after each test module.

    Each loaded XLA program holds memory mappings of its code; the whole suite in one
    process passes the kernel's vm.max_map_count (65530 here) and the process dies with
    a segmentation fault. Measured: three orbit tests leave 3145 mappings, 667 after this.
    """
    yield
    jax.clear_caches()
    gc.collect()


@pytest.fixture(scope="session")
def train_a200():
    return jg.paper_train("A", 200.0)


@pytest.fixture(scope="session")
def train_a70():
    return jg.paper_train("A", 70.0)
