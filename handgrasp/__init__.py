"""handgrasp: reproducible grasp analysis of tendon-driven hands.

Reproduces and extends Inouye & Valero-Cuevas, "Anthropomorphic tendon-driven
robotic hands can exceed human grasping capabilities following optimization",
IJRR 2013 (DOI 10.1177/0278364913504247).
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import (  # noqa: E402
    DataFileError,
    HandgraspError,
    InadmissibleError,
    ParameterError,
    PostureError,
    ResultsFileError,
)

__all__ = [
    "__version__",
    "HandgraspError",
    "ParameterError",
    "DataFileError",
    "InadmissibleError",
    "PostureError",
    "ResultsFileError",
]

# The geometry engine and the robot model are imported when present so that
# the package stays importable while modules are being added.
try:  # pragma: no cover - transitional
    from .forceset import ForceSet  # noqa: F401
    from .quality import GraspQuality, grasp_quality  # noqa: F401

    __all__ += ["ForceSet", "GraspQuality", "grasp_quality"]
except ImportError:  # pragma: no cover
    pass
