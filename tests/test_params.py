"""Parameters: geometry, the paper's tables, and validation of bad input."""

import math

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.model import presets


def test_base_radii_match_model_md():
    # docs/model.md 1: r = m_t Z cos(alpha_t) / 2 = 28.775, 117.979, 44.862, 110.116 mm
    np.testing.assert_allclose(presets.paper_radii() * 1e3,
                               [28.775, 117.979, 44.862, 110.116], atol=1e-3)


@pytest.mark.parametrize("key", presets.available_tables())
def test_tables_satisfy_eq9(key):
    """Eq. (9): k = Fbar / q_s, so kbar * dbar = Fbar to the tables' rounding (< 0.6%)."""
    s = presets.paper_train(*key)
    fbar = np.asarray(s.mean_mesh_forces())
    np.testing.assert_allclose(np.asarray(s.kbar * s.dbar), fbar, rtol=6e-3)


def test_phase_relation_of_tables():
    """docs/model.md 4: the first stiffness harmonic is the Fourier term of Fbar/q_s: phi = psi + pi."""
    s = presets.paper_train("A", 200.0)
    m = s.meshes[0]
    fbar = float(s.mean_mesh_forces()[0])
    assert float(m.kappa[0]) == pytest.approx(fbar * float(m.delta[0]) / float(m.dbar) ** 2, rel=0.05)
    assert math.remainder(float(m.phi[0]) - float(m.psi[0]) - math.pi, 2 * math.pi) == pytest.approx(0, abs=0.02)


def test_fundamental_order_for_ze8():
    """docs/model.md 8: Ze = 8 gives 20.5 shaft revolutions = 164 ripple periods."""
    s = presets.paper_train("A", 200.0)
    order = s.fundamental_order(8)
    assert 1 / order == pytest.approx(20.5)
    assert 8 / order == pytest.approx(164)


def _rebuild(system, **changes):
    d = jg.config.system_to_dict(system)
    for path, value in changes.items():
        table, key = path.split("__")
        d[table][key] = value
    return jg.config.system_from_dict(d)


@pytest.mark.parametrize("path, value, needle", [
    ("inertia__I1", -0.012, "I1 = -0.012 kg m^2"),
    ("inertia__I23", float("nan"), "I23 = nan"),
    ("mesh1__kbar", 0.0, "mesh1.kbar = 0.0 N/m"),
    ("driveline__kt", 0.0, "kt = 0.0 N m/rad"),
    ("backlash__b2", -1e-4, "b2 = -0.0001 m"),
    ("motor__torque", 0.0, "motor.torque = 0.0"),
    ("motor__ze", -12.0, "motor.ze = -12.0"),
    ("mesh2__delta", [1.0, 0.0, 0.0], "mesh2.delta"),
    ("motor__ripple", [], "motor.ripple has shape (0,)"),
])
def test_bad_values_name_the_field(train_a200, path, value, needle):
    with pytest.raises(jg.ParameterError, match=None) as err:
        _rebuild(train_a200, **{path: value})
    assert needle in str(err.value)


def test_direct_construction_is_validated():
    with pytest.raises(jg.ParameterError, match="I4 = 0.0"):
        s = presets.paper_train("A", 200.0)
        jg.Drivetrain(I1=0.01, I23=0.1, I4=0.0, radii=s.radii, half_backlash=s.half_backlash,
                      meshes=s.meshes, motor=s.motor, kt=1e5, alpha=1.0, beta=1e-7, teeth=s.teeth)


def test_unknown_table_and_torque():
    with pytest.raises(jg.ParameterError, match="tabulates only"):
        presets.paper_train("B", 70.0)
    with pytest.raises(jg.ParameterError, match="damping = 'wet'"):
        presets.paper_train("A", 200.0, damping="wet")


def test_validation_is_skipped_under_tracing(train_a200):
    """Parameters stay usable under jit/grad: the checks only read concrete values."""
    import jax

    def f(i1):
        s = eqx.tree_at(lambda s: s.I1, train_a200, i1)
        return jg.modes(s).frequencies_hz[0]

    g = jax.grad(f)(0.012)
    assert np.isfinite(g) and g < 0   # more input inertia, lower first mode
