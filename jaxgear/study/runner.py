"""Running a study: batches of designs on this machine or on a Dask cluster, into the store.

:func:`run_study` samples the designs (:mod:`jaxgear.study.sampling`), creates the
store (:mod:`jaxgear.study.store`) or, with ``resume``, reopens it and keeps every
complete batch, then computes the missing batches, each one vmapped call
(:func:`jaxgear.study.batch.sweep_batch`), and writes each as it finishes.

Executors:

* local (the default): the batches run in this process, one per core at a time, each
  in a thread (XLA releases the GIL; a batch keeps about one core busy); nothing to
  install or start.
* Dask (``dask="local:N"`` or a scheduler address such as ``tcp://host:8786``): each
  batch is a task on the cluster's workers (``pip install "jaxgear[dask]"``); the
  workers need jaxgear installed, and nothing else: the spec travels with each task,
  the base train included, so no worker reads a file. ``local:N`` starts N single-threaded worker
  processes here, for trying it. The results come back to this process, which alone
  writes the store.

The batch size and the integration windows come from the spec alone (the windows from
the base train and the corners of the sampled box, :func:`study_windows`), so a study
gives the same numbers whichever executor runs it and however often it is resumed.
"""

from __future__ import annotations

import json
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._version import __version__
from .._errors import ParameterError
from ..analysis.sensitivity import make_objective
from ..analysis.sweep import Windows, choose_windows
from ..model.graph import as_train
from ..output import WRITING
from . import _DEFAULT_STOP
from . import store as st
from .batch import design_folds, design_train, objective_batch, sweep_batch
from .sampling import sample_designs
from .spec import StudySpec

#: :attr:`StudyRun.executor` of a resume that found every batch complete (nothing ran).
EXECUTOR_NONE = "none: the store is complete"


@dataclass
class StudyRun:
    """What a run of a study did.

    Attributes:
        store: the store's path.
        designs: designs in the study.
        done_before: designs already complete in the store (``resume``).
        computed: designs computed by this run.
        batches: batches computed by this run.
        seconds: wall time of the computing (s).
        stopped: True when it stopped early (its ``stop`` event), the store complete up to
            the last finished batch.
        executor: "local, N threads", "dask ADDRESS", or :data:`EXECUTOR_NONE` when a
            resume found every batch complete.
        windows: the windows' note.
    """

    store: str
    designs: int
    done_before: int
    computed: int
    batches: int
    seconds: float
    stopped: bool
    executor: str
    windows: str = ""
    timing: dict = field(default_factory=dict)

    @property
    def rate(self) -> float:
        """Designs per second of this run."""
        return self.computed / self.seconds if self.seconds > 0 else float("nan")

    @property
    def complete(self) -> bool:
        return self.done_before + self.computed >= self.designs


def _factors(spec: StudySpec):
    f = {i: (v.targets, v.target_base) for i, v in enumerate(spec.variables) if v.targets}
    return f or None


def _corners(values):
    return np.vstack([values.min(axis=0), values.max(axis=0)])


def study_windows(spec: StudySpec, values):
    """The windows of every design: :func:`jaxgear.choose_windows` of the base train
    and of the two corners of the sampled box (each parameter at its smallest, at its
    largest value), the longest settle and start windows of the three."""
    cands = [spec.base] + [design_train(spec.base, spec.names, row, _factors(spec)) for row in _corners(values)]
    ws = [choose_windows(t, spec.rpm, steps_per_cycle=spec.steps_per_cycle, measure_revs=spec.measure_revs)
          for t in cands]
    w0 = ws[0]
    start, settle = max(w.start_revs for w in ws), max(w.settle_revs for w in ws)
    note = w0.note + (f"; settle {settle} rev, start {start} rev over the sampled corners"
                      if (start, settle) != (w0.start_revs, w0.settle_revs) else "")
    return Windows(steps_per_rev=max(w.steps_per_rev for w in ws), start_revs=start, settle_revs=settle,
                   measure_revs=w0.measure_revs, note=note)


def check_designs(spec: StudySpec, values) -> None:
    """Every design must be a valid train: the two corners of the sampled box pass
    :func:`jaxgear.model.params.validate` (the validity ranges are per field, so the
    corners bound every design); a ParameterError names the parameter and the value."""

    if not np.all(np.isfinite(values)):
        raise ParameterError("the sampled designs hold a non-finite value")
    for row in _corners(values):
        try:
            design_train(spec.base, spec.names, row, _factors(spec))
        except ParameterError as err:
            said = ", ".join(f"{n} = {v:.6g}" for n, v in zip(spec.names, row))
            raise ParameterError(f"{spec.source}: a sampled design is not a valid train ({said}): {err}") from None


def _attrs(spec: StudySpec, windows) -> dict:
    return {
        "title": spec.title,
        "spec": json.dumps(spec.raw, sort_keys=True, default=str),
        "spec_fingerprint": spec.fingerprint(),
        "base_train": spec.base_text,
        "jaxgear_version": __version__,
        "model": f"{spec.model}, {spec.backlash} backlash" + (f" (width {spec.width} m)" if spec.width else ""),
        "windows": windows.note,
        "sampling": json.dumps({"method": spec.method, "samples": spec.samples, "seed": spec.seed,
                                "calc_second_order": spec.second_order, "designs": spec.designs}),
        "parameters": json.dumps([v.describe() for v in spec.variables]),
        "band": json.dumps(list(spec.band)),
        "batch": spec.batch,
        "objective": json.dumps(spec.objective),
        "folds": spec.folds,
        "conventions": "SI units (rpm in rev/min); rows of 'complete' False are not computed (NaN, motion -1)",
    }


class _Evaluator:
    """A batch's numbers from its design values (the same in this process and on workers)."""

    def __init__(self, spec: StudySpec, windows):
        self.spec, self.windows = spec, windows
        self.model = spec.make_model()
        self.factors = _factors(spec)
        self._objective = None

    def objective(self):
        if self._objective is None and self.spec.objective is not None:
            o = self.spec.objective
            self._objective = make_objective(o["kind"], self.spec.base, rpm=self.spec.rpm,
                                             coordinate=o["coordinate"], branch=o["branch"])
        return self._objective

    def __call__(self, values):
        # a short last batch is padded with copies of its last design to the batch size:
        # one shape, so one compilation serves the whole study
        n = values.shape[0]
        padded = np.concatenate([values, np.repeat(values[-1:], self.spec.batch - n, axis=0)])
        out = sweep_batch(self.spec.base, self.model, self.spec.names, padded, self.spec.rpm, self.windows,
                          factors=self.factors, directions=self.spec.directions)
        out = {k: v[:n] for k, v in out.items()}
        if self.spec.folds:
            found = [design_folds(design_train(self.spec.base, self.spec.names, row, self.factors), self.model,
                                  self.spec.band, max_folds=self.spec.folds) for row in values]
            out["folds"] = (np.stack([f for f, _ in found]), np.asarray([c for _, c in found]))
        obj = self.objective()
        if obj is None:
            return out, None, None
        value, grad = objective_batch(obj, self.spec.base, self.spec.names, padded, factors=self.factors)
        return out, value[:n], grad[:n]


_WORKER_CACHE: dict = {}


def _dask_batch(spec, windows, values):
    """A Dask task: the numbers of one batch. The spec travels whole (the base train
    included), so a worker reads no file; each worker builds its evaluator once."""
    key = spec.fingerprint()
    if key not in _WORKER_CACHE:
        _WORKER_CACHE.clear()
        _WORKER_CACHE[key] = _Evaluator(spec, windows)
    return _WORKER_CACHE[key](values)


def _client(address):
    try:
        from dask.distributed import Client, LocalCluster  # lazy: dask (the dask extra)
    except ImportError:
        raise ParameterError(f'--dask {address}: needs dask.distributed: pip install "jaxgear[dask]"') from None
    if address.startswith("local:"):
        try:
            n = int(address.split(":", 1)[1])
        except ValueError:
            n = 0
        if n < 1:
            raise ParameterError(f"--dask {address!r}: write local:N with N >= 1 worker processes")
        # one XLA thread per worker process: the workers, not XLA, share the cores (in the
        # workers' environment only: this process and what it starts later keep their own)
        flags = os.environ.get("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40, env={"XLA_FLAGS": flags})
        return Client(cluster), cluster
    try:
        return Client(address, timeout=30), None
    except Exception as err:
        raise ParameterError(f"--dask {address!r}: cannot reach the scheduler ({type(err).__name__}: {err})") from None


def run_study(spec: StudySpec, store, *, resume: bool = False, dask: str | None = None,
              jobs: int | None = None, progress=None, stop: threading.Event | None = None,
              on_batch=None) -> StudyRun:
    """Run (or, with ``resume``, continue) the study ``spec`` into the Zarr ``store``.

    Args:
        spec: a checked :class:`StudySpec`.
        store: path of the store (a new one unless ``resume``).
        resume: continue the store: its complete batches are kept, the rest computed
            (a store made by another spec is refused; a missing store is created).
        dask: None (local), ``"local:N"`` or a Dask scheduler address.
        jobs: local batches run at once, each in a thread (XLA releases the GIL; one
            batch keeps about one core busy); default the number of cores.
        progress: callable(done, total, seconds) after each batch: designs complete in
            the store, designs in the study, seconds since this run started.
        stop: the run's own event (:class:`threading.Event`); when set, the run ends after
            the running batches, which are written (the command line sets it at the first
            Ctrl-C). Default: the deprecated ``jaxgear.study.STOP``, for code that sets it.
        on_batch: callable(k, done, total), called in the thread that called
            ``run_study``: with ``k = None`` once the store is in place (created, or
            reopened by ``resume``) and before any batch is written, then with the batch
            index ``k`` (designs ``k * batch`` to ``(k + 1) * batch - 1``) as soon as that
            batch's rows and its ``complete`` flags are written (the batch is committed:
            a kill after this call keeps it); ``done`` and ``total`` count designs as in
            ``progress``. The run waits while it runs (the batches already started go on
            in their threads or workers), so it may read the store, record progress, or
            set ``stop``; tests use it to interrupt a run at a known point.

    Returns:
        :class:`StudyRun`. Resuming a store whose batches are all complete computes and
        writes nothing (``computed`` 0, ``executor`` "none: the store is complete"), and
        calls neither ``progress`` nor ``on_batch``.
    """
    stop = _DEFAULT_STOP if stop is None else stop
    values = sample_designs(spec)
    check_designs(spec, values)
    windows = study_windows(spec, values)
    attrs = _attrs(spec, windows)
    n, b = values.shape[0], spec.batch
    n_batches = -(-n // b)
    path = Path(store)
    if resume and path.exists():
        st.check_same_study(path, attrs)
        done = st.completed_batches(path, n, b)
    else:
        if path.exists():
            raise ParameterError(f"--out {path}: exists; continue it with --resume, or give a new path")
        train = as_train(spec.base)
        cnames = train.coordinate_names(spec.model == "3dof")
        st.create(path, st.template(spec, values, cnames, [m.name for m in train.meshes], attrs), b)
        done = np.zeros(n_batches, bool)
    todo = [k for k in range(n_batches) if not done[k]]
    done_before = int(sum(min(b, n - k * b) for k in range(n_batches) if done[k]))
    if not todo:                                # a finished store: nothing to run, nothing written
        return StudyRun(store=str(path), designs=n, done_before=done_before, computed=0, batches=0,
                        seconds=0.0, stopped=False, executor=EXECUTOR_NONE, windows=windows.note,
                        timing={"batches": []})
    complete = done_before
    t0 = time.perf_counter()
    timing = {"batches": []}
    if progress is not None:
        progress(complete, n, 0.0)
    if on_batch is not None:
        on_batch(None, complete, n)

    def finish(k, result):
        nonlocal complete
        out, value, grad = result
        folds = out.pop("folds", None)
        with WRITING:                                   # an interrupt waits for the batch's write
            st.write_batch(path, k * b, out, value, grad, folds)
        complete += min(b, n - k * b)
        timing["batches"].append(time.perf_counter() - t0)
        if progress is not None:
            progress(complete, n, time.perf_counter() - t0)
        if on_batch is not None:
            on_batch(k, complete, n)

    computed_batches = 0
    stopped = False
    if dask is None:
        jobs = max(1, min(len(todo), jobs or os.cpu_count() or 1))
        evaluate = _Evaluator(spec, windows)
        evaluate.objective()                     # built once, before the threads share it
        executor = f"local, {jobs} thread{'s' if jobs > 1 else ''}"
        queue = list(todo)
        with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="jaxgear-study") as pool:
            pending = {}

            def submit():
                k = queue.pop(0)
                pending[pool.submit(evaluate, values[k * b:(k + 1) * b])] = k

            for _ in range(jobs):
                submit()
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    k = pending.pop(f)
                    try:
                        result = f.result()
                    except BaseException:
                        for g in pending:
                            g.cancel()
                        raise
                    finish(k, result)
                    computed_batches += 1
                    if queue and not stop.is_set():
                        submit()
        stopped = bool(queue)
    else:
        client, cluster = _client(dask)
        executor = "dask " + (dask if cluster is None else f"{dask} ({client.scheduler.address})")
        try:
            from dask.distributed import as_completed  # lazy: dask (the dask extra)

            workers = max(1, len(client.scheduler_info().get("workers", {})))
            queue = list(todo)
            running = {}
            ac = as_completed()

            def submit():
                k = queue.pop(0)
                f = client.submit(_dask_batch, spec, windows, values[k * b:(k + 1) * b],
                                  pure=False, key=f"jaxgear-study-{spec.fingerprint()}-{k}")
                running[f.key] = k
                ac.add(f)

            for _ in range(min(len(queue), 2 * workers)):
                submit()
            for fut in ac:                       # to the end: the running batches are kept
                k = running.pop(fut.key)
                finish(k, fut.result())
                computed_batches += 1
                if queue and not stop.is_set():
                    submit()
            stopped = bool(queue)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    seconds = time.perf_counter() - t0
    return StudyRun(store=str(path), designs=n, done_before=done_before, computed=complete - done_before,
                    batches=computed_batches, seconds=seconds, stopped=stopped, executor=executor,
                    windows=windows.note, timing=timing)
