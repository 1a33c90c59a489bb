"""The paper's train A on shafts and bearings (jaxgear/examples/paper-on-bearings.toml):
its torsional limit, a helical countershaft's thrusts, the bearing forces over speed and
their gradients (docs/coupled.md)."""

import json
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis.coupled_response import coupled_linear_response
from jaxgear.cli.app import main
from jaxgear.examples import example_toml
from jaxgear.io.config_files import parse_config
from jaxgear.model.coupled.paths import get_coupled, set_coupled

TEXT = example_toml("paper-on-bearings")
EXAMPLE = pathlib.Path(__file__).resolve().parent.parent / "jaxgear" / "examples" / "paper-on-bearings.toml"


def stiffer(scale, ripple=0.0):
    """paper-on-bearings with E, G and every bearing stiffness times ``scale``."""
    t = TEXT.replace("young = 2.11e11", f"young = {2.11e11 * scale!r}")
    t = t.replace("shear = 8.12e10", f"shear = {8.12e10 * scale!r}")
    for key, value in (("kxx", 1.5e9), ("kyy", 1.5e9), ("kzz", 1.0e9)):
        t = t.replace(f"{key} = {value:.1e}".replace("e+0", "e"), f"{key} = {value * scale!r}")
    return parse_config(t.replace("ripple = [0.0]", f"ripple = [{ripple}]"))


@pytest.fixture(scope="module")
def paper():
    return jg.paper_train("A", 200.0)


def test_the_stiffening_really_stiffens():
    t = stiffer(1e4)
    b = {x.name: x for x in t.bearings}["counter_a"]
    assert float(b.stiffness[0, 0]) == pytest.approx(1.5e13) and float(b.stiffness[2, 2]) == pytest.approx(1e13)
    assert float(t.rotors[0].material.young) == pytest.approx(2.11e15)


def test_stiff_shafts_and_bearings_give_the_torsional_modes(paper):
    """With shafts and bearings s times stiffer the two lowest modes tend to the
    drive-mode torsional model's (1469.9 and 1927.0 Hz) as 1/s, the compliance in series
    with the meshes: 2e-4 and 4e-4 at s = 1e4, ten times less at 1e5 (the nominal model,
    whose shafts twist and whose bearings yield, sits 54-62 % lower)."""
    ref = np.asarray(jg.modes(paper).frequencies_hz)
    err = {}
    for s in (1e4, 1e5):
        f = np.asarray(jg.coupled_modes(stiffer(s)).frequencies_hz)[:2]
        err[s] = np.abs(f - ref) / ref
        md = jg.coupled_modes(stiffer(s))
        assert md.kinds[:2] == ("torsional", "torsional")
    assert np.all(err[1e4] < 4e-4)
    assert np.all(err[1e5] < 4e-5)
    np.testing.assert_allclose(err[1e4] / err[1e5], 10.0, rtol=0.05)      # the 1/s law
    nominal = np.asarray(jg.coupled_modes(stiffer(1.0)).frequencies_hz)[:2]
    assert np.all(nominal < 0.5 * ref)


def test_stiff_shafts_and_bearings_give_the_torsional_linear_response(paper):
    """The linear response with the ripple of Fig. 2 (0.3 at order 12) and the TE tables:
    the mesh deflection rms over 4000-20000 rpm equals the torsional model's
    (jaxgear.linear_sweep, drive mode) within 1e-4 of its peak at s = 1e6, converging as
    1/s (1e-3 at 1e5)."""
    import equinox as eqx

    rpm = np.linspace(4000.0, 20000.0, 41)
    ref_system = eqx.tree_at(lambda s: s.motor.ripple, paper, jnp.asarray([0.3]))
    ref = np.asarray(jg.linear_sweep(ref_system, rpm, 2))[:, :2]
    err = {}
    for s in (1e5, 1e6):
        q = np.asarray(coupled_linear_response(stiffer(s, ripple=0.3), rpm).mesh_rms())
        err[s] = np.max(np.abs(q - ref) / ref.max(axis=0))
    assert err[1e6] < 1e-4
    assert err[1e5] / err[1e6] == pytest.approx(10.0, rel=0.1)


def test_the_countershafts_thrusts_oppose_by_hand():
    """The static thrusts: mesh 1 pushes the countershaft by F1 tan(beta_b) and mesh 2 by
    F2 tan(beta_b) the other way (g2 and g3 both left-handed), with F1 = T / r_b1 and
    F2 = F1 r_b2 / r_b3 (torque balance of the countershaft); the input and output shafts
    carry one thrust each."""
    t = parse_config(TEXT)
    s = jg.coupled_static(t)
    r = {g.name: float(g.base_radius) for g in t.bodies if hasattr(g, "teeth")}
    beta = float(t.meshes[0].helix_angle)
    f1 = 200.0 / r["g1"]
    f2 = f1 * r["g2"] / r["g3"]
    np.testing.assert_allclose(np.asarray(s.mesh_force), [f1, f2], rtol=1e-9)
    axial = {}
    for name, force in zip(s.bearings, np.asarray(s.bearing_force)):
        shaft = name.split("_")[0]
        axial[shaft] = axial.get(shaft, 0.0) + force[2]
    assert abs(axial["input"]) == pytest.approx(f1 * np.tan(beta), rel=1e-8)
    assert abs(axial["output"]) == pytest.approx(f2 * np.tan(beta), rel=1e-8)
    assert abs(axial["counter"]) == pytest.approx((f2 - f1) * np.tan(beta), rel=1e-8)


def _band_objective(train, rpm):
    """Mean square radial force of bearing counter_b over a speed band (N^2): smooth."""
    power = coupled_linear_response(train, rpm).bearing_force_power()
    i = [b.name for b in train.bearings].index("counter_b")
    return jnp.mean(power[:, i, 0] + power[:, i, 1])


def test_the_bearing_force_gradient_is_exact():
    """d(objective)/d(bearing stiffness) and d/d(shaft diameter), by reverse-mode AD
    through the assembly, the mesh geometry and the complex solves, against central
    differences: 1e-5 relative."""
    train = stiffer(1.0, ripple=0.3)
    rpm = jnp.linspace(7000.0, 8500.0, 7)
    names = ("bearing.counter_b.kradial", "rotor.counter.outer_diameter")
    x0 = jnp.stack([get_coupled(train, n) for n in names])
    scale = x0

    def objective(u):
        t = train
        for n, v in zip(names, u * scale):
            t = set_coupled(t, n, v)
        return _band_objective(t, rpm)

    u0 = jnp.ones(2)
    value, grad = jax.value_and_grad(objective)(u0)
    assert np.isfinite(float(value)) and float(value) > 0
    for k in range(2):
        h = 1e-4
        e = jnp.zeros(2).at[k].set(h)
        fd = (objective(u0 + e) - objective(u0 - e)) / (2 * h)
        assert float(grad[k]) == pytest.approx(float(fd), rel=1e-5), names[k]
        assert abs(float(grad[k])) > 1e-3 * float(value)            # the design moves it


def test_sweep_json_carries_the_bearing_forces_and_names_the_peaks(capsys):
    """`jaxgear sweep --method linear --config paper-on-bearings.toml --json`: every bearing's
    rms per direction per speed, and every peak inside the range at a harmonic whose
    frequency order rpm / 60 meets a coupled mode at that speed (within 3 %: the damped
    resonance sits near the undamped mode, and the grid's 200 rpm are 1-2.5 % here)."""
    code = main(["sweep", "--method", "linear", "--config", str(EXAMPLE), "--ripple", "0.3",
                 "--rpm", "4000:20000:200", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    names = [b for b in d["bearings"]]
    assert set(d["bearing_force_rms_n"]) == set(names) and len(names) == 6
    for b in names:
        xyz = np.asarray(d["bearing_force_rms_n"][b])
        assert xyz.shape == (3, len(d["rpm"])) and np.all(np.isfinite(xyz))
    inside = [p for p in d["peaks"] if not p["at_range_end"]]
    assert len(inside) >= 6
    for p in inside:
        assert abs(p["frequency_hz"] - p["mode_hz"]) / p["mode_hz"] < 0.03, p


def _with_cutoff(train, hz):
    return jg.CoupledTrain(train.rotors, train.bodies, train.bearings, train.meshes, train.motor,
                           train.motor_body, train.load_body, train.alpha, train.beta, train.name,
                           modal_cutoff_hz=hz, driveline_stiffness=train.driveline_stiffness)


def test_the_nonlinear_sweep_of_the_stiff_train_is_the_torsional_one(paper):
    """Fig. 2's band 6000-9000 rpm, up and down (the down sweep separates mesh 1 over
    6250-7500 rpm): with shafts and bearings 1e4 times stiffer every elastic mode of the
    structure lies above the 20 kHz cutoff, the time integration keeps the shafts' relative
    rotations alone (two coordinates) and the sweep is the torsional model's to rounding."""
    import equinox as eqx

    from jaxgear.model.equations import make_model

    t = stiffer(1e4, ripple=0.3)
    assert t.modal_count == 2
    model = make_model("nti")
    rpm = np.arange(6000.0, 9001.0, 250.0)
    ref = jg.sweep_continuation(eqx.tree_at(lambda s: s.motor.ripple, paper, jnp.asarray([0.3])), model, rpm)
    got = jg.sweep_continuation(t, model, rpm)
    assert np.max(ref.branches["down"].separated_fraction[:, 0]) > 0.3        # the jump is in the band
    for lab in ("up", "down"):
        a, b = got.branches[lab].rms[:, :2], ref.branches[lab].rms[:, :2]
        assert np.max(np.abs(a - b) / b.max(axis=0)) < 1e-6, lab
        np.testing.assert_array_equal(got.branches[lab].motion, ref.branches[lab].motion)


def test_the_modal_form_carries_the_elastic_modes_and_the_gyroscopic_term():
    """The nominal paper-on-bearings, nonlinear NTI sweep (its meshes stay in contact at
    6000-8000 rpm) against the full linear response (every DOF, gyroscopic at speed): mesh
    deflection rms and bearing forces within 2 % at the default 20 kHz cutoff (measured
    at 6000, 7000, 8000 rpm: 0.9 % and 1.3 %; 13 % and 30 % at 10 kHz, 0.2 % and 0.3 % at
    40 kHz). Without the gyroscopic term the countershaft's y force at 6000 rpm would be
    29 % off."""
    from jaxgear.model.equations import make_model

    t = stiffer(1.0, ripple=0.3)
    assert t.modal_cutoff_hz == 20000.0 and t.modal_count > 30
    rpm = np.array([6000.0, 7000.0])
    got = jg.sweep_continuation(t, make_model("nti"), rpm, direction="up").branches["up"]
    assert np.all(got.separated_fraction == 0)
    lin = coupled_linear_response(t, rpm)
    np.testing.assert_allclose(got.rms[:, :2], np.asarray(lin.mesh_rms()), rtol=2e-2)
    f = got.rms[:, t.bearing_rows()].reshape(rpm.size, -1, 3)
    want = np.asarray(lin.bearing_force_rms())
    big = want > 0.05 * want.max()
    np.testing.assert_allclose(f[big], want[big], rtol=2e-2)


def test_the_nonlinear_sweep_command_gives_every_bearings_force_up_and_down(capsys, tmp_path):
    """`jaxgear sweep --config FILE --json` on a coupled file: bearing_force_rms_n per
    bearing, [x, y, z] per speed, for up and down (the stiff variant: fast). Its two modal
    coordinates carry no bearing load: the forces are the left-out modes' quasi-static
    part (mode acceleration), equal to the full linear response's within 1 % (measured
    0.4 %; the meshes stay in contact at these speeds)."""
    text = TEXT.replace("young = 2.11e11", f"young = {2.11e15!r}").replace("shear = 8.12e10", f"shear = {8.12e14!r}")
    for key, value in (("kxx", 1.5e9), ("kyy", 1.5e9), ("kzz", 1.0e9)):
        text = text.replace(f"{key} = {value:.1e}".replace("e+0", "e"), f"{key} = {value * 1e4!r}")
    path = tmp_path / "stiff.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["sweep", "--config", str(path), "--ripple", "0.3", "--rpm", "6000:7000:500", "--json",
                 "--out", str(out)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    # sweep.csv: the same bearing forces, a column per branch, bearing and direction
    table = np.genfromtxt(out / "sweep.csv", delimiter=",", names=True)
    np.testing.assert_allclose(table["rpm"], d["rpm"])
    np.testing.assert_allclose(table["down_output_a_y_rms_n"], d["down"]["bearing_force_rms_n"]["output_a"][1], rtol=1e-9)
    np.testing.assert_allclose(table["up_counter_a_z_mean_n"], d["up"]["bearing_force_mean_n"]["counter_a"][2], rtol=1e-9)
    assert (out / "bearing_forces.png").stat().st_size > 10_000
    beta, alpha = np.deg2rad(26.67379185335806), np.deg2rad(25.0)
    for lab in ("up", "down"):
        comps = d[lab]["mesh_force_components"]["m1"]
        f_rms = np.asarray(d[lab]["force_rms_n"][0])
        np.testing.assert_allclose(comps["axial"]["rms"], f_rms * np.tan(beta), rtol=1e-6)
        np.testing.assert_allclose(comps["radial"]["mean"], np.asarray(comps["tangential"]["mean"]) * np.tan(alpha),
                                   rtol=1e-9)
        assert {p["bearing"] for p in d["bearing_force_peaks"] if p["branch"] == lab} == set(d["bearings"])
        forces = d[lab]["bearing_force_rms_n"]
        assert sorted(forces) == sorted(d["bearings"]) and len(forces) == 6
        for xyz in forces.values():
            assert np.asarray(xyz).shape == (3, 3) and np.all(np.isfinite(xyz))
        # the radial loads of a shaft's two bearings balance its meshes' dynamic forces:
        # at least one bearing of each shaft carries a dynamic load
        assert all(np.max(np.hypot(*np.asarray(forces[b])[:2])) > 1.0 for b in ("input_a", "counter_a", "output_a"))
    lin = coupled_linear_response(parse_config(text.replace("ripple = [0.0]", "ripple = [0.3]")),
                                  np.array([6000.0, 6500.0, 7000.0]))
    want = np.asarray(lin.bearing_force_rms())
    got = np.stack([np.asarray(d["up"]["bearing_force_rms_n"][b]).T for b in d["bearings"]], axis=1)
    big = want > 0.05 * want.max()
    np.testing.assert_allclose(got[big], want[big], rtol=1e-2)


def test_what_does_not_run_on_a_coupled_train_says_so():
    """The analyses not built for the coupled model refuse it by name at their entrance
    instead of returning a wrong answer; the torsional modes point to coupled_modes; a
    transient on a train without a driveline names the key to give."""
    t = jg.example_train("two-shaft-rotor")
    for call, what in ((lambda: jg.modes(t), "coupled_modes"),
                       (lambda: jg.run_transient(t, jg.make_model("3dof"), 5000.0, None, 0.01), "driveline_stiffness"),
                       (lambda: jg.linear_sweep(t, np.array([5000.0])), "coupled_linear_response"),
                       (lambda: jg.campbell(t, 1000.0, 2000.0), "coupled_campbell")):
        with pytest.raises(jg.ParameterError, match=what):
            call()


def test_a_peak_is_named_by_the_crossing_behind_it():
    """nearest_crossing: at the speed where the ripple order (12) times rpm / 60 equals a
    coupled mode's frequency, the pair found is that order and that mode, to the speed's
    rounding."""
    from jaxgear.analysis.coupled_campbell import nearest_crossing

    t = stiffer(1.0, ripple=0.3)
    f = np.asarray(jg.coupled_modes(t).frequencies_hz)
    k = int(np.argmin(np.abs(f - 1500.0)))          # a mode near 1.5 kHz
    rpm = f[k] * 60.0 / 12.0
    for _ in range(3):                              # the crossing speed: the mode moves with speed (gyroscopic)
        rpm = float(np.asarray(jg.coupled_modes(t, rpm).frequencies_hz)[k]) * 60.0 / 12.0
    near = nearest_crossing(t, rpm)
    assert near["source"] == "ripple" and near["order"] == 12.0
    assert near["mode"] == k + 1 and near["mismatch"] < 1e-6


def test_a_design_study_batch_of_a_coupled_train_equals_its_single_sweeps():
    """A design study of a coupled train (`jaxgear study`, [base] paper-on-bearings): a batch
    of 8 designs in a bearing stiffness and a shaft diameter, each design's modal form built
    on its own and the sweeps vmapped (a vmap over the building deadlocked XLA's CPU pool at
    8 designs and more: jaxgear.study.batch._coupled_batch). Every row of a design, mesh
    deflections and bearing forces, up and down, equals that design's own
    sweep_continuation to 1e-10 of the row's largest value."""
    from jaxgear.study.batch import sweep_batch
    from jaxgear.study.spec import parse_spec

    raw = {"base": {"example": "paper-on-bearings"},
           "vary": {"bearing.output_a.kradial": {"dist": "uniform", "low": 1.0e9, "high": 2.0e9},
                    "rotor.output.outer_diameter": {"dist": "uniform", "low": 0.05, "high": 0.06}},
           "sampling": {"method": "lhs", "samples": 8},
           "analysis": {"kind": "sweep", "rpm": "9500:10000:500", "ripple": 0.3}}
    spec = parse_spec(raw)
    assert spec.base.name == "paper-on-bearings"
    values = np.column_stack([np.linspace(1.0e9, 2.0e9, 8), np.linspace(0.05, 0.06, 8)])
    model = jg.make_model("nti", "exact")
    windows = jg.choose_windows(spec.base, spec.rpm)
    out = sweep_batch(spec.base, model, spec.names, values, spec.rpm, windows)
    assert out["rms"].shape == (8, 2, 2, len(spec.base.coordinate_names()))
    for i in (2, 7):
        design = jg.set_coupled(jg.set_coupled(spec.base, spec.names[0], values[i, 0]), spec.names[1], values[i, 1])
        res = jg.sweep_continuation(design, model, spec.rpm, windows=windows)
        for j, d in enumerate(("up", "down")):
            ref = np.asarray(res[d].rms)
            scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
            assert np.max(np.abs(out["rms"][i, j] - ref) / scale) < 1e-10, (i, d)
    assert not np.allclose(out["rms"][0], out["rms"][7])          # the designs differ


def test_the_modal_basis_follows_its_modes_through_a_crossing():
    """Output_a's radial stiffness from 1.48e9 to 1.45e9 N/m moves an x/y pair of the output
    shaft past one of another shaft (about 1695 Hz): ordered by frequency alone, the two
    pairs swapped places there and a continuation in the stiffness stalled. Ordered by
    block (shaft and plane), then frequency, every coordinate of one step keeps its mode
    at the next: Phi(p)^T M Phi(p + dp) stays the identity to 1e-3 through the crossing."""
    from jaxgear.model.coupled.form import modal_basis, structure_stiffness

    base = jg.example_train("paper-on-bearings")
    values = np.linspace(1.48e9, 1.45e9, 7)
    bases = []
    for v in values:
        t = jg.set_coupled(base, "bearing.output_a.kradial", v)
        w2, phi = modal_basis(t)
        bases.append((np.asarray(w2), np.asarray(phi), np.asarray(structure_stiffness(t)[0])))
    order = [np.argsort(w2, kind="stable") for w2, _, _ in bases]
    assert any(not np.array_equal(order[0], o) for o in order[1:])     # the frequencies do cross
    for (_, a, m), (_, b, _) in zip(bases[:-1], bases[1:]):
        overlap = a.T @ m @ b
        assert np.max(np.abs(overlap - np.eye(overlap.shape[0]))) < 1e-3
