"""The Fig. 2 sweep (161 speeds, up and down, NTI, exact backlash) of this checkout against
another checkout of jaxgear, warm, interleaved in one run on the same machine.

    git worktree add /tmp/baseline 4b41103      # e.g. the last commit before the graph model
    python benchmarks/fig2_against_baseline.py /tmp/baseline [--repeats 3] [--rounds 2]

Each round runs a fresh process per checkout (baseline first, then this one), each
timing ``--repeats`` warm sweeps after one compiling sweep; prints every warm time, the
medians, their ratio, and the largest relative rms difference between the two.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import os
import subprocess
import sys

import numpy as np

RUN = r"""
import sys, time, json
sys.path.insert(0, sys.argv[1])
import numpy as np
import jaxgear as jg
s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
m = jg.make_model("nti")
rpm = np.arange(4000.0, 20001.0, 100.0)
jg.sweep_continuation(s, m, rpm)
ts = []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter()
    r = jg.sweep_continuation(s, m, rpm)
    ts.append(time.perf_counter() - t)
print(json.dumps({"file": jg.__file__, "warm_s": ts,
                  "rms": [r["up"].rms[:, :2].tolist(), r["down"].rms[:, :2].tolist()]}))
"""


def run(path, repeats):
    env = dict(os.environ, JAXGEAR_NO_CACHE="1")   # the old commit has no cache: compare alike
    out = subprocess.run([sys.executable, "-c", RUN, str(path), str(repeats)], capture_output=True,
                         text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("baseline", help="path of the other checkout (its folder holding jaxgear/)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    here = pathlib.Path(__file__).resolve().parents[1]
    base = pathlib.Path(args.baseline).resolve()
    if not (base / "jaxgear" / "__init__.py").is_file():
        ap.error(f"{base}: no jaxgear/ package there")
    times = {"baseline": [], "this": []}
    last = {}
    for _ in range(args.rounds):
        for key, path in (("baseline", base), ("this", here)):
            r = run(path, args.repeats)
            times[key] += r["warm_s"]
            last[key] = r
            print(f"{key:8s} {r['file']}: warm " + ", ".join(f"{t:.3f}" for t in r["warm_s"]) + " s")
    med = {k: float(np.median(v)) for k, v in times.items()}
    a, b = np.array(last["baseline"]["rms"]), np.array(last["this"]["rms"])
    print(f"median warm: baseline {med['baseline']:.3f} s, this {med['this']:.3f} s,"
          f" ratio this/baseline {med['this'] / med['baseline']:.3f}")
    print(f"largest relative rms difference (q1, q2, up and down): {np.max(np.abs(b - a) / a):.2e}")


if __name__ == "__main__":
    main()
