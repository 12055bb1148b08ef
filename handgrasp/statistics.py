"""Summaries of samples: central intervals of seed bands, SD draws and chain ends."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pandas as pd

__all__ = ["interval"]


def interval(values: pd.Series | npt.ArrayLike, level: float = 0.95) -> dict[str, float | None]:
    """Central ``level`` interval, median and SD of a sample (all ``None`` when it is empty)."""
    v = np.asarray(values, float)
    if not v.size:
        return {"lo": None, "hi": None, "median": None, "sd": None, "n": 0.0}
    a = 100 * (1 - level) / 2
    return {"lo": float(np.percentile(v, a)), "hi": float(np.percentile(v, 100 - a)),
            "median": float(np.median(v)), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0, "n": float(v.size)}
