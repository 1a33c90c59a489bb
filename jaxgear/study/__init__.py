"""Design studies: tolerance Monte Carlo, DOE and global sensitivity over many designs.

Layers: :mod:`~jaxgear.study.spec` (the TOML spec, checked whole), :mod:`~jaxgear.study.sampling`
(seeded designs), :mod:`~jaxgear.study.batch` (the numerics: one vmapped call per batch),
:mod:`~jaxgear.study.store` (the Zarr store), :mod:`~jaxgear.study.runner` (local or Dask
execution, resume), :mod:`~jaxgear.study.report` (statistics, Sobol indices, plots).
``jaxgear study SPEC.toml`` runs one; ``docs/study.md`` documents the spec and the store.
Needs the ``study`` extra (xarray, zarr, scipy, SALib); Dask clusters the ``dask`` extra.
"""

import threading as _threading

#: Set to stop a running study after its running batch (the command line's first Ctrl-C).
STOP = _threading.Event()
