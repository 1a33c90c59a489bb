"""The figures of a design study's report: what each needs, computed here, drawn by
:mod:`jaxgear.plotting.study` (matplotlib)."""

from __future__ import annotations

from ..plotting.study import bands_figure, histogram_figure, scatter_figure, sensitivity_figure
from .analysed import AnalysedStudy
from .probability import exceedance_probability
from .summaries import percentile_bands

#: Most individual designs drawn as thin grey lines in ``bands.png``.
MAX_LINES = 50


def figures(ds, *, threshold=None, band=None, coordinate=0, jump_rtol: float = 0.25,
            max_lines: int = MAX_LINES) -> dict:
    """The report's figures, ``{file name: matplotlib Figure}``:

    * ``bands.png``: rms[coordinate] (um, or mrad for a shaft) against speed: the 5-95 %
      band shaded and the median, per branch, with up to ``max_lines`` individual designs
      as thin grey lines and the speed band of interest marked;
    * ``histogram.png``: histogram of the band maximum (um), the threshold and
      P(exceed) when ``threshold`` (m) is given;
    * ``scatter.png``: band maximum against each of the (up to 3) most influential
      parameters, designs with a jump in the band marked apart;
    * ``sensitivity.png``: S1 and ST with their confidence error bars (Sobol study), else
      |Spearman rho|; the DGSM bounds in a second panel when the store has a gradient.
    """
    return figures_of(AnalysedStudy(ds, threshold=threshold, band=band, coordinate=coordinate, jump_rtol=jump_rtol),
                      max_lines=max_lines)


def figures_of(a: AnalysedStudy, max_lines=MAX_LINES) -> dict:
    """:func:`figures` of a Dataset already analysed (:class:`AnalysedStudy`)."""
    bands = percentile_bands(a.dc, (5, 50, 95), coordinate=a.coordinate)
    exceedance = (None if a.threshold is None
                  else exceedance_probability(a.summ["band_max"].values, a.threshold))
    return {"bands.png": bands_figure(a, bands, max_lines), "histogram.png": histogram_figure(a, exceedance),
            "scatter.png": scatter_figure(a), "sensitivity.png": sensitivity_figure(a)}
