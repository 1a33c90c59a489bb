"""Excitation signals: the term-by-term derivatives against forward-mode autodiff of the
series, the motor torque and the drive-regen schedule of Eq. (10)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.model import excitation as ex


@pytest.mark.parametrize("train", ["A", "C"])
def test_mesh_signals_match_autodiff_of_the_series(train):
    s = jg.paper_train(train, 200.0)
    mesh = s.meshes[0]
    wm = 20 * 2 * np.pi * 7000 / 60
    for t in (0.0, 1.234e-4, 0.0371):
        sig = ex.mesh_signals(mesh, t, wm)
        k, kd, _ = ex.with_rates(lambda tt: ex.mesh_stiffness(mesh, tt, wm), t)
        qs, qsd, _ = ex.with_rates(lambda tt: ex.static_deflection(mesh, tt, wm), t)
        e, ed, _ = ex.with_rates(lambda tt: ex.unloaded_te(mesh, tt, wm), t)
        np.testing.assert_allclose([sig.k, sig.k_rate, sig.qs, sig.qs_rate, sig.eps, sig.eps_rate],
                                   [k, kd, qs, qsd, e, ed], rtol=1e-10, atol=1e-18)


def test_ntv_excitation_rate_is_the_derivative(train_a200):
    """NTV: the offset e + eps, e = q_s - Fbar/k(t): its rate from the model equals d/dt by autodiff."""
    m = jg.make_model("ntv")
    w1 = 2 * np.pi * 9000 / 60
    t = 3.3e-3
    e, de = jax.jvp(lambda tt: jg.model.equations.excitation(m, train_a200, tt, w1).offset, (t,), (1.0,))
    exc = jg.model.equations.excitation(m, train_a200, t, w1)
    np.testing.assert_allclose(np.asarray(exc.offset_rate), np.asarray(de), rtol=1e-10)


def test_motor_torque_ripple_and_reversal():
    motor = jg.Motor(torque=200.0, ripple=0.3, ze=12.0, regen_torque=-200.0, t_star=0.1)
    w1 = 2 * np.pi * 6000 / 60
    we = 12 * w1
    t = 0.01
    assert float(ex.motor_torque(motor, t, w1)) == pytest.approx(200 * (1 + 0.3 * np.sin(we * t)))
    t = 0.2
    assert float(ex.motor_torque(motor, t, w1)) == pytest.approx(-200 * (1 + 0.3 * np.sin(we * t)))
    ramp = eqx.tree_at(lambda m: m.ramp, motor, 0.02)
    assert float(ex.mean_torque(ramp, 0.11)) == pytest.approx(0.0, abs=1e-9)
    assert float(ex.mean_torque(ramp, 0.13)) == pytest.approx(-200.0)


def test_fundamental_period_covers_every_excitation(train_a200):
    """tau_f (docs/model.md 8) is a common period of the mesh and ripple excitations."""
    o = float(train_a200.fundamental_order(8.0))
    w1 = 2 * np.pi * 10650 / 60
    tau_f = 2 * np.pi / (o * w1)
    m = jg.make_model("ntv")
    s = eqx.tree_at(lambda s: (s.motor.ze, s.motor.ripple), train_a200, (8.0, jnp.array([0.3])))
    a = jg.model.equations.excitation(m, s, 0.0123, w1)
    b = jg.model.equations.excitation(m, s, 0.0123 + tau_f, w1)
    np.testing.assert_allclose(np.asarray(a.offset), np.asarray(b.offset), rtol=1e-9)
    assert float(a.torque) == pytest.approx(float(b.torque), rel=1e-9)
