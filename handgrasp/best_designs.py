"""The paper's own best designs (IJRR Fig. 9, Results #1 and #2) in our model, their joint centres by our step 1.

The paper draws the routings and the maximal-tension bars of its two best designs (read into
``designs/fig9_result1.yaml`` and ``fig9_result2.yaml``) but not their optimised joint centres. Scored
with centred joints they cannot be compared with the paper's 34.8 / 33.1 N; here each design's centres
are optimised by the study's own step 1 (the greedy chain of :mod:`handgrasp.mcmc`, finger after
finger, the scenario's iterations, proposal width and MIV floors), from the centred start, with
several chain seeds, in the scenario's posture and contacts. If the paper's designs reach its numbers
in our model, the gap lies in our search; if not, in the model's inputs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import partial
from typing import Any

import numpy as np
import pandas as pd

from . import config, design, mcmc, robot
from .paths import DESIGNS_DIR
from .settings import GraspModel, hand_geometry

__all__ = ["FIG9_FILES", "FIG9_CLAIMS", "step1_scores", "comparison", "finding"]

#: The design files of the paper's Results #1 and #2, and the claims holding their published GQ.
FIG9_FILES = {"Result #1": "fig9_result1.yaml", "Result #2": "fig9_result2.yaml"}
FIG9_CLAIMS = {"Result #1": "best_design_1", "Result #2": "best_design_2"}
#: Stream of these chains (apart from the study's: ``spawn_key`` (this, design, seed, finger)).
_STREAM = 91


def _hand(name: str) -> dict[str, robot.FingerDesign]:
    d = design.load_design(DESIGNS_DIR / FIG9_FILES[name])
    out = {}
    for f in config.FINGERS:
        fd = d.finger(f).robot_design()
        assert fd is not None  # the Fig. 9 files give sign patterns
        out[f] = fd
    return out


def _quality(hand: Mapping[str, robot.FingerDesign], cfg: Mapping[str, Any]) -> mcmc.Evaluation:
    q, mi, mt = robot.hand_quality(hand["index"], hand["thumb"], **hand_geometry(cfg),
                                   grasp_model=GraspModel.of(cfg))
    return mcmc.Evaluation(float(q.value), float(mi), float(mt))


def _rng(cfg: Mapping[str, Any], design: int, seed: int, finger: int, phase: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(cfg["seed"], spawn_key=(_STREAM, design, int(seed), finger,
                                                                                  phase)))


def step1_scores(cfg: Mapping[str, Any], seeds: Sequence[int] = range(5), with_floors: bool = True) -> pd.DataFrame:
    """GQ of each Fig. 9 design with centred joints and after our step 1, per chain seed.

    Parameters
    ----------
    cfg : mapping
        A scenario's values: its posture, contacts, grasp model, floors and step-1 settings enter.
    seeds : sequence of int
        Chain seeds (each a stream of its own).
    with_floors : bool
        Accept only states meeting both human MIV floors (the study's step 1). The drawn designs with
        centred joints start below them, so first each finger's chain moves its centres to raise
        ``min(1, MIV / floor)`` (the same proposals, as many iterations), then step 1 runs from there;
        if a finger never reaches its floor, step 1 accepts no move. ``False`` drops the floors, to
        show what the routing and tensions reach without them (the MIVs are reported either way).

    Returns
    -------
    DataFrame
        One row per (design, seed): ``design``, ``seed``, ``gq_centred``, ``gq_step1`` (N),
        ``miv_index``, ``miv_thumb`` (N, after step 1), ``floors``, ``step1_moves_index`` /
        ``_thumb`` (accepted step-1 moves) and ``claim`` (the claim holding the published GQ).
    """
    rows = []
    floors = config.floors_of(cfg) if with_floors else (0.0, 0.0)
    geometry = hand_geometry(cfg)
    propose = partial(mcmc.propose_centres, sigma=mcmc.centre_sigma(cfg["sigma_centres"]))
    for k, name in enumerate(FIG9_FILES):
        start = _hand(name)
        centred = _quality(start, cfg)
        for seed in seeds:
            hand = dict(start)
            order = cfg["finger_order"].split(",")
            for j, finger in enumerate(order if with_floors else ()):
                # first every finger to its floor: maximise min(1, MIV / floor) over its own centres (a
                # finger's MIV depends on its centres alone), since step 1 accepts only states meeting both
                f = config.FINGERS.index(finger)

                def reach(u: np.ndarray, finger: str = finger, f: int = f, hand: dict = hand) -> mcmc.Evaluation:
                    miv = robot.finger_forceset(hand[finger].replace(centres=u), posture=geometry[f"{finger}_posture"],
                                                contact=geometry[f"{finger}_contact"]).miv
                    return mcmc.Evaluation(min(1.0, float(miv) / floors[f]), math.inf, math.inf)

                chain = mcmc.run_chain(hand[finger].centres, reach, propose, cfg["n_iter_centres"],
                                       _rng(cfg, k, seed, j, phase=1), floors=(0.0, 0.0), checkpoint_every=0,
                                       min_gain=cfg["min_relative_gain"])
                hand[finger] = hand[finger].replace(centres=chain.final_state)
            moves = {}
            for j, finger in enumerate(order):

                def objective(u: np.ndarray, finger: str = finger, hand: dict = hand) -> mcmc.Evaluation:
                    return _quality({**hand, finger: hand[finger].replace(centres=u)}, cfg)

                chain = mcmc.run_chain(hand[finger].centres, objective, propose, cfg["n_iter_centres"],
                                       _rng(cfg, k, seed, j, phase=2), floors=floors, checkpoint_every=0,
                                       min_gain=cfg["min_relative_gain"])
                hand[finger] = hand[finger].replace(centres=chain.final_state)
                moves[finger] = int(chain.accepted[1:].sum())
            final = _quality(hand, cfg)
            rows.append({"design": name, "seed": int(seed), "gq_centred": centred.value, "gq_step1": final.value,
                         "miv_index": final.miv_index, "miv_thumb": final.miv_thumb, "floors": with_floors,
                         **{f"step1_moves_{f}": moves[f] for f in config.FINGERS},
                         "claim": FIG9_CLAIMS[name]})
    return pd.DataFrame(rows)


def comparison(readings: Mapping[str, Mapping[str, Any]], seeds: Sequence[int] = range(3)) -> pd.DataFrame:
    """Both Fig. 9 designs under several readings: centred, after step 1 with and without the floors.

    Parameters
    ----------
    readings : mapping
        ``{label: scenario values}`` (e.g. the default and the calibrated reading).
    seeds : sequence of int
        Chain seeds of each step 1.

    Returns
    -------
    DataFrame
        One row per (design, reading): ``design``, ``reading``, ``paper`` (N), ``centred`` (N),
        ``step1_floors_best`` (N, the best over the seeds), ``step1_floors_mivs`` (text, its two MIVs),
        ``step1_free_best`` (N, without the floors) and ``step1_free_mivs``.
    """
    from .published import paper_value

    rows = []
    for label, cfg in readings.items():
        parts = {flag: step1_scores(cfg, seeds, with_floors=flag) for flag in (True, False)}
        for name in FIG9_FILES:
            paper = paper_value(FIG9_CLAIMS[name])
            assert not isinstance(paper, tuple)  # a single published value per design
            row: dict[str, Any] = {"design": name, "reading": label, "paper": float(paper)}
            for flag, tag in ((True, "floors"), (False, "free")):
                d = parts[flag][parts[flag]["design"] == name]
                best = d.loc[d["gq_step1"].idxmax()]
                row["centred"] = float(best["gq_centred"])
                row[f"step1_{tag}_best"] = float(best["gq_step1"])
                row[f"step1_{tag}_mivs"] = f"{best['miv_index']:.2f} / {best['miv_thumb']:.2f}"
            rows.append(row)
    return pd.DataFrame(rows)


def finding(table: pd.DataFrame, reading: str, tolerance: float = 0.1) -> str:
    """What :func:`comparison` says about one reading, in one sentence (the paper's value met within ``tolerance``)."""
    d = table[table["reading"] == reading]
    reach_floors = bool((d["step1_floors_best"] >= (1 - tolerance) * d["paper"]).all())
    reach_free = bool((d["step1_free_best"] >= (1 - tolerance) * d["paper"]).all())
    if reach_floors:
        return ("With the floors met, our step 1 brings both drawn designs to within "
                f"{100 * tolerance:.0f} % of the paper's values: the gap of the study lies in its search.")
    if reach_free:
        return ("Only without the MIV floors does our step 1 bring both drawn designs to within "
                f"{100 * tolerance:.0f} % of the paper's values; with the floors met it stays below: in our model "
                "these routings and tension bars do not reach the paper's grasp quality under the human floors, so "
                "the gap lies in the model's inputs (or the unprinted centres and the bars' reading), not in the "
                "search alone.")
    return (f"Even without the MIV floors our step 1 leaves the drawn designs more than {100 * tolerance:.0f} % "
            "below the paper's values: the gap lies in the model's inputs or in the designs' reading.")
