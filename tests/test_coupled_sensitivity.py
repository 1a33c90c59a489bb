"""`jaxgear sensitivity` on a coupled train: the exact gradient of the linear response's
band-mean bearing force (N^2) with respect to named bearing stiffnesses, shaft diameters
and element lengths (the names of --set), against central differences (--check-fd), and
the refusals that keep the torsional and coupled objectives apart."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis.coupled_sensitivity import bearing_force_objective, coupled_unit
from jaxgear.cli.app import main

EXAMPLE = pathlib.Path(__file__).resolve().parent.parent / "jaxgear" / "examples" / "paper-on-bearings.toml"
WRT = "bearing.output_a.kradial,rotor.output.outer_diameter,rotor.output.length.1"
BASE = ["sensitivity", "--config", str(EXAMPLE), "--ripple", "0.3", "--rpm", "9000:10500:500",
        "--objective", "bearing-force"]


def test_the_gradient_matches_central_differences(capsys):
    """AD against central differences within 1e-5 for a bearing stiffness, a shaft diameter
    and an element length; J is the band mean of output_a's radial mean-square force from
    the linear response, and the elasticities are p / J dJ/dp."""
    code = main(BASE + ["--bearing", "output_a", "--wrt", WRT, "--check-fd", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    names = WRT.split(",")
    assert list(d["gradient"]) == names and d["unit"] == "N^2"
    assert d["parameter_units"] == {n: "N/m" if "kradial" in n else "m" for n in names}
    for n in names:
        assert d["fd_difference_kind"][n] == "rel" and d["fd_relative_difference"][n] < 1e-5, n
        assert d["elasticity"][n] == pytest.approx(d["values"][n] * d["gradient"][n] / d["objective"], rel=1e-12)
    train = jg.set_coupled(jg.example_train("paper-on-bearings"), "ripple", 0.3)
    rpm = np.arange(9000.0, 10501.0, 500.0)
    p = np.asarray(jg.coupled_linear_response(train, rpm).bearing_force_power())
    i = [b.name for b in train.bearings].index("output_a")
    assert d["objective"] == pytest.approx(float(np.mean(p[:, i, 0] + p[:, i, 1])), rel=1e-12)
    assert float(bearing_force_objective(train, rpm)(train)) > d["objective"]   # every bearing: more


@pytest.mark.parametrize("extra, message", [
    (["--bearing", "output_c", "--wrt", WRT], "output_c"),
    (["--wrt", "bearing.output_a.kradiall"], "kradiall"),
    (["--objective", "band-rms", "--coordinate", "21", "--wrt", WRT], "20 bearing.output_b.z"),
    (["--objective", "band-rms", "--model", "3dof", "--wrt", WRT], "--model"),
    (["--at", "9000", "--wrt", WRT], "--at"),
])
def test_bad_coupled_options_are_named(capsys, extra, message):
    args = [a for a in BASE if a not in ("--objective", "bearing-force")] if "--objective" in extra else BASE
    code = main(args + extra)
    assert code == 2
    assert message in capsys.readouterr().err


def test_a_torsional_train_has_no_bearing(capsys):
    code = main(["sensitivity", "--train", "A", "--torque", "200", "--bearing", "output_a"])
    assert code == 2
    assert "--bearing output_a" in capsys.readouterr().err


def test_units_of_the_coupled_names():
    assert [coupled_unit(n) for n in ("bearing.a.ktilt", "bearing.a.cxx", "rotor.r.length.0", "material.s.density",
                                      "gear.g.polar", "mesh.m1.kbar", "torque", "ripple")] == \
        ["N m/rad", "N s/m", "m", "kg/m^3", "kg m^2", "N/m", "N m", "-"]


def test_a_nonlinear_objective_s_gradient_matches_central_differences(capsys):
    """`jaxgear sensitivity --config FILE --objective rms --coordinate K --check-fd`: the
    time-domain objective (smoothed backlash, RK4 through the modal form) of output_a's x
    force (N) at 9500 rpm, differentiated through the modal basis (the kept subspace's
    derivative; kxx alone splits a repeated x/y pair, the diameter moves the metric)
    against central differences (3e-4 relative steps: CoupledDesign.fd_scale), within 1e-5."""
    wrt = "bearing.output_a.kradial,rotor.output.outer_diameter,bearing.output_b.kxx"
    code = main(["sensitivity", "--config", str(EXAMPLE), "--ripple", "0.3", "--rpm", "9500", "--branch",
                 "equilibrium", "--objective", "rms", "--coordinate", "15", "--wrt", wrt, "--check-fd", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["coordinate_name"] == "bearing.output_a.x" and d["unit"] == "N" and d["objective"] > 0
    assert d["parameter_units"] == {"bearing.output_a.kradial": "N/m", "rotor.output.outer_diameter": "m",
                                    "bearing.output_b.kxx": "N/m"}
    for n in wrt.split(","):
        assert d["fd_difference_kind"][n] == "rel" and d["fd_relative_difference"][n] < 1e-5, (n, d)
