"""Greedy Markov-chain Monte Carlo of the two optimisation steps (IJRR §2.3.2–2.3.3).

Both steps are the same greedy chain on a different state:

* **step 1, joint centres of rotation** — the state is the finger's normalised joint centres
  ``u ∈ [−1, 1]^N``; all joints are perturbed at once by independent normal numbers with a
  standard deviation of 2 % of the joint diameter. Because the diameter ``D_i`` spans
  ``Δu = 2``, that is ``σ_u = 2 · 0.02 = 0.04`` in ``u`` units for every joint. Values that
  leave ``[−1, 1]`` are *reflected* back (the technique of Santos et al. 2009);
* **step 2, maximal-tension distribution** — the state is the finger's maximal tensions
  ``F ∈ [0, S]^m`` with ``Σ F = S`` (764 N index, 478 N thumb); the proposal is an isotropic
  normal step with ``σ = 2 % of S``, reflected into the hypercube ``[0, S]^m`` and then
  projected orthogonally onto the hyperplane ``Σ F = S``.

The chain is greedy: a proposal replaces the current state only if the grasp quality rises
*and* both fingers still meet their MIV floors (2.89 N index, 5.37 N thumb; the floors are
the paper's reason for the MIV constraint; that the chain rejects a step breaking them is our
reading, gap G10 of the book's assumptions chapter).

Everything here is a pure function of arrays and an explicit ``numpy.random.Generator``.
The objective is injected (``objective(x) -> Evaluation``), so the chain logic is tested on
cheap synthetic objectives and the study plugs in the hand model. What the chains' traces say
(convergence, acceptance) is summarised in :mod:`handgrasp.statistics`; the two-tendon chain of
Fig. 5 is :mod:`handgrasp.tension_demo`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config
from .errors import ParameterError

__all__ = [
    "Evaluation",
    "Chain",
    "ChainSpec",
    "run_chains",
    "reflect",
    "project_sum",
    "propose_centres",
    "propose_tensions",
    "centre_sigma",
    "tension_sigma",
    "accepts",
    "run_chain",
    "NONNEGATIVITY",
    "CENTRE_BOUNDS",
]

#: Bounds of the normalised joint centre ``u`` (the centre may not leave the joint diameter).
CENTRE_BOUNDS = (-1.0, 1.0)

#: How step 2 keeps every tension ≥ 0 after the projection onto Σ F = S (see :func:`propose_tensions`).
NONNEGATIVITY = ("iterate", "reject")


class Evaluation(NamedTuple):
    """What the chain needs to know about one state.

    Attributes
    ----------
    value : float
        Grasp quality GQ (N), the quantity being maximised.
    miv_index, miv_thumb : float
        Maximal isotropic value of each finger's feasible force set (N).
    """

    value: float
    miv_index: float
    miv_thumb: float


def centre_sigma(sigma_fraction: float | None = None) -> float:
    """Step-size of the joint-centre proposal in normalised ``u`` units.

    The paper's σ is ``sigma_fraction`` of the joint diameter ``D``; ``u`` maps ``D`` onto
    the interval ``[−1, 1]`` of length 2, so ``σ_u = 2 · sigma_fraction`` whatever the joint.
    ``None`` = the scenario's ``sigma_centres`` (``params/paper.yaml``: 0.02).
    """
    return 2.0 * float(config.PAPER["sigma_centres"] if sigma_fraction is None else sigma_fraction)


def tension_sigma(total: float, sigma_fraction: float | None = None) -> float:
    """Step-size (N) of the tension proposal: ``sigma_fraction`` of the tension sum ``S`` (N).

    ``None`` = the scenario's ``sigma_tensions`` (``params/paper.yaml``: 0.02).
    """
    return float(config.PAPER["sigma_tensions"] if sigma_fraction is None else sigma_fraction) * float(total)


def reflect(x: npt.ArrayLike, low: npt.ArrayLike, high: npt.ArrayLike) -> np.ndarray:
    r"""Reflect ``x`` back into ``[low, high]``, repeating until it lies inside.

    Each reflection maps ``x > high`` to ``2·high − x`` and ``x < low`` to ``2·low − x``.
    Repeating that is a triangle wave of period ``2 (high − low)``, evaluated here in closed
    form (so a very large excursion costs no more than a small one). Points already inside
    are returned unchanged, bit for bit.

    Parameters
    ----------
    x : array_like, shape (n,) or any
        Points (any units).
    low, high : float or array_like broadcastable to ``x``
        Bounds with ``low < high``.

    Returns
    -------
    ndarray, same shape as ``x``
        The reflected points, each in ``[low, high]``.

    Notes
    -----
    With :math:`w = h - \ell` (:math:`\ell` = ``low``, :math:`h` = ``high``), elementwise,

    .. math::

        \operatorname{reflect}(x) = \begin{cases}
            x & \ell \le x \le h, \\
            \ell + \min(y,\ 2w - y), \quad y = (x - \ell) \bmod 2w & \text{otherwise},
        \end{cases}

    clipped to :math:`[\ell, h]` against round-off: the closed form of repeating
    :math:`x \mapsto 2h - x` (:math:`x > h`) and :math:`x \mapsto 2\ell - x` (:math:`x < \ell`).
    """
    x = np.asarray(x, dtype=float)
    low = np.broadcast_to(np.asarray(low, dtype=float), x.shape)
    high = np.broadcast_to(np.asarray(high, dtype=float), x.shape)
    if np.any(~(high > low)):
        raise ParameterError(f"reflect needs low < high, got low={low.min()}, high={high.max()}")
    if not np.all(np.isfinite(x)):
        raise ParameterError("reflect needs finite values")
    inside = (x >= low) & (x <= high)
    width = high - low
    y = np.mod(x - low, 2.0 * width)
    y = np.where(y > width, 2.0 * width - y, y)
    # rounding in the modular arithmetic must not leak a hair outside the bounds
    folded = np.clip(low + y, low, high)
    return np.where(inside, x, folded)


def project_sum(F: npt.ArrayLike, total: float) -> np.ndarray:
    r"""Orthogonal projection onto the hyperplane ``Σ F = total``.

    ``F ← F − ((Σ F − total) / n) · 1`` (the paper's Fig. 5: the step from the reflected
    point to the sum line is perpendicular to it).

    Parameters
    ----------
    F : array_like, shape (n,)
        Maximal tendon tensions (N).
    total : float
        Tension sum ``S`` (N).

    Returns
    -------
    ndarray, shape (n,)
        Projected tensions; they may be negative if ``F`` had a small component (see
        :func:`propose_tensions`).

    Notes
    -----
    The projection onto :math:`H_S = \{ F \in \mathbb{R}^n : \mathbf 1 \cdot F = S \}` is

    .. math::

        \Pi_{H_S}(F) = \operatorname*{arg\,min}_{G \in H_S} \lVert G - F \rVert
        = F - \frac{\mathbf 1 \cdot F - S}{n}\, \mathbf 1.
    """
    F = np.asarray(F, dtype=float)
    return F - (F.sum() - float(total)) / F.size


def propose_centres(u: npt.ArrayLike, rng: np.random.Generator, *, sigma: float | None = None,
                    bounds: tuple[float, float] = CENTRE_BOUNDS) -> tuple[np.ndarray, bool]:
    r"""Step-1 proposal: all joint centres at once, ``u' = reflect(u + N(0, σ²))``.

    Parameters
    ----------
    u : array_like, shape (N,)
        Current normalised joint centres.
    rng : numpy.random.Generator
        The chain's own stream.
    sigma : float or None
        Standard deviation in ``u`` units; ``None`` = :func:`centre_sigma` of the scenario's
        ``sigma_centres`` (0.04 = 2 % of the joint diameter).
    bounds : (float, float)
        Allowed interval of ``u``.

    Returns
    -------
    proposal : ndarray, shape (N,)
    valid : bool
        Always ``True`` (reflection always lands inside).

    Notes
    -----
    .. math::

        u' = \operatorname{reflect}_{[-1, 1]}(u + \xi), \qquad
        \xi \sim \mathcal N(0, \sigma^2 I_N), \qquad \sigma = 2 \cdot 0.02 = 0.04

    (:func:`reflect`; book § methods-mcmc).
    """
    u = np.asarray(u, dtype=float)
    step = rng.normal(0.0, centre_sigma() if sigma is None else sigma, size=u.shape)
    return reflect(u + step, bounds[0], bounds[1]), True


def propose_tensions(
    F: npt.ArrayLike,
    rng: np.random.Generator,
    *,
    total: float,
    sigma: float,
    nonnegativity: str | None = None,
    max_rounds: int | None = None,
) -> tuple[np.ndarray, bool]:
    r"""Step-2 proposal: normal step, reflection into ``[0, S]^n``, projection onto ``Σ F = S``.

    The projection can push a small tension below zero (a tendon cannot push). What then
    happens is left open by the paper (book § methods-mcmc); ``nonnegativity`` names the choice.
    A valid proposal has every tension strictly > 0: a tendon of zero maximal tension would be
    a removed tendon, i.e. another structure matrix.

    * ``"iterate"`` (default): alternate reflection into ``[0, S]^n`` and projection until
      every tension is > 0, at most ``max_rounds`` rounds; if that fails the proposal is
      invalid. Each round moves the point by the reflected excess only, so for the paper's
      small steps it ends after one or two rounds and keeps the proposal symmetric near the
      boundary, as a plain reflection would;
    * ``"reject"``: a proposal with a negative tension is invalid (counted as a rejected
      iteration, without evaluating the grasp).

    Parameters
    ----------
    F : array_like, shape (n,)
        Current maximal tensions (N), ``Σ F = total``, all ≥ 0.
    rng : numpy.random.Generator
        The chain's own stream.
    total : float
        Tension sum ``S`` (N).
    sigma : float
        Standard deviation of each component's step (N), e.g. ``0.02 · S``.
    nonnegativity : {"iterate", "reject"} or None
        ``None`` = the scenario's ``nonnegativity`` (``params/paper.yaml``: ``"iterate"``).
    max_rounds : int or None
        Cap on reflection/projection rounds for ``"iterate"``; ``None`` = the scenario's
        ``max_rounds`` (50).

    Returns
    -------
    proposal : ndarray, shape (n,)
        Tensions summing to ``total`` (to rounding); all > 0 when ``valid``.
    valid : bool

    Notes
    -----
    With :func:`reflect` into :math:`[0, S]^n` and :func:`project_sum` :math:`\Pi` onto
    :math:`\mathbf 1 \cdot F = S`,

    .. math::

        F' = \Pi\big(\operatorname{reflect}_{[0, S]^n}(F + \xi)\big), \qquad
        \xi \sim \mathcal N(0, \sigma^2 I_n),

    valid iff :math:`F' > 0` componentwise. ``"iterate"`` repeats
    :math:`F' \leftarrow \Pi(\operatorname{reflect}_{[0, S]^n}(F'))` up to ``max_rounds`` times
    until it is (book § methods-mcmc).
    """
    if nonnegativity is None:
        nonnegativity = str(config.PAPER["nonnegativity"])
    if max_rounds is None:
        max_rounds = int(config.PAPER["max_rounds"])
    if nonnegativity not in NONNEGATIVITY:
        raise ParameterError(f"nonnegativity={nonnegativity!r} is not allowed: expected one of {NONNEGATIVITY}")
    F = np.asarray(F, dtype=float)
    total = float(total)
    step = rng.normal(0.0, sigma, size=F.shape)
    x = project_sum(reflect(F + step, 0.0, total), total)
    if np.all(x > 0.0):
        return x, True
    if nonnegativity == "reject":
        return x, False
    for _ in range(max_rounds):
        x = project_sum(reflect(x, 0.0, total), total)
        if np.all(x > 0.0):
            return x, True
    return x, False


def accepts(
    candidate: Evaluation, current: Evaluation, floors: tuple[float, float], min_gain: float | None = None
) -> bool:
    r"""Greedy acceptance: GQ higher by more than ``min_gain`` (relative) and both MIV floors met.

    ``min_gain`` exists because the GQ landscape has exact plateaus (e.g. when the
    MIV face of one finger limits the friction-cone cut): with a bare ``>`` a
    proposal on a plateau would be accepted or not by the last bit of round-off, so
    the whole chain would depend on floating-point details of the engine.  A
    relative threshold of 1e-9 is far above round-off (1e-15) and far below any
    physically meaningful gain. ``None`` = the scenario's ``min_relative_gain``.

    Notes
    -----
    With the candidate :math:`c`, the current state :math:`s`, the floors
    :math:`(\underline m_{\mathrm{index}}, \underline m_{\mathrm{thumb}})` and
    :math:`\epsilon` = ``min_gain``,

    .. math::

        \operatorname{accepts}(c, s) \iff
        \mathrm{GQ}_c > \mathrm{GQ}_s + \epsilon\, |\mathrm{GQ}_s|
        \ \wedge\ \mathrm{MIV}_{\mathrm{index}, c} \ge \underline m_{\mathrm{index}}
        \ \wedge\ \mathrm{MIV}_{\mathrm{thumb}, c} \ge \underline m_{\mathrm{thumb}}.
    """
    if min_gain is None:
        min_gain = float(config.PAPER["min_relative_gain"])
    return bool(
        candidate.value > current.value + min_gain * abs(current.value)
        and candidate.miv_index >= floors[0]
        and candidate.miv_thumb >= floors[1]
    )


@dataclass(frozen=True, eq=False)
class Chain:
    """The full trace of one greedy chain.

    Row 0 is the starting state (its "proposal" is the start itself, ``accepted`` True);
    row ``k`` is iteration ``k``. ``d`` is the state dimension (joints or tendons).

    Attributes
    ----------
    proposal : ndarray, shape (n_iter + 1, d)
        Proposed state at each iteration.
    state : ndarray, shape (n_iter + 1, d)
        Accepted (current) state after each iteration.
    value_proposal, miv_index_proposal, miv_thumb_proposal : ndarray, shape (n_iter + 1,)
        GQ and MIVs (N) of each proposal (NaN when the proposal was invalid and not evaluated).
    value, miv_index, miv_thumb : ndarray, shape (n_iter + 1,)
        GQ and MIVs (N) of the current state after each iteration (``value`` never decreases).
    accepted, valid : ndarray of bool, shape (n_iter + 1,)
    """

    proposal: np.ndarray
    state: np.ndarray
    value_proposal: np.ndarray
    miv_index_proposal: np.ndarray
    miv_thumb_proposal: np.ndarray
    value: np.ndarray
    miv_index: np.ndarray
    miv_thumb: np.ndarray
    accepted: np.ndarray
    valid: np.ndarray

    @property
    def n_iter(self) -> int:
        """Number of iterations (rows minus the start)."""
        return len(self.value) - 1

    @property
    def final_state(self) -> np.ndarray:
        """The state after the last iteration (a copy)."""
        return self.state[-1].copy()

    @property
    def final(self) -> Evaluation:
        """GQ and MIVs of the final state."""
        return Evaluation(float(self.value[-1]), float(self.miv_index[-1]), float(self.miv_thumb[-1]))

    def to_frame(self, **labels: Any) -> pd.DataFrame:
        """Tidy trace: one row per iteration, ``proposal_k`` / ``state_k`` columns, plus ``labels``."""
        d = self.state.shape[1]
        cols: dict[str, Any] = {k: v for k, v in labels.items()}
        cols["iteration"] = np.arange(self.n_iter + 1)
        cols["accepted"] = self.accepted
        cols["valid"] = self.valid
        cols["gq_proposal"] = self.value_proposal
        cols["miv_index_proposal"] = self.miv_index_proposal
        cols["miv_thumb_proposal"] = self.miv_thumb_proposal
        cols["gq"] = self.value
        cols["miv_index"] = self.miv_index
        cols["miv_thumb"] = self.miv_thumb
        for k in range(d):
            cols[f"proposal_{k}"] = self.proposal[:, k]
        for k in range(d):
            cols[f"state_{k}"] = self.state[:, k]
        n = self.n_iter + 1
        return pd.DataFrame({k: (np.repeat(v, n) if np.ndim(v) == 0 else v) for k, v in cols.items()})

    @classmethod
    def from_frame(cls, df: pd.DataFrame) -> "Chain":
        """Inverse of :meth:`to_frame` (label columns are ignored)."""
        df = df.sort_values("iteration")
        d = sum(1 for c in df.columns if c.startswith("state_"))
        return cls(
            proposal=df[[f"proposal_{k}" for k in range(d)]].to_numpy(float),
            state=df[[f"state_{k}" for k in range(d)]].to_numpy(float),
            value_proposal=df["gq_proposal"].to_numpy(float),
            miv_index_proposal=df["miv_index_proposal"].to_numpy(float),
            miv_thumb_proposal=df["miv_thumb_proposal"].to_numpy(float),
            value=df["gq"].to_numpy(float),
            miv_index=df["miv_index"].to_numpy(float),
            miv_thumb=df["miv_thumb"].to_numpy(float),
            accepted=df["accepted"].to_numpy(bool),
            valid=df["valid"].to_numpy(bool),
        )

    def fraction_of_gain(self, iteration: int) -> float:
        """Share of the chain's total GQ improvement reached by ``iteration`` (NaN if no gain)."""
        gain = self.value[-1] - self.value[0]
        if gain <= 0:
            return float("nan")
        return float((self.value[min(iteration, self.n_iter)] - self.value[0]) / gain)


_ROW = ("proposal", "state", "value_proposal", "miv_index_proposal", "miv_thumb_proposal",
        "value", "miv_index", "miv_thumb", "accepted", "valid")


def run_chain(
    x0: npt.ArrayLike,
    objective: Callable[[np.ndarray], Evaluation],
    propose: Callable[[np.ndarray, np.random.Generator], tuple[np.ndarray, bool]],
    n_iter: int,
    rng: np.random.Generator,
    *,
    floors: tuple[float, float] = (config.MIV_FLOOR["index"], config.MIV_FLOOR["thumb"]),
    resume: Mapping[str, Any] | None = None,
    checkpoint: Callable[[dict[str, Any]], None] | None = None,
    checkpoint_every: int | None = None,
    min_gain: float | None = None,
) -> Chain:
    """Run one greedy MCMC chain and return its full trace.

    Parameters
    ----------
    x0 : array_like, shape (d,)
        Starting state (joint centres or tensions).
    objective : callable
        ``objective(x) -> Evaluation`` (GQ and both MIVs of the hand with state ``x``).
    propose : callable
        ``propose(x, rng) -> (proposal, valid)``, e.g. a ``functools.partial`` of
        :func:`propose_centres` or :func:`propose_tensions`.
    n_iter : int
        Number of proposals (the paper uses 150 per finger).
    rng : numpy.random.Generator
        The chain's own stream (one per chain: results never depend on the order of chains).
    floors : (float, float)
        MIV floors (index, thumb) in N that every accepted state must meet.
    resume : mapping, optional
        A checkpoint previously passed to ``checkpoint``: the chain continues from it, with the
        generator restored to its saved ``bit_generator.state``, so the finished chain is
        bit-identical to an uninterrupted one.
    checkpoint : callable, optional
        Called with a JSON-serialisable dict every ``checkpoint_every`` iterations.
    checkpoint_every : int or None
        0 = never; ``None`` = the scenario's ``checkpoint_every`` (no effect on the results).
    min_gain : float or None
        Smallest relative GQ rise that counts as an improvement (see :func:`accepts`); ``None`` =
        the scenario's ``min_relative_gain``.

    Returns
    -------
    Chain

    Notes
    -----
    The chain of :func:`run_chains` with one member: the same proposals, evaluations and decisions.
    """
    return run_chains([ChainSpec(x0, propose, n_iter, rng, resume)], lambda states: [objective(x) for _, x in states],
                      floors=floors, checkpoint=None if checkpoint is None else (lambda states: checkpoint(states[0])),
                      checkpoint_every=checkpoint_every, min_gain=min_gain)[0]


@dataclass(frozen=True, eq=False)
class ChainSpec:
    """One member of a lockstep run (:func:`run_chains`).

    Attributes
    ----------
    x0 : array_like, shape (d,)
        Starting state.
    propose : callable
        ``propose(x, rng) -> (proposal, valid)``.
    n_iter : int
        Number of proposals of this chain.
    rng : numpy.random.Generator
        The chain's own stream.
    resume : mapping or None
        A checkpoint of this chain to continue from (see :func:`run_chain`).
    """

    x0: npt.ArrayLike
    propose: Callable[[np.ndarray, np.random.Generator], tuple[np.ndarray, bool]]
    n_iter: int
    rng: np.random.Generator
    resume: Mapping[str, Any] | None = None


def run_chains(
    specs: Sequence[ChainSpec],
    objective: Callable[[Sequence[tuple[int, np.ndarray]]], Sequence[Evaluation]],
    *,
    floors: tuple[float, float] = (config.MIV_FLOOR["index"], config.MIV_FLOOR["thumb"]),
    checkpoint: Callable[[list[dict[str, Any]]], None] | None = None,
    checkpoint_every: int | None = None,
    min_gain: float | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[Chain]:
    """Advance many independent greedy chains together, scoring each iteration's proposals in one call.

    Parameters
    ----------
    specs : sequence of ChainSpec
        The chains: start, proposal kernel, length, own random stream, optional resume point and
        checkpoint sink of each.
    objective : callable
        ``objective([(c, x), ...]) -> [Evaluation, ...]``: GQ and MIVs of chain ``c``'s hand with
        state ``x``, for several chains at once (one batch call per iteration).
    checkpoint : callable, optional
        Called every ``checkpoint_every`` iterations (before the longest chain's last) with the
        checkpoints of *all* chains at once (a list in the order of ``specs``; a chain that has
        already finished is saved finished), so that a group always resumes together from one
        iteration: a resumed group then scores exactly the batches of an uninterrupted one.
    floors, checkpoint_every, min_gain
        As in :func:`run_chain`, shared by every chain.
    progress : callable, optional
        Called with the iteration number after each iteration (e.g. a progress bar's ``update``).

    Returns
    -------
    list of Chain
        In the order of ``specs``.

    Notes
    -----
    Chains stay independent: chain ``c`` draws only from its own ``rng``, in the order a lone chain
    would (one proposal per iteration, none for an evaluation), and its acceptance depends only on
    its own evaluations, so each chain equals :func:`run_chain` on its own whatever the other
    members are; only the grouping of the evaluations into calls changes.
    """
    if checkpoint_every is None:
        checkpoint_every = int(config.PAPER["checkpoint_every"])
    if min_gain is None:
        min_gain = float(config.PAPER["min_relative_gain"])
    for s in specs:
        if int(s.n_iter) != s.n_iter or s.n_iter < 0:
            raise ParameterError(f"n_iter={s.n_iter!r} is not allowed: expected an integer ≥ 0")
    n = len(specs)
    rows: list[dict[str, list[Any]]] = [{k: [] for k in _ROW} for _ in range(n)]
    plain: list[dict[str, list[Any]]] = [{} for _ in range(n)]  # rows already converted for checkpoints
    x: list[np.ndarray] = [np.empty(0)] * n
    current: list[Evaluation] = [Evaluation(float("nan"), float("nan"), float("nan"))] * n
    start = [1] * n
    fresh = []
    for c, s in enumerate(specs):
        if s.resume is not None:
            saved = s.resume["rows"]
            rows[c] = {k: [(float("nan") if v is None else v) for v in saved[k]] for k in _ROW}
            rows[c]["proposal"] = [np.asarray(v, dtype=float) for v in saved["proposal"]]
            rows[c]["state"] = [np.asarray(v, dtype=float) for v in saved["state"]]
            s.rng.bit_generator.state = s.resume["rng_state"]
            start[c] = int(s.resume["iteration"]) + 1
            x[c] = rows[c]["state"][-1]
            current[c] = Evaluation(rows[c]["value"][-1], rows[c]["miv_index"][-1], rows[c]["miv_thumb"][-1])
        else:
            x[c] = np.asarray(s.x0, dtype=float).copy()
            fresh.append(c)
    for c, ev in zip(fresh, objective([(c, x[c]) for c in fresh]) if fresh else ()):
        current[c] = Evaluation(float(ev.value), float(ev.miv_index), float(ev.miv_thumb))
        _append(rows[c], x[c], x[c], current[c], current[c], True, True)
    last = max((int(s.n_iter) for s in specs), default=0)
    for it in range(min(start, default=1), last + 1):
        active = [c for c in range(n) if start[c] <= it <= specs[c].n_iter]
        props: dict[int, tuple[np.ndarray, bool]] = {}
        for c in active:
            prop, valid = specs[c].propose(x[c], specs[c].rng)
            props[c] = (np.asarray(prop, dtype=float), bool(valid))
        todo = [c for c in active if props[c][1]]
        evals = dict(zip(todo, objective([(c, props[c][0]) for c in todo]))) if todo else {}
        for c in active:
            prop, valid = props[c]
            if valid:
                ev = evals[c]
                cand = Evaluation(float(ev.value), float(ev.miv_index), float(ev.miv_thumb))
                ok = accepts(cand, current[c], floors, min_gain)
            else:
                cand, ok = Evaluation(float("nan"), float("nan"), float("nan")), False
            if ok:
                x[c], current[c] = prop, cand
            _append(rows[c], prop, x[c], cand, current[c], ok, valid)
        if checkpoint is not None and checkpoint_every and it % checkpoint_every == 0 and it < last:
            checkpoint([_checkpoint(rows[c], min(it, int(specs[c].n_iter)), specs[c].rng, plain[c]) for c in range(n)])
        if progress is not None:
            progress(it)
    return [_chain_of(r) for r in rows]


def _chain_of(rows: Mapping[str, list[Any]]) -> Chain:
    return Chain(
        proposal=np.vstack(rows["proposal"]),
        state=np.vstack(rows["state"]),
        value_proposal=np.asarray(rows["value_proposal"], float),
        miv_index_proposal=np.asarray(rows["miv_index_proposal"], float),
        miv_thumb_proposal=np.asarray(rows["miv_thumb_proposal"], float),
        value=np.asarray(rows["value"], float),
        miv_index=np.asarray(rows["miv_index"], float),
        miv_thumb=np.asarray(rows["miv_thumb"], float),
        accepted=np.asarray(rows["accepted"], bool),
        valid=np.asarray(rows["valid"], bool),
    )


def _append(rows: dict[str, list[Any]], prop: npt.ArrayLike, x: npt.ArrayLike, cand: Evaluation,
            current: Evaluation, ok: bool, valid: bool) -> None:
    rows["proposal"].append(np.array(prop, dtype=float))
    rows["state"].append(np.array(x, dtype=float))
    rows["value_proposal"].append(cand.value)
    rows["miv_index_proposal"].append(cand.miv_index)
    rows["miv_thumb_proposal"].append(cand.miv_thumb)
    rows["value"].append(current.value)
    rows["miv_index"].append(current.miv_index)
    rows["miv_thumb"].append(current.miv_thumb)
    rows["accepted"].append(bool(ok))
    rows["valid"].append(bool(valid))


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return [float(a) for a in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    v = float(v)
    return None if v != v else v  # JSON has no NaN (invalid proposals are not evaluated)


def _checkpoint(rows: Mapping[str, list[Any]], it: int, rng: np.random.Generator,
                plain: dict[str, list[Any]]) -> dict[str, Any]:
    """The chain's state as JSON-ready values; ``plain`` keeps the rows already converted (rows are only appended)."""
    for k in _ROW:
        done = plain.setdefault(k, [])
        done.extend(_plain(v) for v in rows[k][len(done):])
    return {
        "iteration": it,
        "rows": {k: list(plain[k]) for k in _ROW},
        "rng_state": rng.bit_generator.state,
    }
