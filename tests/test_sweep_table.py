"""The excitation of the fixed-step integrator, evaluated once instead of at every stage.

* Angle addition (:func:`excitation_steps`) against the direct series at every instant,
  for every model, a planetary train with mesh phases, a ripple map and a reversal.
* The table over the fundamental period (:func:`sweep_table`) against the direct series,
  across the period's wrap (its periodicity is the claim that lets it serve every block),
  with the rates scaled by the speed; and the cases where no table may be built.
* The sweep integrator on the table, on angle addition, and the integrator of the
  previous releases (the series evaluated at every stage, ``rk4_steps`` fed by the
  direct :func:`excitation`), against each other over many blocks.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis import sweep as sw
from jaxgear.examples import example_train
from jaxgear.model.graph import as_train
from jaxgear.model.equations import excitation, excitation_steps, prepare, start_trig, step_rotations

FIELDS = ("stiffness", "offset", "offset_rate", "eps", "torque")


def _direct(model, system, ts, w1):
    return jax.vmap(lambda t: excitation(model, system, t, w1))(jnp.asarray(ts))


def _close(a, b, rtol):
    for f in FIELDS:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert x.shape == y.shape, f
        scale = np.max(np.abs(y)) + 1e-300
        assert np.max(np.abs(x - y)) <= rtol * scale, (f, np.max(np.abs(x - y)) / scale)


def _systems():
    a = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    mapped = eqx.tree_at(lambda s: (s.motor.ripple_map_torque, s.motor.ripple_map_ratio), a,
                         (jnp.array([20.0, 100.0, 200.0]), jnp.array([0.1, 0.075, 0.05])),
                         is_leaf=lambda x: x is None)
    reversing = eqx.tree_at(lambda s: s.motor, a, jg.Motor(torque=200.0, ripple=0.3, ze=12.0,
                                                          regen_torque=-150.0, t_star=0.0123))
    return {"A": a, "C": jg.paper_train("C", 200.0, ripple=0.2, ze=8.0), "ripple map": mapped,
            "reversal": reversing, "planetary": example_train("planetary")}


@pytest.mark.parametrize("name", ["A", "C", "ripple map", "reversal", "planetary"])
@pytest.mark.parametrize("model", ["nti", "ntv", "3dof"])
def test_angle_addition_equals_the_series_at_every_instant(name, model):
    system = _systems()[name]
    m = jg.make_model(model)
    w1 = 2 * np.pi * 7300 / 60
    dt = 2 * np.pi / (w1 * 320) / 2
    for t0 in (0.0, 0.01197, 0.0311):              # the reversal at 0.0123 s falls in a block
        rot = step_rotations(m, system, w1, dt, 81)
        got = excitation_steps(m, system, t0, w1, rot)
        _close(got, _direct(m, system, t0 + dt * np.arange(81), w1), 1e-12)
        # the block-start trigonometry computed beforehand gives the same
        pre = start_trig(m, system, jnp.asarray([t0, t0 + 1.0]), w1)
        first = jax.tree_util.tree_map(lambda a: a[0], pre)
        _close(excitation_steps(m, system, t0, w1, rot, first), got, 1e-15)


@pytest.mark.parametrize("name", ["A", "C", "planetary"])
def test_table_is_the_series_over_the_period_and_past_its_wrap(name):
    system = _systems()[name]
    m = jg.make_model("nti" if name != "planetary" else "ntv")
    spr = 320
    table = sw.sweep_table(m, system, spr)
    assert table is not None
    train = as_train(system)
    revs = 1 / train.fundamental_order()
    assert table.period == 2 * spr * revs                       # half steps per tau_f
    w1 = 2 * np.pi * 11000 / 60
    dth = np.pi / spr
    for start in (0, 37, table.period - 40, table.period + 5, 7 * table.period + 123):
        got = table.lookup(start, 81, w1)
        want = _direct(m, system, (start + np.arange(81)) * dth / w1, w1)
        _close(got, want, 1e-10)


def test_no_table_where_the_excitation_is_not_a_function_of_angle():
    a = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    m = jg.make_model("nti")
    reversing = eqx.tree_at(lambda s: s.motor, a, jg.Motor(torque=200.0, ripple=0.3, ze=12.0,
                                                          regen_torque=-100.0, t_star=0.2))
    assert sw.sweep_table(m, reversing, 320) is None
    assert sw.sweep_table(m, eqx.tree_at(lambda s: s.motor.ze, a, jnp.asarray(12.0 + 1e-7)), 320) is None
    seen = []

    def traced(ze):
        seen.append(sw.sweep_table(m, eqx.tree_at(lambda s: s.motor.ze, a, ze), 320))
        return ze

    jax.jit(traced)(12.0)
    assert seen == [None]
    # a period that is not a whole number of half steps: Ze = 20/3 makes tau_f = 12.3 rev,
    # 196.8 half steps at 8 steps per revolution (and 1968 at 80)
    third = eqx.tree_at(lambda s: s.motor.ze, a, jnp.asarray(20.0 / 3.0))
    assert sw.sweep_table(m, third, 8) is None
    assert sw.sweep_table(m, third, 80).period == 1968


def _old_advance(model, system, w1, theta, y, n_blocks, spr):
    """The integrator before the table: every stage's excitation from the series."""
    block = spr // sw.BLOCKS_PER_REV
    h = 2 * jnp.pi / (w1 * spr)
    t0 = theta / w1
    form = prepare(model, system)[1]

    def one(y, kb):                  # a scan over the blocks: one block traced, not n_blocks
        ts = t0 + (kb * block + jnp.arange(2 * block + 1) / 2.0) * h
        ys, _ = sw.rk4_steps(model, form, _direct(model, system, ts, w1), y, h)
        return ys[-1], None

    return jax.lax.scan(one, y, jnp.arange(n_blocks))[0]


@pytest.mark.parametrize("name, model", [("A", "nti"), ("C", "ntv"), ("planetary", "ntv")])
def test_sweep_integrator_on_table_angle_addition_and_series_agree(name, model):
    system = _systems()[name]
    m = jg.make_model(model)
    spr, n_blocks = 320, 24
    y0 = jg.static_equilibrium(m, system)
    theta = 2 * np.pi / sw.BLOCKS_PER_REV * 173                      # past several periods
    w1 = jnp.asarray(2 * np.pi * 6100 / 60)
    table = sw.sweep_table(m, system, spr)
    assert table is not None
    run = jax.jit(lambda tab: sw._advance(m, system, w1, jnp.asarray(theta), y0, n_blocks, spr, tab))
    y_table, y_add = run(table)[1], run(None)[1]
    y_old = jax.jit(lambda: _old_advance(m, system, w1, jnp.asarray(theta), y0, n_blocks, spr))()
    scale = np.max(np.abs(np.asarray(y_old)))
    assert np.max(np.abs(np.asarray(y_table) - np.asarray(y_old))) < 1e-9 * scale
    assert np.max(np.abs(np.asarray(y_add) - np.asarray(y_old))) < 1e-9 * scale
    # and the motion is not trivial: it moved away from the start
    assert np.max(np.abs(np.asarray(y_old) - np.asarray(y0))) > 1e-3 * scale


def test_sweeps_use_the_table_only_on_whole_half_steps(train_a200, monkeypatch):
    s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    m = jg.make_model("nti")
    rpm = np.array([6000.0, 9000.0])
    w = sw.choose_windows(s, rpm, measure_revs=2.0)
    built = []
    real = sw.sweep_table

    def spy(*args, **kw):
        out = real(*args, **kw)
        built.append(out is not None)
        return out

    monkeypatch.setattr(sw, "sweep_table", spy)
    on = jg.sweep_parallel(s, m, rpm, windows=w, theta0=2 * np.pi / 640 * 17)
    off = jg.sweep_parallel(s, m, rpm, windows=w, theta0=2 * np.pi / 640 * 17 + 1e-3)
    assert built == [True]                       # the second, off the grid: angle addition
    # a shift of the start angle by 1 mrad changes the transient, not the steady motion
    np.testing.assert_allclose(on["equilibrium"].rms, off["equilibrium"].rms, rtol=2e-3)
