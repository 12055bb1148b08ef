"""Figures of the book. Compute lives elsewhere: these functions only draw.

One module per chapter (``human``, ``robot``, ``optimisation``, ``assumptions``, ``environment``);
shared helpers in :mod:`handgrasp.plotting.common`.
"""

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure; no display needed

from .common import key_numbers, show_figure, stamp_figure  # noqa: E402

__all__ = ["key_numbers", "show_figure", "stamp_figure"]
