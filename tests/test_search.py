"""The design search: its space and budget accounting, the Dask executor, identical results whatever the
workers or the scheduler, a worker killed mid-search, resume after an interrupt, named errors.

Runs the ``test`` scenario's tiny search (params/test.yaml: 360 evaluations per optimiser, four tasks)
into temporary folders; the Dask tests share one ``LocalCluster`` of two worker processes.
"""

import dataclasses
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import cloudpickle
import numpy as np
import pytest

from handgrasp import cli, config, executor, faults, robot, study
from handgrasp import design as hand_design
from handgrasp.errors import ParameterError, SchedulerError, SearchError
from handgrasp.executor import map_ordered
from handgrasp.mcmc import Evaluation
from handgrasp.search import direct, evaluate, optimisers, runner, space
from handgrasp.settings import hand_geometry
from handgrasp.storage import read_json

TEST = config.load("test")


# ---------------------------------------------------------------------------------------------- helpers

def content(root: Path) -> bytes:
    """search.json byte for byte (its provenance sidecar names the commit, which others may change)."""
    return (Path(root) / "search.json").read_bytes()


def record_call(path: str) -> int:
    """A job with a side effect: one line per call (Dask must run equal jobs separately)."""
    with open(path, "a") as fh:
        fh.write("x\n")
    return os.getpid()


def setenv(key: str, value: str | None) -> None:
    """Set (or, with None, remove) an environment variable in the process that runs it (a Dask worker)."""
    if value is None:
        os.environ.pop(key, None)
    else:
        os.environ[key] = value


@pytest.fixture(scope="module", autouse=True)
def frozen_sources():
    """Other engineers edit the package while the tests run: pin the search's code hashes for this module."""
    snap = runner._sources()
    mp = pytest.MonkeyPatch()
    mp.setattr(runner, "_sources", lambda: dict(snap))
    yield snap
    mp.undo()


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two single-threaded worker processes, and its client."""
    from distributed import Client, LocalCluster

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": ":0"})
    client = Client(lc)
    yield lc, client
    client.close()
    lc.close()
    cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The test scenario's search in this process (the single-process path)."""
    out = tmp_path_factory.mktemp("ref") / "search"
    lines = []
    runner.run_search(TEST, out=out, workers=1, progress=False, log=lines.append)
    return out, lines


# ---------------------------------------------------------------------------------------------- space and budget

def test_search_parameters_are_registered_with_documented_ranges():
    keys = runner.SEARCH_KEYS
    assert keys and all(k.startswith("search_") for k in keys)
    for k in keys:
        assert config.SPEC[k].doc and config.SPEC[k].rule.describe()
    paper = config.load("paper")
    assert paper["search_budget"] == paper["search_greedy_restarts"] * (
        4 * paper["n_per_class"] + paper["n_top"] ** 2 + 4 * paper["n_designs"] * paper["n_iter_centres"])
    with pytest.raises(ParameterError, match="search_budget"):
        config.load("test", search_budget=0)


def test_plan_gives_every_optimiser_the_same_budget():
    cfg = TEST.replace(search_budget=361, search_greedy_restarts=3, search_restarts=2)
    jobs = runner.plan(cfg)
    per = {}
    for j in jobs:
        per.setdefault(j["optimiser"], []).append(j["budget"])
    assert sorted(per) == sorted(optimisers.OPTIMISERS)
    assert {k: sum(v) for k, v in per.items()} == {"greedy": 361, "local": 361}
    assert per["greedy"] == [121, 120, 120] and per["local"] == [181, 180]
    assert len({j["name"] for j in jobs}) == len(jobs)


def test_greedy_chains_share_what_monte_carlo_and_crossover_leave():
    paper = config.load("paper")
    assert optimisers.greedy_chain_share(paper, 10100) == [150] * 40  # the paper's protocol exactly
    share = optimisers.greedy_chain_share(TEST, 4 * 6 + 9 + 8 * 5 + 3)
    assert share == [6, 6, 6, 5, 5, 5, 5, 5]


def test_the_baseline_spends_exactly_the_budget_of_the_stronger_optimiser(monkeypatch):
    """Counted at the grasp-model kernel itself, not by the optimisers' own bookkeeping."""
    calls = []
    for kernel in ("_per_hand", "_batch"):
        real = getattr(evaluate, kernel)
        monkeypatch.setattr(evaluate, kernel, lambda cfg, hands, *memo, real=real: calls.append(len(hands)) or real(cfg, hands, *memo))
    cfg = dict(TEST)
    used = {}
    for opt in optimisers.OPTIMISERS:
        calls.clear()
        out = optimisers.run_task({"cfg": cfg, "optimiser": opt, "restart": 1, "budget": 187, "name": opt})
        used[opt] = sum(calls)
        assert out["used"] == out["budget"] == 187
        assert len(out["curve"]) == cfg["search_curve_points"]
    assert used == {"greedy": 187, "local": 187}


def test_the_two_kernels_agree(monkeypatch):
    """The seam: the batch kernel and one hand_quality call per hand give the same evaluations."""
    s = space.DesignSpace.from_config(TEST)
    rng = np.random.default_rng(5)
    hands = [s.equal_hand({f: s.random_routing(f, config.CLASSES[k % 4], rng) for f in ("index", "thumb")})
             for k in range(12)]
    hands = [{**h, "index": h["index"].replace(centres=rng.uniform(-0.5, 0.5, 4))} for h in hands]
    monkeypatch.setattr(evaluate, "KERNEL", "per_hand")
    one = evaluate.evaluate_hands(dict(TEST), hands)
    monkeypatch.setattr(evaluate, "KERNEL", "batch")
    many = evaluate.evaluate_hands(dict(TEST), hands)
    single = [evaluate.evaluate_hands(dict(TEST), [h])[0] for h in hands]
    assert single == one  # a batch of one is the per-hand path, bit for bit
    np.testing.assert_allclose(np.array(many), np.array(one), rtol=1e-12, atol=1e-12)
    assert any(e.value > 0 for e in one)


def _counted_forcesets(monkeypatch) -> list[str]:
    """robot.finger_forceset, each call recorded by its finger (the memo's only way to build a set)."""
    built, build = [], robot.finger_forceset
    monkeypatch.setattr(robot, "finger_forceset", lambda d, **kw: built.append(d.finger) or build(d, **kw))
    return built


UNCOUNTED_FORCESET = robot.finger_forceset


def test_the_force_set_memo_tells_designs_apart_by_every_value(monkeypatch):
    """A memo hit is a finger with the same routing, centres, tensions, posture and contact; any one
    changed is a miss, and gets its own force set."""
    built = _counted_forcesets(monkeypatch)
    s = space.DesignSpace.from_config(TEST)
    rng = np.random.default_rng(8)
    d = s.equal_hand({f: s.random_routing(f, "2N", rng) for f in ("index", "thumb")})["index"]
    geo = hand_geometry(TEST)
    post, contact = geo["index_posture"], geo["index_contact"]
    memo = evaluate.ForceSetMemo(size=8)
    first = memo.forceset(d, post, contact)
    same = d.replace(centres=np.array(d.centres), tensions=np.array(d.tensions))  # another object, equal values
    assert same is not d and memo.forceset(same, post, contact) is first and len(built) == 1
    other_signs = s.random_routing("index", "2N", rng)
    assert not np.array_equal(other_signs, d.signs)
    other_contact = dataclasses.replace(contact, **{f.name: getattr(contact, f.name) * 1.01
                                                      for f in dataclasses.fields(contact)
                                                      if isinstance(getattr(contact, f.name), float)})
    assert other_contact != contact
    misses = [(d.replace(centres=d.centres + 1e-9), post, contact),
              (d.replace(tensions=d.tensions * (1 + 1e-12)), post, contact),
              (robot.FingerDesign("index", other_signs, d.centres, d.tensions), post, contact),
              (d, tuple(a + 1e-9 for a in post), contact), (d, post, other_contact)]
    for k, (design, p, c) in enumerate(misses, start=2):
        fs = memo.forceset(design, p, c)
        assert fs is not first and len(built) == k
        fresh = UNCOUNTED_FORCESET(design, posture=p, contact=c)
        assert np.array_equal(fs.normals, fresh.normals) and np.array_equal(fs.offsets, fresh.offsets)


def test_the_force_set_memo_keeps_the_last_designs_only(monkeypatch):
    built = _counted_forcesets(monkeypatch)
    s = space.DesignSpace.from_config(TEST)
    d = s.equal_hand({f: s.random_routing(f, "N+1", np.random.default_rng(3)) for f in ("index", "thumb")})["index"]
    geo = hand_geometry(TEST)
    args = (geo["index_posture"], geo["index_contact"])
    memo = evaluate.ForceSetMemo(size=2)
    a, b, c = (d.replace(centres=np.full(4, v)) for v in (0.0, 0.1, 0.2))
    memo.forceset(a, *args)
    memo.forceset(b, *args)
    memo.forceset(a, *args)  # a hit: now the most recently used
    memo.forceset(c, *args)  # b goes
    assert len(built) == 3 and len(memo) == 2
    memo.forceset(a, *args)
    memo.forceset(c, *args)
    assert len(built) == 3
    memo.forceset(b, *args)
    assert len(built) == 4


def test_evaluations_with_the_memo_are_those_without_it(monkeypatch):
    """One finger held while the other moves (the local solver's coordinate steps): the same evaluations, bit
    for bit, and the held finger's force set is built once."""
    built = _counted_forcesets(monkeypatch)
    s = space.DesignSpace.from_config(TEST)
    rng = np.random.default_rng(9)
    hand = s.equal_hand({f: s.random_routing(f, "N+1", rng) for f in ("index", "thumb")})
    steps = [[{**hand, "index": hand["index"].replace(centres=rng.uniform(-0.5, 0.5, 4)),
               "thumb": hand["thumb"].replace(tensions=np.array(hand["thumb"].tensions))} for _ in range(k)]
             for k in (1, 1, 3, 1)]
    memo = evaluate.ForceSetMemo()
    with_memo = [evaluate.evaluate_hands(dict(TEST), hs, memo) for hs in steps]
    assert built.count("thumb") == 1 and built.count("index") == sum(len(hs) for hs in steps)
    without = [evaluate.evaluate_hands(dict(TEST), hs) for hs in steps]
    assert with_memo == without and any(e.value > 0 for evs in without for e in evs)
    assert built.count("thumb") == 1 + sum(len(hs) for hs in steps)  # without the memo: every time


def test_the_local_search_does_not_hang_on_the_kernels_last_bits(monkeypatch):
    """Its decisions see GQ and MIVs to 6 digits: both kernels (1e-15 apart) give the same designs."""
    job = {"cfg": dict(TEST), "optimiser": "local", "restart": 0, "budget": 300, "name": "local"}
    out = {}
    for kernel in evaluate.KERNELS:
        monkeypatch.setattr(evaluate, "KERNEL", kernel)
        out[kernel] = [(d["index"], d["thumb"]) for d in optimisers.run_task(job)["designs"]]
    assert out["batch"] == out["per_hand"] and out["batch"]
    assert optimisers.decided(26.123456789) == 26.1235


def test_a_budget_is_a_hard_limit():
    b = evaluate.Budget(dict(TEST), 2)
    s = space.DesignSpace.from_config(TEST)
    hand = s.equal_hand({"index": s.random_routing("index", "N+1", np.random.default_rng(1)),
                         "thumb": s.random_routing("thumb", "N+1", np.random.default_rng(2))})
    b.evaluate([hand])
    with pytest.raises(evaluate.BudgetExhaustedError):
        b.evaluate([hand, hand])
    with pytest.raises(SearchError, match="used 1 of its 2"):
        b.curve(5)
    b.evaluate([hand])
    assert b.left == 0 and len(b.best) == 2


def test_merit_ranks_every_feasible_design_above_every_infeasible_one():
    floors = (2.89, 5.37)
    assert space.merit(Evaluation(0.0, 2.89, 5.37), floors) == 0.0
    assert space.merit(Evaluation(50.0, 2.0, 5.37), floors) < 0.0
    assert space.merit(Evaluation(50.0, 2.0, 5.37), floors) > space.merit(Evaluation(50.0, 1.0, 5.37), floors)


def test_encode_decode_keeps_the_constraints():
    s = space.DesignSpace.from_config(TEST)
    rng = np.random.default_rng(3)
    hand = s.equal_hand({f: s.random_routing(f, "N+3", rng) for f in ("index", "thumb")})
    x = space.encode(hand)
    back = space.decode(x, hand, s)
    for f in ("index", "thumb"):
        np.testing.assert_allclose(back[f].tensions, hand[f].tensions, rtol=1e-12)
    wild = x + rng.normal(0.0, 30.0, size=x.shape)
    h = space.decode(wild, hand, s)
    s.check_hand(h)  # tension sums, positive tensions, centres in the joints, admissible routings
    bad = {**h, "index": h["index"].replace(tensions=h["index"].tensions * 1.01)}
    with pytest.raises(SearchError, match="tensions sum"):
        s.check_hand(bad)
    with pytest.raises(SearchError, match="miss the floors"):
        s.check_hand(h, Evaluation(30.0, 1.0, 9.0))


def test_a_flip_moves_one_tendon_and_stays_admissible():
    s = space.DesignSpace.from_config(TEST)
    rng = np.random.default_rng(4)
    S = s.random_routing("thumb", "N+2", rng)
    T = s.flip("thumb", S, rng)
    assert T is not None and int(np.sum(S != T)) == 1 and s.class_of("thumb", T) == "N+2"


def test_greedy_restart_zero_is_the_study(tmp_path):
    """The baseline is the paper's protocol: with the study's seed and chain lengths it is the study."""
    root = study.run_study(TEST, out=tmp_path / "study", workers=1, progress=False, log=None, stages=["step2"])
    s2 = study.read_outputs(root / "step2", "step2")["designs"]
    b = 4 * TEST["n_per_class"] + TEST["n_top"] ** 2 + 4 * TEST["n_designs"] * TEST["n_iter_centres"]
    out = optimisers.run_task({"cfg": dict(TEST), "optimiser": "greedy", "restart": 0, "budget": b, "name": "g"})
    want = sorted(s2, key=lambda r: -r["gq"])
    # the same accepted steps, hence the same designs bit for bit; GQ to the kernels' agreement (the
    # search evaluates the lock-stepped chains in one batch, the study one hand at a time) and to the
    # search's recorded digits (RECORD_DIGITS = 10: at most 5e-10 relative)
    assert [(d["index"], d["thumb"]) for d in want] == [
        tuple({k: d[f][k] for k in ("signs", "centres", "tensions")} for f in ("index", "thumb"))
        for d in out["designs"]]
    np.testing.assert_allclose([d["gq"] for d in out["designs"]], [d["gq"] for d in want], rtol=1e-9)


# ---------------------------------------------------------------------------------------------- the local solver

# A concave quadratic in the box [-1, 1]^6 with one linear floor, whose optimum the KKT conditions give in
# closed form: maximise -Σ w_k (x_k - c_k)² subject to x_1 + … + x_5 ≥ B. The floor is active (Σ c_k < B),
# so x_k = c_k + λ / (2 w_k) for k ≤ 5 with λ = 2 (B - Σ c_k) / Σ 1/w_k; x_6 has its unconstrained
# optimum c_6 = 1.5 outside the box, so it ends on its bound 1.
QUAD_C = (0.1, -0.2, 0.3, 0.0, -0.4, 1.5)
QUAD_W = (1.0, 2.0, 4.0, 0.5, 1.0, 1.0)
QUAD_B = 1.5
_LAMBDA = 2 * (QUAD_B - sum(QUAD_C[:5])) / sum(1 / w for w in QUAD_W[:5])
QUAD_X = tuple(c + _LAMBDA / (2 * w) for c, w in zip(QUAD_C[:5], QUAD_W[:5])) + (1.0,)
LO, HI = [-1.0] * 6, [1.0] * 6


def quad(x):
    value = -sum(w * (v - c) ** 2 for v, c, w in zip(x, QUAD_C, QUAD_W))
    return value, (sum(x[:5]) - QUAD_B,)


QUAD_F = quad(QUAD_X)[0]


class Recorder:
    """``quad`` that remembers every point it was asked about."""

    def __init__(self):
        self.points = []

    def __call__(self, x):
        self.points.append(list(x))
        return quad(x)


def test_the_known_optimum_lies_where_the_closed_form_says():
    """The test problem itself: the point is feasible, on the floor, inside the box and a KKT point."""
    assert max(abs(v) for v in QUAD_X) <= 1.0 and sum(QUAD_X[:5]) == pytest.approx(QUAD_B, abs=1e-15)
    grad = [-2 * w * (v - c) for v, c, w in zip(QUAD_X, QUAD_C, QUAD_W)]
    assert grad[:5] == pytest.approx([-_LAMBDA] * 5, rel=1e-12)  # ∇f = -λ ∇g on the active floor
    assert grad[5] > 0  # pushes against the upper bound


@pytest.mark.parametrize("seed", range(4))
def test_the_direct_search_reaches_the_constrained_optimum(seed):
    """From an infeasible start (x = 0 misses the floor by 1.5), 3000 evaluations in six dimensions."""
    res = direct.maximise(quad, [0.0] * 6, LO, HI, 3000, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    assert res.violation == 0.0 and res.constraints[0] >= 0.0
    # the solver stops refining at min_step = 0.3 / 1024 ≈ 3e-4: the point to that resolution, the
    # value (curvature ≤ 8 along the floor) to a few 1e-4
    assert max(abs(a - b) for a, b in zip(res.x, QUAD_X)) < 3e-4
    assert QUAD_F - 3e-4 < res.value <= QUAD_F
    assert res.x[5] == 1.0  # on its bound, not beyond


@pytest.mark.parametrize("budget", [0, 1, 2, 7, 50, 400])
@pytest.mark.parametrize("known_start", [False, True])
def test_the_direct_search_spends_exactly_its_budget_inside_the_box(budget, known_start):
    rec = Recorder()
    x0 = [0.9, 0.9, 0.9, -0.9, 0.9, 0.0]  # feasible (sum 2.7 ≥ 1.5), near a corner: many steps clip
    res = direct.maximise(rec, x0, LO, HI, budget, step=0.5, rng=np.random.default_rng(1), min_gain=0.0,
                          f0=quad(x0) if known_start else None)
    assert len(rec.points) == res.evaluations == budget
    assert len({tuple(p) for p in rec.points}) == budget  # every evaluation a new point
    assert all(-1.0 <= v <= 1.0 for p in rec.points for v in p)
    assert all(-1.0 <= v <= 1.0 for v in res.x)


@pytest.mark.parametrize("seed", range(6))
def test_the_direct_search_never_returns_an_infeasible_point_once_it_saw_a_feasible_one(seed):
    rng = np.random.default_rng(100 + seed)
    x0 = [float(v) for v in rng.uniform(-1.0, 1.0, 6)]
    rec = Recorder()
    res = direct.maximise(rec, x0, LO, HI, 150, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    values = [quad(p) for p in rec.points]
    feasible_seen = [v for v, g in values if g[0] >= 0.0]
    if feasible_seen:
        assert res.violation == 0.0 and quad(res.x)[1][0] >= 0.0
        assert res.value == max(feasible_seen)  # the best feasible point it evaluated
    else:  # only infeasible points: the least violating one
        assert res.violation == min(-g[0] for _, g in values)


def test_the_direct_search_is_a_function_of_its_seed():
    run = lambda seed: direct.maximise(quad, [0.0] * 6, LO, HI, 200, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    a, b, c = run(7), run(7), run(8)
    assert a == b  # every field, bit for bit
    assert a.x != c.x  # and the seed matters


def test_the_direct_search_touches_no_blas(monkeypatch):
    """Neither its source nor a solve uses a matrix product, numpy.linalg or scipy.optimize."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(direct))
    assert not [n for n in ast.walk(tree) if isinstance(n, (ast.BinOp, ast.AugAssign))
                and isinstance(n.op, ast.MatMult)], "a matrix product (@) in handgrasp.search.direct"
    names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not names & {"linalg", "dot", "matmul", "vdot", "inner", "einsum", "tensordot", "scipy", "optimize"}

    def forbidden(*args, **kwargs):
        raise AssertionError("BLAS/LAPACK or scipy.optimize called during a direct search")

    import scipy.optimize

    with monkeypatch.context() as m:
        for name in ("dot", "matmul", "vdot", "inner", "einsum", "tensordot", "outer"):
            m.setattr(np, name, forbidden)
        for name in ("solve", "lstsq", "norm", "qr", "svd", "eig", "eigh", "cholesky", "inv", "pinv", "det"):
            m.setattr(np.linalg, name, forbidden)
        m.setattr(scipy.optimize, "minimize", forbidden)
        res = direct.maximise(quad, [0.0] * 6, LO, HI, 300, step=0.3, rng=np.random.default_rng(0), min_gain=0.0)
    assert res.evaluations == 300 and res.violation == 0.0
    # and the local search's solve of a real design goes through it, not through COBYLA (the grasp
    # quality itself uses LAPACK, bit-identically under every kernel: only the solver is checked here)
    monkeypatch.setattr(optimisers, "minimize", forbidden)
    s = space.DesignSpace.from_config(TEST)
    hand = s.equal_hand({f: s.random_routing(f, "N+3", np.random.default_rng(9)) for f in ("index", "thumb")})
    budget = evaluate.Budget(dict(TEST), 40)
    _, ev, unused = optimisers.local_solve(s, budget, hand, None, 40, rhobeg=0.3, min_gain=1e-9,
                                           rng=np.random.default_rng(0), solver="direct")
    assert budget.used == 40 and unused == 0


def test_the_local_solve_spends_its_allotment_and_keeps_the_best_design():
    s = space.DesignSpace.from_config(TEST)
    hand = s.equal_hand({f: s.random_routing(f, "N+2", np.random.default_rng(11)) for f in ("index", "thumb")})
    ev0 = evaluate.evaluate_hands(dict(TEST), [hand])[0]
    out = {}
    for solver in optimisers.SOLVERS:
        budget = evaluate.Budget(dict(TEST), 60)
        h, ev, unused = optimisers.local_solve(s, budget, hand, ev0, 60, rhobeg=0.3, min_gain=1e-9,
                                               rng=np.random.default_rng(3), solver=solver)
        assert budget.used + unused == 60
        assert space.merit(ev, s.floors) >= space.merit(ev0, s.floors)
        assert evaluate.evaluate_hands(dict(TEST), [h])[0] == ev  # the returned design is the evaluated one
        out[solver] = (ev, unused)
    assert out["direct"][1] == 0  # the direct search spends all of it
    with pytest.raises(SearchError, match="search_solver 'nelder-mead' is not allowed: expected one of direct, cobyla"):
        optimisers.local_solve(s, evaluate.Budget(dict(TEST), 5), hand, ev0, 5, rhobeg=0.3, min_gain=0.0,
                               rng=np.random.default_rng(0), solver="nelder-mead")


def test_the_solver_is_a_named_parameter():
    assert config.load("paper")["search_solver"] == "direct"
    assert "search_solver" in runner.SEARCH_KEYS  # part of the search's cache key
    with pytest.raises(ParameterError, match="search_solver"):
        config.load("test", search_solver="simplex")
    cfg = dict(TEST.replace(search_solver="cobyla"))
    out = optimisers.run_task({"cfg": cfg, "optimiser": "local", "restart": 0, "budget": 150, "name": "c"})
    assert out["used"] == 150
    # a task records GQ and MIVs to RECORD_DIGITS significant digits (the same file under every BLAS kernel)
    values = [d[k] for d in out["designs"] for k in ("gq", "miv_index", "miv_thumb")]
    values += [v for v in out["curve"] if v is not None]
    assert values and all(float(f"{v:.10g}") == v for v in values)


@pytest.mark.parametrize("kwargs, message", [
    ({"step": 0.0}, "step = 0.0; allowed: a finite number > 0"),
    ({"step": float("nan")}, "step = nan"),
    ({"budget": -1}, "budget = -1; allowed: ≥ 0"),
    ({"lo": [1.5] * 6}, "lower bound exceeds its upper bound"),
    ({"lo": HI}, "the box is a single point"),
    ({"hi": [1.0] * 5}, "lengths 6, 6, 5"),
])
def test_bad_direct_search_arguments_are_named_errors(kwargs, message):
    args = {"fun": quad, "x0": [0.0] * 6, "lo": LO, "hi": HI, "budget": 10, "step": 0.3,
            "rng": np.random.default_rng(0), **kwargs}
    with pytest.raises(SearchError, match=message.replace("(", r"\(")):
        direct.maximise(**args)
    with pytest.raises(SearchError, match="not NaN"):
        direct.maximise(lambda x: (float("nan"), (0.0,)), [0.0] * 6, LO, HI, 3, step=0.3,
                        rng=np.random.default_rng(0))


# ---------------------------------------------------------------------------------------------- errors

def test_bad_search_arguments_are_named_errors(tmp_path):
    with pytest.raises(SearchError, match="search_budget ≥"):
        runner.run_search(TEST, out=tmp_path / "a", budget=20, workers=1, log=None)
    with pytest.raises(SearchError, match="search_screen_share \\+ search_anneal_share"):
        runner.run_search(TEST.replace(search_screen_share=0.6, search_anneal_share=0.5), out=tmp_path / "b",
                          workers=1, log=None)
    with pytest.raises(SearchError, match="search_t_end"):
        runner.run_search(TEST.replace(search_t_end=2.0), out=tmp_path / "c", workers=1, log=None)
    with pytest.raises(SearchError, match="search_starts"):
        runner.run_search(TEST.replace(search_starts=500), out=tmp_path / "d", workers=1, log=None)
    with pytest.raises(SchedulerError, match="tcp://host:8786"):
        runner.run_search(TEST, out=tmp_path / "e", scheduler="http:/nowhere", log=None)
    with pytest.raises(ParameterError, match="workers=0"):
        runner.run_search(TEST, out=tmp_path / "f", workers=0, log=None)
    with pytest.raises(ParameterError, match="search_budget"):
        runner.run_search(TEST, out=tmp_path / "g", budget=-3, log=None)
    assert not any((tmp_path / n / "search.json").exists() for n in "abcdefg")


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "handgrasp", "search", *args], capture_output=True, text=True,
                          timeout=600, **kw)


@pytest.mark.parametrize("args, message", [
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "give either --workers N"),
    (["--workers", "two"], "--workers 'two' is not allowed: expected an integer ≥ 1"),
    (["--budget", "0"], "--budget '0' is not allowed"),
    (["--budget", "12"], "greedy restart budget 6 is too small"),
    (["--scheduler", "localhost"], "scheduler 'localhost' is not allowed"),
    (["-p", "search_starts", "0"], "search_starts"),
])
def test_bad_cli_arguments_are_one_line(tmp_path, capsys, args, message):
    # in this process (cli.main is the whole command): a Python start-up per case would cost a second
    assert cli.main(["search", "--config", "test", "--out", str(tmp_path / "s"), *args]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], err
    assert not (tmp_path / "s" / "search.json").exists()


def test_a_bad_cli_argument_is_one_line_from_a_real_process(tmp_path):
    # nothing else (a warning, a log line of an imported library) reaches the process's stderr
    proc = _cli("--config", "test", "--out", str(tmp_path / "s"), "--workers", "two")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == "error: --workers 'two' is not allowed: expected an integer ≥ 1\n", proc.stderr


@pytest.mark.slow
def test_an_unreachable_scheduler_is_a_named_error(tmp_path, monkeypatch):
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT", 1.0)  # nothing listens there: no need to wait 10 s
    with pytest.raises(SchedulerError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        runner.run_search(TEST, out=tmp_path / "s", scheduler="tcp://127.0.0.1:9", log=None)


# ---------------------------------------------------------------------------------------------- the executor

@pytest.mark.slow
def test_dask_map_keeps_job_order_and_never_merges_equal_jobs(cluster, tmp_path):
    lc, client = cluster
    log = tmp_path / "calls.txt"
    seen = []
    out = map_ordered(record_call, [str(log)] * 5, scheduler=lc.scheduler_address,
                      on_result=lambda i, r: seen.append(i))
    assert len(out) == 5 and sorted(seen) == list(range(5))
    assert log.read_text().count("x") == 5  # five equal jobs, five runs
    assert set(out) <= set(client.run(os.getpid).values())  # ran on the cluster's workers


# ---------------------------------------------------------------------------------------------- the search

@pytest.mark.slow
def test_search_json_is_complete_and_cached(reference):
    out, lines = reference
    assert "computing" in lines[0]
    res = read_json(out / "search.json")[0]
    assert res["budget"]["used"] == {"greedy": TEST["search_budget"], "local": TEST["search_budget"]}
    assert res["seeds"]["greedy"]["root_seeds"] == [TEST["seed"], TEST["seed"] + 1]
    for opt in optimisers.OPTIMISERS:
        curve = res["optimisers"][opt]["curve"]
        assert curve["evaluations"][-1] == TEST["search_budget"]
        vals = [v for v in curve["best_gq"] if v is not None]
        assert vals == sorted(vals) and vals[-1] == res["optimisers"][opt]["best_gq"]
    assert res["best"] and res["best"][0]["gq"] == max(res["comparison"]["greedy_best_gq"],
                                                       res["comparison"]["local_best_gq"])
    gqs = [b["gq"] for b in res["best"]]
    assert gqs == sorted(gqs, reverse=True)
    s = space.DesignSpace.from_config(TEST)
    for b in res["best"]:
        s.check_hand(space.hand_from_record(b), Evaluation(b["gq"], b["miv_index"], b["miv_thumb"]))
    # the best designs are design files too, which `handgrasp evaluate` scores to the same GQ
    man = read_json(out / "manifest.json")[0]
    assert man["files"] == sorted(["search.json"] + [f"designs/best_{k:02d}.yaml" for k in range(1, len(gqs) + 1)])
    d = hand_design.load_design(out / "designs" / "best_01.yaml")
    assert hand_design.evaluate(d)["grasp_quality"] == pytest.approx(gqs[0], rel=1e-9)
    again = []
    runner.run_search(TEST, out=out, workers=1, progress=False, log=again.append)
    assert again == [again[0]] and "cached (key" in again[0]
    assert (out / "search.json.meta.json").exists() and not (out / ".checkpoints").exists()


@pytest.mark.slow
def test_an_existing_cluster_gives_the_same_search(reference, cluster, tmp_path):
    lc, _ = cluster
    out = tmp_path / "search"
    runner.run_search(TEST, out=out, scheduler=lc.scheduler_address, progress=False, log=None)
    assert content(out) == content(reference[0])


@pytest.mark.slow
def test_a_worker_killed_mid_search_is_replaced_and_the_result_unchanged(reference, cluster, tmp_path, monkeypatch):
    lc, client = cluster
    marker = tmp_path / "killed"
    spec = f"local_001@{marker}"
    monkeypatch.setenv(evaluate.KILL_ENV, spec)  # a worker the nanny restarts inherits it (the marker stops it)
    client.run(setenv, evaluate.KILL_ENV, spec)
    try:
        out = tmp_path / "search"
        runner.run_search(TEST, out=out, scheduler=lc.scheduler_address, progress=False, log=None)
    finally:
        client.run(setenv, evaluate.KILL_ENV, None)
    assert marker.exists(), "the task never killed its worker"
    pid = int(marker.read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert content(out) == content(reference[0])


CHILD = (
    "import sys, json; from handgrasp.search import runner; snap = json.loads(sys.argv[1]); "
    "runner._sources = lambda: dict(snap); from handgrasp import cli; sys.exit(cli.main(sys.argv[2:]))"
)


def _child(frozen, *argv, env=None):
    return subprocess.run([sys.executable, "-c", CHILD, json.dumps(frozen), *argv], capture_output=True, text=True,
                          timeout=600, start_new_session=True, env={**os.environ, **(env or {})})


@pytest.mark.slow
@pytest.mark.parametrize("workers", ["1", "2"])
def test_the_cli_gives_the_same_search_with_one_or_two_workers(reference, frozen_sources, tmp_path, workers):
    out = tmp_path / "search"
    proc = _child(frozen_sources, "search", "--config", "test", "--out", str(out), "--workers", workers,
                  "--no-progress")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"results in {out}" in proc.stdout
    assert content(out) == content(reference[0])
    timing = json.loads((out / "timings.json").read_text())
    assert timing["evaluations_run"] == 2 * TEST["search_budget"] and timing["workers"] == int(workers)


@pytest.mark.slow
@pytest.mark.parametrize("sig, workers, code", [("SIGKILL", "1", -signal.SIGKILL), ("SIGINT", "2", 130)])
def test_an_interrupted_search_resumes_to_the_same_result(reference, frozen_sources, tmp_path, sig, workers, code):
    """Stopped right after its first task's checkpoint (handgrasp.faults), then rerun."""
    out = tmp_path / "search"
    proc = _child(frozen_sources, "search", "--config", "test", "--out", str(out), "--workers", workers,
                  "--no-progress", env={faults.SIGNAL_ENV: f"{sig}@search/*"})
    assert proc.returncode == code, proc.stderr[-3000:]
    if sig == "SIGINT":
        assert proc.stderr.strip().splitlines()[-1] == ("interrupted: rerun the same command to resume from the "
                                                        "last checkpoints")
    assert list((out / ".checkpoints").rglob("*.json")) and not (out / "search.json").exists()
    again = _child(frozen_sources, "search", "--config", "test", "--out", str(out), "--workers", "1",
                   "--no-progress")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "resuming: 1 of 4 tasks done" in again.stdout
    assert content(out) == content(reference[0])


# ---------------------------------------------------------------------------------------------- Dask clusters met
# as they are: no worker yet, every worker gone, the scheduler gone (a real scheduler on 127.0.0.1)

DASK = str(Path(sys.executable).with_name("dask"))


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_until(predicate, seconds: float, what: str) -> None:
    import time

    end = time.monotonic() + seconds
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"{what} did not happen within {seconds} s")
        time.sleep(0.2)


@pytest.fixture()
def lonely_scheduler():
    """A Dask scheduler in its own process on a free loopback port, with no worker; killed afterwards."""
    from distributed import Client

    port = _free_port()
    proc = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    address = f"tcp://127.0.0.1:{port}"

    def up():
        try:
            Client(address, timeout="1s").close()
            return True
        except (OSError, TimeoutError):
            return False

    workers = []
    try:
        _wait_until(up, 30, "the scheduler's start")
        yield address, proc, workers
    finally:
        for p in [*workers, proc]:
            p.kill()
            p.wait(timeout=30)


def _start_worker(address: str, workers: list) -> subprocess.Popen:
    """One single-threaded worker process (no nanny: killing it loses the worker for good)."""
    from distributed import Client

    w = subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers.append(w)
    with Client(address, timeout="10s") as c:
        _wait_until(lambda: len(c.nthreads()) >= 1, 60, "the worker's start")
    return w


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_a_scheduler_without_workers_says_so_then_gives_up(lonely_scheduler):
    import time

    address, _, _ = lonely_scheduler
    lines = []
    t0 = time.monotonic()
    # a second is as good a wait as any: the test needs the wait and its end, not its length
    with pytest.raises(SchedulerError, match=rf"no worker connected to the Dask scheduler at {address} within 1 s; "
                                             rf"start workers with `dask worker {address}`"):
        map_ordered(abs, [1, 2], scheduler=address, worker_timeout=1, log=lines.append)
    assert 1 <= time.monotonic() - t0 < 30
    assert lines and set(lines) == {f"waiting for workers at {address}: 0 connected"}, lines


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_the_cli_waits_visibly_for_workers_and_fails_in_one_line(lonely_scheduler, tmp_path, capsys):
    address, _, _ = lonely_scheduler
    proc = _cli("--config", "test", "--out", str(tmp_path / "s"), "--scheduler", address, "--worker-timeout", "1",
                "--no-progress")
    assert proc.returncode == 2, proc.stderr
    assert f"waiting for workers at {address}: 0 connected" in proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: no worker connected to the Dask scheduler at {address} "
                                                   "within 1 s"), proc.stderr
    assert cli.main(["search", "--config", "test", "--out", str(tmp_path / "s"), "--scheduler", address,
                     "--worker-timeout", "0"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "error: worker timeout '0' is not allowed: expected a number of seconds > 0", err


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_the_worker_count_is_shown_and_a_cluster_that_loses_every_worker_is_one_error(lonely_scheduler):
    address, _, workers = lonely_scheduler
    worker = _start_worker(address, workers)
    lines, done = [], []

    def first_result_kills_the_worker(i, result):
        done.append(i)
        if len(done) == 1:
            worker.kill()

    import time

    # job 0 ends at once; the others would outlast the test on the only worker, which dies after job 0
    with pytest.raises(SchedulerError, match=rf"lost every worker of the Dask cluster at {address} \(none for 1 s\) "
                                             r"after 1 of 3 job\(s\); the finished jobs' checkpoints are kept: start "
                                             r"workers .* and rerun the same command to resume"):
        map_ordered(time.sleep, [0, 300, 300], scheduler=address, worker_timeout=1, log=lines.append,
                    on_result=first_result_kills_the_worker, desc="sleep")
    assert lines[0] == f"sleep: 1 worker(s) connected at {address}; 3 job(s)", lines
    assert f"waiting for workers at {address}: 0 connected" in lines[1:], lines


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_scheduler_lost_mid_search_is_one_error_and_a_rerun_resumes(reference, lonely_scheduler, tmp_path,
                                                                      monkeypatch):
    from handgrasp import cache
    from handgrasp.executor import SchedulerLostError

    address, scheduler, workers = lonely_scheduler
    _start_worker(address, workers)
    save = cache.Checkpoints.save

    def save_then_kill_the_scheduler(self, name, obj):
        save(self, name, obj)
        scheduler.kill()  # right after the first task's checkpoint

    monkeypatch.setattr(cache.Checkpoints, "save", save_then_kill_the_scheduler)
    out = tmp_path / "search"
    with pytest.raises(SchedulerLostError) as info:
        runner.run_search(TEST, out=out, scheduler=address, progress=False, log=None)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and msg.startswith(f"search: lost the connection to the Dask scheduler at "
                                                         f"{address} after 1 of 4 job(s)"), msg
    assert "checkpoints are kept: rerun the same command" in msg and str(out) in msg
    monkeypatch.setattr(cache.Checkpoints, "save", save)
    lines = []
    runner.run_search(TEST, out=out, workers=1, progress=False, log=lines.append)
    assert any("resuming: 1 of 4 tasks done" in line for line in lines), lines
    assert content(out) == content(reference[0])


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_the_study_on_a_cluster_without_workers_waits_visibly_too(lonely_scheduler, tmp_path):
    address, _, _ = lonely_scheduler
    proc = subprocess.run([sys.executable, "-m", "handgrasp", "study", "--config", "test", "--out", str(tmp_path / "st"),
                           "--scheduler", address, "--worker-timeout", "1", "--no-progress"],
                          capture_output=True, text=True, timeout=170)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith(f"error: no worker connected to the Dask scheduler at {address} within 1 s"), lines
    assert lines[:-1] and set(lines[:-1]) == {f"waiting for workers at {address}: 0 connected"}, lines


@pytest.mark.parametrize("seed", range(4))
def test_the_direct_search_sees_the_same_floors_under_another_kernels_round_off(seed):
    """The solver walks onto the MIV floors, where ``MIV / floor - 1`` is ~1e-8: six significant digits
    of it resolve 1e-14, the size of another BLAS kernel's round-off, and the paper-scale search took
    another path under Prescott than under Haswell. On the absolute grid the solver's inputs agree."""
    rng = np.random.default_rng(seed)
    floors = (2.89, 5.37)
    for _ in range(2000):
        ev = Evaluation(30.0 * (1 + rng.uniform(-1e-3, 1e-3)), floors[0] * (1 + rng.uniform(-1e-7, 1e-7)),
                        floors[1] * (1 + rng.uniform(-1e-7, 1e-7)))
        e = 1.0 + 4e-15 * rng.uniform(-1.0, 1.0, 3)  # another kernel: each value off by a few ulps
        other = Evaluation(ev.value * e[0], ev.miv_index * e[1], ev.miv_thumb * e[2])
        assert optimisers.direct_score(other, floors) == optimisers.direct_score(ev, floors)


def test_a_floor_constraint_on_its_grid_keeps_its_sign():
    assert optimisers.decided_floor(3e-7) == 0.0 and optimisers.decided_floor(-3e-7) == -optimisers.FLOOR_GRID
    assert optimisers.decided_floor(2.4e-6) == pytest.approx(2e-6, abs=1e-18)
    assert str(optimisers.decided_floor(-1e-12)) == "-1e-06" and str(optimisers.decided_floor(0.0)) == "0.0"
    assert optimisers.decided_floor(1.0 + 1e-12) == 1.0  # the grid is absolute, not relative
