"""The graph examples and the paper's train in graph form, through every analysis.

The paper's train read from its graph file must give today's results (the same vector
field, built by another path); the compliant countershaft must tend to the paper's
rigid one as its shaft stiffens; the three-stage and compliant-countershaft examples
run modes, a sweep, a transient and a sensitivity from their files.
"""

from __future__ import annotations

import json

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import config as cfg
from jaxgear.analysis import sensitivity as sens
from jaxgear.cli import main
from jaxgear.examples import example_train


@pytest.fixture(scope="module")
def paper_pair():
    """(Drivetrain, the same train read back from its graph TOML) at That = 0.3, Ze = 12."""
    s = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    g = cfg.parse_config(cfg.paper_graph_toml("A", 200.0), "paper graph")
    g = eqx.tree_at(lambda t: (t.motor.ripple, t.motor.ze), g, (s.motor.ripple, s.motor.ze))
    assert isinstance(g, jg.GearTrain)
    return s, g


def test_paper_graph_file_gives_the_same_sweep(paper_pair):
    s, g = paper_pair
    rpm = np.array([6000.0, 6500.0, 7000.0, 7100.0])
    m = jg.make_model("nti")
    a = jg.sweep_continuation(s, m, rpm)
    b = jg.sweep_continuation(g, m, rpm)
    for lab in ("up", "down"):
        np.testing.assert_allclose(b[lab].rms, a[lab].rms, rtol=1e-9)
        np.testing.assert_array_equal(b[lab].motion, a[lab].motion)


def test_paper_graph_file_gives_the_same_sensitivity(paper_pair):
    s, g = paper_pair
    obj = sens.make_objective("rms", s, rpm=[6500.0])
    names = {"I1": "body.g1.inertia", "I23": "body.g23.inertia", "k1": "mesh.m1.kbar"}
    va, ga = sens.value_and_gradient(obj, s, list(names))
    obj_g = sens.make_objective("rms", g, rpm=[6500.0])
    vb, gb = sens.value_and_gradient(obj_g, g, list(names.values()))
    assert vb == pytest.approx(va, rel=1e-9)
    for short, dotted in names.items():
        assert gb[dotted] == pytest.approx(ga[short], rel=1e-7)


def test_paper_graph_file_gives_the_same_transient():
    s = jg.paper_train("A", 200.0, damping="transient")
    g = cfg.parse_config(cfg.paper_graph_toml("A", 200.0, damping="transient"), "paper graph")
    m = jg.make_model("3dof")
    scen = jg.reversal(200.0, -200.0, 0.02)
    y0 = jg.static_equilibrium(m, s)
    a = jg.transient_metrics(jg.run_transient(s, m, 9000.0, scen, 0.06, start=y0))
    b = jg.transient_metrics(jg.run_transient(g, m, 9000.0, scen, 0.06, start=y0))
    assert b["impacts"] == a["impacts"]
    assert b["drive_side_returns"] == a["drive_side_returns"]
    # the file holds b1 = 0.000169 m where the preset computes 0.338e-3 / 2 = 0.00016900000000000002:
    # one ulp of backlash moves the adaptive steps through the impacts, and the peaks by 2e-6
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
