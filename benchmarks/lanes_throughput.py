"""Batched throughput: speeds x designs per second for 1, 8, 64 and 512 lanes, on any device.

    python benchmarks/lanes_throughput.py [--lanes 1,8,64,512] [--repeats 3] [--json]
    JAX_PLATFORMS=cuda python benchmarks/lanes_throughput.py      # the same on a GPU
    PYTHONPATH=/path/to/other/checkout python benchmarks/lanes_throughput.py   # before/after

A lane is one design at one speed: train A at 200 N m (That = 0.3, Ze = 12, NTI, exact
backlash) with I1 scaled over +-10% across the lanes and the speed spread over
4000-20000 rpm, each lane settling from the static equilibrium and measuring, with the
Fig. 2 windows (:func:`jaxgear.choose_windows` over 4000-20000 rpm), all lanes in one
vmapped call of the sweep integrator (the one :func:`jaxgear.sweep_parallel` runs).
Prints, warm (compiled first, best of ``--repeats``), per lane count: the wall time, the
lanes (speeds x designs) per second, the RK4 steps per second, the ns per lane-step per
core (wall time x CPU cores / lane-steps) and per lane-step of CPU time, and the device JAX
found. Nothing here is specific to the CPU: on a machine with a GPU the same script
reports that device's figures.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import resource
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import jaxgear as jg
from jaxgear.analysis import sweep as sw
from jaxgear.analysis.design import set_params
from jaxgear.model.equations import static_equilibrium


def make_lanes(system, model, windows):
    """A compiled f(I1 values (L,), w1 values (L,)) -> rms (L, coordinates)."""
    tabulated = "table" in inspect.signature(sw._advance).parameters      # this checkout's integrator
    spr = windows.steps_per_rev

    @eqx.filter_jit
    def lanes(i1s, w1s):
        def one(i1, w1):
            s = set_params(system, {"I1": i1})
            extra = (sw.sweep_table(model, s, spr),) if tabulated else ()
            y0 = static_equilibrium(model, s)
            theta, y = sw._advance(model, s, w1, jnp.zeros(()), y0, windows.start_blocks, spr, *extra)
            return sw._measure(model, s, w1, theta, y, windows.measure_blocks, spr, *extra)[2]["rms"]

        return jax.vmap(one)(i1s, w1s)

    return lanes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lanes", default="1,8,64,512")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    counts = [int(x) for x in a.lanes.split(",")]
    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    model = jg.make_model("nti")
    windows = jg.choose_windows(system, np.arange(4000.0, 20001.0, 100.0))
    steps = (windows.start_blocks + windows.measure_blocks) * (windows.steps_per_rev // sw.BLOCKS_PER_REV)
    f = make_lanes(system, model, windows)
    i1 = float(np.asarray(system.I1))
    rows = []
    for n in counts:
        i1s = jnp.asarray(i1 * np.linspace(0.9, 1.1, n))
        w1s = jnp.asarray(2 * np.pi * np.linspace(4000.0, 20000.0, n) / 60)
        jax.block_until_ready(f(i1s, w1s))
        best, cpu = np.inf, 0.0
        for _ in range(a.repeats):
            r0, t = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
            out = jax.block_until_ready(f(i1s, w1s))
            wall, r1 = time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF)
            if wall < best:
                best, cpu = wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        if not np.all(np.isfinite(np.asarray(out))):
            raise SystemExit(f"{n} lanes: non-finite rms")
        lane_steps = n * steps
        rows.append({"lanes": n, "wall_s": best, "lanes_per_s": n / best, "steps_per_s": lane_steps / best,
                     "ns_per_lane_step_per_core": best * (os.cpu_count() or 1) * 1e9 / lane_steps,
                     "ns_per_lane_step_cpu_time": cpu * 1e9 / lane_steps})
    report = {"jaxgear": jg.__file__, "device": str(jax.devices()[0]), "platform": jax.default_backend(),
              "cpu_count": os.cpu_count(), "rk4_steps_per_lane": steps, "windows": windows.note, "rows": rows}
    if a.json:
        print(json.dumps(report, indent=1))
        return
    print(f"{report['device']} ({report['platform']}, {report['cpu_count']} CPU cores); jaxgear from {jg.__file__}")
    print(f"  one lane = one design at one speed, {steps} RK4 steps ({windows.note})")
    print(f"  {'lanes':>6s} {'wall (s)':>10s} {'speeds x designs / s':>22s} {'RK4 steps / s':>15s}"
          f" {'ns/lane-step/core':>18s} {'ns/lane-step CPU':>17s}")
    for r in rows:
        print(f"  {r['lanes']:6d} {r['wall_s']:10.3f} {r['lanes_per_s']:22.1f} {r['steps_per_s']:15.3g}"
              f" {r['ns_per_lane_step_per_core']:18.1f} {r['ns_per_lane_step_cpu_time']:17.1f}")
    print("  ns/lane-step/core: wall x CPU cores / lane-steps (issue 28's measure); CPU: process CPU time"
          " / lane-steps")


if __name__ == "__main__":
    main()
