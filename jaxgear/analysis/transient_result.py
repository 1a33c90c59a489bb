"""The result of a transient run (:class:`TransientResult`) and where its driveline
coordinate xi sits in a history (:func:`driveline_column`)."""

from __future__ import annotations

import equinox as eqx
import numpy as np

from .scenarios import Scenario
from .simulate import TimeHistory
from .transient_start import SteadyStart


class TransientResult(eqx.Module):
    """A transient run: the history, the schedule and where it started.

    Attributes:
        history: the :class:`jaxgear.TimeHistory` over ``[start.t0, start.t0 + duration]``;
            ``mean_force`` holds the static mesh forces of the first torque (N).
        scenario: the :class:`Scenario`.
        start: the :class:`SteadyStart`.
        reference_force: |Fbar_j| (N) at the larger of the scheduled |torques|, the
            steady mesh force that the peak-force ratios compare with, shape (2,).
        driveline: name of the shaft whose twist is the driveline coordinate xi: the
            load shaft (:attr:`jaxgear.model.graph.GearTrain.load_shaft`, the shaft
            that carries the load to ground; "driveline" on the paper's train), or None.
    """

    history: TimeHistory
    scenario: Scenario
    start: SteadyStart
    reference_force: np.ndarray
    driveline: str | None = eqx.field(static=True, default=None)

    @property
    def driveline_index(self) -> int | None:
        """Column of :attr:`driveline` in ``history.q`` (meshes, then shafts), or None."""
        return driveline_column(self.history, self.driveline)


def driveline_column(history: TimeHistory, driveline: str | None = None) -> int | None:
    """Column of the driveline twist xi in ``history.q``: the shaft named ``driveline``
    (the load shaft), or the first shaft when ``driveline`` is None; None for a history
    without shafts (the drive-mode model)."""
    n_mesh = np.shape(history.half_backlash)[0]
    if np.shape(history.q)[1] <= n_mesh:
        return None
    names = tuple(history.names)
    if driveline is not None and driveline in names[n_mesh:]:
        return n_mesh + names[n_mesh:].index(driveline)
    return n_mesh
