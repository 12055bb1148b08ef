"""The design space of the search: what a hand design is, which designs the paper's constraints allow.

A **hand design** is, for each finger (index: N = 4 joints, thumb: N = 5),

* a tendon class (N+1, N+2, N+3 or 2N) and its template (the scenario's ``terminations``),
* a sign matrix filling that template with ±1 that is admissible (Lee & Tsai 1991, the scenario's
  ``null_test``),
* the normalised joint centres ``u ∈ [−1, 1]^N`` (centres inside the joints),
* maximal tendon tensions ``F > 0`` with ``Σ F = S`` (764 N index, 478 N thumb: the tension sums).

It is **feasible** when both fingers' MIVs meet the human floors (2.89 N, 5.37 N). Infeasible designs
are still ranked, below every feasible one, by how far they miss the floors (:func:`merit`), so a
search can start from them and walk into the feasible set.

The continuous part of a design is a flat vector for ``scipy.optimize`` (:func:`encode`,
:func:`decode`): log-tensions ``z`` (``F = S · softmax(z)``, so every tension is positive and the
sum is ``S`` whatever ``z``) and the centres ``u``, for the index then the thumb.

Everything here is a pure function of the space, arrays and an explicit ``numpy.random.Generator``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import config, montecarlo, robot, structure
from ..errors import SearchError
from ..mcmc import Evaluation

__all__ = ["DesignSpace", "Hand", "merit", "feasible", "encode", "decode", "bounds", "hand_record",
           "hand_from_record", "routing_features", "shared_features", "Z_BOUND", "SUM_RTOL"]

FINGERS = config.FINGERS
#: Bound of the log-tensions ``z``: ``F_j / S ≥ e^(−2·Z_BOUND) / m`` (about 1e-9 of the sum).
Z_BOUND = 10.0
#: Relative tolerance of a finger's tension sum (round-off of the softmax and of the projection).
SUM_RTOL = 1e-9

#: A hand design: ``{"index": FingerDesign, "thumb": FingerDesign}``.
Hand = dict


@dataclass(frozen=True)
class DesignSpace:
    """The paper's design space and constraints, taken from a scenario.

    Attributes
    ----------
    templates : dict
        ``{finger: {class: (N, m) 0/1 array}}``.
    tension_sum : dict
        ``{finger: S}`` (N).
    floors : (float, float)
        MIV floors (index, thumb) (N).
    null_test : str
        Admissibility test of the sign patterns.
    """

    templates: Mapping[str, Mapping[str, np.ndarray]]
    tension_sum: Mapping[str, float]
    floors: tuple[float, float]
    null_test: str

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> DesignSpace:
        """The space of a scenario's values (templates, tension sums, MIV floors, admissibility test)."""
        terms = config.PAPER.replace(terminations=cfg["terminations"]).terminations()
        templates = {f: {c: structure.template_from_termination(terms[f][c], config.N_JOINTS[f])
                         for c in config.CLASSES} for f in FINGERS}
        return cls(templates, {f: float(cfg[f"tension_sum_{f}"]) for f in FINGERS}, config.floors_of(cfg),
                   str(cfg["null_test"]))

    # ---------------------------------------------------------------------------------- routings

    def class_of(self, finger: str, signs: npt.ArrayLike) -> str:
        """The tendon class whose template a sign matrix fills (:class:`SearchError` if none)."""
        S = np.asarray(signs)
        for c, T in self.templates[finger].items():
            if T.shape == S.shape and np.array_equal(T, (S != 0).astype(int)):
                return c
        raise SearchError(f"{finger} sign matrix {structure.signs_to_string(S)} fills none of the templates "
                          f"{', '.join(config.CLASSES)} of this scenario's terminations")

    def random_routing(self, finger: str, cls: str, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random admissible sign matrix of ``finger`` in class ``cls`` ((N, m) int)."""
        signs, _ = montecarlo.draw_admissible(self.templates[finger][cls], rng, null_test=self.null_test)
        return signs

    def flip(self, finger: str, signs: npt.ArrayLike, rng: np.random.Generator, tries: int = 200
             ) -> np.ndarray | None:
        """An admissible neighbour of a routing: one tendon moved to the other side of one joint.

        Draws crossings (non-zero entries) uniformly until the flipped matrix is admissible, at most
        ``tries`` times; ``None`` when none was (no grasp-quality evaluation is spent on a draw).

        Returns
        -------
        (N, m) int array or None
        """
        S = np.asarray(signs, dtype=int)
        cells = np.argwhere(S != 0)
        for _ in range(int(tries)):
            i, j = cells[rng.integers(len(cells))]
            T = S.copy()
            T[i, j] = -T[i, j]
            if structure.is_admissible(T, null_test=self.null_test):
                return T
        return None

    def equal_hand(self, signs: Mapping[str, npt.ArrayLike]) -> Hand:
        """The hand with these routings, centred joints and equal tensions ``S / m``."""
        out = {}
        for f in FINGERS:
            s = np.asarray(signs[f], dtype=int)
            if self.null_test == "lp":  # drawn or checked by this same test: skip repeating it
                robot.note_admissible(s)
            out[f] = robot.FingerDesign.equal_tensions(f, s, total=self.tension_sum[f])
        return out

    # ---------------------------------------------------------------------------------- checks

    def check_hand(self, hand: Mapping[str, robot.FingerDesign], ev: Evaluation | None = None) -> None:
        """Raise :class:`SearchError` unless ``hand`` lies in the space (and, given ``ev``, meets the floors).

        Checks each finger's routing against the templates and admissibility, centres in
        ``[−1, 1]``, tensions positive with the finger's tension sum (relative :data:`SUM_RTOL`).
        """
        for f in FINGERS:
            d = hand[f]
            self.class_of(f, d.signs)
            if not structure.is_admissible(d.signs, null_test=self.null_test):
                raise SearchError(f"{f} routing {structure.signs_to_string(d.signs)} is not admissible")
            if np.any(np.abs(d.centres) > 1.0):
                raise SearchError(f"{f} joint centres {d.centres.tolist()} leave the joints ([-1, 1])")
            S = self.tension_sum[f]
            if np.any(d.tensions <= 0) or abs(float(d.tensions.sum()) - S) > SUM_RTOL * S:
                raise SearchError(f"{f} tensions sum to {float(d.tensions.sum())!r} N; the space requires "
                                  f"positive tensions summing to {S} N")
        if ev is not None and not feasible(ev, self.floors):
            raise SearchError(f"MIVs ({ev.miv_index:.4g}, {ev.miv_thumb:.4g}) N miss the floors {self.floors} N")


# -------------------------------------------------------------------------------------- ranking

def feasible(ev: Evaluation, floors: tuple[float, float]) -> bool:
    """Whether both MIVs (N) meet their floors (N)."""
    return bool(ev.miv_index >= floors[0] and ev.miv_thumb >= floors[1])


def merit(ev: Evaluation, floors: tuple[float, float]) -> float:
    r"""The search's score of an evaluated design: GQ (N) if feasible, else minus the relative floor deficit.

    .. math::

        \text{merit} = \begin{cases} GQ & \text{both floors met} \\
        -\sum_f \max(0, 1 - \mathrm{MIV}_f / \text{floor}_f) & \text{otherwise} \end{cases}

    so every feasible design (GQ ≥ 0) ranks above every infeasible one (merit < 0).
    """
    if feasible(ev, floors):
        return float(ev.value)
    return -float(sum(max(0.0, 1.0 - m / fl) for m, fl in zip((ev.miv_index, ev.miv_thumb), floors) if fl > 0))


# -------------------------------------------------------------------------------------- continuous part

def encode(hand: Mapping[str, robot.FingerDesign]) -> np.ndarray:
    """Flat vector ``[z_index (m_i), z_thumb (m_t), u_index (4), u_thumb (5)]`` of a hand's continuous part.

    ``z = log F − mean(log F)`` (so :func:`decode` gives the same tensions back to round-off).

    Returns
    -------
    ndarray, shape (m_i + m_t + 9,)
    """
    parts = []
    for f in FINGERS:
        z = np.log(np.asarray(hand[f].tensions, float))
        parts.append(np.clip(z - z.mean(), -Z_BOUND, Z_BOUND))
    parts += [np.asarray(hand[f].centres, float) for f in FINGERS]
    return np.concatenate(parts)


def _softmax_sum(z: np.ndarray, total: float) -> np.ndarray:
    w = np.exp(z - z.max())
    return total * (w / w.sum())


def decode(x: npt.ArrayLike, hand: Mapping[str, robot.FingerDesign], space: DesignSpace) -> Hand:
    """The hand with ``hand``'s routings and the continuous part ``x`` (:func:`encode`'s layout).

    Log-tensions are clipped to ``[−Z_BOUND, Z_BOUND]`` and centres to ``[−1, 1]`` (COBYLA may step a
    hair outside its bounds), so the result always lies in the space.
    """
    x = np.asarray(x, dtype=float)
    m = {f: hand[f].n_tendons for f in FINGERS}
    n = {f: config.N_JOINTS[f] for f in FINGERS}
    zi, zt = x[:m["index"]], x[m["index"]:m["index"] + m["thumb"]]
    k = m["index"] + m["thumb"]
    ui, ut = x[k:k + n["index"]], x[k + n["index"]:k + n["index"] + n["thumb"]]
    out = {}
    for f, z, u in (("index", zi, ui), ("thumb", zt, ut)):
        out[f] = hand[f].replace(tensions=_softmax_sum(np.clip(z, -Z_BOUND, Z_BOUND), space.tension_sum[f]),
                                 centres=np.clip(u, -1.0, 1.0))
    return out


def bounds(hand: Mapping[str, robot.FingerDesign]) -> list[tuple[float, float]]:
    """Box bounds of :func:`encode`'s vector (log-tensions ``±Z_BOUND``, centres ``[−1, 1]``)."""
    m = sum(hand[f].n_tendons for f in FINGERS)
    return [(-Z_BOUND, Z_BOUND)] * m + [(-1.0, 1.0)] * sum(config.N_JOINTS[f] for f in FINGERS)


# -------------------------------------------------------------------------------------- records

def hand_record(hand: Mapping[str, robot.FingerDesign], ev: Evaluation, space: DesignSpace) -> dict[str, Any]:
    """The JSON record of an evaluated hand (the study's hand-record layout plus each finger's class).

    ``{"index": {"class", "signs", "centres", "tensions"}, "thumb": {...}, "gq", "miv_index",
    "miv_thumb", "feasible"}`` (N, normalised centres).
    """
    rec: dict[str, Any] = {}
    for f in FINGERS:
        d = hand[f]
        rec[f] = {"class": space.class_of(f, d.signs), "signs": structure.signs_to_string(d.signs),
                  "centres": [float(v) for v in d.centres], "tensions": [float(v) for v in d.tensions]}
    rec.update(gq=float(ev.value), miv_index=float(ev.miv_index), miv_thumb=float(ev.miv_thumb),
               feasible=feasible(ev, space.floors))
    return rec


def hand_from_record(rec: Mapping[str, Any]) -> Hand:
    """The hand (:class:`handgrasp.robot.FingerDesign` per finger) of a hand record."""
    return {f: robot.FingerDesign(f, structure.signs_from_string(rec[f]["signs"]),
                                  np.asarray(rec[f]["centres"], float), np.asarray(rec[f]["tensions"], float))
            for f in FINGERS}


def routing_features(rec: Mapping[str, Any]) -> dict[str, Any]:
    """Routing features of a hand record, per finger.

    For each finger: ``class``, ``tendons`` (m), ``flexor_side`` / ``extensor_side`` (tendons on the
    flexion/abduction (+) and the extension/adduction (−) side of each joint, proximal to distal),
    ``pure_flexors`` / ``pure_extensors`` (tendons on the + (−) side of every joint they cross),
    ``distal_flexion_tension_share`` (share of the tension sum on the + side of the distal joint),
    ``largest_tendon_share`` (the strongest tendon's share of the sum), ``largest_tendon_joints``
    (joints it crosses) and ``largest_tendon_distal_side`` (``"+"`` or ``"-"``: its side of the last
    joint it crosses).

    Returns
    -------
    dict
        ``{"index": {...}, "thumb": {...}}`` of plain ints, lists and floats.
    """
    out = {}
    for f in FINGERS:
        S = structure.signs_from_string(rec[f]["signs"])
        F = np.asarray(rec[f]["tensions"], float)
        crossed = S != 0
        pure_plus = int(np.sum(np.all((S > 0) | ~crossed, axis=0)))
        pure_minus = int(np.sum(np.all((S < 0) | ~crossed, axis=0)))
        out[f] = {"class": rec[f].get("class"), "tendons": int(S.shape[1]),
                  "flexor_side": [int(v) for v in (S > 0).sum(axis=1)],
                  "extensor_side": [int(v) for v in (S < 0).sum(axis=1)],
                  "pure_flexors": pure_plus, "pure_extensors": pure_minus,
                  "distal_flexion_tension_share": float(F[S[-1] > 0].sum() / F.sum())}
        j = int(np.argmax(F))  # the first of equal maxima
        crossed_j = np.flatnonzero(S[:, j])
        out[f].update(largest_tendon_share=float(F[j] / F.sum()), largest_tendon_joints=int(crossed_j.size),
                      largest_tendon_distal_side="+" if S[crossed_j[-1], j] > 0 else "-")
    return out


def shared_features(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The discrete routing features (:func:`routing_features`) equal in every record.

    Returns
    -------
    dict
        ``{"<finger>.<feature>": value}`` for each integer/list/class feature with the same value in
        all ``records`` (the tension share, a continuous number, is left out).
    """
    feats = [routing_features(r) for r in records]
    out: dict[str, Any] = {}
    if not feats:
        return out
    for f in FINGERS:
        for key, val in feats[0][f].items():
            if isinstance(val, float):
                continue
            if all(x[f][key] == val for x in feats[1:]):
                out[f"{f}.{key}"] = val
    return out
