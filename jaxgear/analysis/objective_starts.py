"""Where each run of an objective starts: a state and a shaft angle per (branch, speed),
from a preliminary continuation sweep or from the static equilibrium (constants: no
gradient flows into them)."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from ..model.equations import GearTrainModel, static_equilibrium
from ..model.graph import GearTrain
from ..model.params import Drivetrain
from .sweep import sweep_continuation
from .windows import Windows, check_rpm_grid

#: Branch codes of :class:`Starts`.
BRANCHES = ("up", "down", "equilibrium")


class Starts(eqx.Module):
    """Initial states of the runs of an objective, one per (branch, speed); constants.

    Attributes:
        rpm: speeds (rev/min), shape (S,).
        y0: states (SI), shape (S, 2 dof).
        theta0: input-shaft angles (rad), shape (S,).
        ze_ref: the ripple order the states belong to (phase reference).
        eq_ref: the static equilibrium of the system the states belong to, (2 dof,):
            a run starts from ``y0 + (equilibrium(system) - eq_ref)``, so the start
            follows the static equilibrium when a parameter moves it (backlash,
            static deflection, kt).
        branch: branch code of each entry, shape (S,): 0 up, 1 down, 2 equilibrium
            (:data:`BRANCHES`; an array, so objectives that differ only in it share
            one compilation).
        settled: True when the states are steady (settle ``settle_revs``), False
            from the equilibrium (settle ``start_revs``).
    """

    rpm: jnp.ndarray
    y0: jnp.ndarray
    theta0: jnp.ndarray
    ze_ref: jnp.ndarray
    eq_ref: jnp.ndarray
    branch: jnp.ndarray
    settled: bool = eqx.field(static=True)

    @property
    def size(self) -> int:
        return int(self.rpm.shape[0])

    @property
    def labels(self) -> list[str]:
        """Branch name of each entry."""
        return [BRANCHES[int(c)] for c in np.asarray(self.branch)]

    def select(self, index) -> "Starts":
        """The entries ``index`` (an int, slice or index array) as a new :class:`Starts`."""
        idx = np.atleast_1d(np.arange(self.size)[index])
        take = lambda a: jnp.asarray(a)[idx]  # noqa: E731
        return Starts(rpm=take(self.rpm), y0=take(self.y0), theta0=take(self.theta0),
                      ze_ref=self.ze_ref, eq_ref=self.eq_ref, branch=take(self.branch),
                      settled=self.settled)


def starts_from_equilibrium(system: Drivetrain | GearTrain, model: GearTrainModel, rpm) -> Starts:
    """Every speed from the static equilibrium at shaft angle 0 (the no-impact branch)."""
    rpm = check_rpm_grid(rpm)
    eq = np.asarray(static_equilibrium(model, system))
    y = np.broadcast_to(eq, (rpm.size, eq.shape[0]))
    return Starts(rpm=jnp.asarray(rpm), y0=jnp.asarray(y), theta0=jnp.zeros(rpm.size),
                  ze_ref=jnp.asarray(float(np.asarray(system.motor.ze))), eq_ref=jnp.asarray(eq),
                  branch=jnp.full(rpm.size, 2), settled=False)


def starts_from_sweep(system: Drivetrain | GearTrain, model: GearTrainModel, rpm, branch: str = "up", *,
                      windows: Windows | None = None, at=None, progress=None) -> Starts:
    """Steady states of a continuation sweep (up, down or both) of ``system``, ``model``.

    The objective then follows the chosen branch: "up" (from low speed, the lower
    branch in a two-motion range), "down" (the upper, impacting one), or "both"
    (the two lanes, S = 2 x speeds, up first).

    Args:
        rpm: the sweep's speed grid (rev/min).
        branch: "up", "down" or "both".
        windows: the sweep's windows (default :func:`jaxgear.choose_windows`).
        at: keep only these speeds of the grid (nearest grid points), e.g. one speed
            approached from above on the down branch; default all.
        progress: passed to :func:`jaxgear.sweep_continuation` (a progress callback).
    """
    rpm = np.sort(check_rpm_grid(rpm))
    if branch not in ("up", "down", "both"):
        raise ParameterError(f"branch = {branch!r}: choose up, down or both")
    res = sweep_continuation(system, model, rpm, direction=branch, windows=windows, progress=progress)
    labs = ["up", "down"] if branch == "both" else [branch]
    keep = np.arange(rpm.size) if at is None else np.unique(
        [int(np.argmin(np.abs(rpm - r))) for r in np.atleast_1d(np.asarray(at, float))])
    y = np.concatenate([res[b].state[keep] for b in labs])
    th = np.concatenate([res[b].theta[keep] for b in labs])
    return Starts(rpm=jnp.asarray(np.tile(rpm[keep], len(labs))), y0=jnp.asarray(y),
                  theta0=jnp.asarray(th), ze_ref=jnp.asarray(float(np.asarray(system.motor.ze))),
                  eq_ref=jnp.asarray(np.asarray(static_equilibrium(model, system))),
                  branch=jnp.asarray(np.repeat([BRANCHES.index(b) for b in labs], keep.size)),
                  settled=True)
