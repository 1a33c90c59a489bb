"""Periodic orbits of the coupled model (jaxgear.shooting on a CoupledTrain): the
ripple-only orbit of paper-on-bearings at 6000 rpm (That = 0.3, Ze = 12; every mesh in
contact, so the motion is linear) against two independent results: the frequency-domain
linear response (every structure DOF; the orbit carries the kept modes below the 20 kHz
cutoff, docs/coupled.md section 8) and the Floquet multipliers of a linear time-invariant
system, ``|mu| = exp(-sigma_k T)`` with the modes' decay rates ``sigma_k = zeta_k w_k``."""

from __future__ import annotations

import numpy as np
import pytest

import jaxgear as jg

RPM = 6000.0


@pytest.fixture(scope="module")
def orbit():
    train = jg.excitation_only(jg.set_coupled(jg.example_train("paper-on-bearings"), "ripple", 0.3), "ripple")
    problem = jg.shooting(train, jg.make_model("nti", "exact"), rpm_min=RPM)
    return train, problem, jg.periodic_orbit(problem, RPM, march=20)


def test_the_orbit_is_one_ripple_period_and_converged(orbit):
    _, problem, o = orbit
    assert problem.revs == pytest.approx(1.0 / 12.0)
    assert o.residuals[-1] < 1e-9 and o.stable


def test_the_orbits_bearing_forces_are_the_linear_response(orbit):
    """Bearing force rms of the orbit (the reported rows, with the left-out modes'
    quasi-static part) against |F| / sqrt(2) of the linear response's ripple harmonic:
    within 3e-3 (measured 7.7e-4, the cutoff's error)."""
    train, _, o = orbit
    lin = jg.coupled_linear_response(train, np.array([RPM]))
    h = [k for k, s in enumerate(lin.sources) if s == "ripple"]
    ref = np.abs(np.asarray(lin.bearing))[0, h[0], :, :3] / np.sqrt(2.0)
    rms = np.asarray(o.rms)[len(train.meshes):].reshape(-1, 3)
    big = ref > 0.05 * ref.max()
    assert big.sum() >= 10
    np.testing.assert_allclose(rms[big], ref[big], rtol=3e-3)
    assert np.all(rms[~big] < 0.06 * ref.max())


def test_the_floquet_multipliers_are_the_modes_decay(orbit):
    """A linear time-invariant motion: the largest multiplier over one period T is
    exp(-sigma_min T), sigma_min the slowest decay rate of the kept modes (Rayleigh damping,
    zeta_k w_k of coupled_modes at rest); within 1e-3 in the exponent (measured 9e-5: the
    gyroscopic term at 6000 rpm)."""
    train, problem, o = orbit
    md = jg.coupled_modes(train)
    f, z = np.asarray(md.frequencies_hz), np.asarray(md.damping_ratios)
    sigma = (z * 2 * np.pi * f)[f < train.modal_cutoff_hz]
    period = problem.revs * 60.0 / RPM
    mu = np.abs(np.asarray(o.multipliers)).max()
    assert np.log(mu) / (-sigma.min() * period) == pytest.approx(1.0, abs=1e-3)


def test_a_coupled_orbit_needs_its_lowest_speed(orbit):
    train, _, _ = orbit
    with pytest.raises(jg.ParameterError, match="rpm_min"):
        jg.shooting(train, jg.make_model("nti"))
