"""The whole Fig. 2 frequency response with the paper's TE tables, against the sweep.

    python benchmarks/orbits_full_te.py [--lo 5000] [--hi 8500] [--grid 10] [--json]

Train A, 200 N m, That 0.3, Ze 12, NTI, exact backlash, every excitation on (a 20.5-rev
period, 41 shooting segments). ``jg.frequency_response`` traces the branch from each end of
the band to its limit (the canard-like families of docs/model.md 10) and the unstable middle
branch between the limits; the up and down ``jg.sweep_continuation`` of the same band runs
on a ``--grid`` rpm grid, warm (its second call). Reports each branch's points, Newton
iterations, residuals and end, the limits against the sweep's jumps, and the times.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lo", type=float, default=5000.0)
    ap.add_argument("--hi", type=float, default=8500.0)
    ap.add_argument("--grid", type=float, default=10.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    import jaxgear as jg

    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    model = jg.make_model("nti", "exact")
    grid = np.arange(args.lo, args.hi + 0.5 * args.grid, args.grid)
    jg.sweep_continuation(system, model, grid)                     # compile
    t = time.perf_counter()
    sweep = jg.sweep_continuation(system, model, grid)
    sweep_s = time.perf_counter() - t
    up, down = sweep["up"], sweep["down"]
    jumps_up = up.rpm[1:][np.diff(up.rms[:, 0]) > 2e-6]
    jumps_down = down.rpm[:-1][np.diff(down.rms[:, 0]) > 2e-6]

    problem = jg.shooting(system, model)
    t = time.perf_counter()
    response = jg.frequency_response(problem, args.lo, args.hi)
    response_s = time.perf_counter() - t
    out = {"band_rpm": [args.lo, args.hi], "grid_rpm": args.grid, "sweep_s": sweep_s,
           "response_s": response_s, "ratio": response_s / sweep_s,
           "sweep_up_jump_rpm": float(jumps_up[0]) if jumps_up.size else None,
           "sweep_down_jump_rpm": float(jumps_down[-1]) if jumps_down.size else None,
           "notes": response.notes, "branches": []}
    for label, br in zip(response.labels, response.branches):
        out["branches"].append({
            "label": label, "end": br.end, "points": int(br.values.size),
            "rpm": [float(br.values.min()), float(br.values.max())],
            "stable_points": int(np.sum(br.stable)),
            "iterations_mean": float(np.mean(br.iterations[1:])) if br.values.size > 1 else None,
            "iterations_max": int(np.max(br.iterations)), "residual_max": float(np.max(br.residuals)),
            "mu_max": float(np.max(np.abs(br.multipliers))),
            "bifurcations": [{"kind": b.kind, "rpm": b.value, "q1_rms_um": float(b.rms[0]) * 1e6}
                             for b in br.bifurcations],
            "time_s": br.timing_s["total"]})
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print(f"band {args.lo:g}-{args.hi:g} rpm, full TE tables (20.5-rev period)")
    print(f"  up+down sweep on a {args.grid:g} rpm grid (warm): {sweep_s:.2f} s; up jump to"
          f" {out['sweep_up_jump_rpm']}, down jump to {out['sweep_down_jump_rpm']} rpm")
    for b in out["branches"]:
        ends = ", ".join(f"{x['kind']} {x['rpm']:.6g}" for x in b["bifurcations"]) or "-"
        print(f"  {b['label']:22s} {b['points']:4d} points {b['rpm'][0]:.6g}-{b['rpm'][1]:.6g} rpm,"
              f" {b['stable_points']} stable, Newton {b['iterations_mean']:.2f} per point (max"
              f" {b['iterations_max']}), residual <= {b['residual_max']:.1e}, |mu|max {b['mu_max']:.2g};"
              f" end {b['end']}; {ends}; {b['time_s']:.1f} s")
    for n in out["notes"]:
        print(f"  note: {n}")
    print(f"  frequency response {response_s:.1f} s = {out['ratio']:.1f}x the sweep")


if __name__ == "__main__":
    main()
