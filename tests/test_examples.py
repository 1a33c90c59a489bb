"""The graph examples and the paper's train in graph form, through every analysis.

The paper's train built by hand as a graph, from the paper's tables (Table 1 geometry,
Table 2 excitations, the inertias and damping of Sec. 2.2) with ``jg.GearTrain``,
``jg.Body``, ``jg.Shaft`` and ``jg.Mesh``, must give the Drivetrain preset's results (the
same vector field, built by another path: nothing of the preset or of ``paper_graph`` goes
into it but the driveline stiffness, which the preset solves from fd = 45 Hz); the
compliant countershaft must tend to the paper's rigid one as its shaft stiffens; the
three-stage, compliant-countershaft and planetary-ring-support examples run modes, a
sweep, a transient and a sensitivity from their files (the last one's modes against
Lin & Parker in tests/test_housing.py).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import jaxgear as jg
from jaxgear import config as cfg
from jaxgear.analysis import sensitivity as sens
from jaxgear.cli import main
from jaxgear.examples import example_train

# ---- the paper's train written out by hand (Donmez & Kahraman 2024) -----------------------
#: Table 1: teeth of g1..g4, transverse module (mm), transverse pressure angle (deg), total
#: backlash of meshes 1 and 2 (mm). The inertias (kg m^2) and Rayleigh damping of Sec. 2.2
#: (steady: alpha 1/s, beta s) and Sec. 4 (transient).
TEETH = (20, 82, 33, 81)
MODULE_MM = (3.175, 3.175, 3.0, 3.0)
PRESSURE_ANGLE_DEG = 25.0
TOTAL_BACKLASH_MM = (0.338, 0.240)
INERTIA = {"g1": 0.012, "g23": 0.129, "g4": 0.1}
DAMPING = {"steady": (479.0, 1.4e-7), "transient": (10.0, 28e-7)}
#: Table 2, T = 200 N m, per mesh: kbar, kappa (N/um), phi (rad), dbar, delta (um), psi (rad); eps = 0.
TABLE2_200NM = (
    dict(kbar=668, kappa=(12.89, 1.19, 2.84), phi=(0.24, -0.14, 0.77),
         dbar=10.41, delta=(0.20, 0.02, 0.04), psi=(-2.90, 3.04, -2.37)),
    dict(kbar=831, kappa=(11.43, 4.74, 1.79), phi=(-1.55, -1.33, -0.91),
         dbar=21.98, delta=(0.30, 0.13, 0.05), psi=(1.59, 1.81, 2.22)),
)


def paper_train_by_hand(kt, *, torque=200.0, ripple=0.0, ze=12.0, damping="steady") -> jg.GearTrain:
    """The paper's train as a graph, from the tables above (docs/model.md 1, 4, 7): bodies g1,
    g23, g4; meshes m1 = g1-g23 and m2 = g23-g4 with base radii r_i = m_t Z_i cos(alpha_t) / 2
    and the half backlash; the driveline shaft g4-ground of stiffness ``kt`` (N m/rad); the
    motor on g1, the balanced load on g4. Mesh loads Fbar_1 = T / r1, Fbar_2 = T r2 / (r1 r3)."""
    alpha_t = math.radians(PRESSURE_ANGLE_DEG)
    r = [m * 1e-3 * z * math.cos(alpha_t) / 2 for m, z in zip(MODULE_MM, TEETH)]
    loads = (torque / r[0], torque * r[1] / (r[0] * r[2]))
    ex = [jg.MeshExcitation(kbar=d["kbar"] * 1e6, kappa=np.array(d["kappa"]) * 1e6, phi=np.array(d["phi"]),
                            dbar=d["dbar"] * 1e-6, delta=np.array(d["delta"]) * 1e-6, psi=np.array(d["psi"]),
                            upsilon=np.zeros(3), theta=np.zeros(3), load=f)
          for d, f in zip(TABLE2_200NM, loads)]
    bodies = [jg.Body(name, inertia) for name, inertia in INERTIA.items()]
    meshes = [jg.Mesh("m1", ("g1", "g23"), TEETH[0:2], np.array(r[0:2]), TOTAL_BACKLASH_MM[0] * 1e-3 / 2, ex[0]),
              jg.Mesh("m2", ("g23", "g4"), TEETH[2:4], np.array(r[2:4]), TOTAL_BACKLASH_MM[1] * 1e-3 / 2, ex[1])]
    shafts = [jg.Shaft("driveline", ("g4", jg.GROUND), kt)]
    alpha, beta = DAMPING[damping]
    return jg.GearTrain(bodies, meshes, shafts, jg.Motor(torque=torque, ripple=ripple, ze=ze), "g1", "g4",
                        alpha, beta, name="the paper's train, by hand")


def test_the_hand_built_train_is_the_papers():
    """The builder's own numbers against the paper's: base radii (docs/model.md 1: 28.775,
    117.979, 44.862, 110.116 mm), mesh orders Z1 and Z1 Z3 / Z2 (the 10.06:1 ratio), and the
    static deflections kbar dbar = Fbar of Table 2 (Eq. 9: 668 x 10.41 = 6954 N)."""
    s = jg.paper_train("A", 200.0)
    g = paper_train_by_hand(float(s.kt))
    radii = np.concatenate([np.asarray(m.base_radius) for m in g.meshes]) * 1e3
    np.testing.assert_allclose(radii, [28.775, 117.979, 44.862, 110.116], atol=1e-3)
    np.testing.assert_allclose(g.mesh_orders, [20.0, 20 * 33 / 82], rtol=1e-12)
    assert abs(g.speed_ratio("g4")) == pytest.approx((20 / 82) * (33 / 81), rel=1e-12)
    assert 1 / abs(g.speed_ratio("g4")) == pytest.approx(10.06, abs=0.005)
    np.testing.assert_allclose(np.asarray(g.mean_mesh_forces()), np.asarray(g.kbar * g.dbar), rtol=0.005)


@pytest.fixture(scope="module")
def paper_pair():
    """(Drivetrain preset, the same train built by hand) at That = 0.3, Ze = 12."""
    s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    g = paper_train_by_hand(float(s.kt), ripple=0.3, ze=12.0)
    assert isinstance(g, jg.GearTrain)
    return s, g


def test_paper_graph_by_hand_gives_the_same_sweep(paper_pair):
    s, g = paper_pair
    rpm = np.array([6000.0, 6500.0, 7000.0, 7100.0])
    m = jg.make_model("nti")
    a = jg.sweep_continuation(s, m, rpm)
    b = jg.sweep_continuation(g, m, rpm)
    for lab in ("up", "down"):
        np.testing.assert_allclose(b[lab].rms, a[lab].rms, rtol=1e-9)
        np.testing.assert_array_equal(b[lab].motion, a[lab].motion)
    # the file route (paper_graph_toml, read back) lands on the same numbers
    f = cfg.parse_config(cfg.paper_graph_toml("A", 200.0), "paper graph")
    assert [m.name for m in f.meshes] == [m.name for m in g.meshes]
    np.testing.assert_allclose(np.asarray(f.kbar), np.asarray(g.kbar), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(f.inertias()), np.asarray(g.inertias()), rtol=1e-12)


def test_paper_graph_by_hand_gives_the_same_sensitivity(paper_pair):
    s, g = paper_pair
    obj = sens.make_objective("rms", s, rpm=[6500.0])
    names = {"I1": "body.g1.inertia", "I23": "body.g23.inertia", "k1": "mesh.m1.kbar"}
    va, ga = sens.value_and_gradient(obj, s, list(names))
    obj_g = sens.make_objective("rms", g, rpm=[6500.0])
    vb, gb = sens.value_and_gradient(obj_g, g, list(names.values()))
    assert vb == pytest.approx(va, rel=1e-9)
    for short, dotted in names.items():
        assert gb[dotted] == pytest.approx(ga[short], rel=1e-7)


def test_paper_graph_by_hand_gives_the_same_transient():
    s = jg.paper_train("A", 200.0, damping="transient")
    g = paper_train_by_hand(float(s.kt), damping="transient")
    m = jg.make_model("3dof")
    scen = jg.reversal(200.0, -200.0, 0.02)
    y0 = jg.static_equilibrium(m, s)
    a = jg.transient_metrics(jg.run_transient(s, m, 9000.0, scen, 0.06, start=y0))
    b = jg.transient_metrics(jg.run_transient(g, m, 9000.0, scen, 0.06, start=y0))
    assert b["impacts"] == a["impacts"]
    assert b["drive_side_returns"] == a["drive_side_returns"]
    # the radii and backlash computed here may differ from the preset's in the last bit: one ulp
    # moves the adaptive steps through the impacts, and the peaks by about 1e-6
    np.testing.assert_allclose(b["peak_force_ratio"], a["peak_force_ratio"], rtol=1e-4)


def test_compliant_countershaft_tends_to_the_rigid_one():
    """As the shaft between g2 and g3 stiffens, the gear modes tend to the paper's (rigid I23)."""
    cc = example_train("compliant-countershaft")
    rigid = np.asarray(jg.modes(jg.paper_train("A", 200.0)).frequencies_hz)
    assert float(np.asarray(cc.inertias()[1] + cc.inertias()[2])) == pytest.approx(0.129)
    errs = []
    for k in (1e8, 1e10, 1e12):
        stiff = jg.model.paths.set_value(cc, "shaft.countershaft.stiffness", k)
        f = np.asarray(jg.modes(stiff).frequencies_hz)
        assert f.shape == (3,)
        errs.append(np.max(np.abs(f[:2] - rigid) / rigid))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5


@pytest.mark.parametrize("name", ["three-stage", "compliant-countershaft"])
def test_examples_run_every_analysis_from_their_files(tmp_path, capsys, name):
    path = tmp_path / f"{name}.toml"
    assert main(["config", "--example", name]) == 0
    path.write_text(capsys.readouterr().out)
    train = cfg.read_config(path)
    n_mesh = len(train.meshes)

    def run(*argv):
        code = main(list(argv) + ["--config", str(path), "--json"])
        out = capsys.readouterr().out
        assert code == 0, out
        return json.loads(out)

    modes = run("modes")
    assert len(modes["bodies"]) == len(train.bodies)
    sweep = run("sweep", "--ripple", "0.2", "--rpm", "6000:6400:200")
    assert len(sweep["up"]["rms_um"]) == n_mesh
    assert all(np.all(np.isfinite(v)) for v in sweep["up"]["rms_um"])
    tr = run("transient", "--rpm", "6000", "--tstar", "0.02", "--duration", "0.05", "--settle", "0.02")
    assert len(tr["impacts"]) == n_mesh
    body = train.body_names[0]
    sv = run("sensitivity", "--ripple", "0.2", "--rpm", "6000", "--objective", "rms",
             "--wrt", f"body.{body}.inertia,mesh.m1.kbar")
    assert set(sv["gradient"]) == {f"body.{body}.inertia", "mesh.m1.kbar"}
    assert all(np.isfinite(v) for v in sv["gradient"].values())


def test_ring_support_example_runs_every_analysis_from_its_file(tmp_path, capsys):
    """planetary-ring-support (its ring a body on a torsional support to the housing) from
    its file: modes with the support among the coordinates, a sweep and a transient over its
    six meshes, and a sensitivity to the support's stiffness whose gradient matches central
    differences (``--check-fd``): the support acts on the vibration."""
    name = "planetary-ring-support"
    path = tmp_path / f"{name}.toml"
    assert main(["config", "--example", name]) == 0
    path.write_text(capsys.readouterr().out)

    def run(*argv):
        code = main(list(argv) + ["--config", str(path), "--json"])
        out = capsys.readouterr().out
        assert code == 0, out
        return json.loads(out)

    modes = run("modes")
    assert "ring" in modes["bodies"] and "ring_support" in modes["coordinates"]
    sweep = run("sweep", "--ripple", "0.2", "--rpm", "1500:1700:200")
    assert len(sweep["up"]["rms_um"]) == 6
    assert all(np.all(np.isfinite(v)) for v in sweep["up"]["rms_um"])
    tr = run("transient", "--rpm", "1500", "--tstar", "0.02", "--duration", "0.05", "--settle", "0.02")
    assert len(tr["impacts"]) == 6
    sv = run("sensitivity", "--ripple", "0.2", "--rpm", "1500", "--objective", "rms",
             "--wrt", "shaft.ring_support.stiffness", "--check-fd")
    assert sv["gradient"]["shaft.ring_support.stiffness"] != 0.0
    assert sv["fd_relative_difference"]["shaft.ring_support.stiffness"] < 1e-5
