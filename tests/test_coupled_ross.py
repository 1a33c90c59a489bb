"""The coupled model against ROSS 3.1 (tests/data/ross_two_shaft_rotor.json, written by
benchmarks/reference/ross_two_shaft_rotor.py in a separate Python 3.13 environment: ROSS
is a validation peer, never a dependency). The example file two-shaft-rotor.toml is the
ROSS model: two shafts of four Timoshenko elements on four bearings, a 25/73 spur pair."""

import json
import pathlib

import numpy as np
import pytest

from jaxgear.cli.app import main

REF = json.loads((pathlib.Path(__file__).parent / "data" / "ross_two_shaft_rotor.json").read_text())
EXAMPLE = pathlib.Path(__file__).resolve().parent.parent / "jaxgear" / "examples" / "two-shaft-rotor.toml"


def _cli_modes(capsys, *extra):
    assert main(["modes", "--config", str(EXAMPLE), "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("speed", [0, 1], ids=["at rest", "3000 rpm"])
def test_two_shaft_rotor_modes_are_rosses(capsys, speed):
    """The frequencies above 1 Hz (the issue asks the first 18 within 0.5 %; the model is
    the same, so all 57 agree far closer), the three rigid-body motions ROSS drops, and
    per mode the kinetic-energy split between torsion, axial motion and bending
    (lateral + tilt; ROSS's split of bending between translation and tilt carries the
    consistent mass's cross terms differently, so only their sum is compared)."""
    ref = REF["speeds"][speed]
    extra = ["--rpm", str(ref["speed_rpm_pinion_shaft"])] if speed else []
    d = _cli_modes(capsys, *extra)
    f, want = np.array(d["frequencies_hz"]), np.array(ref["wn_hz"])
    assert f.shape == want.shape == (57,)
    assert np.max(np.abs(f[:18] - want[:18]) / want[:18]) < 1e-6
    assert np.max(np.abs(f - want) / want) < 1e-5
    assert d["rigid_modes"] == 60 - 57
    kinds = d["share_kinds"]
    for i, mode in enumerate(ref["modes"]):
        if mode.get("degenerate_with"):
            continue                                    # only a pair's sum is defined
        ke = mode["kinetic_energy_share"]
        mine = dict(zip(kinds, d["energy_shares"][i]))
        assert mine["torsional"] == pytest.approx(ke["torsion"], abs=1e-5)
        assert mine["axial"] == pytest.approx(ke["axial"], abs=1e-5)
        assert mine["lateral"] + mine["tilt"] == pytest.approx(
            ke["lateral_x"] + ke["lateral_y"] + ke["tilt"], abs=1e-5)


def test_the_gyroscopic_split_whirls_as_rosses(capsys):
    """At 3000 rpm every split pair's lower member whirls backward and its upper one
    forward, as ROSS's per-shaft whirl (against each shaft's own spin) says."""
    ref = REF["speeds"][1]
    d = _cli_modes(capsys, "--rpm", "3000")
    checked = 0
    for i, mode in enumerate(ref["modes"]):
        whirls = {s["whirl"] for s in mode["per_shaft"].values() if s["whirl"] in ("forward", "backward")}
        if len(whirls) == 1:
            assert d["whirl"][i] == whirls.pop(), (i, mode["label"])
            checked += 1
    assert checked >= 20
