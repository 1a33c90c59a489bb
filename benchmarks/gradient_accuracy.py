"""How the smoothing width and the step were chosen for gradients (issue 5).

    python benchmarks/gradient_accuracy.py [--rpm 6500] [--half-backlash-um 8] [--json]

At a point where mesh 1 separates (train A, 200 N m, That = 0.3, Ze = 12, the down
sweep's upper branch at 6500 rpm), for several smoothing widths and RK4 steps per mesh
period: the objective (Hann-weighted rms of q1) against the exact-backlash value, and
the relative difference between the reverse-mode derivative and central differences
(h = 1e-4 relative, 1e-4 absolute for ze) for I1, ze and ripple. A smoothing layer that
is crossed in less than a step makes the discrete map rough at the step scale, and the
derivative of a finite run then disagrees with the finite differences. With
``--half-backlash-um 8`` the upper branch reaches the coast flank (double-sided
impacts, the hardest case): there 0.1-0.25 um with 16 steps per period puts d/dZe 1.5%
off, 32 steps bring it to 1e-4, and the default 1 um / 32 steps to 2e-5, at a bias of
the value of 1.7% against the exact law.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import jaxgear as jg
from jaxgear.analysis import sensitivity as sens

CASES = ((0.1e-6, 16), (0.25e-6, 16), (0.25e-6, 32), (0.5e-6, 32), (1.0e-6, 16), (1.0e-6, 32), (2.0e-6, 32))
NAMES = ("I1", "ze", "ripple")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rpm", type=float, default=6500.0)
    ap.add_argument("--half-backlash-um", type=float, default=None,
                    help="set b1 = b2 (um), e.g. 8: the upper branch then reaches the coast flank")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    if a.half_backlash_um is not None:
        b = a.half_backlash_um * 1e-6
        system = jg.set_params(system, {"b1": b, "b2": b})
    grid = np.arange(a.rpm, a.rpm + 1001.0, 100.0)             # approach from above: upper branch
    rows = []
    exact = None
    for width, spc in ((None, 32),) + CASES:
        model = jg.make_model("nti", "exact") if width is None else sens.gradient_model(width=width)
        windows = sens.gradient_windows(system, grid, steps_per_cycle=spc)
        obj = sens.make_objective("rms", system, model, grid, branch="down", at=a.rpm, windows=windows)
        if width is None:
            exact = sens.evaluate(obj, system)
            continue
        v, ad = sens.value_and_gradient(obj, system, NAMES)
        fd = sens.finite_differences(obj, system, NAMES)
        sep = not sens.exact_is_smooth(obj, system)[0]
        rows.append({"width_um": width * 1e6, "steps_per_cycle": spc, "rms_um": v * 1e6,
                     "vs_exact": v / exact - 1.0, "separates": sep,
                     "ad_vs_fd": {n: abs(ad[n] - fd[n]) / abs(fd[n]) for n in NAMES}})
    if a.json:
        print(json.dumps({"rpm": a.rpm, "exact_rms_um": exact * 1e6, "cases": rows}))
        return
    b = np.asarray(system.half_backlash) * 1e6
    print(f"down branch at {a.rpm:g} rpm, b = {b[0]:g}/{b[1]:g} um: exact-backlash rms of q1"
          f" {exact * 1e6:.4f} um")
    print(f"  {'width um':>8s} {'steps':>5s} {'rms um':>8s} {'vs exact':>9s} {'sep':>4s}  "
          + "  ".join(f"|AD-FD|/FD {n:6s}" for n in NAMES))
    for r in rows:
        print(f"  {r['width_um']:8.2f} {r['steps_per_cycle']:5d} {r['rms_um']:8.4f} {r['vs_exact']:+9.2%}"
              f" {'yes' if r['separates'] else 'no':>4s}  "
              + "  ".join(f"{r['ad_vs_fd'][n]:17.2e}" for n in NAMES))


if __name__ == "__main__":
    main()
