"""Former home of multiple shooting, kept so that old imports work: now
:mod:`jaxgear.analysis.periodic.shooting`."""

from .periodic.shooting import (LENGTH_SCALE, RATE_SCALE, Shooting, default_segments,  # noqa: F401
                                default_steps, monodromy_at, monodromy_from_blocks, period_map,
                                rk4_located_steps, shooting, shooting_like, steps_per_revolution)

__all__ = ["Shooting", "shooting", "shooting_like", "period_map", "monodromy_at", "rk4_located_steps",
           "monodromy_from_blocks", "default_steps", "default_segments", "steps_per_revolution"]
