"""The optimisers of the design search, each spending exactly its budget of grasp-quality evaluations.

``greedy`` — the paper's protocol (IJRR §2.3), the baseline
    Each restart is the study itself with root seed ``seed + restart`` (the study's seed, then the
    seeds of its seed band): ``n_per_class`` random admissible designs per class (the study's own
    streams, so restart 0 draws the study's Monte Carlo designs), the ``n_top`` index × ``n_top``
    thumb crossover, the ``n_designs`` best crossed hands, then greedy MCMC of the joint centres
    (step 1) and of the maximal tensions (step 2), finger after finger, with the study's proposals,
    acceptance rule and random streams. The chains share whatever budget the Monte Carlo and the
    crossover leave, equally (at the paper's sizes and 10 100 evaluations per restart: 150 per chain,
    exactly the study). An invalid step-2 proposal (a tension left negative) is drawn again without
    an evaluation, so every chain spends its share.

``local`` — many-start constrained local search with successive halving and routing annealing
    1. *screen*: ``search_screen_share`` of the restart's budget on random admissible routings, each
       finger's class drawn uniformly (mixed classes allowed), centred joints, equal tensions;
    2. *successive halving*: the ``search_starts`` best distinct screened routings each get a local
       solve of their continuous part (all tensions and joint centres of both fingers at once) by
       ``scipy.optimize.minimize(method="COBYLA")`` with the two MIV floors as inequality
       constraints, restarted from its best point while its allotment lasts; the better half goes
       on with twice the evaluations each, until one routing is left;
    3. *routing annealing*: ``search_anneal_share`` of the budget on simulated annealing over
       routings: one tendon moved to the other side of one joint (admissibility is checked before,
       at no evaluation cost), the continuous part warm-started from the current design and
       re-solved with ``search_flip_evals`` evaluations, accepted by the Metropolis rule at a
       temperature falling geometrically from ``search_t_start`` to ``search_t_end`` (N).

Both record the best feasible GQ after every evaluation (:class:`~handgrasp.search.evaluate.Budget`)
and return their best distinct designs. Randomness: the greedy restart ``r`` uses the study's streams
of root seed ``seed + r``; the local restart ``r`` uses ``SeedSequence(search_seed, spawn_key=(2, r))``
alone, so a restart's result depends on nothing but its own parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from .. import config, crossover, mcmc, montecarlo, structure
from ..errors import SearchError
from ..mcmc import Evaluation
from ..study.schema import FINGER_CODE, STREAMS
from . import direct
from .evaluate import Budget, BudgetExhaustedError
from .space import DesignSpace, Hand, bounds, decode, encode, feasible, hand_record, merit

__all__ = ["OPTIMISERS", "OPTIMISER_CODE", "greedy_protocol", "local_search", "local_solve", "run_task",
           "greedy_chain_share", "local_plan", "rank_key", "decided", "decided_floor", "direct_score", "recorded",
           "DECISION_DIGITS", "FLOOR_GRID", "RECORD_DIGITS", "BLOCK", "SOLVERS"]

#: Random designs evaluated per call of the evaluation kernel.
BLOCK = 64
#: Optimiser name -> first element of its restarts' spawn keys.
OPTIMISER_CODE = {"greedy": 1, "local": 2}
#: Proposals of a step-2 chain that may in a row be invalid before the chain gives up.
_MAX_INVALID = 10_000
#: Significant digits that count when designs are ranked (ties broken by order, not round-off).
RANK_DIGITS = 9


#: Significant digits of GQ and MIV that the local search's decisions see (COBYLA's objective and
#: constraints, every comparison of designs). COBYLA's path is a continuous function of the values it is
#: given, so without this a last-bit change of the grasp-quality kernel (1e-15 relative) would change
#: every later point; rounded, a change moves a decision only when a value sits on a rounding
#: boundary (about 1e-9 per evaluation), while 1e-6 relative stays far below the resolution of the
#: search (its final trust region, 1e-4 in log-tension units, moves GQ by ~1e-3 N).
DECISION_DIGITS = 6


#: Significant digits of the grasp qualities and MIVs a task records (its curve and designs, hence
#: search.json). The grasp-quality kernel agrees across BLAS kernels to a few 1e-15 relative, not bit for
#: bit (its LAPACK calls round differently), while every decision of the search is already free of that
#: (:data:`DECISION_DIGITS`); recorded to 10 digits (at most 5e-10 relative off), search.json is the same
#: file under every kernel unless a value lies within that 1e-15 of a rounding boundary (about 1e-5 per value).
RECORD_DIGITS = 10
_RECORDED_KEYS = ("gq", "miv_index", "miv_thumb", "start_gq")


def recorded(value: float | None) -> float | None:
    """``value`` rounded to :data:`RECORD_DIGITS` significant digits (None and non-finite values kept)."""
    if value is None or not math.isfinite(value):
        return value
    return float(f"{value:.{RECORD_DIGITS}g}")


def decided(value: float) -> float:
    """``value`` rounded to :data:`DECISION_DIGITS` significant digits (what the local search compares)."""
    return float(f"{value:.{DECISION_DIGITS}g}") if math.isfinite(value) else value


#: Absolute grid on which the direct search sees a floor constraint ``MIV / floor - 1`` (the
#: resolution :data:`DECISION_DIGITS` gives a quantity of order one). Significant digits
#: (:func:`decided`) would not do: the solver walks onto the floor, where the constraint is ~1e-8 and
#: six significant digits resolve 1e-14, the size of the kernel's round-off (the paper-scale search
#: differed between OpenBLAS kernels that way). On this grid a value moves only when it lies within
#: that round-off of a half step (about 1e-9 per evaluation).
FLOOR_GRID = 1e-6


def decided_floor(value: float) -> float:
    """A floor constraint ``MIV / floor - 1`` on the :data:`FLOOR_GRID`, its sign kept.

    A value just below zero stays below it (``-FLOOR_GRID``), so the direct search's feasibility is
    the merit's (:func:`~handgrasp.search.space.feasible`) exactly.
    """
    if not math.isfinite(value):
        return value
    on_grid = round(value / FLOOR_GRID) * FLOOR_GRID
    if value < 0.0 and on_grid >= 0.0:
        return -FLOOR_GRID
    return on_grid + 0.0  # no -0.0


def direct_score(ev: Evaluation, floors: tuple[float, float]) -> tuple[float, tuple[float, float]]:
    """What the direct search sees of an evaluation: its GQ and its two floor constraints.

    GQ through :func:`decided`; the floors as ``g = MIV / floor - 1 >= 0`` on the :data:`FLOOR_GRID`
    (:func:`decided_floor`).
    """
    return decided(ev.value), (decided_floor(ev.miv_index / floors[0] - 1.0),
                               decided_floor(ev.miv_thumb / floors[1] - 1.0))


def _merit(ev: Evaluation, floors: tuple[float, float]) -> float:
    """:func:`~handgrasp.search.space.merit` as the local search decides on it (:func:`decided`)."""
    return decided(merit(ev, floors))


def rank_key(value: float) -> float:
    """``value`` rounded to :data:`RANK_DIGITS` significant digits (a sort key free of round-off)."""
    return float(f"{value:.{RANK_DIGITS}g}")


def _better(a: float, b: float, min_gain: float) -> bool:
    """Whether merit ``a`` exceeds ``b`` by more than ``min_gain`` relative (``b`` may be -inf)."""
    return bool(a > b + min_gain * abs(b)) if math.isfinite(b) else a > b


# ============================================================================== greedy: the paper

def greedy_chain_share(cfg: Mapping[str, Any], budget: int) -> list[int]:
    """Evaluations of each greedy chain of one restart, in the order step 1 / step 2 × fingers × designs.

    The Monte Carlo (``4 · n_per_class``) and the crossover (``n_top²``) come first; the rest is shared
    equally by the ``4 · n_designs`` chains, the first chains taking one more while a remainder lasts.

    Raises
    ------
    SearchError
        The budget does not leave every chain at least one evaluation.
    """
    fixed = len(config.CLASSES) * cfg["n_per_class"] + cfg["n_top"] ** 2
    n_chains = 2 * len(config.FINGERS) * cfg["n_designs"]
    rest = int(budget) - fixed
    if rest < n_chains:
        raise SearchError(f"greedy restart budget {budget} is too small: the paper's protocol needs "
                          f"{fixed} evaluations for its Monte Carlo (4 × n_per_class = "
                          f"{4 * cfg['n_per_class']}) and crossover (n_top² = {cfg['n_top'] ** 2}) and at least one "
                          f"for each of its {n_chains} chains; allowed: search_budget ≥ {fixed + n_chains} × "
                          f"search_greedy_restarts")
    base, extra = divmod(rest, n_chains)
    return [base + (c < extra) for c in range(n_chains)]


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=tuple(int(k) for k in key)))


def _evaluate_blocks(budget: Budget, hands: Sequence[Hand]) -> list[Evaluation]:
    out: list[Evaluation] = []
    for i in range(0, len(hands), BLOCK):
        out.extend(budget.evaluate(hands[i:i + BLOCK]))
    return out


def _greedy_chains(cfg: Mapping[str, Any], space: DesignSpace, budget: Budget, seed: int, hands: list[Hand],
                   evs: list[Evaluation], stage: str, field: str, finger: str, allot: Sequence[int]
                   ) -> int:
    """Advance one greedy chain per design in lock step (``hands``/``evs`` updated in place).

    Returns the number of invalid proposals (drawn again, not evaluated).
    """
    rngs = [_rng(seed, STREAMS[stage], d, FINGER_CODE[finger]) for d in range(len(hands))]
    if field == "centres":
        proposers = [partial(mcmc.propose_centres, sigma=mcmc.centre_sigma(cfg["sigma_centres"]))] * len(hands)
    else:
        proposers = []
        for h in hands:
            total = float(np.sum(h[finger].tensions))
            proposers.append(partial(mcmc.propose_tensions, total=total,
                                     sigma=mcmc.tension_sigma(total, cfg["sigma_tensions"]),
                                     nonnegativity=cfg["nonnegativity"], max_rounds=cfg["max_rounds"]))
    done = [0] * len(hands)
    invalid = 0
    while True:
        active = [d for d in range(len(hands)) if done[d] < allot[d]]
        if not active:
            return invalid
        cands = []
        for d in active:
            x = getattr(hands[d][finger], field)
            for _ in range(_MAX_INVALID):
                prop, valid = proposers[d](x, rngs[d])
                if valid:
                    break
                invalid += 1
            else:
                raise SearchError(f"greedy {stage} chain of design {d}, {finger}: {_MAX_INVALID} invalid "
                                  "proposals in a row (raise max_rounds or use nonnegativity: iterate)")
            cands.append({**hands[d], finger: hands[d][finger].replace(**{field: np.asarray(prop, float)})})
        for d, cand, ev in zip(active, cands, budget.evaluate(cands)):
            if mcmc.accepts(ev, evs[d], space.floors, cfg["min_relative_gain"]):
                hands[d], evs[d] = cand, ev
            done[d] += 1


def greedy_protocol(cfg: Mapping[str, Any], restart: int, budget: Budget) -> dict[str, Any]:
    """One run of the paper's protocol with root seed ``seed + restart``, spending exactly ``budget``.

    Returns
    -------
    dict
        ``designs``: the ``n_designs`` optimised hand records, best first; ``stats``: evaluations of
        each phase, invalid step-2 proposals, the root seed.
    """
    space = DesignSpace.from_config(cfg)
    seed = int(cfg["seed"]) + int(restart)
    allot = greedy_chain_share(cfg, budget.limit)
    n, nd = cfg["n_per_class"], cfg["n_designs"]
    # 1. Monte Carlo: design k of class c from the study's stream SeedSequence(seed, spawn_key=(c, k))
    rows, hands = [], []
    for ci, cls in enumerate(config.CLASSES):
        for k in range(n):
            signs = {f: montecarlo.draw_admissible(space.templates[f][cls], np.random.default_rng(ss),
                                                   null_test=space.null_test)[0]
                     for f, ss in zip(config.FINGERS, montecarlo.design_streams(seed, ci, k))}
            hands.append(space.equal_hand(signs))
            rows.append({"class": cls, "design": k, **{f"{f}_signs": structure.signs_to_string(signs[f])
                                                        for f in config.FINGERS}})
    for row, ev in zip(rows, _evaluate_blocks(budget, hands)):
        row.update(index_miv=ev.miv_index, thumb_miv=ev.miv_thumb, gq=ev.value)
    mc = pd.DataFrame(rows)
    # 2. crossover: the n_top × n_top grid, evaluated as one batch
    top = {f: crossover.top_structures(mc, f, cfg["n_top"], unique=cfg["unique_structures"]) for f in config.FINGERS}
    grid = [(i, t) for i in top["index"]["signs"] for t in top["thumb"]["signs"]]
    grid_hands = [space.equal_hand({"index": structure.signs_from_string(i), "thumb": structure.signs_from_string(t)})
                  for i, t in grid]
    lookup = dict(zip(grid, budget.evaluate(grid_hands)))
    crossed = crossover.cross(top["index"], top["thumb"], lambda i, t: lookup[(i, t)], floors=space.floors)
    selected = crossover.select(crossed, nd, require_floors=cfg["require_floors"])
    # 3. greedy chains: step 1 (centres) then step 2 (tensions), finger after finger, designs in lock step
    hands = [space.equal_hand({f: structure.signs_from_string(r[f"{f}_signs"]) for f in config.FINGERS})
             for _, r in selected.iterrows()]
    evs = [Evaluation(float(r["gq"]), float(r["miv_index"]), float(r["miv_thumb"])) for _, r in selected.iterrows()]
    start_gq = [e.value for e in evs]
    invalid, c = 0, 0
    for stage, field in (("step1", "centres"), ("step2", "tensions")):
        for finger in cfg["finger_order"].split(","):
            invalid += _greedy_chains(cfg, space, budget, seed, hands, evs, stage, field, finger, allot[c:c + nd])
            c += nd
    recs = [hand_record(h, e, space) | {"design": d, "start_gq": start_gq[d]} for d, (h, e) in enumerate(zip(hands,
                                                                                                      evs))]
    recs.sort(key=lambda r: (not r["feasible"], -rank_key(r["gq"])))
    return {"designs": recs, "stats": {"root_seed": seed, "monte_carlo": len(rows), "crossover": len(grid),
                                       "chain_evaluations": [int(a) for a in allot], "invalid_proposals": invalid}}


# ============================================================================== local search

class _AllotmentSpentError(Exception):
    """A local solve has spent its allotment."""


#: The local solvers of the continuous part (parameter ``search_solver``).
SOLVERS = ("direct", "cobyla")


def local_solve(space: DesignSpace, budget: Budget, hand: Hand, ev: Evaluation | None, allot: int, *,
                rhobeg: float, min_gain: float, rng: np.random.Generator, solver: str = "direct"
                ) -> tuple[Hand, Evaluation, int]:
    """Constrained local search of a hand's continuous part (tensions and centres of both fingers).

    Maximises GQ subject to both MIV floors within the box bounds of :func:`space.bounds`, with

    * ``solver="direct"`` (the default): :func:`handgrasp.search.direct.maximise`, a model-based
      trust-region search in the manner of COBYLA (linear models of GQ and of the floors, a merit
      ``value - mu * violation``, Powell's step control), restarted from its best point whenever its
      step has shrunk below its resolution; it returns the best point evaluated, feasible first.
      Plain Python floats, no BLAS: the same bits on every CPU. Spends exactly ``allot`` evaluations.
    * ``solver="cobyla"`` (the earlier solver, kept selectable for comparisons): scipy's COBYLA with
      the floors as inequality constraints, restarted from the best point found while the allotment
      lasts (from a point perturbed by ``N(0, (rhobeg/4)²)`` when a solve ended without a new
      evaluation). Its linear algebra goes through BLAS, so its path depends on the BLAS kernel.

    Both solvers and the comparisons see GQ and the MIVs rounded to :data:`DECISION_DIGITS`
    significant digits.

    Parameters
    ----------
    space : DesignSpace
    budget : Budget
        Counts every evaluation.
    hand : dict
        The start (its routings are kept).
    ev : Evaluation or None
        The start's evaluation if known (it then costs nothing).
    allot : int
        Evaluations this solve may spend.
    rhobeg : float
        The first step (``direct``) or trust-region radius (``cobyla``).
    min_gain : float
        Relative merit rise that counts as an improvement.
    rng : numpy.random.Generator
        The direct search's directions, COBYLA's perturbed restarts.
    solver : {"direct", "cobyla"}

    Returns
    -------
    hand, evaluation, unused
        The best design (by :func:`~handgrasp.search.space.merit`), its evaluation, and the
        evaluations left unspent (``cobyla`` only, when three solves in a row found nothing new).

    Raises
    ------
    SearchError
        An unknown ``solver``.
    """
    if solver not in SOLVERS:
        raise SearchError(f"search_solver {solver!r} is not allowed: expected one of {', '.join(SOLVERS)}")
    x0 = encode(hand)
    memo: dict[bytes, Evaluation] = {}
    best: list[Any] = [None, None, -math.inf]  # x, evaluation, merit
    used = [0]
    box = bounds(hand)
    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])

    def note(x: np.ndarray, e: Evaluation) -> None:
        m = _merit(e, space.floors)
        if _better(m, best[2], min_gain):
            best[:] = [x.copy(), e, m]

    if ev is not None:
        memo[x0.tobytes()] = ev
        note(x0, ev)

    def evaluate(x: np.ndarray) -> Evaluation:
        key = x.tobytes()
        if key not in memo:
            if used[0] >= allot or budget.left <= 0:
                raise _AllotmentSpentError
            memo[key] = budget.evaluate([decode(x, hand, space)])[0]
            used[0] += 1
            note(x, memo[key])
        return memo[key]

    floors = space.floors
    if solver == "direct":
        def score(e: Evaluation) -> tuple[float, tuple[float, float]]:
            return direct_score(e, floors)

        direct.maximise(lambda x: score(evaluate(np.array(x, dtype=float))), x0.tolist(), lo.tolist(),
                        hi.tolist(), min(int(allot), budget.left), step=float(rhobeg), rng=rng, min_gain=min_gain,
                        f0=None if ev is None else score(ev))
    else:
        cons = [{"type": "ineq", "fun": lambda x: decided(evaluate(x).miv_index) / floors[0] - 1.0},
                {"type": "ineq", "fun": lambda x: decided(evaluate(x).miv_thumb) / floors[1] - 1.0}]
        start, stalls = x0, 0
        while used[0] < allot and stalls < 3:
            before = used[0]
            try:
                minimize(lambda x: -decided(evaluate(x).value), start, method="COBYLA", bounds=box,
                         constraints=cons, options={"rhobeg": float(rhobeg), "maxiter": int(allot) + 100})
            except _AllotmentSpentError:
                break
            stalls = stalls + 1 if used[0] == before else 0
            start = best[0] if best[0] is not None else x0
            if stalls:
                start = np.clip(start + rng.normal(0.0, rhobeg / 4, size=start.shape), lo, hi)
    if best[0] is None:  # nothing evaluated (allotment 0 and no known start)
        return hand, ev if ev is not None else Evaluation(0.0, 0.0, 0.0), allot - used[0]
    return decode(best[0], hand, space), best[1], allot - used[0]


def local_plan(cfg: Mapping[str, Any], budget: int) -> dict[str, int]:
    """Evaluations of each phase of one local-search restart: ``screen``, ``halving``, ``anneal``.

    Raises
    ------
    SearchError
        Shares that leave a phase without evaluations.
    """
    b = int(budget)
    screen = int(math.floor(cfg["search_screen_share"] * b))
    anneal = int(math.floor(cfg["search_anneal_share"] * b))
    starts = cfg["search_starts"]
    if cfg["search_screen_share"] + cfg["search_anneal_share"] >= 1.0:
        raise SearchError(f"search_screen_share + search_anneal_share = "
                          f"{cfg['search_screen_share'] + cfg['search_anneal_share']}; allowed: < 1 (the rest is the "
                          "successive halving's)")
    if screen < starts:
        raise SearchError(f"local restart budget {b}: screening {screen} routings (search_screen_share = "
                          f"{cfg['search_screen_share']}) cannot give search_starts = {starts} starts; allowed: "
                          f"search_screen_share × search_budget / search_restarts ≥ search_starts")
    halving = b - screen - anneal
    if halving < starts:
        raise SearchError(f"local restart budget {b}: {halving} evaluations for the successive halving of "
                          f"{starts} starts; allowed: at least one per start (lower search_starts or the shares)")
    return {"screen": screen, "halving": halving, "anneal": anneal}


def _distinct(cands: Sequence[tuple[Hand, Evaluation]], space: DesignSpace, k: int) -> list[tuple[Hand, Evaluation]]:
    """The ``k`` candidates of highest merit with distinct routings (stable on ties)."""
    order = sorted(range(len(cands)), key=lambda i: -_merit(cands[i][1], space.floors))
    seen, out = set(), []
    for i in order:
        h = cands[i][0]
        key = tuple(crossover.canonical_signs(structure.signs_to_string(h[f].signs)) for f in config.FINGERS)
        if key not in seen:
            seen.add(key)
            out.append(cands[i])
        if len(out) == k:
            break
    return out


def local_search(cfg: Mapping[str, Any], restart: int, budget: Budget) -> dict[str, Any]:
    """One restart of the many-start local search (screen, successive halving, routing annealing).

    Returns
    -------
    dict
        ``designs``: the best hand records with distinct routings (feasible only), best first;
        ``stats``: evaluations of each phase, routings that entered each halving round, flips
        proposed and accepted.
    """
    space = DesignSpace.from_config(cfg)
    rng = _rng(cfg["search_seed"], OPTIMISER_CODE["local"], restart)
    plan = local_plan(cfg, budget.limit)
    gain, rhobeg = cfg["min_relative_gain"], cfg["search_rhobeg"]
    solve: Callable[..., tuple[Hand, Evaluation, int]] = partial(local_solve, space, budget, rhobeg=rhobeg,
                                                                 min_gain=gain, rng=rng,
                                                                 solver=cfg["search_solver"])
    # 1. screen random admissible routings (each finger's class uniform), in blocks
    screened: list[tuple[Hand, Evaluation]] = []
    while len(screened) < plan["screen"]:
        hands = []
        for _ in range(min(BLOCK, plan["screen"] - len(screened))):
            hands.append(space.equal_hand({f: space.random_routing(f, config.CLASSES[int(rng.integers(4))], rng)
                                           for f in config.FINGERS}))
        screened.extend(zip(hands, budget.evaluate(hands)))
    pool = _distinct(screened, space, cfg["search_starts"])
    # 2. successive halving of the local solves
    found: list[tuple[Hand, Evaluation]] = []
    rounds = max(1, math.ceil(math.log2(len(pool)))) + (1 if len(pool) > 1 else 0)
    left = plan["halving"]
    sizes = []
    for j in range(rounds):
        sizes.append(len(pool))
        share = left // (rounds - j)
        base, extra = divmod(share, len(pool))
        nxt, carry = [], 0
        for i, (h, e) in enumerate(pool):
            h2, e2, unused = solve(h, e, base + (i < extra) + carry)
            carry = unused
            nxt.append((h2, e2))
        found.extend(nxt)
        left -= share - carry
        nxt.sort(key=lambda he: -_merit(he[1], space.floors))
        pool = nxt[:max(1, math.ceil(len(nxt) / 2))] if j < rounds - 1 else nxt[:1]
    # 3. simulated annealing over routings, from the halving's winner
    cur = pool[0]
    best = cur
    flips = accepted = 0
    start_left, t0, t1 = budget.left, cfg["search_t_start"], cfg["search_t_end"]
    tries = 0
    while budget.left > 0:
        done = 1.0 - budget.left / start_left if start_left else 1.0
        T = t0 * (t1 / t0) ** done
        finger = config.FINGERS[int(rng.integers(2))]
        signs = space.flip(finger, cur[0][finger].signs, rng)
        tries += 1
        if signs is None:
            if tries > 100 * (flips + 1):  # no admissible flip anywhere: polish the current design instead
                h2, e2, _ = solve(cur[0], cur[1], budget.left)
                found.append((h2, e2))
                break
            continue
        flips += 1
        cand = {**cur[0], finger: cur[0][finger].replace(signs=signs)}
        h2, e2, _ = solve(cand, None, min(cfg["search_flip_evals"], budget.left))
        found.append((h2, e2))
        m_new, m_cur = _merit(e2, space.floors), _merit(cur[1], space.floors)
        if _better(m_new, m_cur, gain) or rng.random() < math.exp(min(0.0, m_new - m_cur) / T):
            cur, accepted = (h2, e2), accepted + 1
        if _better(_merit(cur[1], space.floors), _merit(best[1], space.floors), gain):
            best = cur
    if budget.left > 0:  # a pathological stall: spend the rest on the best design's neighbourhood
        solve(best[0], best[1], budget.left)
    top = [(h, e) for h, e in _distinct(found, space, cfg["search_top"]) if feasible(e, space.floors)]
    return {"designs": [hand_record(h, e, space) for h, e in top],
            "stats": {"screen": plan["screen"], "halving": plan["halving"], "anneal": plan["anneal"],
                      "halving_rounds": sizes, "flips_proposed": flips, "flips_accepted": accepted}}


# ============================================================================== the task

#: Optimiser name -> function ``(cfg, restart, budget) -> {"designs", "stats"}``.
OPTIMISERS: dict[str, Callable[[Mapping[str, Any], int, Budget], dict[str, Any]]] = {
    "greedy": greedy_protocol, "local": local_search}


def run_task(job: Mapping[str, Any]) -> dict[str, Any]:
    """One restart of one optimiser (the unit of work sent to a worker).

    Parameters
    ----------
    job : mapping
        ``cfg`` (scenario values), ``optimiser``, ``restart``, ``budget`` (its evaluations), ``name``.

    Returns
    -------
    dict
        ``name``, ``optimiser``, ``restart``, ``budget``, ``used`` (= ``budget``), ``curve`` (best
        feasible GQ at ``search_curve_points`` evenly spaced evaluation counts), ``designs``, ``stats``.
    """
    cfg = job["cfg"]
    budget = Budget(cfg, job["budget"], job["name"])
    try:
        out = OPTIMISERS[job["optimiser"]](cfg, int(job["restart"]), budget)
    except BudgetExhaustedError as exc:  # an optimiser planned more than its budget: a bug, never a result
        raise SearchError(f"{job['name']}: {exc}") from None
    curve = [recorded(v) for v in budget.curve(cfg["search_curve_points"])]
    for rec in out["designs"]:
        for key in _RECORDED_KEYS:
            if key in rec:
                rec[key] = recorded(rec[key])
    return {"name": job["name"], "optimiser": job["optimiser"], "restart": int(job["restart"]),
            "budget": int(job["budget"]), "used": int(budget.used), "curve": curve, **out}
