"""Writing the graph file form: a :class:`jaxgear.model.graph.GearTrain` (or the paper's
Drivetrain, as its graph) to TOML text, every key commented with its unit and meaning
(:data:`jaxgear.io.graph_schema.GRAPH_SCHEMA`), so that reading it back gives the same
leaves (:func:`graph_to_toml`, :func:`paper_graph_toml`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.graph import as_train, paper_graph
from ..model.params import MeshExcitation
from ..model.presets import DRIVELINE_FREQUENCY_HZ, paper_train
from .graph_schema import GRAPH_SCHEMA, TOOTH_KEYS
from .toml_values import float_text, toml_value


def _graph_value(v) -> str:
    if isinstance(v, (str, bool, int)) and not isinstance(v, np.generic):
        return toml_value(v)
    if isinstance(v, (list, tuple)) and all(isinstance(x, (str, int)) and not isinstance(x, bool)
                                            for x in v):
        return toml_value(list(v))
    a = np.asarray(v)
    if a.ndim == 0:
        return float_text(a)
    return "[" + ", ".join(float_text(x) for x in a.ravel()) + "]"


def _key_line(kind: str, key: str, value, schema=None) -> str:
    _, unit, meaning = (GRAPH_SCHEMA[kind] if schema is None else schema)[key]
    note = ", ".join(x for x in (unit, meaning) if x)
    return f"{key} = {_graph_value(value)}" + (f"  # {note}" if note else "")


def _excitation_lines(exc: MeshExcitation, kind="mesh", schema=None):
    lines = [_key_line(kind, "kbar", exc.kbar, schema), _key_line(kind, "kappa", exc.kappa, schema),
             _key_line(kind, "phi", exc.phi, schema), _key_line(kind, "dbar", exc.dbar, schema),
             _key_line(kind, "delta", exc.delta, schema), _key_line(kind, "psi", exc.psi, schema),
             _key_line(kind, "upsilon", exc.upsilon, schema), _key_line(kind, "theta", exc.theta, schema)]
    if exc.load is not None:
        lines.append(_key_line(kind, "load", exc.load, schema))
    return lines


def _tooth_line(key: str, value) -> str:
    """One ``[mesh.tooth]`` line; floats in full (shortest exact text), since the table
    is static: a round trip must give the same values bit for bit."""
    def text(v):
        if isinstance(v, str):
            return toml_value(v)
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(text(x) for x in v) + "]"
        v = float(v)
        return float_text(v) if not math.isfinite(v) else repr(v)

    _, unit, meaning = TOOTH_KEYS.get(key, ("", "", ""))
    note = ", ".join(x for x in (unit, meaning) if x)
    return f"{key} = {text(value)}" + (f"  # {note}" if note else "")


def graph_to_toml(train, source: dict | None = None, header: str | None = None) -> str:
    """TOML text of a :class:`GearTrain` (a Drivetrain is converted) in graph form.

    Every leaf is written (planetary stages as their bodies and meshes); a float is
    rounded to 15 significant digits where that only removes float noise (at most one
    unit in the last place), else written in full, so
    :func:`~jaxgear.io.config_files.parse_config` of the text gives the same leaves (to
    1e-15 relative). ``source`` becomes a ``[source]``
    table; ``header`` lines are written as comments at the top.
    """
    train = as_train(train)
    lines = []
    if header:
        lines += [f"# {h}".rstrip() for h in header.splitlines()]
    lines += ["# jaxgear gear train, graph form. SI units: kg m^2, kg, m, N/m, N m/rad, N m, rad, s.",
              "# Use it with --config FILE. Unknown keys are errors. --set takes dotted names",
              "# (body.NAME.inertia, mesh.NAME.kbar, ...): `jaxgear config --names --config FILE`.",
              "", f"name = {toml_value(train.name)}", ""]
    if source:
        lines.append("[source]")
        lines += [f"{k} = {_graph_value(v)}" for k, v in source.items()]
        lines.append("")
    m = train.motor
    lines += ["[motor]", _key_line("motor", "body", train.motor_body),
              _key_line("motor", "torque", m.torque), _key_line("motor", "ripple", m.ripple),
              _key_line("motor", "ripple_phase", m.ripple_phase), _key_line("motor", "ze", m.ze),
              _key_line("motor", "regen_torque", m.regen_torque),
              _key_line("motor", "t_star", m.t_star), _key_line("motor", "ramp", m.ramp)]
    lines += [_key_line("motor", key, getattr(m, key))
              for key in ("ripple_map_torque", "ripple_map_ratio") if getattr(m, key) is not None]
    lines.append("")
    if train.load_body is not None:
        lines += ["[load]", _key_line("load", "body", train.load_body), ""]
    lines += ["[damping]", _key_line("damping", "alpha", train.alpha),
              _key_line("damping", "beta", train.beta), ""]
    for b in train.bodies:
        lines += ["[[body]]", _key_line("body", "name", b.name), _key_line("body", "inertia", b.inertia)]
        if float(np.asarray(b.mass)) != 0.0:
            lines.append(_key_line("body", "mass", b.mass))
        lines.append("")
    for me in train.meshes:
        lines += ["[[mesh]]", _key_line("mesh", "name", me.name),
                  _key_line("mesh", "bodies", list(me.bodies)), _key_line("mesh", "teeth", list(me.teeth)),
                  _key_line("mesh", "base_radius_m", me.base_radius),
                  _key_line("mesh", "half_backlash", me.half_backlash)]
        lines += _excitation_lines(me.excitation)
        if float(np.asarray(me.phase)) != 0.0:
            lines.append(_key_line("mesh", "phase", me.phase))
        if me.carrier is not None:
            lines += [_key_line("mesh", "carrier", me.carrier),
                      _key_line("mesh", "carrier_radius_m", me.carrier_radius),
                      _key_line("mesh", "pressure_angle_rad", me.pressure_angle),
                      _key_line("mesh", "internal", bool(me.internal))]
        if me.tooth is not None:
            lines += ["[mesh.tooth]"] + [_tooth_line(k, v) for k, v in me.tooth]
        lines.append("")
    for s in train.shafts:
        lines += ["[[shaft]]", _key_line("shaft", "name", s.name), _key_line("shaft", "bodies", list(s.bodies)),
                  _key_line("shaft", "stiffness", s.stiffness)]
        if s.damping is not None:
            lines.append(_key_line("shaft", "damping", s.damping))
        lines.append("")
    return "\n".join(lines)


def paper_graph_toml(train: str = "A", torque: float = 200.0, damping: str = "steady",
                     fd_hz: float | None = None) -> str:
    """The paper's train (Tables 1-4) in graph form: bodies g1, g23, g4, meshes m1, m2,
    shaft ``driveline`` to ground, motor on g1, load on g4."""
    fd = DRIVELINE_FREQUENCY_HZ if fd_hz is None else fd_hz
    system = paper_train(train, torque, damping=damping, fd_hz=fd)
    source = {"train": str(train).upper(), "torque_nm": float(torque), "damping": damping, "fd_hz": float(fd)}
    return graph_to_toml(paper_graph(system), source)


__all__ = ["graph_to_toml", "paper_graph_toml"]
