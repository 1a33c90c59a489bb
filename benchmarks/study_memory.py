"""Memory of a long design study: the resident set over a 10,000-design run.

    python benchmarks/study_memory.py [--designs 10000] [--rpm 6000:7000:250] [--batch 64]

Train A (200 N m, That = 0.3, Ze = 12, NTI) with I1, ripple and the backlash factor
sampled (Monte Carlo); every design an up and down sweep over a short band (5 speeds by
default, so that 10,000 designs take minutes). Each batch streams to the Zarr store;
the resident set size (RSS) is read after every batch. Prints the RSS after the first
batch, at 10%, 50% and the end of the run, and the peak (``ru_maxrss``): flat when
nothing accumulates in memory.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import tempfile
from pathlib import Path


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=10_000)
    ap.add_argument("--rpm", default="6000:7000:250")
    ap.add_argument("--batch", type=int, default=64)
    args = ap.parse_args(argv)
    from jaxgear.study.runner import run_study
    from jaxgear.study.spec import parse_spec

    spec = parse_spec({
        "base": {"train": "A", "torque": 200},
        "vary": {"I1": {"dist": "uniform", "tol": 0.1}, "ripple": {"dist": "uniform", "tol": 0.1},
                 "backlash": {"dist": "uniform", "tol": 0.2, "scales": ["b1", "b2"]}},
        "sampling": {"method": "mc", "samples": args.designs, "seed": 3},
        "analysis": {"kind": "sweep", "rpm": args.rpm, "ze": 12, "ripple": 0.3, "direction": "both"},
        "run": {"batch": args.batch},
    })
    trace = []

    def progress(done, total, seconds):
        trace.append((done, seconds, rss_mib()))

    tmp = Path(tempfile.mkdtemp(prefix="jaxgear-study-mem-"))
    try:
        run = run_study(spec, tmp / "s.zarr", progress=progress)
        size = sum(p.stat().st_size for p in (tmp / "s.zarr").rglob("*") if p.is_file()) / 2 ** 20
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    pts = [t for t in trace if t[0] > 0]

    def at(frac):
        return min(pts, key=lambda t: abs(t[0] - frac * run.designs))

    rows = {"first batch": pts[0], "10%": at(0.1), "50%": at(0.5), "end": pts[-1]}
    print(f"{run.designs} designs x {spec.rpm.size} speeds x 2 directions in {run.seconds:.0f} s"
          f" ({run.rate:.1f} designs/s, {run.executor}); store {size:.1f} MiB")
    for k, (done, sec, rss) in rows.items():
        print(f"  RSS after {k:12s} ({done:6d} designs, {sec:6.1f} s): {rss:7.1f} MiB")
    print(f"  peak RSS (ru_maxrss): {peak:.1f} MiB")
    print(json.dumps({"designs": run.designs, "seconds": run.seconds, "rss_mib": {k: v[2] for k, v in rows.items()},
                      "peak_mib": peak, "store_mib": size}))


if __name__ == "__main__":
    main()
