"""``jaxgear study``: a design study from a TOML spec into a Zarr store, and its report.

::

    jaxgear study SPEC.toml [--out STORE.zarr] [--dask ADDRESS|local:N] [--resume] [--json]
    jaxgear study report STORE.zarr --out DIR [--threshold UM] [--json]

The spec is checked whole before any work (exit status 2 naming the section, key and
value; nothing written). A progress line shows designs per second and the time left;
the first Ctrl-C stops after the running batch, which is written, and ``--resume``
continues. ``docs/study.md`` documents the spec, the store and the report.
"""

from __future__ import annotations

import argparse
import json
import threading
from pathlib import Path

from .._errors import ParameterError
from .._progress import progress_bar

EXIT_STOPPED = 130

DESCRIPTION = """\
Run a design study: the designs of SPEC.toml (Monte Carlo, Latin hypercube,
Sobol/Saltelli or a grid over --set names), each an up/down continuation sweep,
batched and vmapped on this machine or sent as tasks to a Dask cluster, into a
resumable Zarr store (an xarray Dataset).

  jaxgear study SPEC.toml --out STORE.zarr          run it here
  jaxgear study SPEC.toml --out STORE.zarr --resume continue a killed or stopped run
  jaxgear study SPEC.toml --dask local:2            two local Dask worker processes
  jaxgear study SPEC.toml --dask tcp://host:8786    an existing Dask scheduler
  jaxgear study report STORE.zarr --out DIR         percentile bands, histogram,
                                                    probabilities, Sobol indices

The spec's keys are in docs/study.md."""


def add_study_command(subparsers) -> argparse.ArgumentParser:
    c = subparsers.add_parser("study", help="design studies: tolerance Monte Carlo, DOE, Sobol sensitivity"
                                            " into a Zarr store; `study report STORE` for the report",
                              description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("spec", metavar="SPEC.toml | report", help="the study spec, or `report`")
    c.add_argument("store", nargs="?", metavar="STORE", help="(report) the study's Zarr store")
    c.add_argument("--out", metavar="PATH",
                   help="the Zarr store to write (default SPEC.zarr beside the spec); with report,"
                        " the folder for the report's files")
    c.add_argument("--dask", metavar="ADDRESS|local:N", default=None,
                   help="run the batches on a Dask cluster: a scheduler address, or local:N to start"
                        " N worker processes here (needs jaxgear[dask])")
    c.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="local batches run at once, one per thread (default: the number of cores)")
    c.add_argument("--resume", action="store_true",
                   help="continue the store: keep its complete batches, compute the rest (a finished"
                        " store: says so and writes nothing)")
    c.add_argument("--threshold", type=float, default=None, metavar="UM",
                   help="(report) rms threshold in um for the probability of exceeding it")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.set_defaults(func=cmd_study)
    return c


def study_progress(stream=None):
    """A progress callback(done, total, seconds): a redrawn bar on a terminal, else a
    line at most every 10 s (logs of a cluster job); :func:`jaxgear._progress.progress_bar`."""
    return progress_bar("study", stream, unit=" designs", log_every=10.0)


def cmd_study(args) -> int:
    if args.spec == "report":
        return _cmd_report(args)
    if args.store is not None:
        raise ParameterError(f"study {args.spec} {args.store}: one spec; the store goes in --out"
                             " (or did you mean `jaxgear study report STORE`?)")
    if args.threshold is not None:
        raise ParameterError("--threshold goes with `jaxgear study report`")
    from ..study.runner import EXECUTOR_NONE, run_study  # lazy: a fast jaxgear --help
    from ..study.spec import read_spec  # lazy: a fast jaxgear --help

    spec = read_spec(args.spec)
    out = Path(args.out) if args.out else Path(args.spec).with_suffix(".zarr")
    if out.exists() and not args.resume:
        raise ParameterError(f"--out {out}: exists; continue it with --resume, or give a new path")
    if args.jobs is not None and (args.jobs < 1 or args.dask):
        raise ParameterError(f"--jobs {args.jobs}: " + ("goes with the local executor, not --dask" if args.dask
                                                        else "must be >= 1"))
    # the run's stop event: the one the console script's first Ctrl-C sets (jaxgear.cli.app), else its own
    stop = getattr(args, "stop_event", None) or threading.Event()
    run = run_study(spec, out, resume=args.resume, dask=args.dask, jobs=args.jobs, progress=study_progress(),
                    stop=stop)
    if run.executor == EXECUTOR_NONE:           # --resume of a finished store: nothing computed or written
        if args.json:
            print(json.dumps({"store": run.store, "designs": run.designs, "done_before": run.done_before,
                              "computed": 0, "batches": 0, "stopped": False, "complete": True,
                              "executor": run.executor, "spec_fingerprint": spec.fingerprint()}))
        else:
            print(f"study {spec.source}: store {run.store} is complete ({run.designs} of {run.designs} designs);"
                  " nothing to compute, nothing written")
        return 0
    payload = {"store": run.store, "designs": run.designs, "done_before": run.done_before,
               "computed": run.computed, "batches": run.batches, "seconds": run.seconds,
               "designs_per_second": run.rate, "stopped": run.stopped, "complete": run.complete,
               "executor": run.executor, "batch": spec.batch, "windows": run.windows,
               "spec_fingerprint": spec.fingerprint()}
    if args.json:
        print(json.dumps(payload))
    else:
        state = ("complete" if run.complete else
                 f"stopped: {run.done_before + run.computed} of {run.designs} designs kept;"
                 f" continue with --resume")
        print(f"study {spec.source}: {spec.title}, {run.designs} designs ({spec.method}, seed {spec.seed}),"
              f" {spec.rpm.size} speeds {spec.rpm[0]:g}-{spec.rpm[-1]:g} rpm, {'/'.join(spec.directions)}\n"
              f"  {run.computed} designs computed in {run.seconds:.1f} s ({run.rate:.2f} designs/s,"
              f" batches of {spec.batch}, {run.executor})"
              + (f"; {run.done_before} were already in the store" if run.done_before else "")
              + f"\n  store {run.store}: {state}")
    return EXIT_STOPPED if run.stopped else 0


def _cmd_report(args) -> int:
    if args.store is None:
        raise ParameterError("study report: give the store: jaxgear study report STORE --out DIR")
    if args.dask or args.resume:
        raise ParameterError("--dask and --resume go with running a study, not its report")
    if args.threshold is not None and not args.threshold > 0:
        raise ParameterError(f"--threshold {args.threshold}: must be > 0 (um)")
    from ..study import report as rp  # lazy: xarray, matplotlib (the study extra)
    from ..study.store import open_store  # lazy: a fast jaxgear --help

    ds = open_store(args.store)
    threshold = None if args.threshold is None else args.threshold * 1e-6
    summary = rp.report(ds, threshold=threshold)
    paths = rp.write_report(ds, args.out, threshold=threshold) if args.out else []
    if args.json:
        print(json.dumps({"report": summary, "files": paths}, default=float))
    else:
        print(_report_text(summary, args.store))
        if paths:
            print("wrote " + ", ".join(paths))
    return 0


def _pct(d, unit="", fmt=".3g"):
    return " / ".join("n/a" if d[k] is None else format(d[k], fmt) for k in ("5", "50", "95")) + unit + " (5 / 50 / 95 %)"


def _report_text(r: dict, store) -> str:
    """The report's numbers as a few lines (``--json`` prints them all)."""
    lo, hi = r["band_rpm"]
    lines = [f"study report {store}: {r['title']}, {r['designs']['complete']} of {r['designs']['total']}"
             f" designs complete ({r['sampling']['method']}), band {lo:g}-{hi:g} rpm",
             f"  band maximum of {r['coordinate']} rms: {_pct(r['band_max_um'], ' um')}",
             f"  largest force ratio |F|/Fbar: {_pct(r['force_max'])}"]
    ex = r.get("exceedance")
    if ex:
        lines.append(f"  P(band maximum > {ex['threshold_m'] * 1e6:g} um) = {ex['p']:.3f} +- {ex['standard_error']:.3f}")
    j = r["jump"]
    lines.append(f"  P(jump in the band) = {j['p']:.3f} +- {j['standard_error']:.3f} ({j['count']} designs)")
    sob = (r.get("sobol") or {}).get("indices")
    if sob:
        lines.append("  Sobol indices of the band maximum (S1, ST): " + ", ".join(
            f"{n} {v['S1']:.2f}, {v['ST']:.2f}" for n, v in sorted(sob.items(), key=lambda kv: -kv[1]["ST"])))
    rho = r.get("rank_correlation") or {}
    if rho:
        lines.append("  rank correlation with the band maximum: " + ", ".join(
            f"{n} " + ("n/a" if v is None else f"{v:+.2f}") for n, v in sorted(rho.items(), key=lambda kv: -abs(kv[1] or 0))))
    fo = r.get("folds")
    if fo:
        lines.append(f"  folds of the ripple-only periodic orbits ({fo['designs_traced']} designs traced,"
                     f" {fo['failed']} failed): P(fold pair in the band) = {fo['fold_pair_in_band']['p']:.3f};"
                     f" lowest fold {_pct(fo['lowest_fold_rpm'], ' rpm', '.0f')}, highest {_pct(fo['highest_fold_rpm'], ' rpm', '.0f')}")
    if r.get("dgsm"):
        lines.append("  DGSM bounds on the total indices of the objective: " + ", ".join(
            f"{n} {v['bound']:.2g}" for n, v in r["dgsm"]["measures"].items()))
    return "\n".join(lines)
