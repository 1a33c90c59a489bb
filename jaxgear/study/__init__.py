"""Design studies: tolerance Monte Carlo, DOE and global sensitivity over many designs.

Layers: :mod:`~jaxgear.study.spec` (the TOML spec, checked whole), :mod:`~jaxgear.study.sampling`
(seeded designs), :mod:`~jaxgear.study.batch` (the numerics: one vmapped call per batch),
:mod:`~jaxgear.study.store` (the Zarr store), :mod:`~jaxgear.study.runner` (local or Dask
execution, resume), :mod:`~jaxgear.study.report` (statistics, Sobol indices, plots).
``jaxgear study SPEC.toml`` runs one; ``docs/study.md`` documents the spec and the store.
Needs the ``study`` extra (xarray, zarr, scipy, SALib); Dask clusters the ``dask`` extra.

A run stops early when its own ``stop`` event is set (``run_study(..., stop=event)``; the
command line makes one per run and sets it at the first Ctrl-C). ``jaxgear.study.STOP``,
the one event of the process that did this before, is deprecated: it is still the stop
event of a run given none, for code that sets it.
"""

import threading as _threading
import warnings as _warnings

# The stop event of a run given none: what ``jaxgear.study.STOP`` (deprecated) returns.
_DEFAULT_STOP = _threading.Event()


def __getattr__(name: str):
    if name == "STOP":
        _warnings.warn("jaxgear.study.STOP is deprecated: give run_study its own stop=threading.Event()"
                       " and set that", DeprecationWarning, stacklevel=2)
        return _DEFAULT_STOP
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
