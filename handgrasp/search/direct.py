"""A BLAS-free derivative-free constrained maximiser: an interpolation-model trust-region search.

The local search's continuous solves (:func:`handgrasp.search.optimisers.local_solve`) must give the
same bits on every CPU. scipy's COBYLA does its own linear algebra (the linear models of its
simplex) through the machine's BLAS/LAPACK, whose kernels (OpenBLAS Haswell, Prescott, SkylakeX …)
round differently, so its path, and with it the search's best design, depended on the kernel.

**Why this is BLAS-free.** Every number here is a Python float and every operation a correctly
rounded IEEE 754 ``+``, ``-``, ``*``, ``/`` or :func:`math.sqrt`, in an order fixed by the code;
inner products are :func:`math.fsum` sums (exactly rounded, whatever the order), and the small
linear systems (the model's gradients and the set's Lagrange functions, n ≤ 30 unknowns; the Gram
system of the active constraints, a few) are solved by Gaussian elimination written out in Python
(:func:`_solve`). The only numpy calls are the seeded generator's
``standard_normal`` and ``permutation``, whose output the seed fixes on every platform. There is no
matrix product, no ``numpy.linalg``, no ``scipy.optimize``: the path depends on nothing but the
values ``fun`` returns and the seed.

**Algorithm** (:func:`maximise`), a linear-model trust-region method after COBYLA (Powell 1994,
and its PRIMA form), with the box handled exactly and the constraints ``g ≥ 0`` by COBYLA's merit:

* **Order of points.** ``fun(x)`` returns ``(value, g)``, one ``g_j`` per constraint, feasible when
  every ``g_j ≥ 0``; the violation is ``Σ max(0, −g_j)``. The *result* is the best evaluated point in
  the order of :func:`improves`: a feasible point beats every infeasible one, two feasible points
  compare by value, two infeasible ones by violation, always by more than ``min_gain`` relative; so
  the result is feasible whenever any evaluated point was. The *base* the steps start from moves by
  COBYLA's merit ``value − μ·violation`` instead, so the search may cross the floors (as COBYLA does)
  instead of stalling on them; ``μ`` starts at 0 and is raised (never lowered) to twice the value a
  model step's predicted value loss per unit of predicted violation gain asks for.
* **Interpolation set.** ``n`` points around the base ``x`` (``n`` = dimension), first the
  coordinate steps ``x ± Δ·e_k`` in a seeded order, taken opportunistically (the base moves to every
  step that beats it and the old base takes that step's place, a coordinate search until the model
  starts). The linear model through the base and the set gives the gradients ``ĝ_f`` of the value
  and ``ĝ_j`` of each constraint. A new point replaces the set's point whose Lagrange function is
  largest at it, weighted by its squared distance in steps (Powell's rule: the set keeps spanning and
  stays local); on a success the old base joins the set.
* **Model step.** The trust-region step of the linear models: maximise ``ĝ_f·d`` over ``|d| ≤ Δ``,
  the box, and the linearised constraints ``g_j + ĝ_j·d ≥ m_j·Δ`` (:func:`_tr_step`, an active-set
  iteration: the constraints a step violates join as equalities, the box coordinates it leaves are
  held at their bounds; a least-norm solve of at most a few equations). From an infeasible base the
  violated constraints are equalities from the start (a Newton step onto them, the rest of the radius
  along the value's gradient). ``m_j`` is the margin the constraint's model has earned: the largest
  amount per unit step by which it overestimated ``g_j`` lately (halved at every step), so a
  constraint with a kink or strong curvature is approached with care rather than overshot.
* **Step length.** Powell's ratio test on the merit: actual over predicted gain ``≤ 0.1`` halves ``Δ``
  and is a bad step, ``≤ 0.7`` keeps about the step's length, more doubles it (up to ``max_step``).
  ``Δ`` does not fall below a resolution ``ρ`` (first ``step``) unless a step from a feasible base
  left the feasible set (the constraints' models are wrong at this scale). After a bad step, a set
  point farther than ``2Δ`` is replaced by a *geometry step* (``Δ`` along the gradient of its
  Lagrange function, the direction that best restores the span, one evaluation instead of a new
  set); with no far point ``ρ`` halves. When ``Δ`` or ``ρ`` falls below ``min_step`` the search
  restarts from its best point with a fresh set along a seeded random orthonormal basis (the
  restart-from-best of the COBYLA solve it replaces). A step that lands on a known point is replaced
  by a seeded random direction.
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

#: Seeded random directions tried when the model's step lands on a known point.
_RANDOM_TRIES = 20
#: Factor by which a constraint's margin (its model's error per unit step) decays at every model step.
_MARGIN_DECAY = 0.5
#: Ratio of actual to predicted merit gain at or below which a model step counts as bad (and the step
#: halves), and above which it may grow (Powell's 0.1 and 0.7).
_BAD, _GOOD = 0.1, 0.7

Vector = list[float]


@dataclass(frozen=True)
class Result:
    """The outcome of :func:`maximise`.

    Attributes
    ----------
    x : list of float
        The best evaluated point (inside the box; feasible if any evaluated point was).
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


def _random_basis(rng: np.random.Generator, n: int) -> list[Vector]:
    """A seeded random orthonormal basis (Gram–Schmidt of Gaussian vectors), as Python floats."""
    basis: list[Vector] = []
    while len(basis) < n:
        w = _unit(rng, n)
        for b in basis:
            c = _dot(w, b)
            w = [x - c * y for x, y in zip(w, b)]
        r = math.sqrt(_dot(w, w))
        if r > 1e-6:  # (else w lay in the span found so far: drawn again)
            basis.append([v / r for v in w])
    return basis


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

    best: tuple[Vector, tuple[float, tuple[float, ...]]] | None = None

    def evaluate(y: Vector) -> tuple[float, tuple[float, ...]]:
        nonlocal used, best
        out = _values(fun(list(y)))
        used += 1
        seen.add(tuple(y))
        if best is None or improves(key(out), key(best[1]), min_gain):
            best = (list(y), out)
        return out

    def key(f: tuple[float, tuple[float, ...]]) -> tuple[float, float]:
        return f[0], violation(f[1])

    x = clip(x0)
    fx: tuple[float, tuple[float, ...]] | None = None
    if f0 is not None:
        fx = _values(f0)
        seen.add(tuple(x))
        best = (list(x), fx)
    elif budget > 0:
        fx = evaluate(x)
    if fx is None:
        return Result(x, math.nan, (), math.inf, 0, 0)
    # the interpolation set: n points around the base x whose displacements span the space; the linear
    # model through x and them gives the gradients of the value and of every constraint
    pts: list[tuple[Vector, tuple[float, tuple[float, ...]]]] = []

    def stencil(h: float, rotate: bool = False) -> None:
        """The set made anew: ``x + h·e_k`` for every coordinate in a seeded order (``−h`` at an upper bound).

        Opportunistic: the base moves to every point that beats it and the old base takes that
        point's place, so the set keeps spanning. ``rotate``: along a seeded random orthonormal basis
        instead of the coordinates (a restart, whose coordinate points may all be known already).
        """
        nonlocal x, fx
        pts.clear()
        basis = _random_basis(rng, n) if rotate else None
        for k in [int(v) for v in rng.permutation(n)]:
            if used >= budget:
                return
            if basis is None:
                y = list(x)
                y[k] = x[k] + h if x[k] + h <= hi_[k] else max(lo_[k], x[k] - h)
            else:
                y = clip([a + h * b for a, b in zip(x, basis[k])])
            if tuple(y) in seen:
                continue
            fy = evaluate(y)
            if improves(key(fy), key(fx), min_gain):
                pts.append((x, fx))
                x, fx = y, fy
            else:
                pts.append((y, fy))

    def frame() -> tuple[list[Vector], list[Vector]] | None:
        """The set's displacements from the base and the linear model's gradients (None: no spanning set)."""
        if len(pts) < n:
            return None
        disp = [[a - b for a, b in zip(y, x)] for y, _ in pts]
        rows = [v + [f[0] - fx[0]] + [c - cx for c, cx in zip(f[1], fx[1])] for v, (_, f) in zip(disp, pts)]
        grads = _solve(rows, n)
        return None if grads is None else (disp, grads)

    def lagrange(disp: list[Vector], s: Vector) -> Vector | None:
        """``c`` with ``Σ c_k·disp_k = s``: the set's Lagrange functions at ``base + s``."""
        out = _solve([[disp[k][i] for k in range(n)] + [s[i]] for i in range(n)], n)
        return None if out is None else out[0]

    def replace(y: Vector, fy: tuple[float, tuple[float, ...]], success: bool, disp: list[Vector] | None,
                forced: int | None) -> None:
        """``y`` joins the set (the base moves to it on success, the old base then joins the set).

        The point that leaves is ``forced`` if given, else the one whose Lagrange function is largest at
        ``y``, weighted by its squared distance in step lengths (Powell's rule): the set keeps spanning
        and stays local.
        """
        nonlocal x, fx
        if len(pts) < n or disp is None:
            if success:
                pts.append((x, fx))
                x, fx = y, fy
            else:
                pts.append((y, fy))
            if len(pts) > n:
                far = max(range(len(pts)), key=lambda k: _dot(*([[a - b for a, b in zip(pts[k][0], x)]] * 2)))
                del pts[far]
            return
        k = forced
        if k is None:
            s = [a - b for a, b in zip(y, x)]
            lag = lagrange(disp, s)
            centre = y if success else x
            cands = list(pts) + ([(x, fx)] if success else [])
            if lag is not None:
                ell = lag + ([1.0 - math.fsum(lag)] if success else [])
                score = [abs(ell[i]) * max(1.0, _dot(*([[a - b for a, b in zip(p[0], centre)]] * 2)) / delta ** 2)
                         for i, p in enumerate(cands)]
            else:
                score = [_dot(*([[a - b for a, b in zip(p[0], centre)]] * 2)) for p in cands]
            k = max(range(len(cands)), key=score.__getitem__)
        if success:
            if k < n:
                pts[k] = (x, fx)
            x, fx = y, fy
        else:
            pts[k] = (y, fy)

    delta = rho = float(step)
    restarts, idle, bad = 0, 0, False
    margin = [0.0] * len(fx[1])
    mu = 0.0  # the merit's penalty on the violation (COBYLA's), raised as the model steps need it

    def phi(f: tuple[float, tuple[float, ...]]) -> float:
        """The merit that moves the base: value minus ``mu`` times the violation."""
        return f[0] - mu * violation(f[1])

    def restart() -> None:
        """Converged to the step's resolution: a fresh set at the first step around the best point."""
        nonlocal x, fx, delta, rho, restarts, bad
        assert best is not None
        x, fx = list(best[0]), best[1]
        delta, rho, restarts, bad = float(step), float(step), restarts + 1, False
        stencil(delta, rotate=True)

    stencil(delta)
    while used < budget:
        fr = frame()
        if fr is None and len(pts) == n:  # a degenerate set (clipped steps): made anew along random directions
            stencil(rho, rotate=True)
            fr = frame()
            if used >= budget:
                break
        base_feasible = violation(fx[1]) == 0.0
        kind, forced, disp = "random", None, None
        d: Vector | None = None
        if fr is not None:
            disp, grads = fr
            grad_f, grad_g = grads[0], grads[1:]
            dist = [_norm(v) for v in disp]
            far = max(range(n), key=dist.__getitem__)
            if bad:
                bad = False
                if dist[far] > 2.0 * delta:
                    # the model failed with a far point in it: a geometry step replaces that point, along
                    # the gradient of its Lagrange function (the direction that best restores the span)
                    sol = _solve([disp[k] + [1.0 if k == far else 0.0] for k in range(n)], n)
                    u = _normalised(sol[0]) if sol is not None else None
                    if u is not None:  # the sign the linear models prefer: less violation, then more value
                        plus, minus = ([sgn * delta * v for v in u] for sgn in (1.0, -1.0))
                        g_x = fx[1]
                        d = min(plus, minus, key=lambda t: (violation([c + _dot(gg, t) for gg, c in zip(grad_g, g_x)]),
                                                            -_dot(grad_f, t)))
                        kind, forced = "geometry", far
                elif delta <= rho:
                    rho *= 0.5
                    delta = rho
                    if rho < d_min:
                        restart()
                        continue
            if d is None:
                kind = "model"
                cons = [(gg, kap * delta - c) for gg, c, kap in zip(grad_g, fx[1], margin)]
                d = _tr_step(grad_f, cons, delta, [a - b for a, b in zip(lo_, x)], [a - b for a, b in zip(hi_, x)])
                if _norm(d) < 0.1 * rho:  # the model sees no way on at this scale
                    bad = True
                    delta = max(0.5 * delta, rho)
                    idle += 1
                    if idle <= 64:
                        continue
                    d, kind = None, "random"
        if d is None:
            d = [delta * v for v in _unit(rng, n)]
        y = clip([a + b for a, b in zip(x, d)])
        for _ in range(_RANDOM_TRIES):
            if tuple(y) not in seen:
                break
            # the step is clipped back onto a known point: a seeded random direction instead, so every
            # iteration evaluates a new point
            y, kind, forced = clip([a + delta * b for a, b in zip(x, _unit(rng, n))]), "random", None
        if tuple(y) in seen:
            delta, bad = max(0.5 * delta, rho), True
            continue
        idle = 0
        fy = evaluate(y)
        if kind != "model" or fr is None:
            success = phi(fy) > phi(fx) + min_gain * abs(phi(fx))
        else:
            s = [a - b for a, b in zip(y, x)]
            pred_f = _dot(grad_f, s)
            pred_v = violation(fx[1]) - violation([c + _dot(gg, s) for gg, c in zip(grad_g, fx[1])])
            if pred_v > 0.0 and pred_f < 0.0 and mu < -1.5 * pred_f / pred_v:
                mu = -2.0 * pred_f / pred_v  # COBYLA's rule: the step must promise a better merit
            pred = pred_f + mu * pred_v
            ratio = (phi(fy) - phi(fx)) / pred if pred > 0.0 else -1.0
            success = phi(fy) > phi(fx) + min_gain * abs(phi(fx))
            snorm = _norm(s)
            if snorm > 0.0:  # how far the constraints fell short of their model, per unit step: the next margins
                for j, (gg, c, cy) in enumerate(zip(grad_g, fx[1], fy[1])):
                    margin[j] = max(_MARGIN_DECAY * margin[j], ((c + _dot(gg, s)) - cy) / snorm, 0.0)
            if ratio <= _BAD:
                delta = 0.5 * delta
            elif ratio <= _GOOD:
                delta = max(0.5 * delta, snorm)
            else:
                delta = min(max(0.5 * delta, 2.0 * snorm), d_max)
            if base_feasible and violation(fy[1]) > 0.0:
                # the constraints' model failed at this scale: the step shrinks below the resolution
                rho = min(rho, delta)
            elif delta <= 1.5 * rho:
                delta = rho
            bad = ratio <= _BAD
        replace(y, fy, success, disp, forced)
        if delta < d_min:
            restart()
    assert best is not None
    bx, bf = best
    return Result(bx, bf[0], bf[1], violation(bf[1]), used, restarts)


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(_dot(v, v))


def _ball_step(c: Sequence[float], acts: Sequence[tuple[Vector, float]], fixed: dict[int, float],
               delta: float) -> Vector | None:
    """The step maximising ``c·d`` over ``|d| ≤ delta`` with ``a·d = b`` for ``(a, b)`` in ``acts``.

    The coordinates of ``fixed`` are held at their values; None: the active normals are dependent.

    ``d = d_N + t·p``: ``d_N`` the least-norm solution of the equalities, ``p`` the part of ``c`` orthogonal
    to their normals, ``t`` what the radius leaves; when ``|d_N| ≥ delta`` (the equalities out of reach),
    ``d_N`` cut to the radius.
    """
    n = len(c)
    d = [0.0] * n
    for k, v in fixed.items():
        d[k] = v
    free = [k for k in range(n) if k not in fixed]
    r2 = delta * delta - math.fsum(v * v for v in fixed.values())
    if not free or not r2 > 0.0:
        return d
    rows = [[a[k] for k in free] for a, _ in acts]
    rhs = [b - math.fsum(a[k] * v for k, v in fixed.items()) for a, b in acts]
    cf = [c[k] for k in free]
    if rows:
        gram = [[_dot(ri, rj) for rj in rows] + [bi, _dot(ri, cf)] for ri, bi in zip(rows, rhs)]
        sol = _solve(gram, len(rows))
        if sol is None:
            return None
        kappa, mu = sol
        d_n = [math.fsum(kappa[i] * rows[i][j] for i in range(len(rows))) for j in range(len(free))]
        p = [cf[j] - math.fsum(mu[i] * rows[i][j] for i in range(len(rows))) for j in range(len(free))]
    else:
        d_n, p = [0.0] * len(free), list(cf)
    nn2 = _dot(d_n, d_n)
    if nn2 >= r2:
        s = math.sqrt(r2 / nn2)
        step_ = [s * v for v in d_n]
    else:
        pn = _norm(p)
        t = math.sqrt(r2 - nn2)
        step_ = [a + t / pn * b for a, b in zip(d_n, p)] if pn > 1e-300 else d_n
    for k, v in zip(free, step_):
        d[k] = v
    return d


def _tr_step(c: Sequence[float], cons: Sequence[tuple[Vector, float]], delta: float, lo_d: Sequence[float],
             hi_d: Sequence[float]) -> Vector:
    """Maximise ``c·d`` over ``|d| ≤ delta``, ``lo_d ≤ d ≤ hi_d`` and ``a·d ≥ b`` for ``(a, b)`` in ``cons``.

    An active-set iteration: the ball step (:func:`_ball_step`) with the constraints violated at
    ``d = 0`` as equalities and the box coordinates that push outward held; then, while the step
    leaves the box, the coordinates it leaves are held at their bounds, and while it violates a
    linear constraint, the most violated (per unit normal) joins the equalities.
    """
    n = len(c)
    active = [j for j, (_, b) in enumerate(cons) if b > 0.0]
    skip: set[int] = set()
    fixed = {k: 0.0 for k in range(n) if (lo_d[k] >= 0.0 and c[k] < 0.0) or (hi_d[k] <= 0.0 and c[k] > 0.0)}
    d = [0.0] * n
    for _ in range(n + 2 * len(cons) + 2):
        trial = _ball_step(c, [cons[j] for j in active], fixed, delta)
        if trial is None:  # dependent normals: the last one joined adds nothing usable
            skip.add(active.pop())
            continue
        d = trial
        out = {k: (lo_d[k] if d[k] < lo_d[k] else hi_d[k]) for k in range(n)
               if k not in fixed and not lo_d[k] <= d[k] <= hi_d[k]}
        if out:
            fixed.update(out)
            continue
        worst, gap = -1, 0.0
        for j, (a, b) in enumerate(cons):
            if j in active or j in skip:
                continue
            na = _norm(a)
            r = b - _dot(a, d)
            if na > 0.0 and r > 1e-12 * (abs(b) + na * delta) and r / na > gap:
                worst, gap = j, r / na
        if worst < 0:
            break
        active.append(worst)
    return [lo if v < lo else hi if v > hi else v for v, lo, hi in zip(d, lo_d, hi_d)]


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
