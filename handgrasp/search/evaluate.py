"""Grasp-quality evaluations of the design search: the one seam to the grasp model, and the budget.

Every grasp quality the search computes goes through :func:`evaluate_hands`, a list of hands in, a
list of :class:`~handgrasp.mcmc.Evaluation` out. The optimisers always hand it every design they can
evaluate together (a block of random routings, the crossover grid, one step of the lock-stepped
greedy chains), so that a batch kernel amortises its per-call overhead across them.

**The kernel seam.** :data:`KERNEL` selects how: ``"batch"`` (the default since the batch kernel was
merged) builds each distinct finger's force set once (:func:`handgrasp.robot.finger_forceset`; with a
:class:`ForceSetMemo`, as a :class:`Budget` passes it, once per task for the designs seen lately) and
scores all pairs in one :func:`handgrasp.grasp_quality_batch` call; ``"per_hand"`` (before the merge,
kept for comparisons) makes one :func:`handgrasp.robot.hand_quality` call per hand. Both compute the
same exact fast metric; they agree to about 1e-14 relative, and a batch of one is bit-identical to
``per_hand``, but within a larger batch the last bits of a pair's GQ can depend on the other pairs
(padded, vectorised arithmetic). The optimisers fix every batch's composition themselves (never the
number of workers), so a search is bit-reproducible for a given kernel; the search's cache key
follows this module's source, so changing the kernel recomputes cached searches.

:class:`Budget` counts evaluations against a hard limit and records the best feasible grasp
quality after each one, which gives the GQ-versus-evaluations curves.
"""

from __future__ import annotations

import os
import signal
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import config, robot
from ..batch import grasp_quality_batch
from ..errors import SearchError
from ..forceset import ForceSet
from ..mcmc import Evaluation
from ..settings import GraspModel, hand_geometry
from .space import Hand, feasible

__all__ = ["KERNEL", "KERNELS", "evaluate_hands", "ForceSetMemo", "Budget", "BudgetExhaustedError", "KILL_ENV"]

#: The evaluation kernel: ``"batch"`` (:func:`handgrasp.grasp_quality_batch`) or ``"per_hand"``.
KERNEL = "batch"
KERNELS = ("per_hand", "batch")

#: Test hook: ``HANDGRASP_SEARCH_KILL="<task name>@<marker file>"`` makes the worker running that task
#: kill itself (SIGKILL) half-way through its budget, once (the marker file records that it did), so the
#: tests can check that a worker lost mid-search is replaced and the result is unchanged.
KILL_ENV = "HANDGRASP_SEARCH_KILL"


def _settings(cfg: Mapping[str, Any]) -> tuple[dict[str, Any], GraspModel]:
    return hand_geometry(cfg), GraspModel.of(cfg)


def _per_hand(cfg: Mapping[str, Any], hands: Sequence[Hand]) -> list[Evaluation]:
    geometry, grasp = _settings(cfg)
    out = []
    for h in hands:
        q, mi, mt = robot.hand_quality(h["index"], h["thumb"], **geometry, grasp_model=grasp)
        out.append(Evaluation(float(q.value), float(mi), float(mt)))
    return out


class ForceSetMemo:
    """The finger force sets of the last ``size`` distinct finger designs, by their values.

    A local solver's coordinate steps and a greedy chain move one finger at a time, so the other
    finger of the next evaluation is a design already seen (a new object with the same values). Its
    :class:`~handgrasp.forceset.ForceSet` is then the one built before, and the per-finger work the
    grasp-quality kernels keep per ForceSet (the S3 hull, the finger blocks) is not done again. The key
    is everything :func:`handgrasp.robot.finger_forceset` reads: the finger, its routing, centres and
    tensions, the posture and the contact geometry.
    """

    def __init__(self, size: int = 64) -> None:
        self.size = int(size)
        self._sets: OrderedDict[tuple[Any, ...], ForceSet] = OrderedDict()

    def __len__(self) -> int:
        return len(self._sets)

    def forceset(self, d: robot.FingerDesign, posture: Any, contact: Any) -> ForceSet:
        """``robot.finger_forceset(d, posture=posture, contact=contact)``, built once for the same values.

        The least recently used force set is dropped beyond ``size``.
        """
        k = (d.finger, d.signs.shape, d.signs.tobytes(), d.centres.tobytes(), d.tensions.tobytes(), posture, contact)
        fs = self._sets.get(k)
        if fs is None:
            fs = self._sets[k] = robot.finger_forceset(d, posture=posture, contact=contact)
            while len(self._sets) > self.size:
                self._sets.popitem(last=False)
        self._sets.move_to_end(k)
        return fs


def _batch(cfg: Mapping[str, Any], hands: Sequence[Hand], memo: ForceSetMemo | None = None) -> list[Evaluation]:
    """The batch kernel: each distinct finger's force set once, one ``grasp_quality_batch`` call."""
    geometry, grasp = _settings(cfg)
    sets: dict[int, Any] = {}

    def forceset(d: robot.FingerDesign) -> Any:
        # the same FingerDesign object (the finger an optimiser holds fixed) gives the same ForceSet
        # object, whose per-finger work the kernel then does once; so do the same values seen in an
        # earlier call (``memo``)
        if id(d) not in sets:
            posture, contact = geometry[f"{d.finger}_posture"], geometry[f"{d.finger}_contact"]
            sets[id(d)] = (robot.finger_forceset(d, posture=posture, contact=contact) if memo is None
                           else memo.forceset(d, posture, contact))
        return sets[id(d)]

    pairs = [(forceset(h["index"]), forceset(h["thumb"])) for h in hands]
    qs = grasp_quality_batch(pairs, grasp)
    return [Evaluation(float(q.value), float(a.miv), float(b.miv)) for q, (a, b) in zip(qs, pairs)]


def evaluate_hands(cfg: Mapping[str, Any], hands: Sequence[Hand], memo: ForceSetMemo | None = None
                   ) -> list[Evaluation]:
    """Grasp quality and both MIVs of each hand.

    Parameters
    ----------
    cfg : mapping
        Scenario values (grasp model, postures, contact geometry).
    hands : sequence of dict
        ``{"index": FingerDesign, "thumb": FingerDesign}`` each, B hands.
    memo : ForceSetMemo or None
        Finger force sets of earlier calls (batch kernel only), reused for a finger with the same
        values, posture and contact; None builds every force set.

    Returns
    -------
    list of Evaluation
        B evaluations in input order: ``value`` = GQ (N), ``miv_index``, ``miv_thumb`` (N).
    """
    if not hands:
        return []
    return _batch(cfg, hands, memo) if KERNEL == "batch" else _per_hand(cfg, hands)


class BudgetExhaustedError(Exception):
    """Raised by :meth:`Budget.evaluate` (or a local solve's allotment) when no evaluation is left."""


class Budget:
    """A hard limit of grasp-quality evaluations, and the best feasible GQ after each one.

    Parameters
    ----------
    cfg : mapping
        Scenario values.
    limit : int
        Evaluations allowed.
    name : str
        The task's name (for the :data:`KILL_ENV` test hook).

    Attributes
    ----------
    used : int
        Evaluations so far.
    best : list of float
        ``best[k]``: the highest GQ (N) of a feasible design among the first ``k + 1`` evaluations
        (NaN before the first feasible one).
    """

    def __init__(self, cfg: Mapping[str, Any], limit: int, name: str = "") -> None:
        self.cfg = cfg
        self.floors = config.floors_of(cfg)
        self.limit = int(limit)
        self.used = 0
        self.best: list[float] = []
        self._best = float("nan")
        self._forcesets = ForceSetMemo()
        self._kill_at: int | None = None
        spec = os.environ.get(KILL_ENV, "")
        task, _, marker = spec.partition("@")
        if spec and task == name and marker and not Path(marker).exists():
            self._kill_at, self._marker = max(1, self.limit // 2), marker

    @property
    def left(self) -> int:
        """Evaluations still allowed."""
        return self.limit - self.used

    def evaluate(self, hands: Sequence[Hand]) -> list[Evaluation]:
        """:func:`evaluate_hands`, counted; :class:`BudgetExhaustedError` if ``hands`` needs more than is left."""
        if len(hands) > self.left:
            raise BudgetExhaustedError(f"{len(hands)} evaluations asked, {self.left} left")
        evs = evaluate_hands(self.cfg, hands, self._forcesets)
        for ev in evs:
            if feasible(ev, self.floors) and not (ev.value <= self._best):  # NaN-safe: first feasible counts
                self._best = float(ev.value)
            self.best.append(self._best)
        self.used += len(evs)
        if self._kill_at is not None and self.used >= self._kill_at:
            Path(self._marker).write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return evs

    def curve(self, points: int) -> list[float | None]:
        """Best feasible GQ (N, None before the first) after ``round(k · limit / points)`` evaluations, k = 1..points.

        Raises
        ------
        SearchError
            The budget was not used up (every optimiser must spend exactly its budget).
        """
        if self.used != self.limit:
            raise SearchError(f"task used {self.used} of its {self.limit} evaluations")
        at = np.maximum(1, np.rint(np.arange(1, points + 1) * self.limit / points).astype(int))
        return [None if self.best[k - 1] != self.best[k - 1] else float(self.best[k - 1]) for k in at]
