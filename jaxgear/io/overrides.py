"""Named parameter overrides: ``--set NAME=VALUE`` (and ``--ripple``, ``--ze``) applied to
a drivetrain, and the list of the names a drivetrain takes.

The paper's :class:`~jaxgear.Drivetrain` takes the short names of :data:`SHORT_NAMES`;
a :class:`~jaxgear.model.graph.GearTrain` takes the dotted names of
:mod:`jaxgear.model.paths` (and the short names that resolve on it), plus ``fd`` (Hz,
:func:`jaxgear.model.calibration.with_ground_shaft_frequency`). SI units throughout;
the result is validated as a whole (:func:`jaxgear.model.params.validate`).
"""

from __future__ import annotations

import equinox as eqx

from .._errors import ParameterError
from ..model.calibration import with_ground_shaft_frequency
from ..model.graph import GROUND, paper_graph
from ..model.params import Drivetrain, validate
from ..model.paths import SHORT_NAMES as DOTTED_SHORT_NAMES
from ..model.paths import describe_names as describe_dotted_names
from ..model.paths import names_field, resolve_name, set_value
from .paper_toml import system_from_dict, system_to_dict

#: Short names for ``--set NAME=VALUE``: name -> (table, key, index or None, unit, meaning).
SHORT_NAMES = {
    "I1": ("inertia", "I1", None, "kg m^2", "motor + gear g1 inertia"),
    "I23": ("inertia", "I23", None, "kg m^2", "countershaft inertia"),
    "I4": ("inertia", "I4", None, "kg m^2", "output gear inertia"),
    "ze": ("motor", "ze", None, "-", "ripple order Ze"),
    "ripple": ("motor", "ripple", 0, "-", "first-harmonic ripple ratio That"),
    "ripple_phase": ("motor", "ripple_phase", 0, "rad", "first-harmonic ripple phase"),
    "torque": ("motor", "torque", None, "N m", "mean drive torque (excitation tables stay)"),
    "regen_torque": ("motor", "regen_torque", None, "N m", "mean torque after t_star"),
    "t_star": ("motor", "t_star", None, "s", "reversal instant"),
    "ramp": ("motor", "ramp", None, "s", "reversal ramp time"),
    "b1": ("backlash", "b1", None, "m", "half backlash, mesh 1"),
    "b2": ("backlash", "b2", None, "m", "half backlash, mesh 2"),
    "alpha": ("damping", "alpha", None, "1/s", "Rayleigh alpha"),
    "beta": ("damping", "beta", None, "s", "Rayleigh beta"),
    "kt": ("driveline", "kt", None, "N m/rad", "driveline stiffness"),
    "k1": ("mesh1", "kbar", None, "N/m", "mean mesh stiffness, mesh 1"),
    "k2": ("mesh2", "kbar", None, "N/m", "mean mesh stiffness, mesh 2"),
    "d1": ("mesh1", "dbar", None, "m", "mean static deflection, mesh 1"),
    "d2": ("mesh2", "dbar", None, "m", "mean static deflection, mesh 2"),
    "fd": (None, None, None, "Hz", "driveline mode frequency: sets kt"),
}


def parse_assignment(item: str):
    """``"NAME=VALUE"`` (one ``--set``) to (name, float value); ParameterError naming the item."""
    if not isinstance(item, str) or "=" not in item:
        raise ParameterError(f"--set {item!r}: write NAME=VALUE")
    name, text = (s.strip() for s in item.split("=", 1))
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"--set {item!r}: {text!r} is not a number") from None
    return name, value


def _paper_short_name(name: str):
    """The paper-form short name of a dotted name of the paper's graph, or None."""
    if name in SHORT_NAMES:
        return name
    inverse = {d: s for s, d in DOTTED_SHORT_NAMES.items() if s in SHORT_NAMES}
    inverse.update({"motor.ripple": "ripple", "motor.ripple_phase": "ripple_phase"})
    return inverse.get(name)


def apply_overrides(system, assignments):
    """``system`` with ``NAME=VALUE`` assignments applied, in order (SI units).

    The paper's Drivetrain takes the short names of :data:`SHORT_NAMES` (and the
    dotted names they stand for: ``body.g1.inertia`` = ``I1``); any other dotted name
    of its graph turns it into its :class:`GearTrain` first. A GearTrain takes dotted
    names and the short names that resolve on it (:mod:`jaxgear.model.paths`), plus
    ``fd`` (Hz): the stiffness of its one shaft to ground that puts the lowest mode
    of the general model at fd. Nothing changes unless every assignment is valid.

    The result is validated as a whole (:func:`jaxgear.model.params.validate`): the
    same checks and physical ranges as building it from a file or the API
    (docs/model.md, Validity ranges), with the same message: a command-line option
    (``--ripple X`` is ``ripple=X``), ``--set``, a file and a constructor all word one
    bad value alike, naming the field (``motor.torque = ... N m: ...``).
    """
    if not assignments:
        return system
    parsed = [(item, *parse_assignment(item)) for item in assignments]
    if isinstance(system, Drivetrain):
        short = [_paper_short_name(name) for _, name, _ in parsed]
        if all(s is not None for s in short):
            _check_dotted_on_graph(system, parsed)
            return _apply_short(system, [(item, s, v) for (item, _, v), s in zip(parsed, short)])
        system = paper_graph(system)
    fd = None
    for item, name, value in parsed:
        if name == "fd":
            fd = (item, value)
            continue
        try:
            system = set_value(system, name, value)
        except ParameterError as err:
            raise _naming(item, system, name, err) from None
    if fd is not None:
        system = with_ground_shaft_frequency(system, fd[1])
    return validate(system)


def _naming(item: str, system, name: str, err: ParameterError) -> ParameterError:
    """``err`` as is when it starts with the parameter ``name`` stands for (as every
    route words it: CLI option, --set, file, API), else prefixed with ``--set 'item'``."""
    try:
        dotted = resolve_name(system, name)
    except ParameterError:
        dotted = None
    if dotted is not None and names_field(str(err), dotted):
        return err
    return ParameterError(f"--set {item!r}: {err}")


def _check_dotted_on_graph(system: Drivetrain, parsed) -> None:
    """Errors for dotted names on a Drivetrain name the dotted name the user wrote."""
    if all(name in SHORT_NAMES for _, name, _ in parsed):
        return
    train = paper_graph(system)
    for item, name, value in parsed:
        if name == "fd":
            continue
        try:
            train = set_value(train, name, value)
        except ParameterError as err:
            if name in SHORT_NAMES:
                return                      # the paper-form path words its own error
            raise _naming(item, train, name, err) from None


def _apply_short(system: Drivetrain, parsed) -> Drivetrain:
    d = system_to_dict(system)
    fd = None
    for item, name, value in parsed:
        table, key, index, unit, _ = SHORT_NAMES[name]
        if name == "fd":
            fd = value
            continue
        if index is None:
            d[table][key] = value
        else:
            d[table][key][index] = value
    out = system_from_dict(d)
    if fd is not None:
        # the graph's route, with its checks of fd: the same kt as with_driveline_frequency
        kt = with_ground_shaft_frequency(paper_graph(out), fd).shafts[0].stiffness
        out = eqx.tree_at(lambda s: s.kt, out, kt)
    return validate(out)


def describe_short_names() -> str:
    """A table of the ``--set`` names, their units and meanings."""
    return "\n".join(f"  {n:13s} [{u}] {m}" for n, (_, _, _, u, m) in SHORT_NAMES.items())


def describe_names(system) -> str:
    """The ``--set`` names of ``system``: short names (Drivetrain) or dotted names (graph)."""
    if isinstance(system, Drivetrain):
        return ("Short names (SI units):\n" + describe_short_names()
                + "\nDotted names of the same train in graph form:\n"
                + describe_dotted_names(paper_graph(system)))
    text = "Dotted names (SI units):\n" + describe_dotted_names(system)
    if sum(s.bodies[1] == GROUND for s in system.shafts) == 1:
        text += f"\n  {'fd':34s} [Hz] lowest general-model mode: sets the stiffness of the shaft to ground"
    return text


__all__ = ["SHORT_NAMES", "apply_overrides", "describe_names", "describe_short_names", "parse_assignment"]
