"""Tests of the finger force set (FFS): HPSM H-representation, MIV, vertices, degeneracy, input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from forcesets import human_bases, random_forceset
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull

from handgrasp.forceset import ForceSet, hpsm, slice_vertices


def brute_force_miv(fs):
    """MIV from an independent route: slice-vertex enumeration, 3-D hull, smallest facet offset."""
    hull = ConvexHull(slice_vertices(fs.A, fs.C))
    return float(np.min(-hull.equations[:, 3])), hull


# ------------------------------------------------------------------ analytic cases

def test_box_from_orthogonal_generators():
    """[diag(a), -diag(a)] is the box prod [-a_i, a_i]: MIV = min a, volume = 8 a1 a2 a3."""
    a = np.array([2.0, 3.0, 5.0])
    fs = ForceSet.from_basis(np.hstack([np.diag(a), -np.diag(a)]))
    assert fs.degenerate is None
    assert fs.miv == pytest.approx(2.0, rel=1e-12)
    assert fs.volume == pytest.approx(8 * 2 * 3 * 5, rel=1e-12)
    assert len(fs.vertices) == 8
    assert np.allclose(np.sort(np.abs(fs.vertices), axis=0), np.tile(a, (8, 1)))


def test_sliced_box():
    """Tendon 7 duplicates tendon 1 (C: a1 = a7), so f_x = 2 a1 - a2 in [-1, 2]: box 3 x 2 x 2."""
    A = np.hstack([np.eye(3)[:, [0]], -np.eye(3)[:, [0]], np.eye(3)[:, [1]], -np.eye(3)[:, [1]],
                   np.eye(3)[:, [2]], -np.eye(3)[:, [2]], np.eye(3)[:, [0]]])
    C = np.array([[1.0, 0, 0, 0, 0, 0, -1.0]])
    fs = ForceSet.from_basis(A, C)
    assert fs.miv == pytest.approx(1.0, rel=1e-12)
    assert fs.volume == pytest.approx(12.0, rel=1e-12)
    assert fs.vertices[:, 0].max() == pytest.approx(2.0) and fs.vertices[:, 0].min() == pytest.approx(-1.0)
    # Without the slice the extra tendon adds a full [0, e_x]: f_x in [-1, 2] still, but the set is
    # the same box; with C = a7 = 0 instead f_x in [-1, 1]: MIV 1, volume 8.
    fs0 = ForceSet.from_basis(A, np.eye(7)[[6]])
    assert fs0.volume == pytest.approx(8.0, rel=1e-12)


def test_dependent_constraint_rows_are_harmless():
    rng = np.random.default_rng(3)
    fs = random_forceset(rng, 7, 1)
    C2 = np.vstack([fs.C, 2.5 * fs.C])
    fs2 = ForceSet.from_basis(fs.A, C2)
    assert fs2.miv == pytest.approx(fs.miv, rel=1e-12)
    assert fs2.volume == pytest.approx(fs.volume, rel=1e-10)


def test_hpsm_square():
    """Zonotope of e1, e2 in 2-D is the unit square: rows (+-1, 0), (0, +-1) with offsets 1 / 0."""
    c, h = hpsm(np.eye(2))
    assert np.allclose(np.linalg.norm(c, axis=1), 1.0)
    got = sorted((tuple(np.round(ci, 12) + 0.0), round(hi, 12)) for ci, hi in zip(c, h))
    assert got == [((-1.0, 0.0), 0.0), ((0.0, -1.0), 0.0), ((0.0, 1.0), 1.0), ((1.0, 0.0), 1.0)]


# ------------------------------------------------------------------ human numbers

def test_human_index_miv():
    B, _ = human_bases()
    fs = ForceSet.from_basis(B[:3], B[3:])
    assert abs(fs.miv - 2.885) <= 0.005
    assert len(fs.vertices) == 40  # an independent implementation: 40 vertices, volume 76 215 N^3
    assert fs.volume == pytest.approx(76215, abs=1.0)


def test_human_thumb_miv():
    _, B = human_bases()
    fs = ForceSet.from_basis(B)
    assert abs(fs.miv - 5.371) <= 0.005
    assert len(fs.vertices) == 92  # an independent implementation: 92 vertices, volume 17 462 N^3
    assert fs.volume == pytest.approx(17462, abs=1.0)


def test_human_index_ignoring_torque_is_the_plain_zonotope():
    """Ignoring tau_y gives MIV 8.66 N at x4 (so the slice matters)."""
    B, _ = human_bases()
    assert ForceSet.from_basis(B[:3]).miv == pytest.approx(8.66, abs=0.01)


# ------------------------------------------------------------------ HPSM vs independent enumeration

@pytest.mark.parametrize("m,k", [(5, 0), (7, 0), (10, 0), (6, 1), (8, 1), (7, 2), (10, 2)])
def test_miv_and_vertices_match_slice_enumeration(m, k):
    rng = np.random.default_rng(100 + 10 * m + k)
    for _ in range(3):
        fs = random_forceset(rng, m, k)
        miv_bf, hull = brute_force_miv(fs)
        assert fs.miv == pytest.approx(miv_bf, rel=1e-9)
        assert fs.volume == pytest.approx(hull.volume, rel=1e-9)
        V_bf = hull.points[hull.vertices]
        assert len(fs.vertices) == len(V_bf)
        # every enumerated vertex is one of ours (same set, any order)
        d = np.linalg.norm(V_bf[:, None, :] - fs.vertices[None, :, :], axis=2).min(axis=1)
        assert d.max() < 1e-9 * np.abs(fs.A).sum()


def test_contains_agrees_with_vertex_hull():
    rng = np.random.default_rng(7)
    fs = random_forceset(rng, 8, 1)
    hull = ConvexHull(fs.vertices)
    span = np.abs(fs.vertices).max()
    pts = rng.uniform(-span, span, size=(3000, 3))
    inside_hull = np.all(pts @ hull.equations[:, :3].T + hull.equations[:, 3] <= 0, axis=1)
    assert np.array_equal(fs.contains(pts, tol=0.0), inside_hull)
    assert fs.contains(fs.vertices, tol=1e-9).all()
    assert fs.contains(np.zeros(3)) is True


# ------------------------------------------------------------------ properties

# forces below 1e-30 N read as 0: the engine refuses tendon forces outside FORCE_RANGE by name
finite = st.floats(-20, 20, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-30 else x)


_EPS32 = 5.96046448e-08  # thin sets found by hypothesis in CI: aspect ratio about 1e-7


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(arrays(float, (3, 4), elements=finite), arrays(float, (3, 3), elements=finite))
@example(A1=np.array([[_EPS32, 0.0, 1.0, _EPS32], [1.0, _EPS32, _EPS32, _EPS32], [_EPS32] * 4]),
         A2=np.zeros((3, 3)))
@example(A1=np.zeros((3, 4)),
         A2=np.array([[0.0, _EPS32, _EPS32], [_EPS32, 1.0, _EPS32], [_EPS32] * 3]))
def test_minkowski_sum_contains_both_summands(A1, A2):
    """FFS([A1 A2]) = FFS(A1) ⊕ FFS(A2) (no slice), and both contain 0: it contains each summand."""
    s1, s2 = ForceSet.from_basis(A1), ForceSet.from_basis(A2)
    s12 = ForceSet.from_basis(np.hstack([A1, A2]))
    tol = 1e-9 * (1 + np.abs(A1).sum() + np.abs(A2).sum())
    for s in (s1, s2):
        assert s12.contains(s.vertices, tol=tol).all()
    # and each vertex sum lies in the sum
    sums = (s1.vertices[:, None, :] + s2.vertices[None, :, :]).reshape(-1, 3)
    assert s12.contains(sums, tol=tol).all()
    assert s12.miv >= max(s1.miv, s2.miv) - tol


@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(arrays(float, (3, 4), elements=finite), arrays(float, (1, 8), elements=finite),
       st.floats(1.0, 4.0))
@example(B=np.array([[0, 1.2e-7, 1.2e-7, 1.2e-7], [1.2e-7, 0, 1.2e-7, 1.2e-7], [1.2e-7] * 4]),
         C=np.ones((1, 8)), s=1.0)  # force rows 1e-7 against a constraint row of 1: mixed scales
def test_scaling_scales_miv_and_volume(B, C, s):
    """Scaling A by s scales the FFS by s (C untouched): MIV x s, volume x s^3."""
    A = np.hstack([B, -B])  # positively spanning when rank B = 3, so the origin is usually interior
    fs = ForceSet.from_basis(A, C)
    assume(fs.miv > 1e-3)
    big = ForceSet.from_basis(s * A, C)
    assert big.miv == pytest.approx(s * fs.miv, rel=1e-9)
    assert big.volume == pytest.approx(s ** 3 * fs.volume, rel=1e-9)


# ------------------------------------------------------------------ degenerate sets

def test_empty_interior_by_constraint():
    """C a = sum a = 0 forces a = 0: the FFS is the single point 0."""
    fs = ForceSet.from_basis(np.hstack([np.eye(3), -np.eye(3)]), np.ones((1, 6)))
    assert fs.miv == 0.0 and fs.volume == 0.0
    assert "empty interior" in fs.degenerate
    assert fs.interior_point is None
    assert np.allclose(fs.vertices, 0.0)


def test_empty_interior_planar_rank_deficient():
    """All forces in the x-y plane: rank A = 2, a flat FFS (a square)."""
    A = np.array([[1.0, -1, 0, 0], [0, 0, 1, -1], [0, 0, 0, 0]])
    fs = ForceSet.from_basis(A)
    assert fs.miv == 0.0 and "empty interior" in fs.degenerate
    assert len(fs.vertices) == 4
    assert fs.contains([0.5, -0.5, 0.0]) and not fs.contains([0.5, -0.5, 0.1])
    assert not np.isnan(fs.miv)


def test_empty_interior_by_slice_plane():
    """C = a1 + a4 = 0 forces a1 = a4 = 0, so f_x = 0: a flat square in the y-z plane."""
    fs = ForceSet.from_basis(np.hstack([np.eye(3), -np.eye(3)]), [[1.0, 0, 0, 1.0, 0, 0]])
    assert fs.miv == 0.0 and "empty interior" in fs.degenerate
    assert np.allclose(fs.vertices[:, 0], 0.0) and len(fs.vertices) == 4


def test_origin_on_boundary():
    """Generators e1, e2, e3 give the unit cube with the origin as a corner."""
    fs = ForceSet.from_basis(np.eye(3))
    assert fs.miv == 0.0
    assert "boundary" in fs.degenerate
    assert fs.volume == pytest.approx(1.0)
    assert len(fs.vertices) == 8


def test_immutable():
    fs = ForceSet.from_basis(np.hstack([np.eye(3), -np.eye(3)]))
    with pytest.raises(dataclasses.FrozenInstanceError):
        fs.miv = 3.0
    with pytest.raises(ValueError):
        fs.normals[0, 0] = 1.0  # read-only array


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("A,C,word", [
    (np.ones((2, 5)), None, "A"),
    (np.ones(5), None, "A"),
    (np.ones((3, 0)), None, "A"),
    (np.array([[1.0, np.nan, 0], [0, 1, 0], [0, 0, 1]]), None, "A"),
    (np.array([[1.0, np.inf, 0], [0, 1, 0], [0, 0, 1]]), None, "A"),
    (np.eye(3), np.ones((1, 4)), "C"),
    (np.eye(3), np.ones(3), "C"),
    (np.eye(3), [[1.0, np.nan, 0]], "C"),
    ([["a", "b", "c"]] * 3, None, "A"),
])
def test_bad_input(A, C, word):
    with pytest.raises(ValueError, match=rf"^{word} "):
        ForceSet.from_basis(A, C)


def test_subnormal_constraint_rows_give_finite_vertices():
    """A constraint row of subnormal numbers (found by hypothesis) must not turn the slice
    enumeration into inf/NaN: the slice is still {a : C a = 0} and its vertices are finite."""
    import warnings

    A = np.array([[-5e-324, 5e-324, 5e-324, 1.5, 5e-324, -5e-324, -5e-324],
                  [0.0, 0.0, 20.0, 2.2e-308, 0.0, 0.0, -20.0],
                  [-20.0, 2.2e-308, -1.0, 1.0, 20.0, -2.2e-308, 1.0]])
    C = np.array([[5e-324, -5e-324, -5e-324, 0.0, 5e-324, 0.0, 5e-324]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        fs = ForceSet.from_basis(A, C)
        V = fs.vertices
    assert len(V) > 0 and np.all(np.isfinite(V))
    assert fs.miv == 0.0 and fs.degenerate
