"""Figures of the book.  Compute lives elsewhere: these functions only draw.

One module per chapter (``human``, ``robot``, ``optimisation``); shared helpers
in :mod:`handgrasp.plotting.common`.
"""

from .common import key_numbers, show_figure, stamp_figure

__all__ = ["key_numbers", "show_figure", "stamp_figure"]
