"""Time histories of the coupled model (jaxgear.simulate on a CoupledTrain): the bearing
forces of a steady run against the independent linear response (frequency domain, every
structure mode) and the static solve, and the command line's bearing-force output.

paper-on-bearings with Fig. 2's ripple (That = 0.3, Ze = 12) at 6000 rpm: every mesh stays
in contact (a linear motion), so the run's spectrum at the ripple order must be the linear
response's ripple harmonic, to the modal cutoff's error (docs/coupled.md, section 8:
about 1e-3 here at the default 20 kHz), and its mean the static bearing loads."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis.coupled_history import bearing_force_spectrum, bearing_forces
from jaxgear.analysis.coupled_response import coupled_linear_response
from jaxgear.analysis.coupled_static import coupled_static
from jaxgear.cli.app import main

EXAMPLE = pathlib.Path(__file__).resolve().parent.parent / "jaxgear" / "examples" / "paper-on-bearings.toml"
RPM = 6000.0
#: 0.1 s: the first half settles (the slowest decay time of the kept modes is about 4 ms,
#: so 12 of them), the second half is 5 motor revolutions, 60 ripple periods on the bins
DURATION = 0.1


@pytest.fixture(scope="module")
def train():
    return jg.set_coupled(jg.example_train("paper-on-bearings"), "ripple", 0.3)


@pytest.fixture(scope="module")
def run(train):
    hist = jg.simulate(train, jg.make_model("nti"), RPM, DURATION)
    return hist, bearing_force_spectrum(hist, train)


def test_the_run_stays_in_contact(run):
    hist, _ = run
    assert np.all(hist.contact_state[hist.t >= DURATION / 2] == 1)


def test_the_ripple_line_of_every_bearing_is_the_linear_response(train, run):
    """Each bearing's x and y line at order 12 against |F| of the linear response's ripple
    harmonic (one complex solve on every degree of freedom), within 0.5 % (measured 9e-4 at
    the 20 kHz cutoff, 1.4e-4 at 40 kHz: the error is the cutoff's)."""
    _, spec = run
    lin = coupled_linear_response(train, np.array([RPM]))
    h = [k for k, s in enumerate(lin.sources) if s == "ripple"]
    assert len(h) == 1
    ref = np.abs(np.asarray(lin.bearing))[0, h[0], :, :3]           # (bearings, 3)
    for i, b in enumerate(spec.bearings):
        for d, axis in enumerate("xy"):
            if ref[i, d] < 0.05 * ref[:, :2].max():
                continue                                             # a line too small to read
            f, a = spec.line(12.0, b, axis)
            assert f == pytest.approx(12.0 * RPM / 60.0, rel=1e-3)
            assert a == pytest.approx(ref[i, d], rel=5e-3), (b, axis)


def test_the_mean_bearing_force_is_the_static_load(train, run):
    """The mean over the steady part is the static bearing load (K_b u of the static solve,
    at the mean torque): the ripple and the TE average out."""
    _, spec = run
    st = np.asarray(coupled_static(train).bearing_force)[:, :3]
    scale = np.abs(st).max()
    assert np.max(np.abs(spec.mean - st)) < 2e-4 * scale      # measured 2.5e-5


def test_the_rms_is_the_spectrum_summed(run):
    """Parseval over the Hann-windowed record: the rms about the mean against the lines'
    amplitudes A/sqrt(2), within 3 % (the window's leakage of off-bin lines)."""
    _, spec = run
    df = spec.frequencies_hz[1] - spec.frequencies_hz[0]
    # a Hann window spreads a line over 3 bins with power weights 1/4, 1, 1/4 of 3/2 in all
    power = np.sum(spec.amplitude ** 2, axis=0) / 2.0 / 1.5
    big = spec.rms > 0.05 * spec.rms.max()
    assert np.allclose(np.sqrt(power[big]), spec.rms[big], rtol=0.03)
    assert df == pytest.approx(1.0 / spec.duration_s, rel=0.01)


def test_a_history_of_another_train_is_refused(run):
    hist, _ = run
    with pytest.raises(jg.ParameterError, match="coupled form"):
        bearing_forces(hist, jg.example_train("two-shaft-rotor"))


def train_orders():
    t = jg.example_train("paper-on-bearings")
    return [float(o) for o in t.mesh_orders]


def test_simulate_command_gives_the_bearing_forces(capsys, tmp_path, run):
    """`jaxgear simulate --config paper-on-bearings.toml --ripple 0.3 --json` carries every
    bearing's mean, rms and largest lines; --out writes the CSV of the bearing forces and
    the spectra, the same numbers as the run above."""
    _, spec = run
    code = main(["simulate", "--config", str(EXAMPLE), "--ripple", "0.3", "--rpm", str(RPM),
                 "--duration", str(DURATION), "--json", "--out", str(tmp_path)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["bearings"] == list(spec.bearings)
    for i, b in enumerate(spec.bearings):
        assert np.allclose(d["bearing_force_rms_n"][b], spec.rms[i], rtol=1e-6)
        assert np.allclose(d["bearing_force_mean_n"][b], spec.mean[i], rtol=1e-6, atol=1e-6)
    # every line of note sits on an excitation order (within a bin, 0.2 orders here): the
    # ripple's k Ze and the meshes' k Z |ratio| (a linear motion mixes no orders)
    orders = [12.0 * k for k in (1, 2, 3)] + [o * k for o in train_orders() for k in (1, 2, 3)]
    largest = max(ln["amplitude_n"] for b in d["bearings"] for lns in d["bearing_force_lines"][b].values()
                  for ln in lns)
    for b in d["bearings"]:
        for lns in d["bearing_force_lines"][b].values():
            for ln in lns:
                if ln["amplitude_n"] > 0.01 * largest:
                    assert min(abs(ln["order"] - o) for o in orders) <= 0.2 + 1e-9, (b, ln)
    header = (tmp_path / "simulate.csv").read_text().splitlines()[0].split(",")
    assert "F_output_a_y_n" in header and "q_m1_m" in header
    assert (tmp_path / "bearing_spectrum.png").stat().st_size > 10_000


#: Radial damping of every bearing in the damped case (N s/m): a few % of critical on the
#: shafts' lateral modes, enough to move the bearing forces by more than the cutoff's error.
BEARING_DAMPING = 3.0e3


def test_bearing_dampers_in_the_run_are_the_linear_responses(train, run):
    """With every bearing damped radially (cxx = cyy), the run's ripple line of every
    bearing against the linear response of the damped train ((K_b + i w C_b) U, the dampers
    in the dynamic stiffness): within 0.5 %; and the dampers move the forces by more than
    that (the check could fail)."""
    damped = train
    for b in train.bearings:
        for term in ("cxx", "cyy"):
            damped = jg.set_coupled(damped, f"bearing.{b.name}.{term}", BEARING_DAMPING)
    hist = jg.simulate(damped, jg.make_model("nti"), RPM, DURATION)
    spec = bearing_force_spectrum(hist, damped)
    lin = coupled_linear_response(damped, np.array([RPM]))
    h = [k for k, s in enumerate(lin.sources) if s == "ripple"][0]
    ref = np.abs(np.asarray(lin.bearing))[0, h, :, :3]
    _, undamped = run
    moved = 0.0
    for i, b in enumerate(spec.bearings):
        for d, axis in enumerate("xy"):
            if ref[i, d] < 0.05 * ref[:, :2].max():
                continue
            a = spec.line(12.0, b, axis)[1]
            assert a == pytest.approx(ref[i, d], rel=5e-3), (b, axis)
            moved = max(moved, abs(a / undamped.line(12.0, b, axis)[1] - 1))
    assert moved > 0.02
