"""The Fig. 2 sweep of jaxgear against the same algorithm as a hand-compiled (numba) loop.

    pip install -e ".[bench]"            # numba: a benchmark dependency, not a runtime one
    python benchmarks/against_compiled.py [--repeats 5] [--json]

The paper's Fig. 2 (train A, 200 N m, ripple 0.3 at Ze = 12, NTI, exact backlash, 161
speeds up and down): the same equations (Eq. 7), the same windows and step rule
(:func:`jaxgear.choose_windows`), the same classical RK4 steps (1.76 M of them), the same
metrics, as two plain numba loops, one direction per core (two threads, as jaxgear):

* ``numba direct``: every stage evaluates the excitation series (cos and sin of every
  harmonic of both meshes and of the ripple), as jaxgear did before its excitation table.
* ``numba table``: every stage reads the excitation from jaxgear's own table over the
  fundamental period (:func:`jaxgear.analysis.sweep.sweep_table`), the algorithm jaxgear
  runs now; what is left is the RK4 chain and the metrics.

Both loops are checked against jaxgear's rms at every speed and direction (to 1e-9
relative: the run fails otherwise), and timed warm in this one run with jaxgear, each
the best of ``--repeats``. Also printed: the cost per RK4 step on one core, and the cold
whole-process time of ``jaxgear.sweep_continuation`` (a fresh Python: import, compile or
load from the persistent cache, run), with and without the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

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


def _problem():
    """The Fig. 2 system, model, grid, windows and every number the loops need (SI)."""
    import jaxgear as jg
    from jaxgear.analysis.sweep import BLOCKS_PER_REV, sweep_table
    from jaxgear.model.equations import prepare, static_coordinates

    s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    m = jg.make_model("nti")
    rpm = np.arange(4000.0, 20001.0, 100.0)
    w = jg.choose_windows(s, rpm)
    train, form = prepare(m, s)
    if not form.identity_q or form.shaft_k.shape[0] or form.n != form.n_mesh:
        raise SystemExit("the loops are written for the paper's NTI model (x = q, no shafts)")
    meshes = [mesh.excitation for mesh in train.meshes]
    kmax = max(int(np.asarray(e.delta).shape[0]) for e in meshes)

    def pad(a):
        a = np.asarray(a, float)
        return np.concatenate([a, np.zeros(kmax - a.shape[0])])

    table = sweep_table(m, s, w.steps_per_rev)
    tv = table.values
    p = dict(
        a_r=np.asarray(form.a_r), b_m=np.asarray(form.b_motor), load=np.asarray(form.load),
        c=np.asarray(form.mesh_c), b=np.asarray(form.half_backlash), alpha=float(form.alpha),
        kbar=np.array([float(e.kbar) for e in meshes]), dbar=np.array([float(e.dbar) for e in meshes]),
        fbar=np.asarray(train.excitation_loads()), order=np.array(train.mesh_orders, float),
        phase=np.array([float(mesh.phase) for mesh in train.meshes]),
        delta=np.stack([pad(e.delta) for e in meshes]), psi=np.stack([pad(e.psi) for e in meshes]),
        ups=np.stack([pad(e.upsilon) for e in meshes]), the=np.stack([pad(e.theta) for e in meshes]),
        torque=float(train.motor.torque), ripple=np.asarray(train.motor.ripple, float),
        rphase=np.asarray(train.motor.ripple_phase, float), ze=float(train.motor.ze),
        ref=np.asarray(static_coordinates(m, s)), y0=np.asarray(jg.static_equilibrium(m, s)),
        tab=np.concatenate([np.asarray(tv.stiffness), np.asarray(tv.offset), np.asarray(tv.offset_rate),
                            np.asarray(tv.eps), np.asarray(tv.torque)[:, None]], axis=1),
        period=int(table.period),
    )
    if train.motor.has_ripple_map:
        raise SystemExit("the loops do not model a ripple map")
    return s, m, rpm, w, p, BLOCKS_PER_REV


def _build(p):
    """The numba loops (compiled on first call)."""
    import numba as nb

    n = p["kbar"].shape[0]
    K = p["delta"].shape[1]
    R = p["ripple"].shape[0]

    @nb.njit(nogil=True, cache=False)
    def rhs(y, k, off, offr, torque, a_r, b_m, load, c, b, alpha, out, f):
        for j in range(n):
            rel = y[j] - off[j]
            if rel > b[j]:
                f[j] = k[j] * (rel - b[j]) + c[j] * (y[n + j] - offr[j])
            elif rel < -b[j]:
                f[j] = k[j] * (rel + b[j]) + c[j] * (y[n + j] - offr[j])
            else:
                f[j] = 0.0
        for i in range(n):
            acc = b_m[i] * torque - load[i] - alpha * y[n + i]
            for j in range(n):
                acc -= a_r[i, j] * f[j]
            out[i] = y[n + i]
            out[n + i] = acc

    @nb.njit(nogil=True, cache=False)
    def direct_excitation(t, w1, base, order, phase, al, be, au, bu, torque, ripple, rphase, ze,
                          k, off, offr, eps):
        """Eqs. (3), (7), (1) at time t: k, e + eps, (e + eps)', eps of every mesh; Te.
        ``al, be`` (``au, bu``): the cosine and sine coefficients of the q_s (eps) series."""
        for j in range(n):
            wm = order[j] * w1
            v = base[j]
            r = 0.0
            e = 0.0
            for kk in range(K):
                kw = (kk + 1) * wm
                arg = kw * t - (kk + 1) * 2.0 * np.pi * phase[j]
                ca, sa = np.cos(arg), np.sin(arg)
                v += (al[j, kk] + au[j, kk]) * ca + (be[j, kk] + bu[j, kk]) * sa
                r += kw * ((be[j, kk] + bu[j, kk]) * ca - (al[j, kk] + au[j, kk]) * sa)
                e += au[j, kk] * ca + bu[j, kk] * sa
            k[j] = base[n + j]
            off[j] = v
            offr[j] = r
            eps[j] = e
        rip = 0.0
        for kk in range(R):
            rip += ripple[kk] * np.sin((kk + 1) * ze * w1 * t + rphase[kk])
        return torque * (1.0 + rip)

    @nb.njit(nogil=True, cache=False)
    def run(rpms, y0, tabulated, spr, start_blocks, settle_blocks, measure_blocks, blocks_per_rev,
            a_r, b_m, load, c, b, alpha, base, order, phase, al, be, au, bu,
            torque, ripple, rphase, ze, ref, tab, period):
        """One direction of the continuation sweep; returns the rms of every coordinate, (S, n)."""
        block = spr // blocks_per_rev
        y = y0.copy()
        out = np.empty((rpms.shape[0], n))
        theta = 0.0
        half = 0                                    # half steps from theta = 0
        k0, o0, r0, e0 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        km, om, rm, em = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        k1, o1, r1, e1 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        d1, d2, d3, d4 = np.empty(2 * n), np.empty(2 * n), np.empty(2 * n), np.empty(2 * n)
        yt = np.empty(2 * n)
        f = np.empty(n)
        s1, s2 = np.zeros(n), np.zeros(n)
        for si in range(-1, rpms.shape[0]):
            w1 = 2.0 * np.pi * rpms[max(si, 0)] / 60.0
            h = 2.0 * np.pi / (w1 * spr)
            t0 = theta / w1
            for phase_ in range(2):
                if si < 0 and phase_ == 1:
                    break
                nb_ = start_blocks if si < 0 else (settle_blocks if phase_ == 0 else measure_blocks)
                measuring = si >= 0 and phase_ == 1
                if measuring:
                    s1[:] = 0.0
                    s2[:] = 0.0
                for kb in range(nb_):
                    for i in range(block):
                        if tabulated:
                            i0 = (half + 2 * i) % period
                            for j in range(n):
                                k0[j], o0[j], r0[j] = tab[i0, j], tab[i0, n + j], tab[i0, 2 * n + j] * w1
                                km[j], om[j], rm[j] = (tab[i0 + 1, j], tab[i0 + 1, n + j],
                                                       tab[i0 + 1, 2 * n + j] * w1)
                                k1[j], o1[j], r1[j] = (tab[i0 + 2, j], tab[i0 + 2, n + j],
                                                       tab[i0 + 2, 2 * n + j] * w1)
                                e1[j] = tab[i0 + 2, 3 * n + j]
                            tq0, tqm, tq1 = tab[i0, 4 * n], tab[i0 + 1, 4 * n], tab[i0 + 2, 4 * n]
                        else:
                            ta = t0 + (kb * block + i) * h
                            if kb == 0 and i == 0:
                                tq0 = direct_excitation(ta, w1, base, order, phase, al, be, au, bu, torque,
                                                        ripple, rphase, ze, k0, o0, r0, e0)
                            else:                   # the last step's end: the same instant
                                tq0 = tq1
                                k0[:], o0[:], r0[:], e0[:] = k1, o1, r1, e1
                            tqm = direct_excitation(ta + 0.5 * h, w1, base, order, phase, al, be, au, bu,
                                                    torque, ripple, rphase, ze, km, om, rm, em)
                            tq1 = direct_excitation(ta + h, w1, base, order, phase, al, be, au, bu, torque,
                                                    ripple, rphase, ze, k1, o1, r1, e1)
                        rhs(y, k0, o0, r0, tq0, a_r, b_m, load, c, b, alpha, d1, f)
                        for q in range(2 * n):
                            yt[q] = y[q] + 0.5 * h * d1[q]
                        rhs(yt, km, om, rm, tqm, a_r, b_m, load, c, b, alpha, d2, f)
                        for q in range(2 * n):
                            yt[q] = y[q] + 0.5 * h * d2[q]
                        rhs(yt, km, om, rm, tqm, a_r, b_m, load, c, b, alpha, d3, f)
                        for q in range(2 * n):
                            yt[q] = y[q] + h * d3[q]
                        rhs(yt, k1, o1, r1, tq1, a_r, b_m, load, c, b, alpha, d4, f)
                        for q in range(2 * n):
                            y[q] = y[q] + h / 6.0 * (d1[q] + 2.0 * d2[q] + 2.0 * d3[q] + d4[q])
                        if measuring:
                            for j in range(n):
                                dq = y[j] - e1[j] - ref[j]
                                s1[j] += dq
                                s2[j] += dq * dq
                    half += 2 * block
                theta += nb_ * 2.0 * np.pi / blocks_per_rev
                t0 = theta / w1
            if si >= 0:
                count = measure_blocks * block
                for j in range(n):
                    mean = s1[j] / count
                    out[si, j] = np.sqrt(max(s2[j] / count - mean * mean, 0.0))
        return out

    return run


def _numba_sweep(run, p, rpm, w, bpr, tabulated):
    """Both directions, one thread each; returns ({"up", "down"}: rms ascending, (S, n))."""
    base = np.concatenate([p["dbar"] - p["fbar"] / p["kbar"], p["kbar"]])
    al, be = p["delta"] * np.cos(p["psi"]), -p["delta"] * np.sin(p["psi"])
    au, bu = p["ups"] * np.cos(p["the"]), -p["ups"] * np.sin(p["the"])
    args = (p["a_r"], p["b_m"], p["load"], p["c"], p["b"], p["alpha"], base, p["order"], p["phase"],
            al, be, au, bu, p["torque"], p["ripple"], p["rphase"], p["ze"], p["ref"], p["tab"], p["period"])

    def lane(grid):
        return run(grid, p["y0"], tabulated, w.steps_per_rev, w.start_blocks, w.settle_blocks,
                   w.measure_blocks, bpr, *args)

    with ThreadPoolExecutor(2) as ex:
        up, down = ex.map(lane, [rpm, rpm[::-1].copy()])
    return {"up": up, "down": down[::-1]}


def _best(f, repeats):
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), times, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold whole-process runs")
    a = ap.parse_args()
    try:
        import numba  # noqa: F401
    except ImportError:
        raise SystemExit('numba is missing: pip install -e ".[bench]"') from None

    cold = {}
    if not a.no_cold:
        for label, extra in (("cache", {}), ("no_cache", {"JAXGEAR_NO_CACHE": "1"})):
            env = dict(os.environ, **extra)
            subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True, env=env)
            out = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True, env=env)
            cold[label] = json.loads(out.stdout.strip().splitlines()[-1])

    import jaxgear as jg

    s, m, rpm, w, p, bpr = _problem()
    jg.sweep_continuation(s, m, rpm, windows=w)                     # compile
    t_jax, all_jax, res = _best(lambda: jg.sweep_continuation(s, m, rpm, windows=w), a.repeats)
    run = _build(p)
    report = {"speeds": int(rpm.size), "directions": 2, "windows": w.note}
    steps_per_lane = (w.start_blocks + rpm.size * (w.settle_blocks + w.measure_blocks)) * (w.steps_per_rev // bpr)
    report["rk4_steps"] = 2 * steps_per_lane
    report["jaxgear_warm_s"] = t_jax
    report["jaxgear_ns_per_step_per_core"] = 1e9 * t_jax / steps_per_lane
    worst = 0.0
    for label, tab in (("numba_direct", False), ("numba_table", True)):
        _numba_sweep(run, p, rpm[:2], w, bpr, tab)                  # compile
        t_nb, all_nb, out = _best(lambda: _numba_sweep(run, p, rpm, w, bpr, tab), a.repeats)
        diff = max(float(np.max(np.abs(out[d] / res[d].rms[:, :2] - 1))) for d in ("up", "down"))
        worst = max(worst, diff)
        report[label] = {"warm_s": t_nb, "ns_per_step_per_core": 1e9 * t_nb / steps_per_lane,
                         "max_rms_rel_diff": diff, "jaxgear_over_numba": t_jax / t_nb}
    report["cold_whole_process_s"] = {k: v["cold_s"] for k, v in cold.items()}
    report["checked_to_1e-9"] = worst <= 1e-9
    if a.json:
        print(json.dumps(report, indent=1))
    else:
        print(f"Fig. 2 sweep, NTI, {rpm.size} speeds x 2 directions, {report['rk4_steps'] / 1e6:.2f} M RK4 steps"
              f" ({w.note})")
        print(f"  jaxgear warm:        {t_jax:.3f} s  ({report['jaxgear_ns_per_step_per_core']:.0f} ns per step"
              " per core)")
        for label in ("numba_direct", "numba_table"):
            r = report[label]
            print(f"  {label + ':':20s} {r['warm_s']:.3f} s  ({r['ns_per_step_per_core']:.0f} ns per step per core);"
                  f" jaxgear / numba = {r['jaxgear_over_numba']:.2f}; rms within {r['max_rms_rel_diff']:.1e}")
        for k, v in report["cold_whole_process_s"].items():
            print(f"  jaxgear cold, whole process ({k.replace('_', ' ')}): {v:.2f} s")
    if worst > 1e-9:
        raise SystemExit(f"the numba loops and jaxgear differ by {worst:.2e} in rms (relative): above 1e-9")


if __name__ == "__main__":
    main()
