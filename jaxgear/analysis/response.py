"""Former home of the frequency response, kept so that old imports work: now
:mod:`jaxgear.analysis.periodic.response`."""

from .periodic.response import (LABELS, FrequencyResponse, _homotopy, _seed_unknowns,  # noqa: F401
                                frequency_response, middle_orbit)

__all__ = ["FrequencyResponse", "frequency_response", "middle_orbit", "LABELS"]
