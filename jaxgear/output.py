"""Writing results (all-or-nothing file output, CSV tables, spectra, figures): the code
lives in :mod:`jaxgear.io.output`; this module re-exports its names under their old path."""

from .io.output import (WRITING, _sigint_held, csv_bytes, current_umask, figure_bytes,  # noqa: F401
                        history_columns, npz_bytes, spectrum, write_all)
