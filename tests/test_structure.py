"""Templates, sign fills, moment arms and numeric admissibility (Lee & Tsai 1991)."""

import numpy as np
import pytest

from handgrasp import structure as S
from handgrasp.errors import InadmissibleError, ParameterError


def test_templates_from_termination():
    T = S.template_from_termination((1, 2, 3, 4, 4))
    assert T.tolist() == [[1, 1, 1, 1, 1], [0, 1, 1, 1, 1], [0, 0, 1, 1, 1], [0, 0, 0, 1, 1]]
    assert S.termination_from_template(T) == (1, 2, 3, 4, 4)
    # ASB12's 2N index template
    assert S.class_template("index", "2N").tolist() == [[1] * 8, [0, 0] + [1] * 6, [0] * 4 + [1] * 4, [0] * 6 + [1] * 2]
    for finger, n in (("index", 4), ("thumb", 5)):
        for c in S.CLASSES:
            T = S.class_template(finger, c)
            assert T.shape[0] == n and T.shape[1] == n + {"N+1": 1, "N+2": 2, "N+3": 3, "2N": n}[c]


@pytest.mark.parametrize("t", [(1, 2, 3, 4), (2, 1, 3, 4, 4), (1, 2, 3, 5, 5, 0), (1.0, 2, 3, 3), (1, 2, 3, 4, 4, 4)[:3], "abc"])
def test_bad_termination_vectors(t):
    with pytest.raises(ParameterError):
        S.template_from_termination(t, 4 if t != (1.0, 2, 3, 3) else None)


@pytest.mark.parametrize("name,published", [("N+1", 24), ("N+2a", 88), ("N+2b", 296)])
def test_published_3dof_counts(name, published):
    P = S.sign_patterns(S.class_template(3, name))
    assert S.is_admissible_batch(P).sum() == published
    assert np.array_equal(S.is_admissible_batch(P), S.is_admissible_batch(P, null_test="linprog"))


def test_3dof_2n_and_svd_counts():
    P = S.sign_patterns(S.class_template(3, "2N"))
    assert S.is_admissible_batch(P).sum() == 936  # published 872 (unexplained)
    counts = {n: int(S.is_admissible_batch(S.sign_patterns(S.class_template(3, n)), null_test="svd").sum())
              for n in S.TERMINATIONS_3DOF}
    # regression pin of the canonical SVD-literal test (its correctness is tested below)
    assert counts == {"N+1": 24, "N+2a": 72, "N+2b": 200, "2N": 264}


def _sympy_svd_literal(R):
    """Independent slow path: exact projector from sympy's pseudo-inverse, one-signed column?"""
    import sympy as sp

    M = sp.Matrix(R.tolist())
    P = sp.eye(M.cols) - M.pinv() * M
    return any(all(P[i, j] > 0 for i in range(M.cols)) or all(P[i, j] < 0 for i in range(M.cols))
               for j in range(M.cols))


def test_svd_test_matches_an_exact_sympy_projector():
    rng = np.random.default_rng(11)
    for name in S.TERMINATIONS_3DOF:
        P = S.sign_patterns(S.class_template(3, name))
        P = P[S._rank_ok(P.astype(float))]
        pick = P[rng.choice(len(P), size=min(25, len(P)), replace=False)]
        got = S.is_admissible_batch(pick, null_test="svd")
        want = [_sympy_svd_literal(R) and S.row_signs_ok(R[None].astype(float))[0] for R in pick]
        assert list(got) == want


def test_svd_test_is_the_literal_test_for_a_one_dimensional_null_space():
    """m = N + 1 tendons, rank N: the null space is a line and its basis vector is unique up to sign."""
    rng = np.random.default_rng(12)
    for finger, cls in (("index", "N+1"), ("thumb", "N+1"), (3, "N+1")):
        B = S.random_signs(S.class_template(finger, cls), rng, size=300) if finger != 3 else \
            S.sign_patterns(S.class_template(3, cls))
        B = B[S._rank_ok(B.astype(float)) & S.row_signs_ok(B.astype(float))]
        v = np.linalg.svd(B.astype(float))[2][:, -1, :]  # the (unique up to sign) null vector
        literal = np.all(v > 1e-9, axis=1) | np.all(v < -1e-9, axis=1)
        assert np.array_equal(S.is_admissible_batch(B, null_test="svd"), literal)


def test_svd_test_is_canonical_exact_and_implies_the_lp_test():
    rng = np.random.default_rng(13)
    D = np.array([35.6, 40.4, 15.5, 20.2, 11.0])
    for cls in S.CLASSES:
        B = S.random_signs(S.class_template("thumb", cls), rng, size=300)
        svd = S.is_admissible_batch(B, null_test="svd")
        perm = rng.permutation(B.shape[2])
        assert np.array_equal(S.is_admissible_batch(B[:, :, perm], null_test="svd"), svd)  # tendon order
        flip = np.where(rng.random(5) < 0.5, -1, 1)[:, None]
        assert np.array_equal(S.is_admissible_batch(B * flip, null_test="svd"), svd)  # joint sign convention
        assert not np.any(svd & ~S.is_admissible_batch(B))  # a one-signed projection is a positive null vector
        # moment arms at centred joints scale the rows: same null space, same verdict (exact Fraction path)
        R = np.array([S.moment_arm_matrix(b, D, np.zeros(5)) for b in B[:40]])
        assert np.array_equal(S.is_admissible_batch(R, null_test="svd"), svd[:40])


def test_fast_test_equals_linprog_on_random_moment_arm_matrices():
    rng = np.random.default_rng(1)
    D = np.array([10.9, 21.0, 9.25, 5.14])
    for c in S.CLASSES:
        T = S.class_template("index", c)
        signs = S.random_signs(T, rng, size=60)
        R = np.array([S.moment_arm_matrix(s, D, rng.uniform(-0.9, 0.9, 4)) for s in signs])
        assert np.array_equal(S.is_admissible_batch(R), S.is_admissible_batch(R, null_test="linprog"))


def test_fig3_example_and_conditions():
    # The matrix drawn in IJRR Fig. 3 is NOT admissible (rows 4, 3, 2 force x2 = -2 x4):
    fig3 = np.array([[1, -1, -1, 1, -1], [0, 1, 1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, -1, 1]])
    conds = {c.name: c.holds for c in S.admissibility_conditions(fig3)}
    assert conds == {"rank": True, "row_signs": True, "positive_null_vector": False}
    R = np.array([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])
    assert S.is_admissible(R)
    bad = R.copy()
    bad[3] = [0, 0, 0, 1, 1]
    conds = {c.name: c.holds for c in S.admissibility_conditions(bad)}
    assert conds["row_signs"] is False and conds["positive_null_vector"] is False
    with pytest.raises(InadmissibleError, match="row_signs"):
        S.check_admissible(bad)
    rank_def = np.array([[1, -1, 1, -1], [1, -1, 1, -1], [0, 0, 1, -1]])
    with pytest.raises(InadmissibleError, match="rank"):
        S.check_admissible(rank_def)


def test_moment_arms_and_strings():
    rp, rm = S.moment_arms([10.0, 20.0], [0.5, -1.0])
    assert np.allclose(rp, [7.5e-3, 0.0]) and np.allclose(rm, [2.5e-3, 20e-3])
    R = S.moment_arm_matrix([[1, -1, 0], [0, 1, -1]], [10.0, 20.0], [0.0, 0.0])
    assert np.allclose(R, [[5e-3, -5e-3, 0], [0, 10e-3, -10e-3]])
    s = np.array([[1, -1, 1], [0, 1, -1]])
    assert S.signs_to_string(s) == "+-+/0+-"
    assert np.array_equal(S.signs_from_string("+-+/0+-"), s)
    with pytest.raises(ParameterError):
        S.moment_arms([10.0], [1.5])
    with pytest.raises(ParameterError):
        S.signs_from_string("+-/+")
    with pytest.raises(ParameterError):
        S.is_admissible(np.ones(3))


def test_moment_arm_matrices_are_the_single_ones_bit_for_bit():
    rng = np.random.default_rng(12)
    signs = rng.integers(-1, 2, size=(40, 4, 7))
    u = rng.uniform(-1.0, 1.0, size=(40, 4))
    D = [10.2, 9.1, 7.7, 6.3]
    many = S.moment_arm_matrices(signs, D, u)
    for b in range(len(signs)):
        assert many[b].tobytes() == S.moment_arm_matrix(signs[b], D, u[b]).tobytes()
    with pytest.raises(ParameterError, match="one entry per joint"):
        S.moment_arm_matrices(signs, D[:3], u)
    with pytest.raises(ParameterError, match="stack"):
        S.moment_arm_matrices(signs[0], D, u[0])


def test_random_signs_fill_template_only():
    T = S.class_template("thumb", "N+3")
    s = S.random_signs(T, np.random.default_rng(0), size=200)
    assert np.array_equal(np.abs(s[0]), T) and set(np.unique(s)) == {-1, 0, 1}
    assert abs((s[:, T == 1] > 0).mean() - 0.5) < 0.05


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_sign_matrix_separator_table_equals_the_direction_products(n):
    """Sign matrices take the bit-set path; the same matrices as floats take the products c . r_j."""
    rng = np.random.default_rng(n)
    verdicts = set()
    for m in (n + 1, n + 3, 2 * n, 12):
        A = rng.integers(-1, 2, size=(3000, n, m))
        fast = S.no_ternary_separator(A)
        assert np.array_equal(fast, S.no_ternary_separator(A.astype(float))), (n, m)
        verdicts.update(fast.tolist())
    assert verdicts == {False, True}  # both verdicts occur, so the comparison can tell the paths apart


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_sign_minor_determinants_are_exact(k):
    rng = np.random.default_rng(10 + k)
    M = rng.integers(-1, 2, size=(5000, k, k)).astype(float)
    assert np.array_equal(S._sign_minor_det(M), np.round(np.linalg.det(M)))


@pytest.mark.parametrize("finger", ["index", "thumb"])
def test_positive_span_verdict_of_sign_matrices_equals_the_lu_path(finger):
    """Exact minors (entries -1, 0, 1) and LU minors (the same matrices halved) give the same verdicts."""
    rng = np.random.default_rng(4)
    for cls in S.CLASSES:
        B = S.random_signs(S.class_template(finger, cls), rng, size=3000).astype(float)
        B = B[S.row_signs_ok(B) & S._rank_ok(B)]
        exact = S.positive_span_ok(B)
        assert np.array_equal(exact, S.positive_span_ok(0.5 * B)), cls
        assert 0 < exact.sum() < len(B), cls


@pytest.mark.parametrize("finger", ["index", "thumb"])
def test_ternary_certificate_is_a_necessary_condition(finger):
    """The Monte Carlo prefilter never rejects an admissible matrix (so draws are unchanged)."""
    rng = np.random.default_rng(3)
    for cls in S.CLASSES:
        B = S.random_signs(S.class_template(finger, cls), rng, size=1500)
        pre = S.no_ternary_separator(B)
        for test in ("lp", "svd"):
            assert not np.any(S.is_admissible_batch(B, null_test=test) & ~pre)
        assert pre.sum() < S.row_signs_ok(B).sum()  # and it does reject more than the row signs
    R = S.moment_arm_matrix(B[0], np.full(B.shape[1], 10.0), rng.uniform(-0.9, 0.9, B.shape[1]))
    assert S.no_ternary_separator(R[None])[0] >= S.is_admissible(R)
