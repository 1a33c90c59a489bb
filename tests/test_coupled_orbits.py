"""Periodic orbits of the coupled model (jaxgear.shooting on a CoupledTrain): the
ripple-only orbit of paper-on-bearings at 6000 rpm (That = 0.3, Ze = 12; every mesh in
contact, so the motion is linear) against two independent results: the frequency-domain
linear response (every structure DOF; the orbit carries the kept modes below the 20 kHz
cutoff, docs/coupled.md section 8) and the Floquet multipliers of a linear time-invariant
system, ``|mu| = exp(-sigma_k T)`` with the modes' decay rates ``sigma_k = zeta_k w_k``; and
the same orbit by harmonic balance."""

from __future__ import annotations

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.model.equations import prepare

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
    for make in (jg.shooting, jg.harmonic_balance, jg.torus_balance):
        with pytest.raises(jg.ParameterError, match="rpm_min"):
            make(train, jg.make_model("nti"))


def test_the_modal_gauge_is_the_same_compiled_or_not(orbit):
    """The coupled form's modes are fixed in sign and, for a repeated frequency (the x and
    y pairs of isotropic bearings), in their rotation within the pair, by the train alone
    (form.canonical_gauge): built eagerly and inside a compiled program, the mesh rows and
    the bearing rows agree to rounding, so a state from one program means the same in
    another (without it the pairs differ by arbitrary rotations: measured O(1))."""
    train, problem, _ = orbit
    model = problem.model
    eager = prepare(model, train)[1]
    compiled = eqx.filter_jit(lambda t: prepare(model, t)[1])(train)
    for name in ("q", "b_motor", "gyro", "out_rows"):
        a, b = np.asarray(getattr(eager, name)), np.asarray(getattr(compiled, name))
        assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a)), name


@pytest.mark.parametrize("case", ["general model", "40 kHz cutoff"])
def test_the_zero_frequency_cluster_has_a_fixed_gauge(case):
    """The shafts' rotations against each other are one cluster at 0 Hz whose eigenvalues
    are rounding (0 to 1e-6 rad^2/s^2): three modes in the general model (the driveline
    holds the whole train's rotation, form.modal_basis), and at a 40 kHz cutoff two whose
    rounding passed the pair test in one program and not in the other. The cluster is fixed
    by reference vectors (form._zero_gauge): eager and compiled bases agree to rounding
    (before: O(1) apart in both cases, which put a torus balance's eager start and its
    compiled residual in different coordinates)."""
    from jaxgear.model.coupled.form import modal_basis

    from test_coupled_paper import _with_cutoff

    train = jg.example_train("paper-on-bearings")
    grounded = case == "general model"
    if not grounded:
        train = _with_cutoff(train, 40000.0)
    zeros = train.free_count - (train.grounded_counts[0] if grounded else train.rigid_count)
    assert zeros == (3 if grounded else 2)
    _, eager = modal_basis(train, grounded=grounded)
    _, compiled = eqx.filter_jit(lambda t: modal_basis(t, grounded=grounded))(train)
    a, b = np.asarray(eager), np.asarray(compiled)
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))


def test_the_torus_balance_is_the_linear_response():
    """torus_balance on a coupled train (paper-on-bearings, ripple 0.02 and the TE tables:
    every mesh in contact, the motion linear), one base frequency per source, at 6000 rpm:
    each mesh's rms and each bearing force's rms equal the frequency-domain linear response
    (every structure DOF) within 2.5e-3 with the modes kept up to 40 kHz (measured 1.2e-3
    and 1.2e-3; at the default 20 kHz the cutoff's error is 1.9 % and 2.0 %)."""
    from jaxgear.analysis import hbm

    from test_coupled_paper import _with_cutoff

    train = _with_cutoff(jg.set_coupled(jg.example_train("paper-on-bearings"), "ripple", 0.02), 40000.0)
    model = jg.make_model("nti", "exact")
    pt = hbm.torus_balance(train, model, ripple_harmonics=1, order=0, oversample=4, rpm_min=RPM)
    u, _ = hbm.solve_hbm(pt, RPM, pt.from_state(jg.static_equilibrium(model, train), RPM))
    rms = np.asarray(pt.rms(u, RPM))
    lin = jg.coupled_linear_response(train, np.array([RPM]))
    n = len(train.meshes)
    np.testing.assert_allclose(rms[:n], np.asarray(lin.mesh_rms())[0], rtol=2.5e-3)
    ref = np.asarray(lin.bearing_force_rms())[0].reshape(-1)
    big = ref > 0.05 * ref.max()
    assert big.sum() >= 10
    np.testing.assert_allclose(rms[n:][big], ref[big], rtol=2.5e-3)


def test_harmonic_balance_gives_the_same_orbit(orbit):
    """The harmonic balance of the same train (one ripple harmonic: the motion is linear)
    against the shooting orbit, every reported row within 1e-3 (measured 1.1e-4: the two
    carry the same kept modes; the shooting's RK4 error is the difference)."""
    train, problem, o = orbit
    hb = jg.harmonic_balance(train, problem.model, rpm_min=RPM, harmonics=(246,))
    u, info = jg.solve_hbm(hb, RPM, hb.from_state(np.asarray(o.state), RPM))
    rms = np.asarray(hb.rms(u, RPM))
    ref = np.asarray(o.rms)
    big = ref > 0.05 * np.max(ref[len(train.meshes):])
    big[:len(train.meshes)] = True
    np.testing.assert_allclose(rms[big], ref[big], rtol=1e-3)


def test_the_orbits_command_on_a_coupled_file(orbit, tmp_path, capsys):
    """``jaxgear orbits --config paper-on-bearings.toml --excitation ripple``: the branch in rpm
    with each bearing's force rms per point ({bearing: [x, y, z]}, N, as the sweep gives
    it); its first point is the orbit above (1e-6; that one is the linear response's, the
    test before); the mesh rms stays in um; --out adds bearing_forces.png and the bearing
    columns of branch.csv in N; a design parameter is refused by name."""
    import json

    from jaxgear.cli.app import main
    from jaxgear.examples import example_toml

    train, _, o = orbit
    path = tmp_path / "pob.toml"
    path.write_text(example_toml("paper-on-bearings"))
    base = ["orbits", "--config", str(path), "--ripple", "0.3", "--excitation", "ripple"]
    out = tmp_path / "out"
    assert main(base + ["--rpm", "6000:6010", "--json", "--sweep-points", "0", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (out / "bearing_forces.png").stat().st_size > 0
    assert "rms_F_output_a_y_n" in (out / "branch.csv").read_text().splitlines()[0].split(",")
    b = d["branch"]
    assert b["rpm"][0] == pytest.approx(RPM)
    rms = np.asarray(o.rms)
    n = len(train.meshes)
    np.testing.assert_allclose(b["rms_um"][0], rms[:n] * 1e6, rtol=1e-6)
    want = rms[n:].reshape(-1, 3)
    for i, bearing in enumerate(tr.name for tr in train.bearings):
        np.testing.assert_allclose(np.asarray(b["bearing_force_rms_n"][bearing])[:, 0], want[i], rtol=1e-6,
                                   atol=1e-9 * want.max())
    assert main(base + ["--rpm", "6000:6010", "--fold-gradient", "torque"]) != 0
    assert "--fold-gradient on a coupled train" in capsys.readouterr().err
    assert main(base + ["--rpm", "6000:6010", "--fold-curve", "torque:100:200"]) != 0
    assert "--fold-curve on a coupled train" in capsys.readouterr().err
