"""Time the whole Fig. 2 jump-region branch (continuation with stability) against the sweep.

    python benchmarks/orbits_branch.py [--grid 10] [--repeats 3] [--no-full-te]

The problem: train A, 200 N m, That 0.3, Ze 12, NTI, exact backlash, ripple-only excitation
(``jg.excitation_only(..., "ripple")``: one ripple period, 1/12 rev), 5000-8500 rpm.

* branch: ``jg.periodic_orbit`` at 5000 rpm (60 periods marched, then Newton) and
  ``jg.continue_orbits`` to 8500 rpm: every orbit's Floquet multipliers, the folds
  detected and refined;
* sweep: ``jg.sweep_continuation`` up and down over the same band and model on a 10 rpm
  grid (the grid that places each jump to 10 rpm).

Both warm (median of ``--repeats`` calls after a first, compiling one, in this process)
and cold (the first call in a fresh process with ``JAXGEAR_NO_CACHE=1``: compile included,
import reported separately). Also, for reference, one point of the full-TE problem (mesh
harmonics on: a 20.5-rev period, 41 shooting segments): one Newton linearisation (residual,
Jacobian and monodromy) against marching one period with the RK4 map.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

LO, HI = 5000.0, 8500.0

SETUP = r"""
import time, json
t0 = time.perf_counter()
import numpy as np
import jaxgear as jg
t_import = time.perf_counter() - t0
system = jg.excitation_only(jg.paper_train("A", 200.0, ripple=0.3, ze=12.0), "ripple")
model = jg.make_model("nti", "exact")
"""

COLD_BRANCH = SETUP + r"""
t = time.perf_counter()
problem = jg.shooting(system, model)
first = jg.periodic_orbit(problem, LO, march=60)
t_orbit = time.perf_counter() - t
branch = jg.continue_orbits(problem, LO, HI, orbit=first)
print(json.dumps({"import_s": t_import, "call_s": time.perf_counter() - t, "orbit_s": t_orbit,
                  "continue_s": branch.timing_s["total"], "compile_s": branch.timing_s["compile"]}))
"""

COLD_SWEEP = SETUP + r"""
t = time.perf_counter()
res = jg.sweep_continuation(system, model, np.arange(LO, HI + 1.0, GRID))
print(json.dumps({"import_s": t_import, "call_s": time.perf_counter() - t,
                  "compile_s": res.timing_s["compile"]}))
"""


def cold(script: str, grid: float) -> dict:
    env = dict(os.environ, JAXGEAR_NO_CACHE="1")
    src = f"LO, HI, GRID = {LO!r}, {HI!r}, {grid!r}\n" + script
    out = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def timed(f, repeats: int):
    """(result of the first call, its seconds, median seconds of ``repeats`` more calls)."""
    t = time.perf_counter()
    first = f()
    t_first = time.perf_counter() - t
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return first, t_first, float(np.median(ts))


def full_te_point(rpm: float, repeats: int) -> dict:
    """One Newton linearisation vs one marched period at one speed of the full-TE problem."""
    import jax

    import jaxgear as jg
    from jaxgear.analysis.continuation import _linearise     # what each Newton step evaluates

    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    problem = jg.shooting(system, jg.make_model("nti", "exact"))
    t = time.perf_counter()
    orbit = jg.periodic_orbit(problem, rpm)
    t_orbit = time.perf_counter() - t
    u, lam = jax.numpy.asarray(orbit.u), jax.numpy.asarray(rpm)
    lin = lambda: jax.block_until_ready(_linearise(problem, u, lam))
    step = lambda: jg.march_periods(problem, orbit.state, rpm, 1)
    _, _, t_lin = timed(lin, repeats)
    _, _, t_march = timed(step, repeats)
    return {"rpm": rpm, "revs": problem.revs, "segments": problem.segments, "unknowns": problem.size,
            "steps": problem.steps, "first_orbit_s": t_orbit, "newton_iterations": orbit.iterations,
            "linearise_s": t_lin, "march_period_s": t_march}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", type=float, default=10.0, help="sweep grid (rpm)")
    ap.add_argument("--repeats", type=int, default=3, help="warm calls (median)")
    ap.add_argument("--no-full-te", action="store_true", help="skip the full-TE reference point")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    t_all = time.perf_counter()

    cold_branch = cold(COLD_BRANCH, a.grid)
    cold_sweep = cold(COLD_SWEEP, a.grid)

    import jaxgear as jg

    system = jg.excitation_only(jg.paper_train("A", 200.0, ripple=0.3, ze=12.0), "ripple")
    model = jg.make_model("nti", "exact")
    problem = jg.shooting(system, model)
    rpm = np.arange(LO, HI + 1.0, a.grid)

    def run_branch():
        return jg.continue_orbits(problem, LO, HI, orbit=jg.periodic_orbit(problem, LO, march=60))

    branch, _, warm_branch = timed(run_branch, a.repeats)
    first = jg.periodic_orbit(problem, LO, march=60)
    _, _, warm_continue = timed(lambda: jg.continue_orbits(problem, LO, HI, orbit=first), a.repeats)
    sweep, _, warm_sweep = timed(lambda: jg.sweep_continuation(system, model, rpm), a.repeats)
    folds = sorted(f.value for f in branch.folds())
    jumps = {}
    for lab in ("up", "down"):
        b = sweep[lab]
        k = int(np.argmax(np.abs(np.diff(b.rms[:, 0]))))
        jumps[lab] = [float(b.rpm[k]), float(b.rpm[k + 1])]
    te = None if a.no_full_te else full_te_point(6500.0, a.repeats)

    report = {
        "band_rpm": [LO, HI], "grid_rpm": a.grid, "sweep_speeds": int(rpm.size),
        "branch_points": int(branch.values.size), "folds_rpm": [round(f, 1) for f in folds],
        "other_bifurcations": [(b.kind, round(b.value, 1)) for b in branch.bifurcations if b.kind != "fold"],
        "newton_iterations_mean": float(branch.iterations.mean()),
        "newton_iterations_max": int(branch.iterations.max()),
        "sweep_jumps_rpm": jumps,
        "warm_branch_s": warm_branch, "warm_continue_s": warm_continue, "warm_sweep_s": warm_sweep, "warm_ratio": warm_branch / warm_sweep,
        "cold_branch": cold_branch, "cold_sweep": cold_sweep,
        "cold_ratio": cold_branch["call_s"] / cold_sweep["call_s"],
        "full_te": te, "total_s": time.perf_counter() - t_all,
    }
    if a.json:
        print(json.dumps(report, indent=1))
        return
    print(f"Fig. 2 jump region, ripple only, NTI exact backlash, {LO:.0f}-{HI:.0f} rpm")
    print(f"  branch: {report['branch_points']} points, folds at {report['folds_rpm']} rpm,"
          f" other bifurcations {report['other_bifurcations'] or 'none'};"
          f" Newton iterations per point mean {report['newton_iterations_mean']:.2f},"
          f" max {report['newton_iterations_max']}")
    print(f"  sweep: {rpm.size} speeds x 2 directions ({a.grid:g} rpm grid), jumps up {jumps['up']},"
          f" down {jumps['down']} rpm")
    print(f"  warm (median of {a.repeats}): branch {warm_branch:.3f} s (continue_orbits alone"
          f" {warm_continue:.3f} s, the rest the first orbit: 60 periods marched + Newton),"
          f" sweep {warm_sweep:.3f} s, branch/sweep {report['warm_ratio']:.2f}")
    print(f"  cold (fresh process, cache off; import {cold_branch['import_s']:.2f} s not counted):"
          f" branch {cold_branch['call_s']:.2f} s (first orbit {cold_branch['orbit_s']:.2f} s, continue_orbits"
          f" {cold_branch['continue_s']:.2f} s of which compile {cold_branch['compile_s']:.2f} s),"
          f" sweep {cold_sweep['call_s']:.2f} s (compile {cold_sweep['compile_s']:.2f} s),"
          f" branch/sweep {report['cold_ratio']:.2f}")
    if te:
        print(f"  full TE at {te['rpm']:g} rpm ({te['revs']:g} rev period, {te['segments']} segments,"
              f" {te['unknowns']} unknowns, {te['steps']} RK4 steps): first orbit {te['first_orbit_s']:.1f} s"
              f" ({te['newton_iterations']} Newton iterations, compile included);"
              f" one linearisation {te['linearise_s'] * 1e3:.1f} ms, one marched period"
              f" {te['march_period_s'] * 1e3:.1f} ms ({te['linearise_s'] / te['march_period_s']:.1f}x)")
    print(f"  total {report['total_s']:.0f} s")


if __name__ == "__main__":
    main()
