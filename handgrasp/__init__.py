"""handgrasp: reproducible grasp analysis of tendon-driven hands.

Reproduces and extends Inouye & Valero-Cuevas, "Anthropomorphic tendon-driven robotic hands can
exceed human grasping capabilities following optimization", IJRR 2013
(DOI 10.1177/0278364913504247).

The flat API: :class:`ForceSet` (a finger force set and its MIV), :func:`grasp_quality` (the
paper's metric of a two-finger pinch), :func:`grasp_quality_batch` (many pinches at once), :class:`GraspModel` and
:class:`ContactGeometry` (the grasp model and a fingertip contact, :mod:`handgrasp.settings`),
:func:`is_admissible` / :func:`verify_admissible` (structure matrices), and :mod:`handgrasp.config`
(every parameter, from ``params/paper.yaml``).
"""

from __future__ import annotations

from . import config, params
from .batch import grasp_quality_batch
from .errors import (
    DataFileError,
    DesignFileError,
    HandgraspError,
    InadmissibleError,
    ParameterError,
    PostureError,
    ResultsFileError,
    StudyBusyError,
)
from .forceset import ForceSet
from .quality import GraspQuality, grasp_quality
from .settings import ContactGeometry, GraspModel
from .structure import is_admissible
from .version import __version__

__all__ = [
    "__version__",
    "config",
    "params",
    "GraspModel",
    "ContactGeometry",
    "HandgraspError",
    "ParameterError",
    "DataFileError",
    "DesignFileError",
    "InadmissibleError",
    "PostureError",
    "ResultsFileError",
    "StudyBusyError",
    "ForceSet",
    "GraspQuality",
    "grasp_quality",
    "grasp_quality_batch",
    "is_admissible",
    "verify_admissible",
]


def __getattr__(name: str) -> object:
    # sympy takes a fifth of the package's import time and only the structure checks use it:
    # import it when verify_admissible is first asked for
    if name == "verify_admissible":
        from .symbolic import verify_admissible

        return verify_admissible
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
