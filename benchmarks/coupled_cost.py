"""What the coupled lateral-torsional-axial model costs against the torsional one.

    python benchmarks/coupled_cost.py [--rpm 4000:20000:100] [--cutoffs 10000,20000,40000]

On the paper's train A (torsional, 2 coordinates) and paper-on-bearings (the same train
on shafts and six bearings, jaxgear/examples/paper-on-bearings.toml), both at 200 N m with
the Fig. 2 ripple (0.3 at order 12), NTI, exact backlash. Prints, warm (second call in one
process):

* the cost of one RK4 step (the sweeps' step loop: 20.5 revolutions of the Fig. 2 windows
  at 8000 rpm, timed over a whole measuring call and divided by its steps);
* the RK4 steps per revolution each model needs: ``choose_windows`` raises them until the
  highest kept mode takes at most 2.5 rad per step at the lowest speed (RK4's stability
  limit), so the coupled model's cutoff (``modal_cutoff_hz``) sets its step;
* the whole sweep (up and down), and for the coupled model at each cutoff the error of
  its mesh deflection and bearing-force rms against the full linear response (every DOF,
  gyroscopic) at three speeds where the meshes stay in contact.
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np

import jaxgear as jg
from jaxgear.analysis.integrator import _advance
from jaxgear.model.equations import static_equilibrium


def _rpm(text):
    lo, hi, step = (float(x) for x in text.split(":"))
    return np.arange(lo, hi + step / 2, step)


def with_cutoff(t, hz):
    return jg.CoupledTrain(t.rotors, t.bodies, t.bearings, t.meshes, t.motor, t.motor_body, t.load_body,
                           t.alpha, t.beta, t.name, modal_cutoff_hz=hz)


def step_cost(system, model, windows, rpm=8000.0, blocks=None):
    """Seconds per RK4 step of the sweeps' integrator (warm), and the steps timed."""
    w1 = jax.numpy.asarray(rpm * 2 * np.pi / 60)
    y0 = static_equilibrium(model, system)
    n_blocks = blocks or int(20.5 * 40)
    run = jax.jit(lambda w, y: _advance(model, system, w, 0.0 * w, y, n_blocks, windows.steps_per_rev))
    jax.block_until_ready(run(w1, y0))
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        jax.block_until_ready(run(w1, y0))
        best = min(best, time.perf_counter() - t0)
    steps = n_blocks * windows.steps_per_rev // 40
    return best / steps, steps


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rpm", default="4000:20000:100")
    p.add_argument("--cutoffs", default="10000,20000,40000")
    args = p.parse_args()
    rpm = _rpm(args.rpm)
    model = jg.make_model("nti")
    paper = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    coupled = jg.set_coupled(jg.example_train("paper-on-bearings"), "ripple", 0.3)
    print(f"sweep {rpm[0]:g}-{rpm[-1]:g} rpm, {rpm.size} speeds, up and down; NTI, exact backlash")
    wt = jg.choose_windows(paper, rpm)
    per, steps = step_cost(paper, model, wt)
    jg.sweep_continuation(paper, model, rpm, windows=wt)
    t0 = time.perf_counter()
    jg.sweep_continuation(paper, model, rpm, windows=wt)
    sweep_t = time.perf_counter() - t0
    print(f"torsional (2 coordinates): {wt.steps_per_rev} steps/rev, {per * 1e9:.0f} ns per RK4 step,"
          f" sweep {sweep_t:.2f} s warm")
    check = np.array([6000.0, 7000.0, 8000.0])
    lin = jg.coupled_linear_response(coupled, check)
    lq, lb = np.asarray(lin.mesh_rms()), np.asarray(lin.bearing_force_rms())
    big = lb > 0.05 * lb.max()
    for hz in (float(x) for x in args.cutoffs.split(",")):
        t = with_cutoff(coupled, hz)
        w = jg.choose_windows(t, rpm)
        per_c, _ = step_cost(t, model, w)
        jg.sweep_continuation(t, model, rpm, windows=w)           # compile
        t0 = time.perf_counter()
        jg.sweep_continuation(t, model, rpm, windows=w)
        sweep_c = time.perf_counter() - t0
        r = jg.sweep_continuation(t, model, check, direction="up", windows=jg.choose_windows(t, check)).branches["up"]
        f = r.rms[:, t.bearing_rows()].reshape(check.size, -1, 3)
        eq = np.max(np.abs(r.rms[:, :2] - lq) / lq)
        eb = np.max(np.abs(f[big] - lb[big]) / lb[big])
        print(f"coupled, cutoff {hz:g} Hz ({t.modal_count} coordinates): {w.steps_per_rev} steps/rev,"
              f" {per_c * 1e9:.0f} ns per RK4 step ({per_c / per:.1f}x), sweep {sweep_c:.2f} s warm"
              f" ({sweep_c / sweep_t:.0f}x); error against the full linear response: mesh {eq:.2%},"
              f" bearings {eb:.2%}")
        print(f"    windows: {w.note}")


if __name__ == "__main__":
    main()
