"""Time the paper's Fig. 2 sweep (161 speeds, up and down) and compare with scipy.

    python benchmarks/fig2_sweep.py [--scipy-speeds 4]

Prints: the cold time (a fresh process without the compilation cache: import, compile
and run), the warm time (a
second sweep in one process), the rms error against a converged run (4x smaller
step, 5x longer window, twice the settle), and a plain scipy ``solve_ivp`` (RK45)
implementation of the same NTI equations run at matched accuracy on a few speeds of
the same continuation, scaled to the whole sweep.
The paper's reference: about 3 minutes on a 4-core 3.4 GHz machine (NTI, Fig. 2).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

COLD = r"""
import time, json
t0 = time.perf_counter()
import numpy as np
import jaxgear as jg
s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
res = jg.sweep_continuation(s, jg.make_model("nti"), np.arange(4000.0, 20001.0, 100.0))
print(json.dumps({"cold_s": time.perf_counter() - t0, "compile_s": res.timing_s["compile"]}))
"""


def scipy_nti(system, rpm_list, windows, y0, theta0, rtol):
    """The NTI equations (Eq. 7) in plain numpy, integrated by scipy's RK45."""
    from scipy.integrate import solve_ivp

    r1, r2, r3, r4 = np.asarray(system.radii)
    i1, i23, i4 = float(system.I1), float(system.I23), float(system.I4)
    b = np.asarray(system.half_backlash)
    kb = np.asarray(system.kbar)
    fbar = np.asarray(system.mean_mesh_forces())
    tout = float(system.output_torque())
    alpha, beta = float(system.alpha), float(system.beta)
    tbar = float(system.motor.torque)
    ripple, ze = float(system.motor.ripple[0]), float(system.motor.ze)
    o1, o2 = system.mesh_orders
    mesh = [(np.asarray(m.delta), np.asarray(m.psi), float(m.dbar)) for m in system.meshes]
    kk = np.arange(1, 4)

    def rhs(t, y, w1):
        out = np.empty(4)
        f = np.empty(2)
        for j, order in enumerate((o1, o2)):
            d, p, dbar = mesh[j]
            arg = kk * order * w1 * t + p
            e = dbar + np.sum(d * np.cos(arg)) - fbar[j] / kb[j]
            de = -np.sum(d * kk * order * w1 * np.sin(arg))
            x = y[j] - e
            g = x - b[j] if x > b[j] else (x + b[j] if x < -b[j] else 0.0)
            h = 1.0 if abs(x) > b[j] else 0.0
            f[j] = kb[j] * g + beta * kb[j] * h * (y[2 + j] - de)
        te = tbar * (1 + ripple * np.sin(ze * w1 * t))
        p1 = (te - r1 * f[0]) / i1
        p23 = (r2 * f[0] - r3 * f[1]) / i23
        p4 = (r4 * f[1] - tout) / i4
        out[0], out[1] = y[2], y[3]
        out[2] = r1 * p1 - r2 * p23 - alpha * y[2]
        out[3] = r3 * p23 - r4 * p4 - alpha * y[3]
        return out

    rms, y, theta = [], np.asarray(y0, float), float(theta0)
    for rpm in rpm_list:
        w1 = 2 * np.pi * rpm / 60
        t0 = theta / w1
        t_settle = t0 + windows.settle_revs * 2 * np.pi / w1
        t_end = t_settle + windows.measure_revs * 2 * np.pi / w1
        n = int(windows.measure_revs * windows.steps_per_rev)
        ts = np.linspace(t_settle, t_end, n + 1)[1:]
        sol = solve_ivp(rhs, (t0, t_end), y, args=(w1,), rtol=rtol, atol=rtol * 1e-6,
                        t_eval=ts, method="RK45")
        rms.append(sol.y[:2].std(axis=1))
        y, theta = sol.y[:, -1], t_end * w1
    return np.array(rms)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scipy-speeds", type=int, default=4)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    # a first-ever cold start: the persistent compilation cache off (benchmarks/startup.py
    # times the second cold start, with the cache)
    env = dict(os.environ, JAXGEAR_NO_CACHE="1")
    out = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True, env=env)
    cold = json.loads(out.stdout.strip().splitlines()[-1])

    import jaxgear as jg

    s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    m = jg.make_model("nti")
    rpm = np.arange(4000.0, 20001.0, 100.0)
    jg.sweep_continuation(s, m, rpm)                        # compile
    t = time.perf_counter()
    res = jg.sweep_continuation(s, m, rpm)
    warm = time.perf_counter() - t

    conv_w = jg.choose_windows(s, rpm, steps_per_cycle=80, settle_time_constants=6.0, measure_revs=41.0)
    conv = jg.sweep_continuation(s, m, rpm, windows=conv_w)
    err = np.concatenate([np.abs(res[d].rms[:, :2] / conv[d].rms[:, :2] - 1).ravel() for d in ("up", "down")])
    worst = []
    for d in ("up", "down"):
        e = np.abs(res[d].rms[:, :2] / conv[d].rms[:, :2] - 1)
        for i, j in np.argwhere(e > 0.01):
            worst.append(f"{d} {res[d].rpm[i]:g} rpm q{j + 1}: {100 * e[i, j]:.2f}%")

    # scipy on a few consecutive speeds of the up sweep, from jaxgear's own state there
    up = res["up"]
    k = up.at(6500.0)
    speeds = up.rpm[k + 1:k + 1 + a.scipy_speeds]
    ref = up.rms[k + 1:k + 1 + a.scipy_speeds, :2]
    t = time.perf_counter()
    sp = scipy_nti(s, speeds, res.windows, up.state[k], up.theta[k], rtol=1e-7)
    t_scipy = time.perf_counter() - t
    scipy_err = float(np.max(np.abs(sp / ref - 1)))
    scipy_full = t_scipy / len(speeds) * 2 * rpm.size

    report = {
        "speeds": int(rpm.size), "directions": 2, "windows": res.windows.note,
        "cold_s": round(cold["cold_s"], 2), "compile_s": round(cold["compile_s"], 2),
        "warm_s": round(warm, 3),
        "rms_error_vs_converged": {"median": float(np.median(err)), "p95": float(np.percentile(err, 95)),
                                   "max": float(err.max()), "points_over_1pct": worst},
        "scipy_rk45_rtol": 1e-7, "scipy_speeds_timed": len(speeds),
        "scipy_rms_difference": scipy_err,
        "scipy_full_sweep_estimate_s": round(scipy_full, 1),
        "speedup_warm_vs_scipy": round(scipy_full / warm, 1),
        "paper_reference_s": 180,
    }
    if a.json:
        print(json.dumps(report, indent=1))
        return
    print(f"Fig. 2 sweep, NTI, {rpm.size} speeds x 2 directions ({res.windows.note})")
    print(f"  cold (fresh process, compile included): {report['cold_s']:.2f} s (compile ~{report['compile_s']:.2f} s)")
    print(f"  warm:                                   {report['warm_s']:.3f} s")
    print(f"  rms vs converged run: median {np.median(err):.2e}, 95% {np.percentile(err, 95):.2e}, max {err.max():.2e}")
    for w in worst:
        print(f"    over 1%: {w}")
    print(f"  scipy solve_ivp RK45 (rtol 1e-7), {len(speeds)} speeds: {t_scipy:.2f} s,"
          f" rms within {100 * scipy_err:.3f}% of jaxgear; whole sweep ~{scipy_full:.0f} s")
    print(f"  jaxgear warm is {scipy_full / warm:.0f}x faster than scipy; the paper quotes ~180 s")


if __name__ == "__main__":
    main()
