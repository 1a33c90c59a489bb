"""Start-up and compile cost of three everyday commands, cold and warm.

    python benchmarks/startup.py [--cases modes,fig2,transient] [--no-cache-column]

For each command, wall times (s) of:

* cold 1st:  a new process with a new, empty compilation cache (``XDG_CACHE_HOME`` points
             to a fresh temporary folder, so jaxgear's own cache settings apply);
* cold 2nd:  another new process, same cache, now filled by the first;
* warm:      the second call of the same command inside one Python process
             (``jaxgear.cli.main`` called twice; the time of the second call);
* cache off: a new process with ``JAXGEAR_NO_CACHE=1`` (with --no-cache-column).

Then, for fig2, the console script itself (``jaxgear sweep ...``, its cache filled) and a
bare JAX start (``python -c "import jax, jax.numpy as jnp; jnp.zeros(1)"``) one after the
other ``--repeats`` times, with the ratio of their medians (issue 28's target: at most 2).

Each process also reports its import time of ``jaxgear.cli`` and the seconds JAX spent
tracing, lowering and compiling (or loading from the cache) during the command, from
``jaxgear._runtime.compile_seconds(all_threads=True)``. The machine's load average is
printed before and after: the numbers mean little on a busy machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

CASES = {
    "modes": ["modes"],
    "fig2": ["sweep", "--train", "A", "--torque", "200", "--ripple", "0.3", "--ze", "12",
             "--rpm", "4000:20000:100", "--direction", "both"],
    "transient": ["transient", "--train", "A", "--torque", "200", "--regen-torque", "-200",
                  "--ripple", "0", "--rpm", "9000"],
}

CHILD = r"""
import contextlib, io, json, sys, time
t0 = time.perf_counter()
from jaxgear.cli import main
from jaxgear._runtime import cache_status, compile_seconds
imp = time.perf_counter() - t0
calls, argv = int(sys.argv[1]), sys.argv[2:]
out = []
for _ in range(calls):
    c0, t = compile_seconds(all_threads=True), time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(argv)
    out.append({"s": time.perf_counter() - t, "compile_s": compile_seconds(all_threads=True) - c0, "rc": rc})
print(json.dumps({"import_s": imp, "calls": out, "cache": cache_status()}))
"""


def run(argv, cache_home, calls=1, no_cache=False):
    env = {k: v for k, v in os.environ.items() if k not in ("JAX_COMPILATION_CACHE_DIR", "JAXGEAR_NO_CACHE")}
    env["XDG_CACHE_HOME"] = cache_home
    if no_cache:
        env["JAXGEAR_NO_CACHE"] = "1"
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", CHILD, str(calls), *argv], env=env, capture_output=True,
                       text=True)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{p.stderr[-3000:]}")
    d = json.loads(p.stdout.strip().splitlines()[-1])
    if any(c["rc"] != 0 for c in d["calls"]):
        raise SystemExit(f"{' '.join(argv)}: exit codes {[c['rc'] for c in d['calls']]}")
    d["wall_s"] = wall
    return d


BARE_JAX = [sys.executable, "-c", "import jax, jax.numpy as jnp; jnp.zeros(1)"]


def _wall(cmd, env):
    t = time.perf_counter()
    p = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{p.stderr[-3000:]}")
    return time.perf_counter() - t


def against_bare_jax(repeats):
    """The second cold Fig. 2 sweep of the console script ``jaxgear`` (its cache filled by a
    first run) against a bare JAX start, run one after the other ``repeats`` times; medians."""
    exe = shutil.which("jaxgear", path=os.path.dirname(sys.executable)) or shutil.which("jaxgear")
    if exe is None:
        print("fig2 against bare JAX: no jaxgear console script found (pip install -e .)")
        return
    home = tempfile.mkdtemp(prefix="jaxgear-startup-bare-")
    env = {k: v for k, v in os.environ.items() if k not in ("JAX_COMPILATION_CACHE_DIR", "JAXGEAR_NO_CACHE")}
    env["XDG_CACHE_HOME"] = home
    cmd = [exe, *CASES["fig2"]]
    try:
        _wall(cmd, env)                                   # fills the cache: the first cold run
        ours, bare = [], []
        for _ in range(repeats):
            ours.append(_wall(cmd, env))
            bare.append(_wall(BARE_JAX, env))
    finally:
        shutil.rmtree(home, ignore_errors=True)
    mo, mb = statistics.median(ours), statistics.median(bare)
    print(f"fig2 console script, cold 2nd, against a bare JAX start ({repeats} pairs, interleaved):")
    print(f"  jaxgear {' '.join(CASES['fig2'])}: median {mo:.2f} s (min {min(ours):.2f}, max {max(ours):.2f})")
    print(f"  python -c 'import jax, jax.numpy as jnp; jnp.zeros(1)': median {mb:.2f} s"
          f" (min {min(bare):.2f}, max {max(bare):.2f})")
    print(f"  ratio of medians: {mo / mb:.2f} (target: at most 2)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma list of {', '.join(CASES)}")
    ap.add_argument("--no-cache-column", action="store_true", help="also time a cold run with the cache off")
    ap.add_argument("--repeats", type=int, default=7,
                    help="pairs of (jaxgear fig2, bare JAX) console runs timed against each other (0: skip)")
    args = ap.parse_args()
    names = [c.strip() for c in args.cases.split(",") if c.strip()]
    bad = [c for c in names if c not in CASES]
    if bad:
        ap.error(f"unknown case(s) {bad}: choose from {', '.join(CASES)}")

    import jax

    print(f"jaxgear start-up benchmark: {platform.node()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}, jax {jax.__version__}, {time.strftime('%Y-%m-%d %H:%M')}")
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    head = f"{'case':10s} {'cold 1st':>9s} {'cold 2nd':>9s} {'warm':>7s}"
    if args.no_cache_column:
        head += f" {'cache off':>10s}"
    head += "   (cold 2nd: import, compile+load; cold 1st: compile)"
    print(head)
    for name in names:
        argv = CASES[name]
        home = tempfile.mkdtemp(prefix="jaxgear-startup-")
        try:
            first = run(argv, home)
            second = run(argv, home)
            warm = run(argv, home, calls=2)["calls"][1]
            line = f"{name:10s} {first['wall_s']:9.2f} {second['wall_s']:9.2f} {warm['s']:7.2f}"
            if args.no_cache_column:
                off_home = tempfile.mkdtemp(prefix="jaxgear-startup-off-")
                off = run(argv, off_home, no_cache=True)
                shutil.rmtree(off_home, ignore_errors=True)
                line += f" {off['wall_s']:10.2f}"
            line += (f"   ({second['import_s']:.2f} s, {second['calls'][0]['compile_s']:.2f} s;"
                     f" {first['calls'][0]['compile_s']:.2f} s)")
            print(line, flush=True)
        finally:
            shutil.rmtree(home, ignore_errors=True)
    if "fig2" in names and args.repeats > 0:
        against_bare_jax(args.repeats)
    print("load average after:  %.2f %.2f %.2f" % os.getloadavg())
    print("commands:")
    for name in names:
        print(f"  {name}: jaxgear {' '.join(CASES[name])}")


if __name__ == "__main__":
    main()
