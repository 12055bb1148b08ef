"""Exact sympy admissibility: agreement with the numeric test, certificates, symbolic moment arms."""

import numpy as np
import pytest
import sympy as sp

from handgrasp import structure as S
from handgrasp import symbolic as Y
from handgrasp.errors import ParameterError


@pytest.mark.parametrize("name,lp_count", [("N+1", 24), ("N+2a", 88),
                                           pytest.param("N+2b", 296, marks=pytest.mark.slow),
                                           pytest.param("2N", 936, marks=pytest.mark.slow)])
def test_exact_matches_numeric_on_every_3dof_pattern(name, lp_count):
    """Every sign pattern of the 3-DOF template is decided exactly and agrees with the numeric test.

    Published counts (STAR Fig. 4): 24, 88, 296, 872; the LP reading gives 936 for 2N (unexplained).
    """
    P = S.sign_patterns(S.class_template(3, name))
    exact = np.array([Y.verify_admissible(p).admissible for p in P])
    assert np.array_equal(exact, S.is_admissible_batch(P))
    assert exact.sum() == lp_count
    # the orbit shortcut used by exact_admissible_count gives the same number
    assert Y.exact_admissible_count(S.class_template(3, name)) == lp_count


def test_row_flip_symmetry_exact_on_sample():
    P = S.sign_patterns(S.class_template(3, "N+2b"))
    rng = np.random.default_rng(0)
    for p in P[rng.choice(len(P), 20, replace=False)]:
        flip = np.diag(rng.choice([-1, 1], 3)) @ p
        assert Y.verify_admissible(p).admissible == Y.verify_admissible(flip).admissible


def test_exact_matches_numeric_on_1000_random_4_and_5_dof_patterns():
    rng = np.random.default_rng(2013)
    n_checked = 0
    for finger in ("index", "thumb"):
        for c in S.CLASSES:
            signs = S.random_signs(S.class_template(finger, c), rng, size=125)
            numeric = S.is_admissible_batch(signs)
            exact = np.array([Y.verify_admissible(s).admissible for s in signs])
            assert np.array_equal(exact, numeric), (finger, c)
            n_checked += len(signs)
    assert n_checked == 1000


def test_certificates_are_exact():
    R = [[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]]
    rep = Y.verify_admissible(R)
    x = sp.Matrix(rep.certificate["positive_null_vector"])
    assert rep.admissible and sp.Matrix(R) * x == sp.zeros(4, 1) and min(x) >= 1
    assert all(isinstance(v, sp.Rational) for v in x)
    fig3 = [[1, -1, -1, 1, -1], [0, 1, 1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, -1, 1]]
    rep = Y.verify_admissible(fig3)
    y = sp.Matrix([rep.certificate["separating_vector"]])
    w = y * sp.Matrix(fig3)
    assert not rep.admissible and rep.failed() == ["positive_null_vector"]
    assert all(v >= 0 for v in w) and any(v > 0 for v in w)
    rank_def = Y.verify_admissible([[1, -1, 1, -1], [2, -2, 2, -2], [0, 0, 1, -1]])
    assert rank_def.certificate["rank"] == 2 and "rank" in rank_def.failed()


def test_exact_simplex_fallback_agrees():
    R = sp.Matrix([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])
    x = Y._exact_simplex(R)
    assert R * sp.Matrix(x) == sp.zeros(4, 1) and min(x) >= 1
    assert Y._exact_simplex(sp.Matrix([[1, -1, -1, 1, -1], [0, 1, 1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, -1, 1]])) is None


def test_symbolic_structure_matrix_and_centre_shift():
    signs = np.array([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])
    Rs, u, D = Y.symbolic_structure_matrix(signs, [10.9, 21.0, 9.25, 5.14])
    assert Rs[0, 0] == sp.Rational(109, 20) * (1 + u[0]) and Rs[3, 4] == -sp.Rational(257, 100) * (1 - u[3])
    centred = Rs.subs({ui: 0 for ui in u})
    assert Y.verify_admissible(centred).admissible
    # agrees with the numeric moment-arm matrix (mm vs m)
    num = S.moment_arm_matrix(signs, [10.9, 21.0, 9.25, 5.14], [0.3, -0.2, 0.1, 0.5]) * 1e3
    shifted = Rs.subs(dict(zip(u, [sp.Rational(3, 10), sp.Rational(-1, 5), sp.Rational(1, 10), sp.Rational(1, 2)])))
    assert np.allclose(np.array(shifted.tolist(), dtype=float), num)
    assert Y.verify_admissible(shifted).admissible == S.is_admissible(num)
    Rsym, _, Dsym = Y.symbolic_structure_matrix(signs)
    assert Rsym[1, 1] == Dsym[1] / 2 * (1 + u[1])
    with pytest.raises(ParameterError):
        Y.verify_admissible(Rsym)


def test_float_matrices_are_taken_exactly():
    R = np.array([[0.1, -0.1, 0.2], [0.0, 0.3, -0.3]])
    rep = Y.verify_admissible(R)
    assert rep.matrix[0, 0] == sp.Rational(0.1)  # the binary value of 0.1, not 1/10
    assert rep.admissible == S.is_admissible(R)
