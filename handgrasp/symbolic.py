"""Exact (sympy) structure matrices and admissibility certificates.

Paper nouns (IJRR sections 2.3.1-2.3.2; Lee & Tsai 1991): the **structure matrix** with moment arms
as functions of the normalised **centres of rotation** u, and the three **admissibility** conditions
(rank N; a positive and a negative entry in every row; a strictly positive null vector).

:func:`verify_admissible` decides all three conditions in exact rational arithmetic. Floating point is
used only to *find* a candidate certificate; the verdict rests on an exact check of that certificate:

* a strictly positive null vector x (rational, scaled so that min x = 1, so ``R x = 0, x >= 1``), or
* by Stiemke's theorem of the alternative, a vector y with ``y^T R >= 0`` and ``y^T R != 0``
  (rational), which proves that no strictly positive null vector exists.

Candidates come from a numeric LP (HiGHS) whose solution is rounded onto an exact rational basis (of
the null space of R, resp. of the left null space of the tight columns). If neither candidate
verifies, sympy's exact rational simplex (``sympy.solvers.simplex.linprog``) decides
``{x >= 1, R x = 0}`` directly. No float enters the final verdict.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt
import sympy as sp
from scipy.optimize import linprog
from sympy.polys.domains import QQ
from sympy.polys.matrices import DomainMatrix
from sympy.solvers.simplex import linprog as exact_linprog

from .errors import ParameterError
from .structure import Condition, positive_span_ok, sign_patterns

__all__ = [
    "AdmissibilityReport",
    "symbolic_structure_matrix",
    "to_rational_matrix",
    "verify_admissible",
    "exact_admissible_count",
]

_DEN_LIMIT = 10**6


@dataclass(frozen=True)
class AdmissibilityReport:
    """Exact verdict of :func:`verify_admissible`.

    Attributes
    ----------
    admissible : bool
        All three conditions hold (exactly).
    conditions : tuple of Condition
        ``rank``, ``row_signs``, ``positive_null_vector``, each with ``holds`` and ``detail``.
    certificate : dict
        ``"rank"``: exact rank (int); ``"bad_rows"``: 1-based rows lacking a + or a - entry;
        ``"positive_null_vector"``: list of sympy Rational x with ``R x = 0`` and ``x >= 1``, or None;
        ``"separating_vector"``: list of sympy Rational y with ``y^T R >= 0, y^T R != 0`` (no positive
        null vector exists), or None; ``"method"``: how the null-vector question was decided
        (``"one-signed row"``, ``"rounded LP + exact check"`` or ``"exact simplex"``).
    matrix : sympy.Matrix
        The exact rational matrix that was checked.
    """

    admissible: bool
    conditions: tuple[Condition, ...]
    certificate: dict[str, Any] = field(repr=False)
    matrix: sp.Matrix = field(repr=False)

    def failed(self) -> list[str]:
        """Names of the conditions that fail."""
        return [c.name for c in self.conditions if not c.holds]


def symbolic_structure_matrix(signs: npt.ArrayLike, diameters: Sequence[float] | None = None
                              ) -> tuple[sp.Matrix, tuple[sp.Symbol, ...], tuple[Any, ...]]:
    r"""Structure matrix in symbols: moment arms as functions of the centres u.

    Parameters
    ----------
    signs : (N, m) array_like of -1/0/+1
    diameters : (N,) sequence or None
        Joint diameters (mm). Numbers are converted exactly from their decimal text (10.9 -> 109/10);
        ``None`` keeps symbols ``D_1 .. D_N``.

    Returns
    -------
    R : sympy.Matrix (N, m)
        ``R[i, j] = (D_i/2)(1 + u_i)`` where signs = +1, ``-(D_i/2)(1 - u_i)`` where -1, else 0 (mm).
    u : tuple of sympy.Symbol
        ``u_1 .. u_N`` (real, in [-1, 1]).
    D : tuple
        The symbols or exact Rationals used for the diameters.

    Notes
    -----
    .. math::

        R_{ij}(u) = \begin{cases} \tfrac{D_i}{2} (1 + u_i) & S_{ij} = +1, \\
                    -\tfrac{D_i}{2} (1 - u_i) & S_{ij} = -1, \\ 0 & S_{ij} = 0, \end{cases}

    the exact counterpart of :func:`handgrasp.structure.moment_arm_matrix` (in mm).
    """
    S = np.asarray(signs)
    if S.ndim != 2 or not np.all(np.isin(S, (-1, 0, 1))):
        raise ParameterError(f"signs must be a 2-D array of -1/0/+1, got {signs!r}")
    n, m = S.shape
    u = sp.symbols(f"u_1:{n + 1}", real=True)
    if diameters is None:
        D = sp.symbols(f"D_1:{n + 1}", positive=True)
    else:
        if len(diameters) != n:
            raise ParameterError(f"need {n} diameters, got {len(diameters)}")
        D = tuple(sp.Rational(str(float(d))) for d in diameters)
    rows = []
    for i in range(n):
        half = D[i] / 2
        rows.append([half * (1 + u[i]) if s > 0 else (-half * (1 - u[i]) if s < 0 else sp.Integer(0))
                     for s in S[i]])
    return sp.Matrix(rows), u, D


def to_rational_matrix(R: Any) -> sp.Matrix:
    """Exact rational sympy Matrix of ``R``.

    Integers and sympy Rationals are kept; Python/numpy floats are converted *exactly* (their binary
    value), so the verdict is about the matrix actually given. Symbolic entries are rejected.
    """
    if isinstance(R, sp.MatrixBase):
        M = sp.Matrix(R)
    else:
        A = np.asarray(R, dtype=object)
        if A.ndim != 2 or A.size == 0:
            raise ParameterError(f"R must be a non-empty 2-D array, got shape {np.shape(R)}")
        M = sp.Matrix(A.shape[0], A.shape[1], [_exact(v) for v in A.ravel()])
    if M.rows == 0 or M.cols == 0:
        raise ParameterError("R must be non-empty")
    for v in M:
        if not v.is_Rational:
            raise ParameterError(f"R entries must be numbers (substitute u and D first), got {v}")
    return M


def _exact(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        raise ParameterError("R entries must be numbers, got a bool")
    if isinstance(v, (int, np.integer)):
        return sp.Integer(int(v))
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            raise ParameterError("R must be finite")
        return sp.Rational(Fraction(float(v)))
    if isinstance(v, Fraction):
        return sp.Rational(v)
    e = sp.sympify(v)
    return e


def _dm(M: sp.Matrix) -> DomainMatrix:
    return DomainMatrix.from_Matrix(M).convert_to(QQ)


def _nullspace(M: sp.Matrix) -> list[list[Any]]:
    """Exact rational basis (m x k) of {x : M x = 0} as a list of lists of QQ elements."""
    if M.rows == 0:
        return [[QQ(int(i == j)) for j in range(M.cols)] for i in range(M.cols)]
    ns = _dm(M).nullspace().to_Matrix()  # rows = basis vectors
    return [list(ns.row(i)) for i in range(ns.rows)]


def _round_combination(basis: list[list[Any]], target: np.ndarray) -> list[Any]:
    """Rational coefficients d (rounded LS fit) with sum_k d_k basis_k ~ target; returns exact vector."""
    B = np.array([[float(v) for v in b] for b in basis]).T  # (m, k)
    d, *_ = np.linalg.lstsq(B, target, rcond=None)
    dq = [sp.Rational(Fraction(float(x)).limit_denominator(_DEN_LIMIT)) for x in d]
    m = len(basis[0])
    return [sum((dq[k] * sp.Rational(basis[k][j]) for k in range(len(basis))), sp.Integer(0)) for j in range(m)]


def _positive_null_candidate(M: sp.Matrix, Rf: np.ndarray) -> list[Any] | None:
    n, m = Rf.shape
    basis = _nullspace(M)
    if not basis:
        return None
    # Most interior point of {x >= t, R x = 0, x <= 1}: maximise the margin t so rounding keeps x > 0.
    A_eq = np.hstack([Rf, np.zeros((n, 1))])
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res = linprog(np.r_[np.zeros(m), -1.0], A_ub=A_ub, b_ub=np.zeros(m), A_eq=A_eq, b_eq=np.zeros(n),
                  bounds=[(None, 1.0)] * m + [(None, 1.0)], method="highs")
    if res.status != 0 or res.x[-1] <= 0:
        return None
    x = _round_combination(basis, res.x[:m])
    if all(v > 0 for v in x) and all(v == 0 for v in M * sp.Matrix(x)):
        lo = min(x)
        return [v / lo for v in x]
    return None


def _separating_candidate(M: sp.Matrix, Rf: np.ndarray) -> list[Any] | None:
    n, m = Rf.shape
    # max sum(w) with w = R^T y, 0 <= w <= 1 (y free): w != 0 proves no positive null vector.
    A_ub = np.vstack([-Rf.T, Rf.T])
    b_ub = np.r_[np.zeros(m), np.ones(m)]
    res = linprog(-Rf.sum(axis=1), A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * n, method="highs")
    if res.status != 0:
        return None
    w = Rf.T @ res.x
    if w.max() <= 1e-9:
        return None
    tight = [j for j in range(m) if w[j] <= 1e-9 * max(1.0, w.max())]
    # y must be exactly orthogonal to the tight columns: round y onto that exact subspace.
    basis = _nullspace(M[:, tight].T) if tight else [[QQ(int(i == j)) for j in range(n)] for i in range(n)]
    if not basis:
        return None
    y = _round_combination(basis, res.x)
    wy = list(sp.Matrix([y]) * M)
    if all(v >= 0 for v in wy) and any(v > 0 for v in wy):
        return y
    return None


def _exact_simplex(M: sp.Matrix) -> list[Any] | None:
    n, m = M.shape
    # x = 1 + z with z >= 0 (sympy's default bounds): R z = -R 1. (The ``bounds`` argument and an
    # empty inequality block are avoided: sympy 1.14 mishandles both.)
    try:
        _, z = exact_linprog(sp.Matrix([1] * m), A=sp.zeros(1, m), b=sp.zeros(1, 1),
                             A_eq=M, b_eq=-M * sp.ones(m, 1))
    except Exception as exc:  # sympy raises InfeasibleLPError; keep the module import-light
        if type(exc).__name__ == "InfeasibleLPError":
            return None
        raise
    return [1 + v for v in z]


def verify_admissible(R: Any) -> AdmissibilityReport:
    r"""Exact Lee & Tsai admissibility of a structure matrix, with certificates.

    Parameters
    ----------
    R : (N, m) array_like or sympy.Matrix
        Sign matrix or moment-arm matrix with numeric entries (floats are taken at their exact binary
        value; use :func:`symbolic_structure_matrix` and ``.subs`` for symbolic arms).

    Returns
    -------
    AdmissibilityReport

    Notes
    -----
    The three conditions, decided in exact rational arithmetic:

    .. math::

        \text{(1)}\ \operatorname{rank} R = N, \qquad
        \text{(2)}\ \forall i\ \exists j, j' : R_{ij} > 0 > R_{ij'}, \qquad
        \text{(3)}\ \exists\, x \in \mathbb{Q}^m : R x = 0,\ x \ge 1.

    Condition (3) is certified either by such an x, or (Stiemke's theorem of the alternative)
    by a separating vector

    .. math::

        y \in \mathbb{Q}^N : \quad y^{\mathsf T} R \ge 0, \quad y^{\mathsf T} R \ne 0,

    whose existence rules out every :math:`x > 0` with :math:`R x = 0`.

    Examples
    --------
    >>> rep = verify_admissible([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])
    >>> rep.admissible, rep.certificate["positive_null_vector"]
    (True, [2, 2, 2, 1, 1])
    """
    M = to_rational_matrix(R)
    n, m = M.shape
    rows = M.tolist()
    rank = int(_dm(M).rank())
    bad_rows = [i + 1 for i, r in enumerate(rows) if not (any(v > 0 for v in r) and any(v < 0 for v in r))]
    Rf = np.array([[float(v) for v in r] for r in rows])  # only to *search* for certificates
    x = y = None
    method = "rounded LP + exact check"
    one_signed = [i for i, r in enumerate(rows) if any(v != 0 for v in r)
                  and (all(v >= 0 for v in r) or all(v <= 0 for v in r))]
    if one_signed:
        # A nonzero one-signed row i is itself a separating vector: y = +-e_i.
        i = one_signed[0]
        y = [sp.Integer(0)] * n
        y[i] = sp.Integer(1 if any(v > 0 for v in rows[i]) else -1)
        method = "one-signed row"
    else:
        # Numeric hint only decides which certificate to look for first.
        hint = bool(positive_span_ok(Rf[None])[0]) if rank == n else True
        if hint:
            x = _positive_null_candidate(M, Rf)
            y = None if x is not None else _separating_candidate(M, Rf)
        else:
            y = _separating_candidate(M, Rf)
            x = None if y is not None else _positive_null_candidate(M, Rf)
        if x is None and y is None:
            x = _exact_simplex(M)
            method = "exact simplex"
    if x is not None:  # belt and braces: the certificate is re-checked exactly whatever found it
        assert all(v >= 1 for v in x) and all(v == 0 for v in M * sp.Matrix(x))
    pos = x is not None
    cond = (
        Condition("rank", rank == n, f"exact rank R = {rank} (need N = {n})"),
        Condition("row_signs", not bad_rows,
                  "every row has a + and a - entry" if not bad_rows else
                  f"row(s) {bad_rows} lack a positive or a negative entry"),
        Condition("positive_null_vector", pos,
                  (f"R x = 0 exactly with x = {[str(v) for v in x]} >= 1" if x is not None else
                   (f"y^T R >= 0, != 0 exactly with y = {[str(v) for v in y]}: no x > 0 with R x = 0"
                    if y is not None else "exact simplex: {x >= 1, R x = 0} is infeasible"))),
    )
    cert = {"rank": rank, "bad_rows": bad_rows,
            "positive_null_vector": [sp.Rational(v) for v in x] if x is not None else None,
            "separating_vector": [sp.Rational(v) for v in y] if y is not None else None,
            "method": method}
    return AdmissibilityReport(all(c.holds for c in cond), cond, cert, M)


def exact_admissible_count(template: npt.ArrayLike) -> int:
    """Number of admissible sign fills of a template, decided exactly by :func:`verify_admissible`.

    Row flips ``R -> diag(+-1) R`` preserve rank, the row-sign condition and the positive null vector
    exactly, so one pattern per flip orbit (first nonzero entry of every row = +1) is verified and the
    count multiplied by ``2^N``.

    Parameters
    ----------
    template : (N, m) 0/1 array

    Returns
    -------
    int
    """
    P = sign_patterns(template)
    first = np.array([[row[np.flatnonzero(row)[0]] if row.any() else 1 for row in p] for p in P])
    reps = P[(first == 1).all(axis=1)]
    return int(sum(verify_admissible(p).admissible for p in reps)) * (len(P) // len(reps))
