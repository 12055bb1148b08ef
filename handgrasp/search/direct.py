"""A BLAS-free derivative-free constrained maximiser: an interpolation-model direct search.

The local search's continuous solves (:func:`handgrasp.search.optimisers.local_solve`) must give the
same bits on every CPU. scipy's COBYLA does its own linear algebra (the linear models of its
simplex) through the machine's BLAS/LAPACK, whose kernels (OpenBLAS Haswell, Prescott, SkylakeX …)
round differently, so its path, and with it the search's best design, depended on the kernel.

**Why this is BLAS-free.** Every number here is a Python float and every operation a correctly
rounded IEEE 754 ``+``, ``-``, ``*``, ``/`` or :func:`math.sqrt`, in an order fixed by the code;
inner products are :func:`math.fsum` sums (exactly rounded, whatever the order), and the one small
linear system (the model's gradients, n ≤ 30 unknowns) is solved by Gaussian elimination written
out in Python (:func:`_solve`). The only numpy calls are the seeded generator's
``standard_normal`` and ``permutation``, whose output the seed fixes on every platform. There is no
matrix product, no ``numpy.linalg``, no ``scipy.optimize``: the path depends on nothing but the
values ``fun`` returns and the seed.

**Algorithm** (:func:`maximise`), a model-based direct search in the spirit of COBYLA (Powell 1994)
and of implicit filtering (Kelley 2011), with the box handled by projection and the constraints
``g ≥ 0`` by an extreme barrier:

* **Order of points.** ``fun(x)`` returns ``(value, g)``, one ``g_j`` per constraint, feasible when
  every ``g_j ≥ 0``; the violation is ``Σ max(0, −g_j)``. A feasible point beats every infeasible
  one, two feasible points compare by value, two infeasible ones by violation, always by more than
  ``min_gain`` relative. Before the first feasible point the search walks down the violation;
  once it holds a feasible base point, no infeasible point replaces it (the extreme barrier), so
  the result is feasible whenever any evaluated point was.
* **Interpolation set.** ``n`` points around the base ``x`` (``n`` = dimension), first the
  coordinate steps ``x ± Δ·e_k`` in a seeded order, taken opportunistically (the base moves to every
  step that beats it and the old base takes that step's place, a coordinate search until the model
  starts). The linear model through the base and the set gives the gradients ``ĝ_f`` of the value
  and ``ĝ_j`` of each constraint.
* **Step.** From a feasible base: ``x + Δ·d`` with ``d`` the unit model gradient, bent along the
  boundary (Gram–Schmidt) of every constraint it would walk into (``ĝ_f·ĝ_j < 0``) that a step of
  this length could cross (``g_j < Δ·|ĝ_j|``). If the step leaves the feasible set, one restoring
  step follows, a Newton step on each violated linearised constraint. From an infeasible base:
  down the summed gradients of the violated constraints. (A step that lands on a known point is
  replaced by a seeded random direction.)
* **Update.** Every new point joins the set in place of its point farthest from the base (the set
  stays local). A success moves the base and doubles ``Δ`` (up to ``max_step``); a failure halves
  it, and two failures in a row rebuild the set at the current ``Δ``. When ``Δ`` falls below
  ``min_step`` the search restarts from its best point with the first step again (the
  restart-from-best of the COBYLA solve it replaces).
* **Budget.** Exactly ``budget`` evaluations are made (every call of ``fun`` is a new point), so the
  caller's budget accounting stays exact.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SearchError

__all__ = ["Result", "maximise", "improves", "violation"]

#: Factor of the step after a success.
_GROW = 2.0
#: Unsuccessful model steps in a row after which the interpolation set is rebuilt at the current step.
_REBUILD = 2
#: Seeded random directions tried when the model's step lands on a known point.
_RANDOM_TRIES = 20

Vector = list[float]


@dataclass(frozen=True)
class Result:
    """The outcome of :func:`maximise`.

    Attributes
    ----------
    x : list of float
        The best point (inside the box).
    value : float
        Its value.
    constraints : tuple of float
        Its ``g`` (all ``≥ 0``: feasible).
    violation : float
        ``Σ max(0, −g_j)`` (0: feasible).
    evaluations : int
        Calls of ``fun`` (= the budget).
    restarts : int
        Restarts from the best point after the step fell below ``min_step``.
    """

    x: Vector
    value: float
    constraints: tuple[float, ...]
    violation: float
    evaluations: int
    restarts: int


def violation(g: Sequence[float]) -> float:
    """``Σ max(0, −g_j)``: how far constraint values ``g`` (feasible: all ``≥ 0``) miss feasibility."""
    return math.fsum(-v for v in g if v < 0.0)


def improves(a: tuple[float, float], b: tuple[float, float] | None, min_gain: float) -> bool:
    """Whether ``(value, violation)`` ``a`` beats ``b`` (feasible first, then value, else violation).

    ``b is None`` (nothing known yet) is beaten by anything; a gain must exceed ``min_gain`` relative.
    """
    if b is None:
        return True
    (va, ca), (vb, cb) = a, b
    if ca == 0.0 and cb == 0.0:
        return va > vb + min_gain * abs(vb)
    if ca == 0.0 or cb == 0.0:
        return ca == 0.0
    return ca < cb - min_gain * cb


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    """Exactly rounded inner product (``math.fsum``: no BLAS, no dependence on the summation order)."""
    return math.fsum(x * y for x, y in zip(a, b))


def _normalised(d: Sequence[float]) -> Vector | None:
    norm = math.sqrt(_dot(d, d))
    return None if not norm > 1e-300 else [v / norm for v in d]


def _unit(rng: np.random.Generator, n: int) -> Vector:
    """A random direction uniform on the unit sphere, as Python floats."""
    d = _normalised([float(v) for v in rng.standard_normal(n)])
    return d if d is not None else [1.0] + [0.0] * (n - 1)  # probability zero


def _tangent(d: Sequence[float], normals: Sequence[Sequence[float]]) -> Vector | None:
    """``d`` without its components along ``normals`` (Gram–Schmidt), normalised; None if nothing is left."""
    basis: list[Vector] = []
    for v in normals:
        w = list(v)
        for b in basis:
            c = _dot(w, b)
            w = [x - c * y for x, y in zip(w, b)]
        w_ = _normalised(w)
        if w_ is not None:
            basis.append(w_)
    t = list(d)
    for b in basis:
        c = _dot(t, b)
        t = [x - c * y for x, y in zip(t, b)]
    norm = math.sqrt(_dot(t, t))
    return None if not norm > 1e-9 * math.sqrt(_dot(d, d)) else [v / norm for v in t]


def _values(f: tuple[float, Sequence[float]]) -> tuple[float, tuple[float, ...]]:
    v, g = f
    gs = tuple(float(c) for c in g)
    if any(c != c for c in gs) or float(v) != float(v):
        raise SearchError(f"maximise: fun returned value {v!r} and constraints {gs!r}; allowed: numbers, not NaN")
    return float(v), gs


def maximise(fun: Callable[[Vector], tuple[float, Sequence[float]]], x0: Sequence[float], lo: Sequence[float],
             hi: Sequence[float], budget: int, *, step: float, rng: np.random.Generator, min_gain: float | None = None,
             f0: tuple[float, Sequence[float]] | None = None, min_step: float | None = None,
             max_step: float | None = None) -> Result:
    """Maximise ``fun`` over the box ``[lo, hi]`` under constraints ``g ≥ 0`` with exactly ``budget`` evaluations.

    The algorithm is the module's docstring's.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (value, g)`` for a list ``x`` of floats; ``g`` a sequence of constraint values
        (possibly empty), feasible when every one is ``≥ 0``.
    x0 : sequence of float
        The start (projected onto the box).
    lo, hi : sequence of float
        Box bounds, ``lo ≤ hi`` elementwise.
    budget : int
        Evaluations to spend (≥ 0), all of them.
    step : float
        First step length ``Δ₀`` (> 0), in the units of ``x``.
    rng : numpy.random.Generator
        The random directions (the only randomness).
    min_gain : float, optional
        Relative improvement that counts as a success (≥ 0); ``None`` = the paper scenario's
        ``min_relative_gain``.
    f0 : (float, sequence of float), optional
        ``fun(x0)`` if already known: then ``x0`` costs nothing.
    min_step, max_step : float, optional
        Restart below ``min_step`` (default ``step / 1024``); steps never exceed ``max_step``
        (default: the box's largest side).

    Returns
    -------
    Result

    Raises
    ------
    SearchError
        Bad arguments (lengths, an empty box or a single point, a non-positive step, a negative
        budget), or ``fun`` returning NaN.
    """
    n = len(x0)
    lo_, hi_ = [float(v) for v in lo], [float(v) for v in hi]
    if len(lo_) != n or len(hi_) != n or n == 0:
        raise SearchError(f"maximise: x0, lo and hi have lengths {n}, {len(lo_)}, {len(hi_)}; allowed: equal, ≥ 1")
    if any(not (a <= b) for a, b in zip(lo_, hi_)):
        raise SearchError("maximise: a lower bound exceeds its upper bound (or is NaN); allowed: lo ≤ hi")
    if all(a == b for a, b in zip(lo_, hi_)):
        raise SearchError("maximise: the box is a single point (lo == hi everywhere); allowed: lo < hi for at "
                          "least one coordinate")
    if not (step > 0.0 and math.isfinite(step)):
        raise SearchError(f"maximise: step = {step!r}; allowed: a finite number > 0")
    if int(budget) < 0:
        raise SearchError(f"maximise: budget = {budget}; allowed: ≥ 0")
    budget = int(budget)
    if min_gain is None:
        from ..config import PAPER

        min_gain = float(PAPER["min_relative_gain"])
    if not (min_gain >= 0.0 and math.isfinite(min_gain)):
        raise SearchError(f"maximise: min_gain = {min_gain!r}; allowed: a finite number ≥ 0")
    d_min = step / 1024.0 if min_step is None else float(min_step)
    d_max = max(max(b - a for a, b in zip(lo_, hi_)) if max_step is None else float(max_step), step)

    def clip(y: Sequence[float]) -> Vector:
        return [a if v < a else b if v > b else float(v) for v, a, b in zip(y, lo_, hi_)]

    seen: set[tuple[float, ...]] = set()
    used = 0

    def evaluate(y: Vector) -> tuple[float, tuple[float, ...]]:
        nonlocal used
        out = _values(fun(list(y)))
        used += 1
        seen.add(tuple(y))
        return out

    def key(f: tuple[float, tuple[float, ...]]) -> tuple[float, float]:
        return f[0], violation(f[1])

    x = clip(x0)
    fx: tuple[float, tuple[float, ...]] | None = None
    if f0 is not None:
        fx = _values(f0)
        seen.add(tuple(x))
    elif budget > 0:
        fx = evaluate(x)
    if fx is None:
        return Result(x, math.nan, (), math.inf, 0, 0)
    # the interpolation set: n points around the base x whose displacements span the space; the linear
    # model through x and them gives the gradients of the value and of every constraint
    pts: list[tuple[Vector, tuple[float, tuple[float, ...]]]] = []

    def stencil(h: float) -> None:
        """The set made anew: ``x + h·e_k`` for every coordinate in a seeded order (``−h`` at an upper bound).

        Opportunistic: the base moves to every point that beats it and the old base takes that
        point's place, so the set keeps spanning.
        """
        nonlocal x, fx
        pts.clear()
        for k in [int(v) for v in rng.permutation(n)]:
            if used >= budget:
                return
            y = list(x)
            y[k] = x[k] + h if x[k] + h <= hi_[k] else max(lo_[k], x[k] - h)
            if tuple(y) in seen:
                continue
            fy = evaluate(y)
            if improves(key(fy), key(fx), min_gain):
                pts.append((x, fx))
                x, fx = y, fy
            else:
                pts.append((y, fy))

    def gradients() -> list[Vector] | None:
        """Value and constraint gradients of the linear interpolation model (None: the set does not span)."""
        if len(pts) < n:
            return None
        rows = [[a - b for a, b in zip(y, x)] + [f[0] - fx[0]] + [c - cx for c, cx in zip(f[1], fx[1])]
                for y, f in pts]
        return _solve(rows, n)

    def insert(y: Vector, f: tuple[float, tuple[float, ...]]) -> None:
        """``y`` replaces the point of the set farthest from the base (the set stays local)."""
        if len(pts) < n:
            pts.append((y, f))
            return
        far = max(range(len(pts)), key=lambda k: _dot(*([[a - b for a, b in zip(pts[k][0], x)]] * 2)))
        pts[far] = (y, f)

    delta, restarts, fails = float(step), 0, 0
    stencil(delta)
    while used < budget:
        grads = gradients()
        if grads is None:  # a degenerate set (clipped coordinates): rebuild it
            stencil(delta)
            grads = gradients()
        grad_f, grad_g = (grads[0], grads[1:]) if grads is not None else ([0.0] * n, [])
        # the direction: up the model's value gradient along the boundary of the constraints a step of
        # this length could cross (feasible base), or down the violation (infeasible base)
        if violation(fx[1]) == 0.0:
            # only the constraints the gradient would walk into (ĝ_f·ĝ_j < 0) bend it
            near = [gg for gg, c in zip(grad_g, fx[1]) if c < delta * math.sqrt(_dot(gg, gg))]
            blocking: list[Vector] = []
            d = _normalised(grad_f)
            for gg in near:
                if d is not None and _dot(d, gg) < 0.0:
                    blocking.append(gg)
                    d = _tangent(grad_f, blocking)
        else:
            worse = [gg for gg, c in zip(grad_g, fx[1]) if c < 0.0]
            d = _normalised([math.fsum(col) for col in zip(*worse)]) if worse else None
        if d is None:  # no usable gradient: a seeded random direction
            d = _unit(rng, n)
        trials = []
        y = clip([a + delta * b for a, b in zip(x, d)])
        for _ in range(_RANDOM_TRIES):
            if tuple(y) not in seen:
                break
            # the model's step is clipped back onto a known point (at the bounds, or the same step as before
            # a restart): a seeded random direction instead, so every iteration evaluates a new point
            y = clip([a + delta * b for a, b in zip(x, _unit(rng, n))])
        if tuple(y) not in seen and used < budget:
            fy = evaluate(y)
            trials.append((y, fy))
            if violation(fy[1]) > 0.0 and violation(fx[1]) == 0.0 and used < budget:
                # the step left the feasible set: one restoring step, a Newton step on each violated
                # linearised constraint (g_j(y) + ĝ_j·r = 0)
                r = [0.0] * n
                for gg, c in zip(grad_g, fy[1]):
                    nn = _dot(gg, gg)
                    if c < 0.0 and nn > 0.0:
                        r = [a - c / nn * b for a, b in zip(r, gg)]
                y2 = clip([a + b for a, b in zip(y, r)])
                if tuple(y2) not in seen:
                    trials.append((y2, evaluate(y2)))
        best = None
        for t in trials:
            if improves(key(t[1]), key(fx) if best is None else key(best[1]), min_gain if best is None else 0.0):
                best = t
        if best is not None:
            old = (x, fx)
            x, fx = best
            for t in trials:
                if t is not best:
                    insert(*t)
            insert(*old)  # the old base joins the set, which keeps spanning around the new one
            fails = 0
            delta = min(_GROW * delta, d_max)
        else:
            for t in trials:
                insert(*t)
            delta, fails = 0.5 * delta, fails + 1
            if delta < d_min:  # converged to the step's resolution: restart from the best point
                delta, restarts, fails = float(step), restarts + 1, 0
                stencil(delta)
            elif fails >= _REBUILD:  # the model keeps failing: a fresh set (a coordinate poll) at this scale
                fails = 0
                stencil(delta)
    return Result(x, fx[0], fx[1], violation(fx[1]), used, restarts)


def _solve(rows: list[Vector], n: int) -> list[Vector] | None:
    """The columns of ``X`` solving ``A X = B`` for the augmented rows ``[A | B]`` (None: ``A`` singular).

    Gaussian elimination with partial pivoting on Python floats (``A`` is n × n, ``B`` has a few
    columns); a pivot below 1e-10 of ``A``'s largest entry counts as singular.
    """
    a = [list(r) for r in rows]
    k_rhs = len(a[0]) - n
    scale = max(abs(v) for r in a for v in r[:n]) or 1.0
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(a[r][col]))
        if abs(a[piv][col]) <= 1e-10 * scale:
            return None
        a[col], a[piv] = a[piv], a[col]
        p = a[col]
        for r in range(col + 1, n):
            f = a[r][col] / p[col]
            if f != 0.0:
                row = a[r]
                for j in range(col, n + k_rhs):
                    row[j] -= f * p[j]
    out = [[0.0] * n for _ in range(k_rhs)]
    for j in range(k_rhs):
        xj = out[j]
        for r in range(n - 1, -1, -1):
            acc = a[r][n + j] - math.fsum(a[r][c] * xj[c] for c in range(r + 1, n))
            xj[r] = acc / a[r][r]
    return out
