"""The design search: how far the paper's own constraints can be pushed, with more than greedy MCMC.

``handgrasp search`` explores the paper's design space (:mod:`.space`: routings of both fingers within
the templates, joint centres inside the joints, tensions with the paper's sums, the human MIV floors)
with the paper's greedy protocol as the baseline and a stronger many-start constrained local search
(:mod:`.optimisers`), each at the same budget of grasp-quality evaluations (:mod:`.evaluate`, the one
seam to the grasp model), as independent tasks on Dask distributed (:mod:`.runner`, through
:func:`handgrasp.executor.map_ordered`). Results: ``results/<scenario>/search/search.json``.
"""

from __future__ import annotations

from .evaluate import KERNEL, Budget, evaluate_hands
from .optimisers import OPTIMISERS, run_task
from .runner import (
           SEARCH_KEYS,
           SEARCH_PARAMS,
           load_search,
           plan,
           run_search,
           search_dir,
           search_provenance,
           search_timings,
)
from .space import DesignSpace, feasible, hand_from_record, hand_record, merit, routing_features, shared_features

__all__ = ["KERNEL", "Budget", "evaluate_hands", "OPTIMISERS", "run_task", "SEARCH_KEYS", "SEARCH_PARAMS",
           "load_search", "plan", "run_search", "search_dir", "search_provenance", "search_timings", "DesignSpace",
           "feasible", "hand_from_record", "hand_record", "merit", "routing_features", "shared_features"]
