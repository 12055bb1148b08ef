"""The design study of IJRR §2.3 as staged, cached, resumable computation.

Monte Carlo → crossover → step 1 (joint centres) → step 2 (maximal tensions) → convergence →
summary; see :mod:`handgrasp.study.stages` for what each stage computes,
:mod:`handgrasp.study.schema` for the files it writes and :mod:`handgrasp.study.runner` for the
cache, the lock and the checkpoints.
"""

from __future__ import annotations

from .chains import finger_design
from .runner import (
                     StudyLock,
                     load_stage,
                     read_outputs,
                     results_root,
                     run_study,
                     scenario_of,
                     stage_dir,
                     stage_provenance,
                     timings,
)
from .schema import OUTPUTS, STAGE_PARAMS, STAGES, UPSTREAM, check_outputs, stage_params
from .variants import CADAVER_VARIANT, CONTACT_VARIANTS, run_variants

__all__ = ["STAGES", "UPSTREAM", "OUTPUTS", "STAGE_PARAMS", "stage_params", "check_outputs", "run_study",
           "load_stage", "read_outputs", "results_root", "scenario_of", "stage_dir", "stage_provenance", "timings",
           "finger_design", "StudyLock", "run_variants", "CONTACT_VARIANTS", "CADAVER_VARIANT"]
