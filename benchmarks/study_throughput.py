"""Design-study throughput: batched designs per second against a Python loop, and Dask scaling.

    python benchmarks/study_throughput.py [--designs 96] [--loop 6] [--batches 8,16,32]
                                          [--dask-designs 128] [--no-dask]

The analysis of every design: an up and down continuation sweep of train A (200 N m,
That = 0.3, Ze = 12, NTI, exact backlash) over 5000:9000:50 rpm (81 speeds), with I1
and the ripple ratio sampled +-10% (LHS). Prints, warm (each executable compiled
before the clock starts):

* a Python loop over ``jaxgear.sweep_continuation`` (the two directions in two threads,
  as the sweep runs them), one design after another: designs/s;
* ``jaxgear.study.batch.sweep_batch`` alone, one batch at a time, per batch size;
* the study's local executor (``run_study``: batches one per core, into a Zarr store);
* Dask ``local:1`` against ``local:2`` (worker processes with one XLA thread each),
  the workers warmed by a first run of the same study (the same windows) so that
  compilation is not timed.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path



def spec_dict(designs, batch, seed=1):
    return {
        "base": {"train": "A", "torque": 200},
        "vary": {"I1": {"dist": "uniform", "tol": 0.1}, "ripple": {"dist": "uniform", "tol": 0.1}},
        "sampling": {"method": "lhs", "samples": designs, "seed": seed},
        "analysis": {"kind": "sweep", "rpm": "5000:9000:50", "ze": 12, "ripple": 0.3, "model": "nti",
                     "direction": "both"},
        "run": {"batch": batch},
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=96)
    ap.add_argument("--loop", type=int, default=6, help="designs of the Python loop")
    ap.add_argument("--batches", default="8,16,32")
    ap.add_argument("--dask-designs", type=int, default=128)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--only-dask", action="store_true")
    args = ap.parse_args(argv)

    import jaxgear as jg
    from jaxgear.config import apply_overrides
    from jaxgear.study.batch import sweep_batch
    from jaxgear.study.runner import run_study, study_windows
    from jaxgear.study.sampling import sample_designs
    from jaxgear.study.spec import parse_spec

    out = {"cores": os.cpu_count()}
    spec = parse_spec(spec_dict(args.designs, 16))
    values = sample_designs(spec)
    windows = study_windows(spec, values)
    model = spec.make_model()
    print(f"81-speed up/down NTI sweeps of train A; windows: {windows.note}")

    def design(i):
        return apply_overrides(spec.base, [f"{n}={float(x)!r}" for n, x in zip(spec.names, values[i])])

    if args.only_dask:
        args.loop, args.batches = 0, ""
    jg.sweep_continuation(design(0), model, spec.rpm, windows=windows)          # compile
    t = time.perf_counter()
    for i in range(args.loop):
        jg.sweep_continuation(design(i), model, spec.rpm, windows=windows)
    loop = args.loop / (time.perf_counter() - t) if args.loop else float("nan")
    out["loop_designs_per_s"] = loop
    print(f"python loop over sweep_continuation: {loop:.2f} designs/s ({args.loop} designs)")

    out["batch"] = {}
    for b in [int(x) for x in args.batches.split(",") if x]:
        sweep_batch(spec.base, model, spec.names, values[:b], spec.rpm, windows)  # compile
        t = time.perf_counter()
        n = 0
        while n + b <= max(b, args.designs // 2):
            sweep_batch(spec.base, model, spec.names, values[n:n + b], spec.rpm, windows)
            n += b
        rate = n / (time.perf_counter() - t)
        out["batch"][b] = rate
        print(f"sweep_batch, batch {b:3d}, one at a time: {rate:6.2f} designs/s ({rate / loop:.1f}x the loop)")

    tmp = Path(tempfile.mkdtemp(prefix="jaxgear-study-bench-"))
    try:
        for b in [int(x) for x in args.batches.split(",") if x][-2:]:
            s = parse_spec(spec_dict(args.designs, b))
            run_study(s, tmp / f"warm{b}.zarr")                                  # compile this shape
            r = run_study(s, tmp / f"local{b}.zarr")
            out.setdefault("run_study_local", {})[b] = r.rate
            print(f"run_study local ({r.executor}), batch {b}: {r.rate:6.2f} designs/s"
                  f" ({r.rate / loop:.1f}x the loop), {r.designs} designs in {r.seconds:.1f} s")
        if not args.no_dask:
            out["dask"] = {}
            from dask.distributed import LocalCluster

            os.environ["XLA_FLAGS"] = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
            b = 16
            s = parse_spec(spec_dict(args.dask_designs, b))
            warm = s            # the same spec (the same windows): the workers compile it once
            for workers in (1, 2):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
                try:
                    run_study(warm, tmp / f"dwarm{workers}.zarr", dask=cluster.scheduler_address)
                    r = run_study(s, tmp / f"dask{workers}.zarr", dask=cluster.scheduler_address)
                finally:
                    cluster.close()
                out["dask"][workers] = r.rate
                print(f"dask, {workers} worker(s), batch {b}: {r.rate:6.2f} designs/s, {r.designs} designs"
                      f" in {r.seconds:.1f} s")
            print(f"dask 2 workers / 1 worker: {out['dask'][2] / out['dask'][1]:.2f}x")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
