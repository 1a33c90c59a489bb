"""Modal calibration of a gear train: the stiffness of its shaft to ground that puts the
lowest mode of the general model (docs/model.md 3) at a given frequency.

``--set fd=HZ`` and :func:`jaxgear.config.apply_overrides` use it; the paper's
``fd_hz`` of :func:`jaxgear.model.presets.paper_train` is the same condition on its
driveline shaft.
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError
from .graph import GROUND, GearTrain
from .mechanics import lowest_mode_stiffness, natural_frequencies_hz
from .params import MAX_SHAFT_STIFFNESS
from .paths import get_value, set_value

#: Lowest driveline mode frequency ``fd`` (Hz) taken (docs/model.md, "Validity ranges"):
#: a period of 1000 s is no drivetrain's, and far below it the stiffness underflows.
MIN_FD_HZ = 1e-3


def with_ground_shaft_frequency(train: GearTrain, fd_hz: float, *, iterations=60, rtol=1e-12) -> GearTrain:
    """``train`` with the stiffness of its one shaft to ground set so that the lowest
    mode of the general model is at ``fd_hz`` (Hz); fixed point ``k <- k (fd / f1)^2``."""
    if not np.isfinite(fd_hz) or fd_hz <= 0:
        raise ParameterError(f"fd = {fd_hz} Hz: must be finite and positive")
    grounds = [s for s in train.shafts if s.bodies[1] == GROUND]
    if len(grounds) != 1:
        raise ParameterError(f"fd = {fd_hz} Hz: needs exactly one shaft to ground, this train has"
                             f" {len(grounds)}; set shaft.NAME.stiffness instead")
    name = f"shaft.{grounds[0].name}.stiffness"
    # the highest the lowest mode reaches: with the stiffest shaft accepted (the gear modes
    # bound it); the fixed point below cannot reach fd beyond it
    top = float(np.asarray(natural_frequencies_hz(set_value(train, name, MAX_SHAFT_STIFFNESS), 3))[0])
    if not fd_hz < top:
        raise ParameterError(f"fd = {fd_hz!r} Hz: above {top:.6g} Hz, the lowest mode of the general"
                             f" model with {name} at its largest, {MAX_SHAFT_STIFFNESS:g} N m/rad (the"
                             " gear modes bound the driveline mode)")
    if fd_hz < MIN_FD_HZ:
        raise ParameterError(f"fd = {fd_hz!r} Hz: below {MIN_FD_HZ:g} Hz (a driveline mode of a period"
                             " over a quarter of an hour); is the unit Hz?")
    k = float(np.asarray(get_value(train, name)))
    try:
        new = lowest_mode_stiffness(lambda v: set_value(train, name, v), k, fd_hz,
                                    iterations=iterations, rtol=rtol)
    except (ZeroDivisionError, FloatingPointError, OverflowError, np.linalg.LinAlgError):
        new = None
    if new is None or not np.isfinite(new) or new <= 0:
        raise ParameterError(f"fd = {fd_hz!r} Hz: {name} did not converge; the lowest"
                             " mode may not be the driveline's")
    try:
        return set_value(train, name, new)
    except ParameterError as err:
        raise ParameterError(f"fd = {fd_hz!r} Hz: {err}") from None


__all__ = ["MIN_FD_HZ", "with_ground_shaft_frequency"]
