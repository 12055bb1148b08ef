"""Tests of the fast grasp-quality engine: human numbers, invariances, properties, degeneracy."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from forcesets import human_bases, random_forceset
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial import ConvexHull

from handgrasp.forceset import ForceSet
from handgrasp.friction import friction_pyramid
from handgrasp.grasp import finger_contact_vertices, grasp_map, pinch_contacts
from handgrasp.quality import GraspQuality, grasp_quality
from handgrasp.settings import GraspModel


@pytest.fixture(scope="module")
def human():
    Bi, Bt = human_bases()
    return ForceSet.from_basis(Bi[:3], Bi[3:]), ForceSet.from_basis(Bt)


def rot_x(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


# ------------------------------------------------------------------ human numbers

# Expected values: an independent implementation of the same definitions (the 6-D Qhull path,
# also matching the naive 6-D hull): 4 decimals at K = 8, the 3-decimal table value at K = 32.
@pytest.mark.parametrize("K,cone,cl,tol", [(8, "inscribed", 18.5612, 5e-5),
                                           (8, "circumscribed", 19.1542, 5e-5),
                                           (32, "inscribed", 18.927, 5e-4)])
def test_human_grasp_quality(human, K, cone, cl, tol):
    q = grasp_quality(*human, GraspModel.of(cone_sides=K, cone=cone))
    assert q.degenerate is None and q.method == "fast" and q.qhull_options is None
    assert q.ball_radius == pytest.approx(4.4861, abs=5e-5)  # independent of K
    assert q.characteristic_length == pytest.approx(cl, abs=tol)
    assert 22.5 <= q.value <= 24.5  # acceptance band around the paper's 24.0 N
    assert q.value == q.ball_radius + q.characteristic_length
    assert q.characteristic_length == pytest.approx((6 * q.volume / math.pi ** 3) ** (1 / 6))


def test_human_torsion_readings(human):
    """Other readings of 'ratio 7' (scaled coefficient 0.00238 / 0.0238 / 0.0417)."""
    mu7 = 0.5 / 7
    for lam_gamma, rb, cl in [(mu7, 4.486, 18.561), (mu7 * 1e-3 / 0.03, 0.150, 10.53),
                              (mu7 * 1e-2 / 0.03, 1.500, 15.46), (2.5e-3 * 0.5 / 0.03, 2.622, 16.97)]:
        q = grasp_quality(*human, GraspModel.of(torsion_ratio=0.5 / lam_gamma))
        assert q.ball_radius == pytest.approx(rb, abs=2e-3)
        assert q.characteristic_length == pytest.approx(cl, abs=0.01)


def test_human_weakest_direction_is_torsion(human):
    """The weakest wrench is (nearly) pure torsion about the grasp axis."""
    q = grasp_quality(*human)
    u = q.weakest_direction
    assert u.shape == (6,) and np.linalg.norm(u) == pytest.approx(1.0)
    assert abs(u[5]) > 0.99


def test_gws_contains_both_finger_wrench_sets(human):
    """GWS = W_index ⊕ W_thumb ⊇ W_i (0 ∈ W_j): every finger wrench satisfies u.w <= r_ball."""
    index, thumb = human
    for cone in ("inscribed", "circumscribed"):
        q = grasp_quality(index, thumb, GraspModel.of(cone=cone))
        pyr = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=8, cone=cone))
        for fs, contact in zip((index, thumb), pinch_contacts(0.03)):
            _, s4 = finger_contact_vertices(fs, pyr, 0.5 / 7)
            W = s4 @ grasp_map(contact, 0.03).T
            assert np.max(W @ q.weakest_direction) <= q.ball_radius * (1 + 1e-12)


# ------------------------------------------------------------------ invariances (book § methods-invariances)

def _cases():
    rng = np.random.default_rng(28)
    Bi, Bt = human_bases()
    yield (Bi[:3], Bi[3:]), (Bt, None)
    yield (random_forceset(rng, 6, 1).A, None), (random_forceset(rng, 7, 0).A, None)
    fa, fb = random_forceset(rng, 7, 1), random_forceset(rng, 8, 2)
    yield (fa.A, fa.C), (fb.A, fb.C)


@pytest.mark.parametrize("case", list(_cases()), ids=["human", "random", "random-sliced"])
@pytest.mark.parametrize("finger", ["index", "thumb"])
def test_invariance_rotation_about_normal_and_ulnar_flip(case, finger):
    """Rotating a finger's force set about its contact normal, or flipping its y axis, keeps GQ.

    With antipodal contacts and lambda = 1/r the GWS is mapped by an orthogonal matrix
    (book § methods-invariances), so r_ball and the volume are unchanged, *provided the friction pyramid maps to
    itself*. The pyramid is fixed to the finger frame, so the rotation angle must be a multiple of
    2 pi / K (here K = 8: 45 and 135 deg, and with K = 6: 60 deg); the y flip maps the pyramid to
    itself because its edges sit at symmetric angles +-theta_k from the z axis. The slice
    constraint C acts on activations, not forces, so it is left unchanged.
    """
    (Ai, Ci), (At, Ct) = case
    base = {K: grasp_quality(ForceSet.from_basis(Ai, Ci), ForceSet.from_basis(At, Ct),
                             GraspModel.of(cone_sides=K)) for K in (6, 8)}
    for K, M in [(8, rot_x(np.pi / 4)), (8, rot_x(3 * np.pi / 4)), (6, rot_x(np.pi / 3)),
                 (8, np.diag([1.0, -1.0, 1.0])), (6, np.diag([1.0, -1.0, 1.0]) @ rot_x(np.pi / 3))]:
        if finger == "index":
            q = grasp_quality(ForceSet.from_basis(M @ Ai, Ci), ForceSet.from_basis(At, Ct),
                              GraspModel.of(cone_sides=K))
        else:
            q = grasp_quality(ForceSet.from_basis(Ai, Ci), ForceSet.from_basis(M @ At, Ct),
                              GraspModel.of(cone_sides=K))
        assert q.ball_radius == pytest.approx(base[K].ball_radius, rel=1e-9)
        assert q.characteristic_length == pytest.approx(base[K].characteristic_length, rel=1e-9)
        assert q.value == pytest.approx(base[K].value, rel=1e-9)


def test_homogeneity(human):
    """Scaling both force sets by s scales every wrench by s: r_ball and CL scale by s."""
    index, thumb = human
    q = grasp_quality(index, thumb)
    s = 2.5
    q2 = grasp_quality(ForceSet.from_basis(s * index.A, index.C), ForceSet.from_basis(s * thumb.A))
    assert q2.ball_radius == pytest.approx(s * q.ball_radius, rel=1e-10)
    assert q2.characteristic_length == pytest.approx(s * q.characteristic_length, rel=1e-10)


def test_swapping_fingers_is_a_symmetry():
    """Index and thumb frames differ by a reflection: swapping the fingers keeps the metrics."""
    rng = np.random.default_rng(5)
    a, b = random_forceset(rng, 6, 1), random_forceset(rng, 7, 0)
    q1, q2 = grasp_quality(a, b), grasp_quality(b, a)
    assert q2.ball_radius == pytest.approx(q1.ball_radius, rel=1e-9)
    assert q2.volume == pytest.approx(q1.volume, rel=1e-9)


# ------------------------------------------------------------------ monotonicity properties

# forces below 1e-30 N read as 0: the engine refuses tendon forces outside FORCE_RANGE by name
finite = st.floats(-20, 20, allow_nan=False, allow_infinity=False).map(lambda x: 0.0 if abs(x) < 1e-30 else x)


def _positive_spanning(B):
    return np.hstack([B, -B[:, :3]])


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(arrays(float, (3, 4), elements=finite), arrays(float, (3, 4), elements=finite),
       st.floats(1.0, 3.0), st.booleans())
def test_enlarging_a_finger_by_scaling_never_lowers_gq(B1, B2, s, which):
    i, t = ForceSet.from_basis(_positive_spanning(B1)), ForceSet.from_basis(_positive_spanning(B2))
    assume(i.miv > 0.05 and t.miv > 0.05)
    q = grasp_quality(i, t)
    if which:
        q2 = grasp_quality(ForceSet.from_basis(s * i.A), t)
    else:
        q2 = grasp_quality(i, ForceSet.from_basis(s * t.A))
    tol = 1e-9 * q.value
    assert q2.value >= q.value - tol
    assert q2.ball_radius >= q.ball_radius - tol
    assert q2.volume >= q.volume * (1 - 1e-9)


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(arrays(float, (3, 4), elements=finite), arrays(float, (1, 7), elements=finite),
       arrays(float, (3, 4), elements=finite), arrays(float, (3,), elements=finite))
@example(B1=np.array([[2e-38, 0, 2e-38, 2e-38], [2e-38, 2e-38, 2e-38, 0], [2e-38] * 4]),
         C1=np.array([[0.0, 1, -3, 1, 1, 1, 1]]), B2=np.eye(3, 4), g=np.ones(3))  # tiny (near the smallest allowed forces): no Qhull error
def test_adding_a_tendon_never_lowers_gq(B1, C1, B2, g):
    """A new unconstrained tendon g gives FFS ⊕ [0, g] ⊇ FFS (its column of C is zero)."""
    i = ForceSet.from_basis(_positive_spanning(B1), C1)
    t = ForceSet.from_basis(_positive_spanning(B2))
    assume(i.miv > 0.05 and t.miv > 0.05)
    q = grasp_quality(i, t)
    i2 = ForceSet.from_basis(np.hstack([i.A, g[:, None]]), np.hstack([C1, [[0.0]]]))
    t2 = ForceSet.from_basis(np.hstack([t.A, g[:, None]]))
    for a, b in ((i2, t), (i, t2)):
        q2 = grasp_quality(a, b)
        assert q2.value >= q.value * (1 - 1e-9)
        assert q2.ball_radius >= q.ball_radius * (1 - 1e-9)


def test_more_cone_sides_inscribed_increase_volume(human):
    """Inscribed pyramids grow with K (for K doubling: the 2K-gon contains the K-gon)."""
    v = [grasp_quality(*human, GraspModel.of(cone_sides=K)).volume for K in (4, 8, 16, 32, 64)]
    assert all(b > a for a, b in zip(v, v[1:]))
    w = [grasp_quality(*human, GraspModel.of(cone_sides=K, cone="circumscribed")).volume
         for K in (4, 8, 16, 32, 64)]
    assert all(b < a for a, b in zip(w, w[1:]))
    assert v[-1] < w[-1]


# ------------------------------------------------------------------ degenerate cases

@pytest.mark.parametrize("method", ["fast", "reference"])
def test_degenerate_cases(human, method):
    index, thumb = human
    flat = ForceSet.from_basis(np.hstack([np.eye(3), -np.eye(3)]), np.ones((1, 6)))
    corner = ForceSet.from_basis(np.eye(3))
    cases = [
        (dict(index=flat, thumb=thumb), "index force set has empty interior"),
        (dict(index=index, thumb=flat), "thumb force set has empty interior"),
        (dict(index=index, thumb=corner), "origin on the boundary of the thumb force set"),
        (dict(index=index, thumb=thumb, mu=0.0), "mu = 0"),
        (dict(index=index, thumb=thumb, torsion_ratio=math.inf), "torsion_ratio = inf"),
    ]
    for kw, reason in cases:
        a, b = kw.pop("index"), kw.pop("thumb")
        q = grasp_quality(a, b, GraspModel.of(**kw), method=method)
        assert q.degenerate is not None and q.degenerate.startswith(reason)
        assert q.ball_radius == 0.0 and q.characteristic_length == 0.0 and q.value == 0.0
        assert q.weakest_direction is None
        assert not any(map(math.isnan, (q.ball_radius, q.characteristic_length, q.volume)))


def test_result_is_frozen(human):
    q = grasp_quality(*human)
    assert isinstance(q, GraspQuality)
    with pytest.raises(dataclasses.FrozenInstanceError):
        q.value = 1.0


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("kw,word", [
    (dict(mu=-0.1), "mu"), (dict(mu=math.nan), "mu"), (dict(mu=math.inf), "mu"),
    (dict(mu="0.5"), "mu"), (dict(cone_sides=2), "cone_sides"), (dict(cone_sides=8.0), "cone_sides"),
    (dict(cone_sides=True), "cone_sides"), (dict(cone="outer"), "cone"),
    (dict(ball_radius=0.0), "ball_radius"), (dict(ball_radius=-0.03), "ball_radius"),
    (dict(ball_radius=math.nan), "ball_radius"), (dict(ball_radius=math.inf), "ball_radius"),
    (dict(torsion_ratio=0.0), "torsion_ratio"), (dict(torsion_ratio=-7.0), "torsion_ratio"),
    (dict(torsion_ratio=math.nan), "torsion_ratio"), (dict(method="slow"), "method"),
])
def test_bad_settings(human, kw, word):
    pattern = rf"^{word} " if word == "method" else rf"^parameter '{word}' = .* is not allowed: expected "
    with pytest.raises(ValueError, match=pattern):
        if word == "method":
            grasp_quality(*human, **kw)
        else:
            grasp_quality(*human, GraspModel.of(**kw))


def test_bad_finger_arguments(human):
    index, thumb = human
    with pytest.raises(ValueError, match=r"^index "):
        grasp_quality(index.A, thumb)
    with pytest.raises(ValueError, match=r"^thumb "):
        grasp_quality(index, None)


# ------------------------------------------------------------------ exact shortcuts of the fast path

@pytest.mark.parametrize("seed", range(6))
def test_hull_free_envelopes_equal_qhull_projections(seed):
    """B(nu) envelopes from the S3 triangulation (incl. the flat torsion case) = 3-D Qhull of B(nu)."""
    from handgrasp import quality as Q
    from handgrasp.grasp import NORMAL, contact_hull, soft_contact_vertices

    rng = np.random.default_rng(seed)
    cst = Q.pinch_constants(GraspModel(0.5, 7.0, 8 + 4 * (seed % 3), "inscribed", 0.03))
    fs = [random_forceset(rng, 7, 1), random_forceset(rng, 8, 2)]
    data = {}
    for i, f in ((1, fs[0]), (2, fs[1])):
        s3, tri, a3, vol3 = contact_hull(f.normals, f.offsets, 0.5 * f.miv * NORMAL, cst["pyr_hs"])
        s4 = soft_contact_vertices(s3, cst["mu_rot"])
        _, eta, _ = Q._finger_facets(s3, cst["mu_rot"], tri=tri, normals=a3, vol3=vol3)
        data[i] = (s3, tri, a3, s4, Q._axes(eta @ cst[i]["Y"])[2])
    n_flat = 0
    for i, j in ((1, 2), (2, 1)):
        s3, tri, a3, s4, _ = data[j]
        g = cst[j]
        assert g["x_torsion_free"]
        X = s4 @ g["Lx"].T
        hull = ConvexHull(X)
        P = X[hull.vertices]
        Pn = np.roll(P, -1, axis=0)
        cr = P[:, 0] * Pn[:, 1] - Pn[:, 0] * P[:, 1]
        moment = np.sum((P + Pn) * cr[:, None], axis=0) / 6.0
        nus = data[i][4]
        new = Q._projections_from_s3(s3, tri, a3, g["Lx"], g["Ly"], g["Lx3_pinv"], cst["mu_rot"], nus,
                                     moment)
        for nu, got in zip(nus, new):
            ref = Q._projection(X, s4 @ g["Ly"].T, nu)
            for s in (+1, -1):
                scale = np.abs(X).max() * hull.volume * np.abs(s4).max()
                assert got[s][0] == pytest.approx(ref[s][0], rel=1e-10, abs=1e-12 * scale)
                a, b = got[s][1], ref[s][1]
                n_flat += len(a) == 1
                # same node sets (Qhull may repeat a node once per coplanar triangle)
                tol = 1e-7 * max(1.0, np.abs(b).max())
                assert np.all(np.min(np.linalg.norm(a[:, None] - b[None], axis=2), axis=1) <= tol)
                assert np.all(np.min(np.linalg.norm(b[:, None] - a[None], axis=2), axis=1) <= tol)
    assert n_flat >= 2  # the torsion-facet directions give flat envelopes (closed form)


def test_cached_finger_blocks_give_the_same_bits_and_cannot_be_changed(monkeypatch):
    """A greedy chain keeps one finger fixed: its cached block must equal a fresh computation."""
    import weakref

    from handgrasp import human as human_hand
    from handgrasp import quality
    index, thumb = human_hand.index_forceset(), human_hand.thumb_forceset()
    first = grasp_quality(index, thumb)
    again = grasp_quality(index, thumb)  # from the cached blocks
    monkeypatch.setattr(quality, "_BLOCKS", weakref.WeakKeyDictionary())
    fresh = grasp_quality(index, thumb)
    for q in (again, fresh):
        assert (q.value, q.ball_radius, q.volume) == (first.value, first.ball_radius, first.volume)
    block = next(iter(quality._BLOCKS[index].values()))
    with pytest.raises(ValueError):
        block["s3"][0, 0] = 1.0
