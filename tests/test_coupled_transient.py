"""Drive-regen transients on the coupled model (the general model: paper-on-bearings with
its driveline to the vehicle, docs/coupled.md): the torsional limit of the reversal, the
static bearing loads before it and the mirrored ones after it, and the command."""

import json

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis.coupled_static import coupled_static
from jaxgear.analysis.transient import reversal, run_transient, transient_metrics
from jaxgear.cli.app import main
from jaxgear.examples import example_toml
from jaxgear.io.config_files import parse_config
from test_coupled_paper import stiffer

RPM = 9000.0                    # paper Sec. 4: 200 -> -200 N m at 9000 rpm, no ripple
MODEL = jg.make_model("3dof")


def transient_damping(train):
    """The paper's Sec. 4 damping (alpha 10 1/s, beta 28e-7 s), as its 3-DOF runs use."""
    return eqx.tree_at(lambda t: (t.alpha, t.beta), train, (10.0, 28e-7))


@pytest.fixture(scope="module")
def clunk(tmp_path_factory):
    """``jaxgear transient --config paper-on-bearings.toml`` on the nominal train with its own
    (steady) damping, reversed at 20 ms, 80 ms record: (JSON, CSV columns, out folder)."""
    d = tmp_path_factory.mktemp("clunk")
    path = d / "pob.toml"
    path.write_text(example_toml("paper-on-bearings"))
    out = d / "out"
    args = ["transient", "--config", str(path), "--rpm", "9000", "--tstar", "0.02", "--duration", "0.08",
            "--settle", "0.02", "--json", "--out", str(out)]
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(args) == 0
    table = np.genfromtxt(out / "transient.csv", delimiter=",", names=True)
    return json.loads(buf.getvalue()), table, out


def test_the_driveline_holds_the_free_rotation():
    """The general model keeps the free rotation of the drive-mode model (held by the
    driveline spring) as a coordinate: one more, and no rigid motion left; its rows are the
    meshes, the driveline twist xi, then the bearings."""
    t = jg.example_train("paper-on-bearings")
    assert t.grounded_counts == (0, t.modal_count + 1)
    assert t.rigid_count == 1
    assert t.coordinate_names(True)[:3] == ("m1", "m2", "driveline")
    assert t.load_shaft == "driveline"


def test_the_stiff_trains_reversal_is_the_torsional_general_models():
    """With shafts and bearings 1e5 times stiffer the coupled general model keeps three
    coordinates (the shafts' rotations) and its reversal is the torsional 3-DOF model's
    (paper Sec. 4, Fig. 13 conditions): over the 20 ms after t*, through the separation and
    the impacts on both flanks, q1, q2 and xi agree within 5e-4 of their peaks (measured
    2.9e-7 at the tolerances 1e-10 used here; at the default 1e-8 the figure is the
    integrator's, amplified through the impacts, and moves with rounding: 6.8e-6 to 1.0e-3
    with the same modes in other bases; 7e-4 at 1e4, the compliance in series with the meshes
    going as 1/s), and the
    impact counts, double-sided cycles and arrival times are the same."""
    tol = dict(rtol=1e-10, atol=1e-10)
    ref = run_transient(jg.paper_train("A", 200.0, damping="transient"), MODEL, RPM,
                        reversal(200.0, -200.0, 0.01), 0.03, settle=0.01, **tol)
    stiff = transient_damping(stiffer(1e5))
    assert stiff.grounded_counts == (0, 3)
    got = run_transient(stiff, MODEL, RPM, reversal(200.0, -200.0, 0.01), 0.03, settle=0.01, **tol)
    a, b = got.history, ref.history
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-12)
    for j in range(3):
        err = np.max(np.abs(a.q[:, j] - b.q[:, j])) / np.max(np.abs(b.q[:, j]))
        assert err < 5e-4, (a.names[j], err)
    assert np.max(np.abs(a.force - b.force)) / np.max(np.abs(b.force)) < 5e-3
    ma, mb = transient_metrics(got), transient_metrics(ref)
    assert ma["impacts"] == mb["impacts"] and min(mb["impacts"]) > 0
    assert ma["drive_side_returns"] == mb["drive_side_returns"]
    np.testing.assert_allclose(ma["arrival_time_s"], mb["arrival_time_s"], atol=2e-5)


def test_before_the_reversal_the_bearings_carry_the_static_loads_and_after_it_their_mirror(clunk):
    """Before t* the run is the steady motion at 200 N m: each bearing's mean force equals
    the static load of the drive-mode model (coupled_static; the driveline spring takes the
    balanced torque instead of the [load] body) within 2e-4 of the largest (measured
    2.4e-5); the driveline carries the output torque Tbar r2 r4 / (r1 r3). Settled after the
    reversal to -200 N m (the mesh forces reversed, every law linear in contact) the means
    over 60-80 ms are the negatives of those loads within 5e-4 (measured 8.9e-5; 2.8e-3
    over 45-60 ms, still settling); the clunk in between overloads some bearing's radial
    force by more than 1.5 times its steady value (the command's JSON, from the CSV)."""
    d, table, _ = clunk
    train = jg.example_train("paper-on-bearings")
    names = [b.name for b in train.bearings]
    static = np.asarray(coupled_static(train).bearing_force)[:, :3]
    f = np.stack([np.stack([table[f"F_{b}_{x}_n"] for x in "xyz"], axis=1) for b in names], axis=1)
    t = table["t_s"]
    top = np.max(np.abs(static))
    steady = (t > 0.005) & (t < 0.02)
    before = f[steady].mean(axis=0)
    after = f[t > 0.06].mean(axis=0)
    assert np.max(np.abs(before - static)) < 2e-4 * top
    assert np.max(np.abs(after + static)) < 5e-4 * top
    r = [float(train.body(g).base_radius) for g in ("g1", "g2", "g3", "g4")]
    tout = 200.0 * r[1] * r[3] / (r[0] * r[2])
    tau = table["T_driveline_nm"]
    assert tau[steady].mean() == pytest.approx(tout, rel=1e-4)
    assert tau[t > 0.06].mean() == pytest.approx(-tout, rel=1e-3)
    radial0 = np.hypot(f[t < 0.02].mean(axis=0)[:, 0], f[t < 0.02].mean(axis=0)[:, 1])
    peak = np.max(np.hypot(f[t >= 0.02][:, :, 0], f[t >= 0.02][:, :, 1]), axis=0)
    np.testing.assert_allclose([d["bearing_radial_peak_ratio"][b] for b in names], peak / radial0, rtol=1e-6)
    assert max(peak / radial0) > 1.5
    np.testing.assert_allclose(d["bearing_force_before_n"]["output_a"], f[t < 0.02].mean(axis=0)[names.index("output_a")],
                               rtol=1e-6)


def test_the_transient_command_on_a_coupled_file(clunk, tmp_path, capsys):
    """``jaxgear transient --config paper-on-bearings.toml``: the metrics and each bearing's
    force before and its peaks after (JSON), the CSV with the bearings' forces and the
    bearing figure; a file without a driveline is refused naming the key to give."""
    d, table, out = clunk
    assert len(d["impacts"]) == 2 and min(d["impacts"]) > 0
    assert set(d["bearing_force_peak_n"]) == {b.name for b in jg.example_train("paper-on-bearings").bearings}
    assert all(len(v) == 3 for v in d["bearing_force_before_n"].values())
    assert (out / "transient_bearing_forces.png").stat().st_size > 0
    assert {"xi_rad", "T_driveline_nm", "F_output_a_x_n", "F_counter_b_z_n", "q1_m"} <= set(table.dtype.names)
    rotor = tmp_path / "rotor.toml"
    rotor.write_text(example_toml("two-shaft-rotor"))
    assert main(["transient", "--config", str(rotor), "--rpm", "3000"]) != 0
    assert "driveline_stiffness" in capsys.readouterr().err


def test_a_bad_driveline_is_refused_by_name():
    text = example_toml("paper-on-bearings")
    with pytest.raises(jg.ParameterError, match=r"load\.driveline_stiffness.*-1"):
        parse_config(text.replace("driveline_stiffness = 170016.76421539864", "driveline_stiffness = -1.0"))
    with pytest.raises(jg.ParameterError, match="driveline_stifness"):
        parse_config(text.replace("driveline_stiffness =", "driveline_stifness ="))
