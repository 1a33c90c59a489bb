"""The stationary housing as a reference of its own (issue 27): a ring gear on a torsional
support to ``"housing"``, against an independent Lin & Parker (1999) assembly; the rigid
limit; ``"housing"`` and ``"ground"`` as a held ring; bad graphs.

The reference is written here from the paper's matrices, not from jaxgear's rows: the
purely rotational model in the coordinates u = r theta (carrier u_c = r_c theta_c with the
planet-centre radius, ring, sun and planets with their base radii), the stiffness matrix
entry by entry (Lin & Parker 1999, the rotational model, with the ring's support k_ru and
the carrier's k_cu), the mass matrix diag(I_c / r_c^2 + N m_p, I_r / r_r^2, I_s / r_s^2,
I_p / r_p^2, ...), solved with numpy.linalg.eigh. Its numbers are read from the example's
TOML text with tomllib, not from the train jaxgear builds of it.
"""

from __future__ import annotations

import json
import math
import pathlib
import tomllib

import numpy as np
import pytest

import jaxgear as jg
import jaxgear.examples
from jaxgear.cli import main
from jaxgear.examples import example_names, example_toml, example_train
from jaxgear.io.config_files import parse_config
from jaxgear.model.paths import set_value

EXAMPLE = "planetary-ring-support"


def _raw(name: str = EXAMPLE) -> dict:
    return tomllib.loads(example_toml(name))


def _stage(d: dict) -> dict:
    """The geometry and stiffnesses of the one stage of a file, SI, from the TOML dict."""
    st = d["planetary"][0]
    bodies = {b["name"]: b for b in d["body"]}
    shafts = {s["name"]: s for s in d["shaft"]}
    a = st["pressure_angle_rad"]
    m = st["module_m"]
    zs, zp, zr = st["teeth_sun"], st["teeth_planet"], st["teeth_ring"]
    out = dict(n=st["planets"], alpha=a, rs=m * zs * math.cos(a) / 2, rp=m * zp * math.cos(a) / 2,
               rr=m * zr * math.cos(a) / 2, rc=m * (zs + zp) / 2, zs=zs, zp=zp, zr=zr,
               i_sun=bodies[st["sun"]]["inertia"], i_car=bodies[st["carrier"]]["inertia"],
               i_pl=st["planet_inertia"], m_pl=st["planet_mass"],
               k_sp=st["sun_mesh"]["kbar"], k_rp=st["ring_mesh"]["kbar"],
               k_out=next(s["stiffness"] for s in shafts.values() if s["bodies"] == [st["carrier"], "ground"]),
               torque=d["motor"]["torque"])
    if st["ring"] in bodies:
        out["i_ring"] = bodies[st["ring"]]["inertia"]
        out["k_ring"] = sum(s["stiffness"] for s in shafts.values() if s["bodies"] == [st["ring"], "housing"])
    return out


def lin_parker_matrices(p: dict, *, k_ru: float, k_cu: float):
    """(K, M) of Lin & Parker's (1999) purely rotational planetary model, ring free to turn.

    Coordinates (u_c, u_r, u_s, u_1 .. u_N), u = r theta; mesh deflections
    delta_sn = u_s + u_n - u_c cos(alpha), delta_rn = u_r - u_n - u_c cos(alpha); every
    sun-planet mesh of stiffness k_s, every ring-planet mesh k_r; supports k_ru on the ring
    and k_cu on the carrier (N/m, on u). The stiffness matrix, entry by entry:

        K_cc = N (k_s + k_r) cos^2(alpha) + k_cu,  K_cr = -N k_r cos(alpha),
        K_cs = -N k_s cos(alpha),                  K_cn = (k_r - k_s) cos(alpha),
        K_rr = N k_r + k_ru,  K_rs = 0,  K_rn = -k_r,
        K_ss = N k_s,         K_sn = k_s,
        K_nn = k_s + k_r,     K_nm = 0 (n != m).
    """
    n, ca = p["n"], math.cos(p["alpha"])
    ks, kr = p["k_sp"], p["k_rp"]
    dim = 3 + n
    c, r, s = 0, 1, 2
    k = np.zeros((dim, dim))
    k[c, c] = n * (ks + kr) * ca ** 2 + k_cu
    k[c, r] = k[r, c] = -n * kr * ca
    k[c, s] = k[s, c] = -n * ks * ca
    k[r, r] = n * kr + k_ru
    k[s, s] = n * ks
    for j in range(3, dim):
        k[c, j] = k[j, c] = (kr - ks) * ca
        k[r, j] = k[j, r] = -kr
        k[s, j] = k[j, s] = ks
        k[j, j] = ks + kr
    m = np.diag([p["i_car"] / p["rc"] ** 2 + n * p["m_pl"], p["i_ring"] / p["rr"] ** 2,
                 p["i_sun"] / p["rs"] ** 2] + [p["i_pl"] / p["rp"] ** 2] * n)
    return k, m


def eig_w2(k, m):
    """Eigenvalues w^2 (rad^2/s^2, ascending) of K u = w^2 M u, M diagonal: eigh of
    M^-1/2 K M^-1/2."""
    s = 1.0 / np.sqrt(np.diag(m))
    w2 = np.linalg.eigh(s[:, None] * k * s[None, :])[0]
    return w2


# ---- (a) every mode against Lin & Parker, both models ---------------------------------------
def test_general_model_against_lin_parker():
    """General model: the carrier's output shaft to ground is Lin & Parker's k_cu =
    k_out / r_c^2, the ring's support k_ru = k_ring / r_r^2; every mode to 1e-9."""
    p = _stage(_raw())
    assert p["k_ring"] == 1.0e7 and p["i_ring"] > 0
    k, m = lin_parker_matrices(p, k_ru=p["k_ring"] / p["rr"] ** 2, k_cu=p["k_out"] / p["rc"] ** 2)
    f_ref = np.sqrt(eig_w2(k, m)) / (2 * math.pi)
    f = np.asarray(jg.modes(example_train(EXAMPLE), 3).frequencies_hz)
    assert f.shape == (p["n"] + 3,)
    np.testing.assert_allclose(f, f_ref, rtol=1e-9, atol=0)


def test_drive_mode_model_against_lin_parker():
    """Drive-mode model: the output shaft to ground is dropped (the balanced load on the
    carrier replaces it), the ring's support stays: Lin & Parker with k_cu = 0 has one
    rigid rotation (w = 0, the ring still), which the drive-mode model does not carry;
    every other mode to 1e-9."""
    p = _stage(_raw())
    k, m = lin_parker_matrices(p, k_ru=p["k_ring"] / p["rr"] ** 2, k_cu=0.0)
    w2 = eig_w2(k, m)
    assert abs(w2[0]) < 1e-9 * w2[1]
    f_ref = np.sqrt(w2[1:]) / (2 * math.pi)
    f = np.asarray(jg.modes(example_train(EXAMPLE), 2).frequencies_hz)
    assert f.shape == (p["n"] + 2,)
    np.testing.assert_allclose(f, f_ref, rtol=1e-9, atol=0)


def test_the_support_moves_the_modes():
    """The check above can fail: without the support's stiffness in it (a held ring, or
    the ring free) the reference misses jaxgear's modes by far more than 1e-9."""
    p = _stage(_raw())
    f = np.asarray(jg.modes(example_train(EXAMPLE), 2).frequencies_hz)
    k, m = lin_parker_matrices(p, k_ru=0.0, k_cu=0.0)       # ring free: two rigid motions
    w2 = eig_w2(k, m)
    assert abs(w2[1]) < 1e-9 * w2[2]
    assert np.max(np.abs(np.sqrt(w2[2:]) / (2 * math.pi) - f[1:]) / f[1:]) > 1e-3


def test_cli_modes_json_of_the_example(capsys):
    """``jaxgear modes --config planetary-ring-support.toml --json`` gives the same
    frequencies, the support among the coordinates and the ring among the bodies."""
    path = pathlib.Path(jaxgear.examples.__file__).parent / f"{EXAMPLE}.toml"
    assert main(["modes", "--config", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    p = _stage(_raw())
    k, m = lin_parker_matrices(p, k_ru=p["k_ring"] / p["rr"] ** 2, k_cu=0.0)
    np.testing.assert_allclose(out["frequencies_hz"], np.sqrt(eig_w2(k, m)[1:]) / (2 * math.pi), rtol=1e-9)
    assert "ring_support" in out["coordinates"] and "output" not in out["coordinates"]
    assert "ring" in out["bodies"]


# ---- kinematics and statics of the supported ring -------------------------------------------
def test_the_support_holds_the_ring_at_speed_zero():
    """One speed ratio, the ring's 0, the carrier's Zs / (Zs + Zr) (Willis, ring still), the
    planets' absolute speed -(Zs / Zp)(u_s - u_c) + u_c, and the mesh order
    Zs (u_s - u_c) of the rigid-ring example."""
    p = _stage(_raw())
    train = example_train(EXAMPLE)
    uc = p["zs"] / (p["zs"] + p["zr"])
    assert train.speed_ratio("ring") == 0.0
    assert train.speed_ratio("carrier") == pytest.approx(uc, rel=1e-12)
    up = uc - p["zs"] / p["zp"] * (1 - uc)
    for j in range(1, p["n"] + 1):
        assert train.speed_ratio(f"stage.p{j}") == pytest.approx(up, rel=1e-12)
    np.testing.assert_allclose(train.mesh_orders, p["zs"] * (1 - uc), rtol=1e-12)
    assert train.mesh_orders == example_train("planetary").mesh_orders


@pytest.mark.parametrize("grounded", [False, True])
def test_the_support_carries_the_ring_reaction(grounded):
    """Static loads: every mesh T / (N r_s), the support the ring's reaction torque
    -T Zr / Zs (the sun's and ring's torques on the planets balance about their pins)."""
    p = _stage(_raw())
    train = example_train(EXAMPLE)
    lam = np.asarray(jg.model.linear_form.static_forces(train, grounded, p["torque"]))
    names = train.coordinate_names(grounded)
    np.testing.assert_allclose(lam[: 2 * p["n"]], p["torque"] / (p["n"] * p["rs"]), rtol=1e-9)
    assert lam[names.index("ring_support")] == pytest.approx(-p["torque"] * p["zr"] / p["zs"], rel=1e-9)
    if grounded:
        # the output shaft carries the carrier's torque T (1 + Zr / Zs)
        assert lam[names.index("output")] == pytest.approx(p["torque"] * (1 + p["zr"] / p["zs"]), rel=1e-9)


# ---- (b) the rigid limit ---------------------------------------------------------------------
@pytest.mark.parametrize("dof", [2, 3])
def test_stiff_support_tends_to_the_held_ring(dof):
    """As the support stiffens (to 1e12 N m/rad, the largest shaft stiffness accepted) the
    ring's own mode goes up as sqrt(k) and the others tend to the rigid-ring example's, the
    gap shrinking as 1 / k (the support's compliance)."""
    rigid = np.asarray(jg.modes(example_train("planetary"), dof).frequencies_hz)
    base = example_train(EXAMPLE)
    errs, ring = [], []
    for k in (1e9, 1e10, 1e11, 1e12):
        f = np.asarray(jg.modes(set_value(base, "shaft.ring_support.stiffness", k), dof).frequencies_hz)
        assert f.shape == (rigid.size + 1,)
        assert f[-1] > 2 * rigid[-1]                   # the ring on its support, above the rest
        ring.append(f[-1])
        errs.append(np.max(np.abs(f[:-1] - rigid) / rigid))
    for a, b in zip(ring, ring[1:]):
        assert b / a == pytest.approx(math.sqrt(10), rel=0.01)
    for a, b in zip(errs, errs[1:]):
        assert b < 0.2 * a                             # about 10x per decade: 1 / k
    assert errs[-1] < 1e-5


# ---- (c) 'housing' and 'ground' as a held ring ------------------------------------------------
@pytest.mark.parametrize("dof", [2, 3])
def test_housing_ring_is_the_ground_ring(dof):
    """``ring = "housing"`` is ``ring = "ground"``: the same structure, rows and modes."""
    text = example_toml("planetary")
    assert 'ring = "ground"' in text
    held = parse_config(text.replace('ring = "ground"', 'ring = "housing"'))
    ground = example_train("planetary")
    assert held.structure == ground.structure
    np.testing.assert_array_equal(np.asarray(held.rows(dof == 3)), np.asarray(ground.rows(dof == 3)))
    a, b = jg.modes(held, dof), jg.modes(ground, dof)
    np.testing.assert_array_equal(a.frequencies_hz, b.frequencies_hz)
    np.testing.assert_array_equal(a.shapes, b.shapes)
    assert held.meshes[1].bodies[0] == jg.HOUSING == "housing"


def test_two_supports_add_as_parallel_springs():
    """A body held by two supports is fine: two shafts of k/2 and k/3 to the housing give the
    modes of one of 5 k / 6 (the stiffnesses add)."""
    text = example_toml(EXAMPLE)
    old = 'stiffness = 1.0e7            # N m/rad, torsional support of the ring to the casing'
    assert old in text
    two = parse_config(text.replace(old, 'stiffness = 5.0e6\n\n[[shaft]]\nname = "torque_arm"\n'
                                         'bodies = ["ring", "housing"]\nstiffness = 3.333333333333333e6'))
    one = set_value(example_train(EXAMPLE), "shaft.ring_support.stiffness", 5.0e6 + 3.333333333333333e6)
    assert two.shaft_names == ("output", "ring_support", "torque_arm")
    for dof in (2, 3):
        np.testing.assert_allclose(jg.modes(two, dof).frequencies_hz, jg.modes(one, dof).frequencies_hz,
                                   rtol=1e-11)


# ---- (d) bad graphs: clear errors -----------------------------------------------------------
def _ring_body_text(support: str) -> str:
    """The example with its support replaced by ``support`` (TOML text, possibly empty)."""
    text = example_toml(EXAMPLE)
    old = ('[[shaft]]\nname = "ring_support"\nbodies = ["ring", "housing"]\n'
           'stiffness = 1.0e7            # N m/rad, torsional support of the ring to the casing\n')
    assert old in text
    return text.replace(old, support)


def test_unsupported_ring_body_is_two_motions():
    """A ring body with no support and no other path: the error of today (two independent
    motions), which now names the housing as the way to hold it."""
    with pytest.raises(jg.ParameterError, match=r"2 independent motions: hold a member.*'housing'"):
        parse_config(_ring_body_text(""))


def test_shaft_to_ground_does_not_hold_the_ring():
    """A shaft to 'ground' is the load end, which holds nothing: the ring still turns freely."""
    with pytest.raises(jg.ParameterError, match=r"2 independent motions.*'ground' is the load end"):
        parse_config(_ring_body_text('[[shaft]]\nname = "ring_support"\nbodies = ["ring", "ground"]\n'
                                     'stiffness = 1.0e7\n'))


def test_a_support_is_no_load_path():
    """Without a [load] body the general model needs a shaft to 'ground'; a support to the
    housing does not do (it holds its body still), and the message says why."""
    text = example_toml(EXAMPLE).replace('[load]\nbody = "carrier"\n', "")
    text = text.replace('bodies = ["carrier", "ground"]', 'bodies = ["carrier", "housing"]')
    d = tomllib.loads(text)
    assert "load" not in d and all(sh["bodies"][1] == "housing" for sh in d["shaft"])
    with pytest.raises(jg.ParameterError, match=r"nothing carries the load.*'housing' is a support"):
        parse_config(text)


def test_shaft_to_ground_on_a_still_body_is_refused():
    """A held ring with a second shaft to 'ground' would be a load end on a body that does not
    turn (the drive-mode model would drop it, the driveline could be it): refused by name."""
    text = example_toml(EXAMPLE) + '\n[[shaft]]\nname = "bad"\nbodies = ["ring", "ground"]\nstiffness = 1.0e6\n'
    with pytest.raises(jg.ParameterError, match=r"shaft\.bad\.bodies = \['ring', 'ground'\]: body 'ring' is"
                                                r" held still.*goes to 'housing'"):
        parse_config(text)


@pytest.mark.parametrize("edit, needle", [
    (('bodies = ["ring", "housing"]', 'bodies = ["housing", "ring"]'),
     r"shaft\.ring_support\.bodies = \['housing', 'ring'\]: put 'housing' second"),
    (('bodies = ["ring", "housing"]', 'bodies = ["ring", 3]'),
     r"shaft\.ring_support\.bodies = \['ring', 3\]: must be a list of two body names"),
    (('bodies = ["ring", "housing"]', 'bodies = ["ring", "houssing"]'),
     r"shaft\.ring_support: unknown body 'houssing'"),
    (('bodies = ["ring", "housing"]', 'bodies = ["ring", "housing"]\nstifness = 1.0'),
     r"unknown key shaft\.ring_support\.stifness.*did you mean stiffness"),
    (('name = "ring"\ninertia', 'name = "housing"\ninertia'), r"body name 'housing' is reserved"),
    (('body = "sun"', 'body = "ring"'), r"motor\.body = 'ring': it cannot turn.*ring_support, to the housing"),
    (('stiffness = 1.0e7 ', 'stiffness = -1.0e7 '),
     r"shaft\.ring_support\.stiffness = -10000000\.0 N m/rad: must be finite and positive"),
])
def test_bad_supports_are_refused_by_name(edit, needle):
    text = example_toml(EXAMPLE)
    assert edit[0] in text
    with pytest.raises(jg.ParameterError, match=needle):
        parse_config(text.replace(edit[0], edit[1], 1))


def test_the_example_is_listed():
    assert EXAMPLE in example_names()
    assert _raw()["name"] == EXAMPLE
