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

from .forceset import ForceSet  # noqa: E402
from .quality import GraspQuality, grasp_quality  # noqa: E402
from .batch import grasp_quality_batch  # noqa: E402
from .structure import is_admissible  # noqa: E402
from .symbolic import verify_admissible  # noqa: E402

__all__ += ["ForceSet", "GraspQuality", "grasp_quality", "grasp_quality_batch", "is_admissible",
            "verify_admissible"]
