"""Structure matrices: termination vectors, templates, random sign fills, moment arms, admissibility.

Paper nouns (IJRR sections 2.3-2.3.2, Figs. 3-4; Lee & Tsai 1991; STAR Fig. 4):

* a **termination vector** ``t`` (length m, non-decreasing, values 1..N): tendon j crosses joints
  1..t_j (a tendon is fully defined by the last joint it crosses);
* the **template** of a design class (N+1, N+2, N+3, 2N): the N x m 0/1 pattern of the ``#`` entries
  (1 = the tendon crosses the joint), rows proximal -> distal;
* a **sign matrix** (the "structure matrix" of the paper): each ``#`` replaced by +1 or -1 (the side of
  the joint the tendon passes: +1 = flexion / abduction side);
* the **moment-arm matrix** ``R`` (N x m, m): the sign matrix times the joint's moment arms, which are
  set by the joint diameter D and the normalised centre of rotation u (IJRR Fig. 4, note 3);
* **admissibility** (Lee & Tsai 1991, IJRR 2.3.1): (1) rank R = N, (2) every row has a positive and a
  negative entry, (3) a strictly positive null vector exists (all tendons can be taut in a posture).

Tests of condition 3 (``null_test``):

* ``"lp"`` (default): feasibility of ``{x >= 1, R x = 0}``. Implemented, by default, with the exact
  LP-free equivalent of book § methods-admissibility (with (1): the columns of R positively span R^N, iff the
  origin is interior to the zonotope ``R [0,1]^m``, iff every HPSM facet offset is > 0); reproduces the
  published 3-DOF counts 24 / 88 / 296 (and 936 for 2N, published 872);
* ``"linprog"``: the same condition by scipy/HiGHS ``linprog`` (slower; a cross-check);
* ``"svd"``: the IJRR text read literally, "a null-space basis vector found via SVD existed whose
  elements all had the same sign". An SVD basis of a null space of dimension >= 2 is not unique (it
  depends on the LAPACK kernel), so the test is made canonical and exact: it passes iff one of the
  orthogonal projections of the tendon axes onto null(R) has all entries strictly of one sign
  (:func:`_svd_ok_batch`; identical to the literal test when the null space is one-dimensional).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any, cast

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy.optimize import linprog

from . import config
from .errors import InadmissibleError, ParameterError

__all__ = [
    "CLASSES",
    "TERMINATIONS",
    "TERMINATIONS_3DOF",
    "NULL_TESTS",
    "template_from_termination",
    "termination_from_template",
    "class_template",
    "random_signs",
    "sign_patterns",
    "moment_arms",
    "moment_arm_matrix",
    "moment_arm_matrices",
    "signs_to_string",
    "signs_from_string",
    "Condition",
    "admissibility_conditions",
    "is_admissible",
    "is_admissible_batch",
    "positive_span_ok",
    "row_signs_ok",
    "no_ternary_separator",
    "check_template",
    "fill_signs",
    "all_in",
    "check_admissible",
    "admissible_counts_3dof",
    "PUBLISHED_COUNTS_3DOF",
]

CLASSES = config.CLASSES

#: The paper scenario's template table ``{finger: {class: termination vector}}``
#: (``params/paper.yaml``, key ``terminations``; presets in :data:`handgrasp.config.TERMINATION_PRESETS`).
TERMINATIONS = config.terminations()
#: The 3-DOF templates printed in STAR Fig. 4 with their published admissible counts.
TERMINATIONS_3DOF = {
    "N+1": (1, 2, 3, 3),
    "N+2a": (1, 1, 2, 3, 3),
    "N+2b": (1, 2, 2, 3, 3),
    "2N": (1, 1, 2, 2, 3, 3),
}
PUBLISHED_COUNTS_3DOF = {"N+1": 24, "N+2a": 88, "N+2b": 296, "2N": 872}

NULL_TESTS = ("lp", "linprog", "svd")

#: HPSM cross products below this times (max column norm)^(N-1) are round-off (book § numerics-thresholds).
_HPSM_ABS_TOL = 1e-10
#: Relative singular-value threshold for the numerical rank.
_RANK_RTOL = 1e-10
#: Interior margin: min facet offset must exceed this times max_i sum_j |R_ij|.
_INTERIOR_RTOL = 1e-9


# ------------------------------------------------------------------------------------------
# templates

def _as_termination(t: Any, n_joints: int | None = None) -> tuple[np.ndarray, int]:
    vals = config.check_termination(np.asarray(t).tolist() if isinstance(t, np.ndarray) else t, n_joints)
    return np.array(vals, dtype=int), (max(vals) if n_joints is None else int(n_joints))


def template_from_termination(t: Sequence[int] | np.ndarray, n_joints: int | None = None) -> np.ndarray:
    r"""0/1 template (N, m) of a termination vector.

    Parameters
    ----------
    t : sequence of int, length m
        Last joint (1-based) crossed by each tendon; non-decreasing, values in 1..N, at least two
        tendons ending at joint N, m >= N + 1.
    n_joints : int or None
        N; default ``max(t)``.

    Returns
    -------
    (N, m) int array
        ``T[i, j] = 1`` if tendon j crosses joint i + 1 (``i + 1 <= t_j``), rows proximal -> distal.

    Raises
    ------
    ParameterError
        An invalid termination vector (the message says which rule is broken).

    Notes
    -----
    .. math::

        T_{ij} = [\, i \le t_j \,], \qquad i = 1, \dots, N, \ j = 1, \dots, m

    (Iverson bracket: 1 if tendon j crosses joint i, else 0; book § methods-templates).
    """
    arr, n = _as_termination(t, n_joints)
    return (np.arange(1, n + 1)[:, None] <= arr[None, :]).astype(int)


def termination_from_template(template: npt.ArrayLike) -> tuple[int, ...]:
    """Inverse of :func:`template_from_termination`; raises ParameterError for non-template patterns."""
    T = np.asarray(template)
    if T.ndim != 2 or not np.all(np.isin(T, (0, 1))):
        raise ParameterError(f"a template must be a 2-D 0/1 array, got {template!r}")
    t = T.sum(axis=0)
    if not np.array_equal(template_from_termination(t, T.shape[0]), T):
        raise ParameterError("template is not pseudo-triangular: each tendon must cross joints 1..t_j")
    return tuple(int(v) for v in t)


def class_template(finger: str | int, design_class: str,
                   terminations: Mapping[str, Sequence[int]] | None = None) -> np.ndarray:
    """The 0/1 template of a design class for a finger.

    Parameters
    ----------
    finger : {"index", "thumb"} (or 3 for the 3-DOF STAR templates)
    design_class : str
        One of :data:`CLASSES` (3-DOF: one of ``TERMINATIONS_3DOF``).
    terminations : mapping or None
        A finger's table ``{class: termination vector}``; default the paper scenario's
        (:data:`TERMINATIONS`).

    Returns
    -------
    (N, m) int array
    """
    # cast: typing only; a finger that is neither 3 nor a known name finds no table (ParameterError)
    table = TERMINATIONS_3DOF if finger == 3 else (terminations or TERMINATIONS.get(cast(str, finger)))
    if table is None:
        raise ParameterError(f"finger must be 'index', 'thumb' or 3, got {finger!r}")
    if design_class not in table:
        raise ParameterError(f"design class must be one of {tuple(table)}, got {design_class!r}")
    n = 3 if finger == 3 else {"index": 4, "thumb": 5}[cast(str, finger)]
    return template_from_termination(table[design_class], n)


def check_template(template: npt.ArrayLike) -> np.ndarray:
    """A template as an (N, m) int array of 0/1; :class:`ParameterError` otherwise."""
    T = np.asarray(template)
    if T.ndim != 2 or T.size == 0 or not all_in(T, (0, 1)):
        raise ParameterError(f"a template must be a non-empty 2-D 0/1 array, got {template!r}")
    return T.astype(int)


def all_in(a: np.ndarray, values: Sequence[int]) -> bool:
    """``np.all(np.isin(a, values))``, without isin's overhead for numeric arrays."""
    if a.dtype.kind in "biuf":
        ok = np.zeros(a.shape, bool)
        for v in values:
            ok |= a == v
        return bool(ok.all())
    return bool(np.all(np.isin(a, values)))


def random_signs(template: npt.ArrayLike, rng: np.random.Generator, size: int | None = None) -> np.ndarray:
    """Fill every ``#`` (1) of a template with +1 or -1, uniformly and independently.

    Parameters
    ----------
    template : (N, m) 0/1 array
    rng : numpy.random.Generator
    size : int or None
        Number of draws; ``None`` returns one matrix.

    Returns
    -------
    (N, m) or (size, N, m) int array of -1/0/+1
    """
    T = check_template(template)
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return fill_signs(T, rng, size)


def fill_signs(T: np.ndarray, rng: np.random.Generator, size: int | None = None) -> np.ndarray:
    """:func:`random_signs` for an already checked (N, m) int template (same use of ``rng``)."""
    shape = T.shape if size is None else (int(size),) + T.shape
    s = rng.integers(0, 2, size=shape, dtype=np.int8).astype(int) * 2 - 1
    return s * T


def sign_patterns(template: npt.ArrayLike) -> np.ndarray:
    """All 2^(number of #) sign fills of a template, (P, N, m) int array (enumeration order fixed)."""
    T = check_template(template)
    idx = np.flatnonzero(T)
    signs = np.array(list(itertools.product((1, -1), repeat=idx.size)), dtype=int)
    out = np.zeros((len(signs), T.size), dtype=int)
    out[:, idx] = signs
    return out.reshape((len(signs),) + T.shape)


def signs_to_string(signs: npt.ArrayLike) -> str:
    """Compact text of a sign matrix: rows of ``+``/``-``/``0`` joined by ``/`` (e.g. ``"+-/0+"``)."""
    S = _check_signs(signs)
    return "/".join("".join("-0+"[v + 1] for v in row) for row in S.tolist())


def signs_from_string(text: str) -> np.ndarray:
    """Inverse of :func:`signs_to_string`: (N, m) int array."""
    if not isinstance(text, str) or not text:
        raise ParameterError(f"sign string must be a non-empty str like '+-+/0+-', got {text!r}")
    rows = text.split("/")
    if len({len(r) for r in rows}) != 1 or not set(text) <= set("+-0/"):
        raise ParameterError(f"sign string must be equal-length rows of +, -, 0 separated by '/', got {text!r}")
    return np.array([[{"+": 1, "-": -1, "0": 0}[c] for c in r] for r in rows], dtype=int)


def _check_signs(signs: npt.ArrayLike) -> np.ndarray:
    S = np.asarray(signs)
    if S.ndim != 2 or S.size == 0 or not all_in(S, (-1, 0, 1)):
        raise ParameterError(f"a sign matrix must be a non-empty 2-D array of -1/0/+1, got {signs!r}")
    return S.astype(int)


# ------------------------------------------------------------------------------------------
# moment arms

def moment_arms(diameters_mm: npt.ArrayLike, centres: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    r"""Positive- and negative-side moment arms of each joint.

    Parameters
    ----------
    diameters_mm : (N,) array_like
        Joint diameters D (mm), e.g. IJRR Table 1.
    centres : (N,) array_like
        Normalised centre of rotation u in [-1, 1]; ``u > 0`` enlarges the positive (flexion /
        abduction) side (book § methods-moment-arms; a convention, gap G12).

    Returns
    -------
    r_plus, r_minus : (N,) arrays (m)
        ``(D/2)(1 + u)`` and ``(D/2)(1 - u)``; they always sum to D.

    Notes
    -----
    For joint i with diameter :math:`D_i` (converted from mm to m) and centre :math:`u_i`,

    .. math::

        r_i^{\pm} = \frac{D_i}{2} (1 \pm u_i), \qquad r_i^+ + r_i^- = D_i, \qquad
        u_i \in [-1, 1]

    (book § methods-moment-arms).
    """
    D = np.asarray(diameters_mm, dtype=float).reshape(-1)
    u = np.asarray(centres, dtype=float).reshape(-1)
    if D.shape != u.shape:
        raise ParameterError(f"diameters ({D.shape}) and centres ({u.shape}) must have one entry per joint")
    if not (np.all(np.isfinite(D)) and np.all(D > 0)):
        raise ParameterError(f"joint diameters must be finite and > 0 (mm), got {D}")
    if not np.all(np.isfinite(u)) or np.any(np.abs(u) > 1.0):
        raise ParameterError(f"normalised centres u must lie in [-1, 1], got {u}")
    half = 0.5e-3 * D
    return half * (1.0 + u), half * (1.0 - u)


def moment_arm_matrix(signs: npt.ArrayLike, diameters_mm: npt.ArrayLike, centres: npt.ArrayLike) -> np.ndarray:
    r"""Moment-arm matrix R (N, m) in m from a sign matrix.

    Parameters
    ----------
    signs : (N, m) array of -1/0/+1
    diameters_mm : (N,) array_like (mm)
    centres : (N,) array_like, u in [-1, 1]

    Returns
    -------
    (N, m) array (m)
        ``R[i, j] = +r_i^+`` where ``signs = +1``, ``-r_i^-`` where ``-1``, 0 where not crossed.

    Notes
    -----
    With the sign matrix :math:`S` and the arms :math:`r_i^{\pm}` of :func:`moment_arms`,

    .. math::

        R_{ij} = \begin{cases} +r_i^+ & S_{ij} = +1, \\ -r_i^- & S_{ij} = -1, \\
                 0 & S_{ij} = 0. \end{cases}
    """
    S = _check_signs(signs)
    rp, rm = moment_arms(diameters_mm, centres)
    if len(rp) != S.shape[0]:
        raise ParameterError(f"signs has {S.shape[0]} rows (joints) but {len(rp)} diameters were given")
    return _signed_arms(S, rp, rm)


def moment_arm_matrices(signs: np.ndarray, diameters_mm: npt.ArrayLike, centres: np.ndarray) -> np.ndarray:
    """:func:`moment_arm_matrix` of a stack of designs of one finger: (B, N, m) in m, each the single one bit for bit.

    Parameters
    ----------
    signs : (B, N, m) array of -1/0/+1
    diameters_mm : (N,) array_like (mm), shared
    centres : (B, N) array, u in [-1, 1]
    """
    S = np.asarray(signs)
    u = np.asarray(centres, dtype=float)
    if S.ndim != 3 or u.shape != S.shape[:2] or not all_in(S, (-1, 0, 1)):
        raise ParameterError(f"signs must be a (B, N, m) stack of -1/0/+1 and centres (B, N), got shapes "
                             f"{S.shape} and {u.shape}")
    if len(S) == 0:
        return np.zeros(S.shape)
    D = np.asarray(diameters_mm, dtype=float).reshape(-1)
    moment_arms(D, u[0])  # the checks (and messages) of the single path, once: D has N entries, > 0
    rp, rm = moment_arms(np.tile(D, len(u)), u.reshape(-1))  # every design's arms, elementwise as one's
    return _signed_arms(S, rp.reshape(u.shape), rm.reshape(u.shape))


def _signed_arms(S: np.ndarray, rp: np.ndarray, rm: np.ndarray) -> np.ndarray:
    """``+r+`` where the signs (..., N, m) are +1, ``-r-`` where -1, else 0, from the arms (..., N)."""
    return np.where(S > 0, rp[..., :, None], 0.0) - np.where(S < 0, rm[..., :, None], 0.0)


# ------------------------------------------------------------------------------------------
# admissibility (numeric)

@dataclass(frozen=True)
class Condition:
    """One admissibility condition: ``name``, whether it ``holds``, and a human-readable ``detail``."""

    name: str
    holds: bool
    detail: str


def _check_R(R: Any) -> np.ndarray:
    try:
        A = np.array(R, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"R must be a numeric 2-D array, got {R!r}") from exc
    if A.ndim == 2:
        A = A[None]
    if A.ndim != 3 or A.shape[1] == 0 or A.shape[2] == 0:
        raise ParameterError(f"R must be an (N, m) array (or a stack (B, N, m)), got shape {np.shape(R)}")
    if not np.all(np.isfinite(A)):
        raise ParameterError("R must be finite (no NaN or inf)")
    return A


def row_signs_ok(A: np.ndarray) -> np.ndarray:
    """Lee & Tsai condition 2 for a stack (B, N, m): every row has a positive and a negative entry."""
    return np.all((A > 0).any(axis=2) & (A < 0).any(axis=2), axis=1)


@lru_cache(maxsize=16)
def _ternary_directions(n: int) -> np.ndarray:
    """All nonzero c in {-1, 0, 1}^n, (3^n - 1, n) float array (read-only)."""
    D = np.array([d for d in itertools.product((-1.0, 0.0, 1.0), repeat=n) if any(d)])
    D.setflags(write=False)
    return D


def no_ternary_separator(A: npt.ArrayLike) -> np.ndarray:
    r"""Cheap exact necessary condition for positive spanning, for each R of a stack (B, N, m).

    If some direction c makes ``c . r_j <= 0`` for every column r_j, the columns cannot positively
    span R^N (no tendon pulls towards c), so R is not admissible under any null test. Checked for
    all c in {-1, 0, 1}^N (the row-sign condition is the case c = +-e_i). For sign matrices the
    products are small integers, computed exactly; a False here is therefore always also a False of
    :func:`is_admissible_batch`, and it rejects most random fills before the HPSM test (used by
    :func:`handgrasp.montecarlo.draw_admissible` to prefilter).

    Returns
    -------
    (B,) bool array
        False where such a separating direction exists.

    Notes
    -----
    With the columns :math:`r_1, \dots, r_m` of :math:`R`, the result is

    .. math::

        \neg\, \exists\, c \in \{-1, 0, 1\}^N \setminus \{0\} :\ c \cdot r_j \le 0 \ \ \forall j.
    """
    A = np.asarray(A)
    if A.shape[0] == 0:
        return np.zeros(0, bool)
    if A.dtype.kind in "iu" and A.shape[1] <= _SEPARATOR_TABLE_MAX_N and all_in(A, (-1, 0, 1)):
        return _no_ternary_separator_signs(A)
    proj = _ternary_directions(A.shape[1]) @ A.astype(float)  # (B, 3^N - 1, m)
    return ~np.any(np.all(proj <= 0.0, axis=2), axis=1)


#: Largest N for which sign matrices use the table of :func:`_separated_by` (3^N rows).
_SEPARATOR_TABLE_MAX_N = 8


@lru_cache(maxsize=16)
def _separated_by(n: int) -> np.ndarray:
    """``(3^n, W)`` uint64 bit sets: bit k of row ``code(r)`` is set iff ``c_k . r <= 0``.

    ``c_k`` is row k of :func:`_ternary_directions` and ``code(r) = sum_i (r_i + 1) 3^i`` numbers
    the columns ``r`` in {-1, 0, 1}^n; ``W = ceil((3^n - 1) / 64)`` words (read-only).
    """
    D = _ternary_directions(n).astype(np.int64)  # (K, n)
    codes = np.arange(3 ** n)
    cols = (codes[:, None] // 3 ** np.arange(n)[None, :]) % 3 - 1  # (3^n, n), column of each code
    bad = cols @ D.T <= 0  # (3^n, K), exact integers
    K = D.shape[0]
    W = -(-K // 64)
    bits = np.zeros((3 ** n, W * 64), bool)
    bits[:, :K] = bad
    table = np.packbits(bits.reshape(3 ** n, W, 64), axis=2, bitorder="little").view(np.uint64)[..., 0]
    table = np.ascontiguousarray(table)
    table.setflags(write=False)
    return table


def _no_ternary_separator_signs(A: np.ndarray) -> np.ndarray:
    """:func:`no_ternary_separator` of a stack of sign matrices (entries -1, 0, 1), by bit sets.

    The same decision as the product ``c . r_j`` over all directions, made exactly: each column is
    looked up as its set of separating candidates, and a direction separates iff it is in the
    intersection over the columns.
    """
    n = A.shape[1]
    codes = np.einsum("bnm,n->bm", A.astype(np.int64) + 1, 3 ** np.arange(n, dtype=np.int64))  # (B, m)
    common = np.bitwise_and.reduce(_separated_by(n)[codes], axis=1)  # (B, W)
    return ~common.any(axis=1)


def _rank_ok(A: np.ndarray) -> np.ndarray:
    n = A.shape[1]
    if A.shape[2] < n:
        return np.zeros(len(A), bool)
    s = np.linalg.svd(A, compute_uv=False)
    return s[:, n - 1] > _RANK_RTOL * np.maximum(s[:, 0], 1e-300)


@lru_cache(maxsize=32)
def _subsets(m: int, k: int) -> np.ndarray:
    return np.array(list(itertools.combinations(range(m), k)), dtype=int).reshape(-1, k)


@lru_cache(maxsize=32)
def _other_rows(n: int) -> np.ndarray:
    """(n, n-1) int array: row k lists 0..n-1 without k (read-only)."""
    r = np.array([[i for i in range(n) if i != k] for k in range(n)], dtype=int).reshape(n, n - 1)
    r.setflags(write=False)
    return r


@lru_cache(maxsize=32)
def _alt_signs(n: int) -> np.ndarray:
    """(n,) array of (-1)^k (read-only)."""
    s = np.array([(-1.0) ** k for k in range(n)])
    s.setflags(write=False)
    return s


def _sign_minor_det(M: np.ndarray) -> np.ndarray:
    """Determinants of a stack (..., k, k) of sign-matrix minors, k <= 4, by cofactor expansion.

    Every product and sum is of small integers, so the result is the exact determinant, where LU
    (``numpy.linalg.det``) is off by round-off. Both give the same verdict of
    :func:`positive_span_ok`: its thresholds sit many orders of magnitude away from both.
    """
    k = M.shape[-1]

    def m2(i: int, j: int, p: int, q: int) -> np.ndarray:  # minor of rows i, j and columns p, q
        return M[..., i, p] * M[..., j, q] - M[..., i, q] * M[..., j, p]

    if k == 1:
        return M[..., 0, 0].copy()
    if k == 2:
        return m2(0, 1, 0, 1)
    if k == 3:
        return M[..., 0, 0] * m2(1, 2, 1, 2) - M[..., 0, 1] * m2(1, 2, 0, 2) + M[..., 0, 2] * m2(1, 2, 0, 1)
    if k == 4:  # Laplace expansion along rows 0 and 1 (complementary 2 x 2 minors)
        return (m2(0, 1, 0, 1) * m2(2, 3, 2, 3) - m2(0, 1, 0, 2) * m2(2, 3, 1, 3)
                + m2(0, 1, 0, 3) * m2(2, 3, 1, 2) + m2(0, 1, 1, 2) * m2(2, 3, 0, 3)
                - m2(0, 1, 1, 3) * m2(2, 3, 0, 2) + m2(0, 1, 2, 3) * m2(2, 3, 0, 1))
    raise ParameterError(f"minors of at most 4 x 4 expected, got {k} x {k}")


def positive_span_ok(A: np.ndarray) -> np.ndarray:
    r"""Origin interior to R [0,1]^m for each R of a stack (assumes rank N): HPSM offsets all > 0.

    Notes
    -----
    For a rank-N matrix :math:`R` with columns :math:`r_j`,

    .. math::

        \exists\, x \ge 1 : R x = 0
        \iff \operatorname{cone}\{r_1, \dots, r_m\} = \mathbb{R}^N
        \iff 0 \in \operatorname{int} R\,[0, 1]^m
        \iff \min_{S} \min\big(h(\hat c_S), h(-\hat c_S)\big) > 0,

    with the unit HPSM normals :math:`\hat c_S` and the support function
    :math:`h(c) = \sum_j \max(0, c \cdot r_j)` of :func:`handgrasp.forceset.hpsm`; the test uses
    the margin ``_INTERIOR_RTOL * max_i sum_j |R_ij|`` and needs at least N surviving normals
    (book § methods-admissibility).
    """
    B, n, m = A.shape
    if n == 1:
        # cast: ndarray.any(axis=...) of a 3-D array is a 2-D array (the stubs also allow a scalar)
        return cast(np.ndarray, (A > 0).any(axis=2))[:, 0] & cast(np.ndarray, (A < 0).any(axis=2))[:, 0]
    sub = _subsets(m, n - 1)
    # (c_S)_k = (-1)^k det(R[rows != k][:, S]): the minors of R[:, S] without row k, all k in one
    # stacked determinant call (the same matrices as deleting row k, hence the same values).
    minors = A[:, _other_rows(n)][:, :, :, sub]  # (B, n, n-1, S, n-1)
    minors = np.transpose(minors, (0, 1, 3, 2, 4))  # (B, n, S, n-1, n-1)
    if n - 1 <= 4 and all_in(A, (-1, 0, 1)):
        det = _sign_minor_det(minors)  # (B, n, S), exact integers
    else:
        det = np.linalg.det(minors)  # (B, n, S)
    c = np.transpose(det * _alt_signs(n)[None, :, None], (0, 2, 1))  # (B, S, n)
    gmax = np.linalg.norm(A, axis=1).max(axis=1)  # (B,)
    norm = np.linalg.norm(c, axis=2)
    keep = norm > _HPSM_ABS_TOL * gmax[:, None] ** (n - 1)
    cu = np.where(keep[..., None], c / np.where(norm > 0, norm, 1.0)[..., None], 0.0)
    proj = np.einsum("bsn,bnm->bsm", cu, A)  # (B, S, m)
    h_pos = np.maximum(proj, 0.0).sum(axis=2)  # support in direction +c
    h_neg = np.maximum(-proj, 0.0).sum(axis=2)  # support in direction -c
    h = np.where(keep, np.minimum(h_pos, h_neg), np.inf).min(axis=1)
    enough = keep.sum(axis=1) >= n  # at least 2N normals (both signs) survive
    scale = np.abs(A).sum(axis=2).max(axis=1)
    return enough & (h > _INTERIOR_RTOL * scale)


def _linprog_ok(R: np.ndarray) -> bool:
    n, m = R.shape
    res = linprog(np.ones(m), A_eq=R, b_eq=np.zeros(n), bounds=[(1, None)] * m, method="highs")
    return res.status == 0


def _exact_matrix(R: np.ndarray) -> list[list[Fraction]]:
    """R as a list of rows of exact ``Fraction`` (floats converted exactly, by their binary value)."""
    return [[Fraction(float(v)) if not float(v).is_integer() else Fraction(int(v)) for v in row] for row in R]


def _fraction_null_projector(R: list[list[Fraction]]) -> list[list[Fraction]] | None:
    """Exact ``P = I - R^T (R R^T)^-1 R`` (m x m, Fractions) of a full-row-rank R, or None if rank R < N."""
    n, m = len(R), len(R[0])
    # entries are Fractions at run time (sums of m >= 1 Fraction products); typed Any because the
    # stubs type sum() as Fraction | Literal[0] and 1 / Fraction via int.__truediv__
    G: list[list[Any]] = [[sum(R[i][k] * R[j][k] for k in range(m)) for j in range(n)] for i in range(n)]
    # Gauss-Jordan on [G | R]: X = G^-1 R, exactly.
    A: list[list[Any]] = [G[i][:] + R[i][:] for i in range(n)]
    for c in range(n):
        piv = next((r for r in range(c, n) if A[r][c] != 0), None)
        if piv is None:
            return None
        A[c], A[piv] = A[piv], A[c]
        inv = 1 / A[c][c]
        A[c] = [v * inv for v in A[c]]
        for r in range(n):
            if r != c and A[r][c] != 0:
                f = A[r][c]
                A[r] = [a - f * b for a, b in zip(A[r], A[c])]
    X = [row[n:] for row in A]  # (n, m)
    return [[(1 if i == j else 0) - sum(R[k][i] * X[k][j] for k in range(n)) for j in range(m)]
            for i in range(m)]


def _integer_null_projectors(A: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``det(G) (I - R^T G^-1 R)`` with ``G = R R^T`` for a stack of integer matrices, exactly.

    Returns the (B, m, m) int64 numerators and a (B,) bool array saying which were verified exact
    (``G adj(G) == det(G) I`` in integer arithmetic); the others must be recomputed with Fractions.
    The adjugate is obtained by rounding ``det(G) G^-1``: for these small integer matrices the
    float error is many orders of magnitude below 0.5, and the integer check proves the result.
    """
    A = np.asarray(A)
    B, n, m = A.shape
    Ai = A.astype(np.int64)
    G = np.einsum("bik,bjk->bij", Ai, Ai)
    Gf = G.astype(float)
    det = np.rint(np.linalg.det(Gf)).astype(np.int64)
    ok = det != 0
    adj = np.zeros_like(G)
    if ok.any():
        adj[ok] = np.rint(det[ok, None, None] * np.linalg.inv(Gf[ok])).astype(np.int64)
    eye = np.eye(n, dtype=np.int64)
    ok &= np.all(np.einsum("bij,bjk->bik", G, adj) == det[:, None, None] * eye, axis=(1, 2))
    num = det[:, None, None] * np.eye(m, dtype=np.int64) - np.einsum("bki,bkl,blj->bij", Ai, adj, Ai)
    return num, ok


def _one_signed_column(P: npt.ArrayLike) -> bool:
    """Whether some column of the (m, m) matrix ``P`` has all entries strictly of one sign."""
    P = np.asarray(P)
    return bool(np.any(np.all(P > 0, axis=0) | np.all(P < 0, axis=0)))


def _svd_ok_batch(A: npt.ArrayLike) -> np.ndarray:
    """The paper-literal null-vector test, made canonical and exact, for a stack (B, N, m).

    IJRR: "tested if a null-space basis vector found via singular value decomposition existed whose
    elements all had the same sign". When the null space of R is one-dimensional its basis vector is
    unique up to sign and the test is well defined. When it has dimension >= 2, the basis an SVD
    returns is arbitrary (LAPACK's choice, which depends on the CPU's BLAS kernel), so the verdict
    would depend on the machine. The canonical replacement used here: the test passes iff one of the
    orthogonal projections ``P e_j`` of the m tendon axes onto null(R), ``P = I - R^T (R R^T)^-1 R``,
    has all m entries strictly of one sign. For a 1-D null space spanned by x, ``P e_j = x_j x / |x|^2``,
    which is exactly the paper's test; for any dimension the set of ``P e_j`` spans the null space,
    does not depend on a basis choice, and is unchanged by renumbering the tendons. It is computed in
    exact integer / rational arithmetic, so no floating-point round-off enters the verdict.
    """
    A = np.asarray(A, dtype=float)
    out = np.zeros(len(A), bool)
    integral = np.all(A == np.rint(A), axis=(1, 2)) & np.all(np.abs(A) < 2**20, axis=(1, 2))
    idx = np.flatnonzero(integral)
    rest = list(np.flatnonzero(~integral))
    if idx.size:
        num, exact = _integer_null_projectors(np.rint(A[idx]).astype(np.int64))
        for k, i in enumerate(idx):
            if exact[k]:
                out[i] = _one_signed_column(num[k])
            else:
                rest.append(i)
    for i in rest:
        P = _fraction_null_projector(_exact_matrix(A[i]))
        # numpy's stubs omit object (here Fraction) arguments of ufuncs; np.sign handles them
        # through the object dtype (returns -1, 0 or 1)
        out[i] = P is not None and _one_signed_column(
            np.array([[float(np.sign(v)) for v in row] for row in P]))  # type: ignore[call-overload]
    return out


def _svd_ok(R: npt.ArrayLike) -> bool:
    """:func:`_svd_ok_batch` of one (N, m) matrix."""
    return bool(_svd_ok_batch(np.asarray(R, dtype=float)[None])[0])


def is_admissible_batch(R: npt.ArrayLike, *, null_test: str | None = None) -> np.ndarray:
    """Vectorised :func:`is_admissible` over a stack of matrices.

    Parameters
    ----------
    R : (B, N, m) or (N, m) array_like
    null_test : {"lp", "linprog", "svd"} or None
        ``None`` = the scenario's ``null_test`` (``params/paper.yaml``: ``"lp"``).

    Returns
    -------
    (B,) bool array
    """
    if null_test is None:
        null_test = str(config.PAPER["null_test"])
    if null_test not in NULL_TESTS:
        raise ParameterError(f"null_test must be one of {NULL_TESTS}, got {null_test!r}")
    A = _check_R(R)
    ok = row_signs_ok(A)  # cheap early rejection first, then rank only on the survivors
    idx = np.flatnonzero(ok)
    if idx.size:
        ok[idx] = _rank_ok(A[idx])
    idx = np.flatnonzero(ok)
    if idx.size:
        if null_test == "lp":
            ok[idx] = positive_span_ok(A[idx])
        elif null_test == "linprog":
            ok[idx] = [_linprog_ok(A[i]) for i in idx]
        else:
            ok[idx] = _svd_ok_batch(A[idx])
    return ok


def is_admissible(R: npt.ArrayLike, *, null_test: str | None = None) -> bool:
    r"""Lee & Tsai admissibility of a structure (sign or moment-arm) matrix, numerically.

    Parameters
    ----------
    R : (N, m) array_like
        Sign matrix (-1/0/+1) or moment-arm matrix; rows = joints, columns = tendons.
    null_test : {"lp", "linprog", "svd"} or None
        Test of "a strictly positive null vector exists" (``None`` = the scenario's: ``"lp"``):
        ``"lp"`` = feasibility of ``{x >= 1, R x = 0}`` by the exact LP-free positive-spanning test;
        ``"linprog"`` = the same by scipy ``linprog``; ``"svd"`` = the paper-literal "an SVD
        null-space basis vector has one sign".

    Returns
    -------
    bool
        rank R = N, every row has a positive and a negative entry, and the null test passes.

    Notes
    -----
    :math:`R \in \mathbb{R}^{N \times m}` is admissible (Lee & Tsai 1991) iff

    .. math::

        \text{(1)}\ \operatorname{rank} R = N, \qquad
        \text{(2)}\ \forall i\ \exists j, j' : R_{ij} > 0 > R_{ij'}, \qquad
        \text{(3)}\ \exists\, x \in \mathbb{R}^m,\ x > 0 : R x = 0.

    Condition (3) is scale-free, so it is the feasibility of :math:`\{x \ge 1 : R x = 0\}`; given
    (1) it holds iff the columns of :math:`R` positively span :math:`\mathbb{R}^N`
    (:func:`positive_span_ok`; book § methods-admissibility).
    """
    A = _check_R(R)
    if A.shape[0] != 1:
        raise ParameterError("is_admissible takes one (N, m) matrix; use is_admissible_batch for a stack")
    return bool(is_admissible_batch(A, null_test=null_test)[0])


def admissibility_conditions(R: npt.ArrayLike, *, null_test: str | None = None) -> list[Condition]:
    """The three Lee & Tsai conditions, each evaluated (numerically) with a detail message.

    Parameters
    ----------
    R : (N, m) array_like
    null_test : {"lp", "linprog", "svd"} or None
        ``None`` = the scenario's ``null_test``.

    Returns
    -------
    list of Condition
        ``rank``, ``row_signs``, ``positive_null_vector`` (in this order).
    """
    if null_test is None:
        null_test = str(config.PAPER["null_test"])
    A = _check_R(R)
    if A.shape[0] != 1:
        raise ParameterError("admissibility_conditions takes one (N, m) matrix")
    M = A[0]
    n, m = M.shape
    rank = int(np.linalg.matrix_rank(M, tol=_RANK_RTOL * max(float(np.linalg.norm(M, 2)), 1e-300)))
    bad_rows = [i + 1 for i in range(n) if not ((M[i] > 0).any() and (M[i] < 0).any())]
    if null_test == "lp":
        pos = bool(positive_span_ok(A)[0]) if rank == n else _linprog_ok(M)
    elif null_test == "linprog":
        pos = _linprog_ok(M)
    elif null_test == "svd":
        pos = _svd_ok(M)
    else:
        raise ParameterError(f"null_test must be one of {NULL_TESTS}, got {null_test!r}")
    return [
        Condition("rank", rank == n, f"rank R = {rank} (need N = {n})"),
        Condition("row_signs", not bad_rows,
                  "every row has a + and a - entry" if not bad_rows else
                  f"row(s) {bad_rows} lack a positive or a negative entry (a joint without flexor or extensor)"),
        Condition("positive_null_vector", pos,
                  ("a strictly positive null vector exists" if pos else
                   "no strictly positive null vector: the tendons cannot all be taut at equilibrium")
                  + f" ({null_test} test)"),
    ]


def check_admissible(R: npt.ArrayLike, *, null_test: str | None = None, what: str = "structure matrix") -> None:
    """Raise :class:`InadmissibleError` naming the failed condition(s) unless R is admissible.

    Returns
    -------
    None
    """
    if is_admissible(R, null_test=null_test):
        return
    failed = [c for c in admissibility_conditions(R, null_test=null_test) if not c.holds]
    if not failed:  # numerically borderline: the fast and the detailed tests disagree
        failed = [Condition("positive_null_vector", False, "borderline positive-spanning test")]
    raise InadmissibleError(
        f"{what} is not admissible (Lee & Tsai 1991): " + "; ".join(f"{c.name}: {c.detail}" for c in failed))


def admissible_counts_3dof() -> pd.DataFrame:
    """Admissible sign patterns of the 3-DOF STAR templates by full enumeration.

    Returns
    -------
    pandas.DataFrame
        One row per template: ``template``, ``termination``, ``patterns`` (2^#), ``published``
        (STAR Fig. 4), ``lp`` (x >= 1, R x = 0 feasible) and ``svd`` (paper-literal SVD basis test).
    """
    rows = []
    for name, t in TERMINATIONS_3DOF.items():
        P = sign_patterns(template_from_termination(t))
        rows.append({"template": name, "termination": ",".join(map(str, t)), "patterns": len(P),
                     "published": PUBLISHED_COUNTS_3DOF[name],
                     "lp": int(is_admissible_batch(P).sum()),
                     "svd": int(is_admissible_batch(P, null_test="svd").sum())})
    return pd.DataFrame(rows)
