"""The ``jaxgear`` command line: :func:`main` and one module per command family."""

from .app import console as console
from .app import main as main

__all__ = ["main", "console"]
