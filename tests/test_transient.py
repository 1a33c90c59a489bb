"""Drive-regen transients (paper Sec. 4): counting rules on synthetic signals, the
paper's qualitative results at 9000 and 6800 rpm, limits and symmetry, and bad input.

The simulations share their compiled solvers: runs with the same durations and sample
rates reuse one compilation, so the 9000 rpm cases all use 0.3 s of settling and a
0.45 s record."""

import argparse
import json

import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import quiet

import jaxgear as jg
from jaxgear.analysis import transient as tr

B = 169e-6   # half backlash of mesh 1 (m)


# ---- counting on synthetic signals ----------------------------------------------------
def _pair(x):
    """Both meshes get the same signal and the same half backlash."""
    return np.stack([x, x], axis=1), np.array([B, B])


def test_counting_known_impacts():
    """rel = 1.5 b cos(2 pi 50 t) over 0.1 s: in contact with the drive flank at t = 0
    (not an impact), then five coast and five drive impacts, alternating."""
    t = np.arange(0, 0.1, 1e-6)
    rel, b = _pair(1.5 * B * np.cos(2 * np.pi * 50 * t))
    st = tr.contact_states(rel, b)
    assert st[0, 0] == 1
    assert tr.impact_times(st[:, 0], t).size == 10
    assert tr.impact_times(st[:, 0], t, flank=-1).size == 5
    assert tr.impact_times(st[:, 0], t, flank=1).size == 5
    np.testing.assert_allclose(tr.impact_times(st[:, 0], t, flank=-1)[0],
                               np.arccos(-1 / 1.5) / (2 * np.pi * 50), atol=2e-6)
    # each visit to the drive flank after the first coast contact is one double-sided cycle
    assert tr.flank_switches(st[:, 0], 1) == 5
    assert tr.flank_switches(st[:, 0], -1) == 5
    assert tr.flank_switches(st[t >= 0.0073, 0], 1) == 5


@pytest.mark.parametrize("side", [1, -1])
def test_grazing_wiggles_do_not_count(side):
    """A mesh resting on a boundary with +-3 nm wiggles (below GRAZING_DEPTH = 5 nm) at
    the mesh frequency makes no impacts and stays NI; with no hysteresis (depth 0) the
    same signal would count hundreds. A mesh 1 um into contact that lifts off to 50 nm
    inside the backlash and comes back makes one impact."""
    t = np.arange(0, 0.05, 2e-6)
    wiggle = 3e-9 * np.sin(2 * np.pi * 3000 * t)
    rel, b = _pair(side * (B + wiggle))
    st = tr.contact_states(rel, b)
    assert tr.impact_times(st[:, 0], t).size == 0
    assert np.all(st[:, 0] == side)
    assert int(jg.motion_type(jnp.asarray(side * rel), jnp.asarray(b))[0]) == 0   # NI
    assert tr.impact_times(tr.contact_states(rel, b, depth=0.0)[:, 0], t).size > 100
    lift = np.where((t > 0.02) & (t < 0.021), 1.05e-6 * np.sin(np.pi * (t - 0.02) / 1e-3), 0.0)
    rel, b = _pair(side * (B + 1e-6 + wiggle - lift))
    assert tr.impact_times(tr.contact_states(rel, b)[:, 0], t).size == 1


def test_grazing_inside_the_backlash_does_not_count():
    """A mesh flying in the backlash that touches the coast flank by at most 4 nm (with
    2 nm wiggles) and flies off again makes no impact; 10 nm deeper makes one."""
    t = np.arange(0, 0.02, 1e-6)
    path = 20e-6 * np.cos(np.pi * t / 0.02) ** 2 - 2e-9 * np.cos(2 * np.pi * 2000 * t)
    rel, b = _pair(-B - 2e-9 + path)
    assert -B - 5e-9 < rel[:, 0].min() < -B - 3e-9
    assert tr.impact_times(tr.contact_states(rel, b)[:, 0], t).size == 0
    rel, b = _pair(-B - 12e-9 + path)
    assert tr.impact_times(tr.contact_states(rel, b)[:, 0], t, flank=-1).size == 1


def test_dominant_frequency_and_spectrogram():
    dt = 1e-4
    t = np.arange(0, 0.4, dt)
    x = 1e-3 * np.exp(-t / 0.2) * np.sin(2 * np.pi * 45 * t) + 1e-5 * np.sin(2 * np.pi * 1500 * t) - 0.01 * t
    assert tr.dominant_frequency(x, dt) == pytest.approx(45.0, abs=0.3)
    # no oscillation resolved: an overdamped decay, and 1.2 cycles of 3 Hz, in 0.4 s
    assert np.isnan(tr.dominant_frequency(1e-3 * np.exp(-t / 0.05) - 0.01 * t, dt))
    assert np.isnan(tr.dominant_frequency(np.sin(2 * np.pi * 3.0 * t), dt))
    assert tr.dominant_frequency(np.sin(2 * np.pi * 6.0 * t), dt) == pytest.approx(6.0, abs=0.3)
    tc, fr, amp = tr.spectrogram(2e-6 * np.sin(2 * np.pi * 1000 * t), dt, window_s=0.02)
    k = int(np.argmax(amp[:, 0]))
    assert fr[k] == pytest.approx(1000.0, abs=50.0)
    assert amp[k, 0] == pytest.approx(2e-6, rel=0.1)
    assert tc[0] == pytest.approx(0.01, abs=dt)


# ---- scenarios and bad input ------------------------------------------------------------
@pytest.mark.parametrize("make, needle", [
    (lambda: tr.reversal(200, 100, 0.05), "opposite sign"),
    (lambda: tr.reversal(200, 0.0, 0.05), "torques[1] = 0.0"),
    (lambda: tr.reversal(200, -200, 0.05, ramp=-1e-3), "ramp = -0.001"),
    (lambda: tr.reversal(200, -200, float("nan")), "times[0] = nan"),
    (lambda: tr.drive_regen_drive(200, -200, 0.05, 0.052, ramp=0.01), "times[1] = 0.052"),
    (lambda: tr.reversal(200, -200, 0.05, ripple=-0.1), "ripple = -0.1"),
])
def test_bad_scenarios(make, needle):
    with pytest.raises(jg.ParameterError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        make()


def test_scenario_signs():
    assert tr.reversal(200, -200, 0.05).flank_signs == (1, -1)
    assert tr.reversal(-200, 200, 0.05).flank_signs == (-1, 1)
    assert tr.drive_regen_drive(200, -150, 0.05, 0.2).phases(0.3) == [(0.05, 0.2, 1, -1), (0.2, 0.3, -1, 1)]


def test_transients_need_the_3dof_model(system):
    with pytest.raises(jg.ParameterError, match="3-DOF"):
        tr.run_transient(system, jg.make_model("nti"), 9000.0, tr.reversal(200, -200, 0.05), 0.1)


def test_reversal_outside_the_record(system):
    y0 = tr.flank_equilibrium(jg.make_model("3dof"), system, 9000.0)
    with pytest.raises(jg.ParameterError, match=r"times\[0\] = 0.5"):
        tr.run_transient(system, jg.make_model("3dof"), 9000.0, tr.reversal(200, -200, 0.5), 0.1, start=y0)
    with pytest.raises(jg.ParameterError, match="6 finite numbers"):
        tr.run_transient(system, jg.make_model("3dof"), 9000.0, tr.reversal(200, -200, 0.05), 0.1,
                         start=jnp.zeros(4))


# ---- simulations ----------------------------------------------------------------------
RPM, TSTAR, DURATION = 9000.0, 0.05, 0.45


@pytest.fixture(scope="module")
def system():
    return jg.paper_train("A", 200.0, damping="transient")


@pytest.fixture(scope="module")
def fig13(system):
    """Sec. 4: train A, 200 / -200 N m, That = 0, 9000 rpm, from the no-impact steady state."""
    res = tr.run_transient(system, jg.make_model("3dof"), RPM, tr.reversal(200, -200, TSTAR), DURATION)
    return res, tr.transient_metrics(res)


def test_fig13_steady_before_the_reversal(fig13, system):
    """Before t* the motion is the static equilibrium on the drive flank plus tiny mesh
    vibration: mean F_j = Fbar_j within 0.1%, fluctuation below 10%, no separation."""
    res, m = fig13
    h = res.history
    pre = np.asarray(h.t) < TSTAR
    f = np.asarray(h.force)[pre]
    np.testing.assert_allclose(f.mean(0), np.asarray(system.mean_mesh_forces()), rtol=1e-3)
    assert np.max(np.abs(f / np.asarray(system.mean_mesh_forces()) - 1)) < 0.1
    assert res.start.motion == ("NI", "NI") and m["motion_before"] == ["NI", "NI"]


def test_fig13_mesh1_single_sided_impacts_on_the_coast_side(fig13):
    """Paper: q1 shows a number of single-sided impacts on the coast side and never
    goes back to the drive flank once it has reached the coast flank."""
    res, m = fig13
    assert m["drive_side_returns"][0] == 0
    assert m["impacts"][0] >= 10
    assert m["arrival_time_s"][0] is not None and m["arrival_time_s"][0] < 0.01
    st = tr.contact_states(res.history.relative, res.history.half_backlash)[:, 0]
    t = np.asarray(res.history.t)
    after = t >= TSTAR + m["arrival_time_s"][0]
    assert np.all(st[after] != 1)
    assert m["settle_time_s"][0] is not None and m["motion_after"][0] == "NI"


def test_fig13_mesh2_double_sided_cycles(fig13):
    """Paper: q2 rebounds from the coast side back to the drive side for four cycles
    of double-sided impacts, then settles on the coast flank."""
    _, m = fig13
    assert 3 <= m["drive_side_returns"][1] <= 5
    assert m["settle_time_s"][1] is not None and m["motion_after"][1] == "NI"


def test_fig13_driveline_mode_and_force_spikes(fig13, system):
    """xi after t* oscillates at the driveline mode fd of the linearised 3-DOF model
    (45 Hz), and the impact force spikes exceed the steady mesh force several times. The
    45 Hz is the preset's input (kt is solved for it): the check on the input is kt against
    the paper's 168 kN m/rad (docs/model.md 7)."""
    _, m = fig13
    fd = float(jg.modes(system, 3).frequencies_hz[0])
    assert float(system.kt) == pytest.approx(168e3, rel=0.015)
    assert m["xi_dominant_hz"] == pytest.approx(fd, abs=1.0)
    assert min(m["peak_force_ratio"]) > 2.0


def test_fig13_ends_in_the_regen_equilibrium(fig13, system):
    """Limit: once the vibration has decayed the meshes carry the regen load on the
    coast flanks, F_j -> -Fbar_j, and the driveline twist -> -Tout/kt."""
    res, _ = fig13
    h = res.history
    last = np.asarray(h.t) > DURATION - 0.0889          # four driveline periods
    np.testing.assert_allclose(np.asarray(h.force)[last].mean(0), -np.asarray(system.mean_mesh_forces()),
                               rtol=0.03)
    xi_ss = float(system.output_torque() / system.kt)
    assert np.asarray(h.q)[last, 2].mean() == pytest.approx(-xi_ss, rel=0.03)


def test_regen_to_drive_mirrors_drive_to_regen(system):
    """Without mesh excitation the regen-to-drive transient is the mirror image of the
    drive-to-regen one (q - e -> -(q - e), F -> -F) as long as the motion is
    deterministic (early phase): same arrival times and first force spike."""
    s = quiet(system, ripple=True)
    m3 = jg.make_model("3dof")
    a = tr.run_transient(s, m3, RPM, tr.reversal(200, -200, TSTAR), DURATION)
    b = tr.run_transient(s, m3, RPM, tr.reversal(-200, 200, TSTAR), DURATION)
    assert b.start.motion == ("NI", "NI")
    t = np.asarray(a.history.t)
    early = (t > TSTAR - 0.01) & (t < TSTAR + 0.006)
    ra, rb = np.asarray(a.history.relative)[early], np.asarray(b.history.relative)[early]
    np.testing.assert_allclose(rb, -ra, atol=1e-3 * B)
    ma, mb = tr.transient_metrics(a), tr.transient_metrics(b)
    np.testing.assert_allclose(mb["arrival_time_s"], ma["arrival_time_s"], atol=1e-5)


def test_ramp_softens_the_reversal(system, fig13):
    """A reversal ramped over 20 ms (a motor controller) gives smaller impact forces
    than the step of Eq. (10) and still ends on the coast flanks."""
    _, step = fig13
    res = tr.run_transient(system, jg.make_model("3dof"), RPM, tr.reversal(200, -200, TSTAR, ramp=0.02),
                           DURATION)
    m = tr.transient_metrics(res)
    assert all(r < s for r, s in zip(m["peak_force_ratio"], step["peak_force_ratio"]))
    assert m["drive_side_returns"][1] < step["drive_side_returns"][1]
    assert m["motion_after"] == ["NI", "NI"]


def test_drive_regen_drive_is_continuous(system):
    """Two reversals as two chained runs: the contact state is continuous at the
    junction, and after the second reversal the meshes settle back on the drive flank."""
    res = tr.run_transient(system, jg.make_model("3dof"), RPM, tr.drive_regen_drive(200, -200, TSTAR, 0.2),
                           DURATION)
    h = res.history
    t = np.asarray(h.t)
    assert np.ptp(np.diff(t)) < 1e-12
    m = tr.transient_metrics(res)
    assert len(m["reversals"]) == 2
    second = m["reversals"][1]
    assert second["motion_after"] == ["NI", "NI"]
    near = (t > 0.2 - 5e-4) & (t < 0.2)
    dr = np.abs(np.diff(np.asarray(h.relative)[near], axis=0))
    assert np.max(dr) < 5 * np.median(dr) + 1e-9            # no jump where the runs join
    last = t > DURATION - 0.0889
    np.testing.assert_allclose(np.asarray(h.force)[last].mean(0), np.asarray(system.mean_mesh_forces()),
                               rtol=0.05)


def test_upper_branch_is_not_found_where_there_is_none(system):
    with pytest.raises(jg.ParameterError, match="branch = 'upper' at rpm = 9000.0"):
        tr.steady_start(system, jg.make_model("3dof"), RPM, "upper", kicks=(0.3,))


def test_fig15_upper_branch_drops_to_the_lower_branch():
    """Sec. 4, Fig. 15: at 6800 rpm, That = 0.3 the 3-DOF model has an impacting (mesh 1
    SSI) upper branch, found here by kicking the pinion; a reversal from it can settle
    on the regen side's no-impact lower branch, as in the paper. Which of the two regen
    branches is reached depends chaotically on t* (about half of the instants land on
    the lower one), so the reversal instant is scanned over one ripple period; every
    outcome must be one of the two coexisting motions."""
    s = tr.with_ripple(jg.paper_train("A", 200.0, damping="transient"), 0.3)
    m3 = jg.make_model("3dof")
    start = tr.steady_start(s, m3, 6800.0, "upper")
    assert start.motion == ("SSI", "NI") and start.kick > 0
    scan = tr.scan_reversal_phase(s, m3, 6800.0, (200.0, -200.0), 0.05, 0.65, start=start, phases=8,
                                  sample_rate_hz=5e4)
    for _, _, m in scan:
        assert m["motion_before"] == ["SSI", "NI"]
        assert m["motion_after"] in (["NI", "NI"], ["SSI", "NI"])
    _, _, m = scan[-1]
    assert m["motion_after"] == ["NI", "NI"]
    assert all(x is not None for x in m["settle_time_s"])
    assert m["xi_dominant_hz"] == pytest.approx(45.0, abs=1.5)


# ---- command line -------------------------------------------------------------------------
def _parser():
    from jaxgear.cli import app as cli
    from jaxgear.cli.transient import add_transient_command

    p = argparse.ArgumentParser()
    add_transient_command(p.add_subparsers(dest="command"), cli._common)
    return p


def test_cli_transient_json_and_out(capsys, tmp_path, fig13):
    args = _parser().parse_args(["transient", "--train", "A", "--torque", "200", "--regen-torque", "-200",
                                 "--ripple", "0", "--rpm", "9000", "--json", "--out", str(tmp_path)])
    assert args.damping == "transient"
    assert args.func(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == set(tr.JSON_KEYS)
    _, m = fig13
    assert d["drive_side_returns"] == m["drive_side_returns"]
    np.testing.assert_allclose(d["peak_force_ratio"], m["peak_force_ratio"], rtol=1e-9)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"transient.csv", "transient_displacements.png", "transient_forces.png",
            "transient_spectrograms.png"} <= names


def test_cli_regen_to_drive_builds():
    """--torque -200 looks the tables up at 200 N m and schedules -200 -> 200."""
    from jaxgear.cli import transient as ct

    args = _parser().parse_args(["transient", "--torque", "-200", "--regen-torque", "200", "--rpm", "9000",
                                 "--back", "0.3"])
    system, scen = ct._system_and_scenario(args)
    assert scen.torques == (-200.0, 200.0, -200.0) and scen.times == (0.05, 0.3)
    assert float(system.alpha) == 10.0


def test_unknown_figure():
    from jaxgear.cli.transient import run_transient_figure

    with pytest.raises(jg.ParameterError, match="fig99"):
        run_transient_figure("fig99")
