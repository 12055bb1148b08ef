"""Named errors of handgrasp.

Every error is a ``ValueError`` subclass so that callers who only care about
"bad input" can catch one thing, while tests and notebooks can tell the
reasons apart.  Messages always say what was wrong *and* what is allowed.
"""

from __future__ import annotations

__all__ = [
    "HandgraspError",
    "ParameterError",
    "DataFileError",
    "InadmissibleError",
    "PostureError",
    "ResultsFileError",
    "StudyBusyError",
    "DesignFileError",
    "SearchError",
    "SchedulerError",
    "CalibrationError",
]


class HandgraspError(ValueError):
    """Base class of every error raised on purpose by handgrasp."""


class ParameterError(HandgraspError):
    """A parameter has the wrong type or lies outside its allowed range."""


class DataFileError(HandgraspError):
    """A file in ``data/`` is missing, malformed or inconsistent with its provenance record."""


class InadmissibleError(HandgraspError):
    """A structure matrix or template violates an admissibility condition (Lee & Tsai 1991)."""


class PostureError(HandgraspError):
    """A finger posture is outside the joint limits or singular for the fingertip."""


class ResultsFileError(HandgraspError):
    """A results file is truncated, corrupted or does not match its checksum/metadata."""


class StudyBusyError(HandgraspError):
    """Another study (or search) is using the same results folder."""


class DesignFileError(HandgraspError):
    """A hand-design file is missing, malformed, or has a field outside its allowed values."""


class SearchError(HandgraspError):
    """A design-search argument or parameter combination is not allowed (the message says what is)."""


class SchedulerError(HandgraspError):
    """A Dask scheduler cannot be reached or lost the search's tasks (workers killed too often)."""


class CalibrationError(HandgraspError):
    """A calibration target's computed value is missing, not a finite number, or cannot enter the objective."""
