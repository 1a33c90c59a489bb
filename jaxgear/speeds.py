"""Speed ranges as users write them (``--rpm``, spec files): the parser lives in
:mod:`jaxgear.io.speeds`; this module re-exports its names under their old path."""

from .io.speeds import (GRID_TOLERANCE, MAX_SPEEDS, _summarise, _usage, check_speeds,  # noqa: F401
                        number, parse_rpm, parse_span, parse_speed)

__all__ = ["GRID_TOLERANCE", "MAX_SPEEDS", "check_speeds", "number", "parse_rpm", "parse_span", "parse_speed"]
