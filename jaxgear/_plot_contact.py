"""The tooth contact figures, now :mod:`jaxgear.plotting.contact` (the numbers they draw in
:mod:`jaxgear.contact.load_distribution`); this module keeps the old import path working."""

from .plotting.contact import *  # noqa: F401,F403
from .plotting.contact import __all__, _line_color, _line_label  # noqa: F401
from .contact.load_distribution import (MM, contact_line_grid, mean_force,  # noqa: F401
                                        solution_arrays)
