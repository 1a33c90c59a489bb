"""Validation of a whole model after edits: :func:`validate` re-runs the checks of
building (each part's ``__check_init__``, docs/model.md "Validity ranges") on every part
of a pytree.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx


def validate(system):
    """Re-run the checks of building on every part of ``system``; return ``system``.

    ``eqx.tree_at`` edits skip the checks that construction runs (each class's
    ``__check_init__``); this walks the pytree (dataclass fields, tuples, lists,
    dicts) and runs the ``__check_init__`` of every :class:`equinox.Module` in it, the
    parts before the whole (a mesh before its train), so the message names the most
    specific field. Only concrete values are checked: tracer leaves are skipped, as in
    building under ``jit``/``grad``. The ranges live in those ``__check_init__``
    (docs/model.md, Validity ranges). Raises :class:`jaxgear.ParameterError`.

    Example:
        >>> s = eqx.tree_at(lambda s: s.motor.torque, paper_train("A", 200.0), 1e9)
        >>> validate(s)     # ParameterError: motor.torque = 1000000000.0 N m: outside ...
    """
    _validate(system)
    return system


def _validate(obj) -> None:
    if isinstance(obj, eqx.Module):
        for f in dataclasses.fields(obj):
            if not f.metadata.get("static", False):
                _validate(getattr(obj, f.name, None))
        for cls in type(obj).__mro__:
            check = cls.__dict__.get("__check_init__")
            if check is not None:
                check(obj)
    elif isinstance(obj, (tuple, list)):
        for x in obj:
            _validate(x)
    elif isinstance(obj, dict):
        for x in obj.values():
            _validate(x)
