"""The package version (base layer: any module may record it, e.g. in a study store)."""

__version__ = "0.1.0"
