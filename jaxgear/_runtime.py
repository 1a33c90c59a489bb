"""Process-wide JAX settings that jaxgear makes on import: the persistent compilation cache.

A jaxgear sweep or transient spends most of a cold start compiling its kernels (XLA
compile of the integrator, several seconds on a laptop CPU); the result depends only on
the shapes, the code and the JAX/XLA version, not on the parameter values. So importing
jaxgear turns on JAX's persistent compilation cache, and a second process that runs the
same analysis (same speed count, same model) loads the compiled kernels from disk.

Where it lives:

* ``$XDG_CACHE_HOME/jaxgear/jax`` if ``XDG_CACHE_HOME`` is set, else ``~/.cache/jaxgear/jax``
  (on macOS ``~/Library/Caches/jaxgear/jax``). Entries are keyed by a hash of the compiled
  program, the compile options, the device and the jax/jaxlib version; stale entries are
  never read, only left behind: delete the folder to reclaim the space, any time.

How to change it:

* ``JAXGEAR_NO_CACHE=1`` (or ``true``/``yes``) in the environment: jaxgear leaves the cache
  off (JAX's own default).
* ``JAX_COMPILATION_CACHE_DIR=/some/dir`` (or ``jax.config.update("jax_compilation_cache_dir",
  ...)`` before importing jaxgear): jaxgear leaves the user's JAX cache settings alone,
  directory and thresholds.
* A cache folder that cannot be created or written (read-only home, ...) does not break the
  import: the cache stays off, silently; :func:`cache_status` says why.

Thresholds: JAX caches only programs that took at least
``jax_persistent_cache_min_compile_time_secs`` (default 1 s) to compile; jaxgear sets it to
:data:`MIN_COMPILE_TIME_S` = 0 (every program) and lifts the entry-size floor (``-1``).
Besides the big kernels (the sweep's chunk, several seconds), a sweep's set-up dispatches
about a hundred small programs of 10-50 ms each; caching them too took the second cold
Fig. 2 sweep from 5.7-5.9 s to 4.6 s (2 cores, load ~3; ``benchmarks/startup.py``), for
about 0.6 MB of cache per distinct sweep shape.

Two processes sharing the cache (two CLI runs at once, pytest-xdist): safe. In jax 0.10
the local cache (``jax._src.lru_cache.LRUCache``, eviction off, which is what jaxgear uses:
no ``jax_compilation_cache_max_size``) writes each entry once, by key, with a plain file
write (not write-to-temp-and-rename), and never deletes. A reader that races a writer can
see a truncated entry; entries are zlib streams (zstd if ``zstandard`` is installed), and
zlib's length and adler-32 checks make a partial entry fail to decompress: JAX then warns
("Error reading persistent compilation cache entry ...") and compiles, as it would have
without the cache. Two writers of one key write the same bytes. Checked: two concurrent
``jaxgear sweep`` runs on one empty cache both succeed with identical results. (Setting a size cap turns on LRU
eviction, which needs the ``filelock`` package and has had races of its own:
jax-ml/jax#22718, #39880; jaxgear does not set one.)

The cache must be configured before the first compilation in the process; a program that
has already run JAX computations before ``import jaxgear`` keeps whatever it had.

Compile time: :func:`compile_seconds` is a per-thread clock of the time JAX itself reports
spending in tracing to a jaxpr, lowering to MLIR and the backend compile (or loading the
executable from the persistent cache), from ``jax.monitoring`` events. The sweeps report the
difference over their run as ``timing_s["compile"]``: real time, whatever the grid size,
and small when the kernels come from the cache.
"""

from __future__ import annotations

import os
import sys
import threading
from pathlib import Path

import jax

#: Programs that took at least this long to compile (s) are written to the cache (0: all).
MIN_COMPILE_TIME_S = 0.0

_status: dict = {"enabled": False, "dir": None, "reason": "not configured yet"}


def default_cache_dir() -> Path:
    """The folder jaxgear uses for JAX's compilation cache (see the module docstring)."""
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg:
        base = Path(xdg)
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path.home() / ".cache"
    return base / "jaxgear" / "jax"


def _truthy(value: str | None) -> bool:
    return value is not None and value.strip().lower() in ("1", "true", "yes", "on")


def enable_compilation_cache() -> dict:
    """Turn on JAX's persistent compilation cache in :func:`default_cache_dir`.

    Does nothing when ``JAXGEAR_NO_CACHE`` is set true, or when the user configured a JAX
    cache folder already (``JAX_COMPILATION_CACHE_DIR`` / ``jax_compilation_cache_dir``).
    Never raises: a folder that cannot be created leaves the cache off.

    Returns:
        :func:`cache_status`.
    """
    if _truthy(os.environ.get("JAXGEAR_NO_CACHE")):
        _status.update(enabled=False, dir=None, reason="JAXGEAR_NO_CACHE is set")
        return cache_status()
    user_dir = jax.config.jax_compilation_cache_dir or os.environ.get("JAX_COMPILATION_CACHE_DIR")
    if user_dir:
        _status.update(enabled=True, dir=str(user_dir), reason="configured by the user (left alone)")
        return cache_status()
    try:
        path = default_cache_dir()
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError(f"{path} is not writable")
        jax.config.update("jax_compilation_cache_dir", str(path))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_TIME_S)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)
    except Exception as ex:  # noqa: BLE001 - the cache is an optimisation, never an error
        _status.update(enabled=False, dir=None, reason=f"cache folder unusable: {type(ex).__name__}: {ex}")
        return cache_status()
    _status.update(enabled=True, dir=str(path), reason="jaxgear default")
    return cache_status()


def cache_status() -> dict:
    """``{"enabled": bool, "dir": str | None, "reason": str}`` for the compilation cache."""
    return dict(_status)


# ---- compile-time clock ------------------------------------------------------------------
#: jax.monitoring duration events (s) that make up "compile": top-level trace to a jaxpr,
#: jaxpr -> MLIR, backend compile (which includes a persistent-cache look-up and load).
COMPILE_EVENTS = frozenset({
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "/jax/core/compile/backend_compile_duration",
})
_clock = threading.local()                     # .total: this thread's seconds
_process_total = [0.0]                         # every thread's seconds
_total_lock = threading.Lock()
_listening = False
_listen_lock = threading.Lock()


def _on_duration(event: str, duration: float, **kwargs) -> None:
    if event in COMPILE_EVENTS:
        _clock.total = getattr(_clock, "total", 0.0) + duration
        with _total_lock:
            _process_total[0] += duration


def compile_seconds(all_threads: bool = False) -> float:
    """Seconds JAX has spent tracing, lowering and compiling so far, in the calling thread
    (default) or in every thread of the process (``all_threads=True``).

    Take the difference of two readings around a computation (in the thread that runs it)
    to get that computation's compile time; only compiles after the first call are counted
    (it installs the listener).
    """
    global _listening
    if not _listening:
        with _listen_lock:
            if not _listening:
                from jax import monitoring

                monitoring.register_event_duration_secs_listener(_on_duration)
                _listening = True
    if all_threads:
        with _total_lock:
            return _process_total[0]
    return getattr(_clock, "total", 0.0)


__all__ = ["COMPILE_EVENTS", "MIN_COMPILE_TIME_S", "cache_status", "compile_seconds", "default_cache_dir",
           "enable_compilation_cache"]
