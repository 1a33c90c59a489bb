"""What XLA's CPU code reaches on the leanest batched RK4 of the NTI model: the floor
under ``benchmarks/lanes_throughput.py``.

    python benchmarks/lanes_floor.py [--lanes 64,512,4096] [--steps 4000]

The kernel is the arithmetic of one NTI RK4 step of the paper's train and nothing else:
two mesh coordinates and their rates, the exact backlash law, mean stiffness, mesh
dampers, the motor torque and the 2 x 2 inverse-mass coupling, with the excitations read
from one shared table by step index (no per-lane table, no per-lane predicates other
than the backlash branches, no metrics). It is written twice: as a ``vmap`` of the
one-lane step (state (L, 4), the layout jaxgear's lanes have) and on a state of shape
(4, L) (lanes contiguous, the layout a vectorising code generator wants). The numbers are
random but of the model's sizes (kbar 5e8 N/m, b 10 um, TE 1 um); only the time matters.

Prints ns per lane-step of wall time and per core (wall x cores used / lane-steps; XLA
runs one program on one core here, so the two agree when the user time equals the wall
time, which is printed too), and the same figures of jaxgear's vmapped sweep integrator
(:func:`benchmarks.lanes_throughput.make_lanes`) at 512 lanes, measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

N_COORD = 2
K, C, B = 5e8, 1e3, 1e-5
ROWS = 960


def _tables(rng):
    return (jnp.asarray(rng.normal(size=(N_COORD, N_COORD)) * 1e-3),
            jnp.asarray(rng.normal(size=(ROWS, 4)) * 1e-6))


def _march(dyn, tab, steps, y0, h):
    """``steps`` classical RK4 steps of length h (s) of y' = dyn(y, e), the excitations e read
    from the table by step index (half steps: start, midpoint, end)."""
    def step(y, i):
        j = (2 * i) % (ROWS - 2)
        e0, em, e1 = tab[j], tab[j + 1], tab[j + 2]
        k1 = dyn(y, e0)
        k2 = dyn(y + h / 2 * k1, em)
        k3 = dyn(y + h / 2 * k2, em)
        k4 = dyn(y + h * k3, e1)
        return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), None
    return jax.lax.scan(step, y0, jnp.arange(steps))[0]


def lanes_last(a_r, tab, steps):
    """RK4 on a state (4, L): every operation runs along contiguous lanes."""
    n = N_COORD

    def dyn(y, e):
        x, v = y[:n], y[n:]
        rel = x - e[:n, None]
        g = jnp.where(rel > B, rel - B, jnp.where(rel < -B, rel + B, 0.0))
        f = K * g + C * v
        acc = e[2] - (a_r[:, 0:1] * f[0:1] + a_r[:, 1:2] * f[1:2]) - 10.0 * v
        return jnp.concatenate([v, acc])

    return jax.jit(lambda y0, hs: _march(dyn, tab, steps, y0, hs[None, :]))


def lanes_vmapped(a_r, tab, steps):
    """The one-lane RK4 (state (4,)) under ``vmap``: state (L, 4)."""
    n = N_COORD

    def dyn(y, e):
        x, v = y[:n], y[n:]
        rel = x - e[:n]
        g = jnp.where(rel > B, rel - B, jnp.where(rel < -B, rel + B, 0.0))
        f = K * g + C * v
        acc = e[2] - jnp.sum(a_r * f[None, :], axis=1) - 10.0 * v
        return jnp.concatenate([v, acc])

    return jax.jit(jax.vmap(lambda y0, h: _march(dyn, tab, steps, y0, h)))


def _timed(f, *args, repeats=3):
    jax.block_until_ready(f(*args))
    best, cpu = np.inf, 0.0
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_SELF)
        t = time.perf_counter()
        jax.block_until_ready(f(*args))
        wall = time.perf_counter() - t
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        if wall < best:
            best, cpu = wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return best, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lanes", default="64,512,4096")
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--no-jaxgear", action="store_true", help="skip jaxgear's own lanes at 512")
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    a_r, tab = _tables(rng)
    print(f"{jax.devices()[0]} ({jax.default_backend()}, {os.cpu_count()} CPU cores), jax {jax.__version__}")
    print(f"  {'kernel':28s} {'lanes':>6s} {'ns/lane-step (wall)':>20s} {'ns/lane-step (CPU time)':>24s}")
    for lanes in [int(x) for x in a.lanes.split(",")]:
        for name, build, y0 in (("lean RK4, state (4, L)", lanes_last, jnp.zeros((2 * N_COORD, lanes))),
                                ("lean RK4, vmap, state (L, 4)", lanes_vmapped, jnp.zeros((lanes, 2 * N_COORD)))):
            f = build(a_r, tab, a.steps)
            wall, cpu = _timed(f, y0, jnp.full(lanes, 1e-6))
            n = lanes * a.steps
            print(f"  {name:28s} {lanes:6d} {wall * 1e9 / n:20.1f} {cpu * 1e9 / n:24.1f}", flush=True)
    if not a.no_jaxgear:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import jaxgear as jg
        from jaxgear.analysis import sweep as sw
        from lanes_throughput import make_lanes
        system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
        windows = jg.choose_windows(system, np.arange(4000.0, 20001.0, 100.0))
        steps = (windows.start_blocks + windows.measure_blocks) * (windows.steps_per_rev // sw.BLOCKS_PER_REV)
        f = make_lanes(system, jg.make_model("nti"), windows)
        lanes = 512
        i1s = jnp.asarray(float(np.asarray(system.I1)) * np.linspace(0.9, 1.1, lanes))
        w1s = jnp.asarray(2 * np.pi * np.linspace(4000.0, 20000.0, lanes) / 60)
        wall, cpu = _timed(f, i1s, w1s)
        n = lanes * steps
        print(f"  {'jaxgear sweep integrator':28s} {lanes:6d} {wall * 1e9 / n:20.1f} {cpu * 1e9 / n:24.1f}")


if __name__ == "__main__":
    main()
