"""The BLAS-free direct search (``handgrasp.search.direct.maximise``) on analytic problems.

Optima known in closed form: a concave quadratic whose linear floor is inactive (optimum inside) or
active (on the boundary), infeasible starts that must become feasible, exact budget accounting through restarts, the result as the best point evaluated
although the search's base crosses the floors, and bit-identical runs for a seed.
"""

import math

import numpy as np
import pytest

from handgrasp.search import direct

C = (0.1, -0.2, 0.3, 0.0, -0.4, 0.5)
W = (1.0, 2.0, 4.0, 0.5, 1.0, 1.0)
LO, HI = [-1.0] * 6, [1.0] * 6


def quadratic(floor):
    """Maximise ``-Σ w_k (x_k - c_k)²`` subject to ``x_1 + … + x_5 ≥ floor``."""

    def fun(x):
        return -math.fsum(w * (v - c) ** 2 for v, c, w in zip(x, C, W)), (math.fsum(x[:5]) - floor,)

    return fun


def on_floor(floor):
    """The KKT point of ``quadratic(floor)`` when the floor is active: ``x_k = c_k + λ / (2 w_k)``."""
    lam = 2 * (floor - sum(C[:5])) / sum(1 / w for w in W[:5])
    return [c + lam / (2 * w) for c, w in zip(C[:5], W[:5])] + [C[5]]


class Recorder:
    def __init__(self, fun):
        self.fun, self.points, self.values = fun, [], []

    def __call__(self, x):
        self.points.append(list(x))
        out = self.fun(x)
        self.values.append(out)
        return out


@pytest.mark.parametrize("seed", range(4))
def test_an_interior_optimum_is_found_to_the_step_resolution(seed):
    """The floor ``Σ x ≥ -3`` is slack at the optimum ``c`` (inside the box): 400 evaluations in six dimensions."""
    fun = quadratic(-3.0)
    res = direct.maximise(fun, [0.8, -0.8, 0.8, -0.8, 0.8, -0.8], LO, HI, 400, step=0.3,
                          rng=np.random.default_rng(seed), min_gain=0.0)
    assert res.violation == 0.0
    assert max(abs(a - b) for a, b in zip(res.x, C)) < 1e-3
    assert -1e-6 < res.value <= 0.0


@pytest.mark.parametrize("seed", range(4))
def test_an_optimum_on_the_floor_is_found_in_few_evaluations(seed):
    """The floor ``Σ x ≥ 1.5`` is active: from a feasible start, 400 evaluations reach the KKT point
    to 1e-3 and its value to 1e-5 (the earlier direct search needed thousands for that)."""
    fun = quadratic(1.5)
    xs = on_floor(1.5)
    assert math.fsum(xs[:5]) == pytest.approx(1.5) and max(map(abs, xs)) < 1.0  # the KKT point lies in the box
    res = direct.maximise(fun, [0.5] * 6, LO, HI, 400, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    assert res.violation == 0.0 and res.constraints[0] >= 0.0
    assert max(abs(a - b) for a, b in zip(res.x, xs)) < 1e-3
    assert fun(xs)[0] - 1e-5 < res.value <= fun(xs)[0]


@pytest.mark.parametrize("seed", range(4))
def test_an_infeasible_start_becomes_feasible(seed):
    """From ``x = -1`` (the floor ``Σ x_{1..5} ≥ 1.5`` missed by 6.5) and from outside a disc: feasible
    within a budget of a few steps per dimension, and then close to the optimum."""
    fun = quadratic(1.5)
    res = direct.maximise(fun, [-1.0] * 6, LO, HI, 60, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    assert res.violation == 0.0
    assert res.value > fun(on_floor(1.5))[0] - 0.05

    def disc(x):  # maximise x_1 + x_2 inside the disc of radius 0.5 around (0.5, 0.5): optimum on its rim
        r2 = (x[0] - 0.5) ** 2 + (x[1] - 0.5) ** 2
        return x[0] + x[1], (0.25 - r2,)

    res = direct.maximise(disc, [-1.0, -1.0], [-1.0] * 2, [1.0] * 2, 60, step=0.3,
                          rng=np.random.default_rng(seed), min_gain=0.0)
    assert res.violation == 0.0 and res.constraints[0] >= 0.0
    assert res.value > 1.0 + 0.5 * math.sqrt(2.0) - 0.1


@pytest.mark.parametrize("budget", [1, 3, 25, 300])
@pytest.mark.parametrize("start", ["infeasible", "known"])
def test_the_budget_is_spent_exactly_through_restarts(budget, start):
    """Every evaluation a new point in the box, exactly ``budget`` of them, also when a coarse
    ``min_step`` makes the search restart again and again."""
    rec = Recorder(quadratic(1.5))
    x0 = [-1.0] * 6 if start == "infeasible" else on_floor(1.5)
    res = direct.maximise(rec, x0, LO, HI, budget, step=0.3, rng=np.random.default_rng(5), min_gain=0.0,
                          f0=quadratic(1.5)(x0) if start == "known" else None, min_step=0.05)
    assert len(rec.points) == res.evaluations == budget
    assert len({tuple(p) for p in rec.points}) == budget
    assert all(-1.0 <= v <= 1.0 for p in rec.points for v in p)
    if budget == 300:
        assert res.restarts > 0


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("start, budget", [(0.5, 120), (0.5, 80), (-1.0, 20)])
def test_the_result_is_the_best_point_evaluated_although_the_base_crosses_the_floor(seed, start, budget):
    """The base moves by COBYLA's merit and may end elsewhere (across the floor, or short of it); the
    result is still the best point evaluated: the best feasible one if any was, else the least violating."""
    rec = Recorder(quadratic(1.5))
    res = direct.maximise(rec, [start] * 6, LO, HI, budget, step=0.3, rng=np.random.default_rng(seed), min_gain=0.0)
    feasible = [v for v, g in rec.values if g[0] >= 0.0]
    if feasible:
        assert res.violation == 0.0 and res.value == max(feasible)
    else:
        assert res.violation == min(-g[0] for _, g in rec.values)
    assert rec.fun(res.x) == (res.value, res.constraints)


def test_a_seed_fixes_every_bit_of_the_path():
    def run(seed):
        rec = Recorder(quadratic(1.5))
        res = direct.maximise(rec, [-1.0] * 6, LO, HI, 250, step=0.3, rng=np.random.default_rng(seed),
                              min_gain=0.0, min_step=0.01)
        return res, [tuple(float(v).hex() for v in p) for p in rec.points]

    (a, pa), (b, pb), (_, pc) = run(3), run(3), run(4)
    assert a == b and pa == pb  # every point evaluated and every field of the result, bit for bit
    assert pa != pc  # and the seed matters
