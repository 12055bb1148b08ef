"""grasp_quality_batch agrees with one grasp_quality call per pair (handgrasp.batch)."""

from __future__ import annotations

import dataclasses
import math
import weakref

import numpy as np
import pytest
from forcesets import random_forceset

import handgrasp
from handgrasp import batch as B
from handgrasp import grasp, human, quality, robot, s3batch, structure
from handgrasp import montecarlo as MC
from handgrasp.errors import ParameterError
from handgrasp.forceset import ForceSet
from handgrasp.friction import friction_pyramid
from handgrasp.grasp import finger_contact_vertices
from handgrasp.quality import GraspQuality, grasp_quality
from handgrasp.settings import GraspModel

REL = 1e-9
FIELDS = ("value", "ball_radius", "characteristic_length", "volume")
SETTINGS = ("mu", "torsion_ratio", "cone_sides", "cone", "ball_radius")


def _designs(n_per_class, seed):
    """Random admissible robot designs, n per class (N+1, N+2, N+3, 2N), as the Monte Carlo draws them."""
    out = []
    for ci, cls in enumerate(structure.CLASSES):
        for k in range(n_per_class):
            fs = {}
            for finger, ss in zip(("index", "thumb"), MC.design_streams(seed, ci, k)):
                T = structure.class_template(finger, cls)
                signs, _ = MC.draw_admissible(T, np.random.default_rng(ss))
                fs[finger] = robot.finger_forceset(robot.FingerDesign.equal_tensions(finger, signs))
            out.append((fs["index"], fs["thumb"]))
    return out


@pytest.fixture(scope="module")
def designs():
    """200 distinct robot pairs (50 per class) plus 20 random Gaussian force-set pairs."""
    pairs = _designs(50, seed=11)
    rng = np.random.default_rng(3)
    pairs += [(random_forceset(rng, 6 + k % 3, k % 2), random_forceset(rng, 7 + k % 4, k % 3))
              for k in range(20)]
    return pairs


@pytest.fixture(autouse=True)
def kernel_even_for_tiny_batches(monkeypatch):
    """Every test exercises the padded kernel, also on batches of one or two pairs."""
    monkeypatch.setattr(B, "_SMALL_BATCH", 0)


@pytest.fixture(scope="module")
def human_pair():
    return human.index_forceset(), human.thumb_forceset()


def _wrench_vertices(fs, role, model):
    cst = quality.pinch_constants(model)
    _, s4 = finger_contact_vertices(fs, friction_pyramid(model), model.mu / model.torsion_ratio)
    return s4 @ cst[role]["GT"]


def assert_same(pairs, got, model=None, check_direction=True):
    """Every batch result equals grasp_quality on its pair (1e-9 relative; reasons identical)."""
    model = model or GraspModel.of()
    assert isinstance(got, list) and len(got) == len(pairs)
    worst = 0.0
    for n, ((a, b), g) in enumerate(zip(pairs, got)):
        q = grasp_quality(a, b, model)
        assert isinstance(g, GraspQuality)
        assert g.degenerate == q.degenerate, n
        assert g.method == "fast" and g.qhull_options is None
        assert isinstance(g.grasp_model, GraspModel) and g.grasp_model == q.grasp_model == model
        for f in SETTINGS:
            x, y = getattr(q.grasp_model, f), getattr(g.grasp_model, f)
            assert y == x and type(y) is type(x)
        for f in FIELDS:
            x, y = getattr(q, f), getattr(g, f)
            assert isinstance(y, float)
            if x == 0.0:
                assert y == 0.0, (n, f)
            else:
                rel = abs(y - x) / abs(x)
                worst = max(worst, rel)
                assert rel <= REL, (n, f, x, y)
        assert g.value == g.ball_radius + g.characteristic_length
        if q.weakest_direction is None:
            assert g.weakest_direction is None
        elif check_direction:
            # the same facet normal, or (exact ties between symmetric facets) another one attaining
            # r_ball: h_GWS(u) = r_ball for the unit vector u
            u = g.weakest_direction
            assert u.shape == (6,) and abs(np.linalg.norm(u) - 1.0) <= 1e-12
            if abs(u @ q.weakest_direction) < 1 - 1e-9:
                h = sum(np.max(_wrench_vertices(fs, role, model) @ u) for role, fs in ((1, a), (2, b)))
                assert abs(h - q.ball_radius) <= REL * q.ball_radius, n
    return worst


# ------------------------------------------------------------------ agreement on random designs

@pytest.mark.parametrize("K", [4, 8, 16])
@pytest.mark.parametrize("cone", ["inscribed", "circumscribed"])
def test_random_designs_all_classes(designs, K, cone):
    model = GraspModel.of(cone_sides=K, cone=cone)
    got = B.grasp_quality_batch(designs, model)
    assert all(g.degenerate is None for g in got)
    assert_same(designs, got, model)


# Strong torsion (small torsion_ratio) moves the weakest wrench onto the x-only facets, cases (a)
# and (b) of the book's methods (§ fast-inradius): those settings test the 2-D hull edges (the default ones do not).
@pytest.mark.parametrize("kw", [dict(mu=0.3, torsion_ratio=3.0), dict(mu=1.2, torsion_ratio=20.0),
                                dict(ball_radius=0.05, cone_sides=6), dict(cone_sides=5, cone="circumscribed"),
                                dict(torsion_ratio=0.5), dict(mu=0.1, torsion_ratio=0.05)])
def test_other_grasp_models(designs, kw):
    sub, model = designs[::4], GraspModel.of(**kw)
    assert_same(sub, B.grasp_quality_batch(sub, model), model)


@pytest.mark.parametrize("small", [0, 2])
def test_human_hand(human_pair, monkeypatch, small):
    """Through the padded kernel (small = 0) and through the tiny-batch path (pair by pair)."""
    monkeypatch.setattr(B, "_SMALL_BATCH", small)
    got = B.grasp_quality_batch([human_pair])
    assert_same([human_pair], got)
    assert got[0].ball_radius == pytest.approx(4.4861, abs=5e-5)
    assert got[0].characteristic_length == pytest.approx(18.5612, abs=5e-5)


def test_mixed_sizes_chunks_and_input_order(designs, human_pair, monkeypatch):
    """Human and robot pairs mixed and shuffled; tiny chunks: results stay in input order."""
    rng = np.random.default_rng(0)
    pairs = list(designs[:40]) + [human_pair, human_pair[::-1]]
    pairs = [pairs[i] for i in rng.permutation(len(pairs))]
    ref = B.grasp_quality_batch(pairs)
    monkeypatch.setattr(B, "_CHUNK", 5)
    got = B.grasp_quality_batch(pairs)
    assert_same(pairs, got)
    for a, b in zip(ref, got):
        assert a.value == pytest.approx(b.value, rel=1e-12)


def _modelled_cost(chunks, size_of):
    """The cost model of batch._chunks summed over chunks of ``(k, index slot, thumb slot)`` triples."""
    return sum(B._CHUNK_FIXED + len(c) * (B._PAIR_COST + B._PAIR_COST_N2 * max(size_of[k] for k, _, _ in c) ** 2)
               for c in chunks)


def _cut_by_brute_force(size_of):
    """Least modelled cost over every way of cutting the size-sorted pairs between runs of equal size."""
    runs = sorted(set(size_of))
    best = math.inf
    for mask in range(2 ** (len(runs) - 1)):
        groups, cur = [], [runs[0]]
        for g in range(1, len(runs)):
            if mask >> (g - 1) & 1:
                groups.append(cur)
                cur = []
            cur.append(runs[g])
        groups.append(cur)
        best = min(best, _modelled_cost([[(k, 0, 0) for k, s in enumerate(size_of) if s in grp] for grp in groups],
                                        size_of))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_chunks_are_the_least_cost_cut_of_the_sorted_pairs(seed):
    """The chunker's cut against every cut between runs (brute force), on random S3 sizes."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200))
    size_of = [int(v) for v in rng.choice(rng.integers(6, 80, size=int(rng.integers(1, 11))), size=n)]
    hulls = [(None, range(s)) for s in size_of] + [(None, range(1))]  # slot n: a tiny thumb for every pair
    pairs = [(k, k, n) for k in range(n)]
    got = B._chunks(pairs, hulls)
    assert [p for c in got for p in c] == [pairs[k] for k in np.argsort(size_of, kind="stable")]
    assert _modelled_cost(got, size_of) == pytest.approx(_cut_by_brute_force(size_of), rel=1e-12)


def test_chunks_cut_off_outliers_and_respect_the_largest_chunk(monkeypatch):
    """Similar sizes share one chunk; a few much larger pairs get their own; no chunk exceeds _CHUNK."""
    size_of = [18] * 40 + [19] * 20 + [20] * 30 + [90] * 3
    hulls = [(None, range(s)) for s in size_of]
    pairs = [(k, k, k) for k in range(len(size_of))]
    got = B._chunks(pairs, hulls)
    assert [len(c) for c in got] == [90, 3]
    monkeypatch.setattr(B, "_CHUNK", 25)
    got = B._chunks(pairs, hulls)
    assert [len(c) for c in got] == [22, 23, 22, 23, 3]


def test_qhull_s3_path_agrees_too(designs, monkeypatch):
    """With S3 from Qhull for every finger (contact_hull, as grasp_quality) the batch agrees as well."""
    monkeypatch.setattr(B, "_QHULL_FREE_S3", False)
    sub = designs[::3]
    for model in (GraspModel.of(), GraspModel.of(cone_sides=16, cone="circumscribed")):
        assert_same(sub, B.grasp_quality_batch(sub, model), model)


@pytest.mark.parametrize("K,cone,mu", [(8, "inscribed", 0.5), (3, "circumscribed", 0.5), (16, "inscribed", 1.5)])
def test_qhull_free_contact_sets_equal_contact_hull(designs, human_pair, K, cone, mu):
    """s3batch.contact_sets: the same polytope as grasp.contact_hull (vertices, volume, closed surface)."""
    fingers = [f for p in designs[:60] for f in p] + list(human_pair)
    pyr = friction_pyramid(GraspModel.of(mu=mu, cone_sides=K, cone=cone))
    hs = np.hstack([pyr.normals, np.zeros((K, 1))])
    got = s3batch.contact_sets(fingers, pyr)
    assert sum(g is not None for g in got) >= 0.7 * len(fingers)  # the vectorised path is used
    for fs, g in zip(fingers, got):
        if g is None:
            continue
        s3, tri, a3, vol = g
        r3, _, _, rvol = grasp.contact_hull(fs.normals, fs.offsets, 0.5 * fs.miv * grasp.NORMAL, hs)
        scale = np.abs(r3).max()
        d = np.linalg.norm(s3[:, None] - r3[None], axis=2)
        assert d.min(axis=1).max() <= 1e-9 * scale and d.min(axis=0).max() <= 1e-9 * scale
        assert vol == pytest.approx(rvol, rel=1e-10)
        assert np.allclose(np.linalg.norm(a3, axis=1), 1.0)
        # every triangle lies in the plane of its normal, with S3 on the inner side
        t0 = s3[tri[:, 0]]
        off = np.einsum("ij,ij->i", a3, t0)
        assert np.all(s3 @ a3.T <= off[None, :] + 1e-9 * scale)
        for c in (1, 2):
            assert np.allclose(np.einsum("ij,ij->i", a3, s3[tri[:, c]]), off, atol=1e-9 * scale)
        # closed 2-manifold: every edge in exactly two triangles
        e = np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
        _, counts = np.unique(e, axis=0, return_counts=True)
        assert np.all(counts == 2)


def _split_duplicates(fs: ForceSet) -> ForceSet:
    """``fs`` with every row replaced by two copies equal up to round-off (2e-15 relative apart) whose
    y coordinate lies on two sides of a rounding midpoint of the 12-digit duplicate merge: each copy
    is the larger on one side of the plane y = 0, so both attain phi somewhere."""
    c = fs.normals / fs.offsets[:, None]
    scale = np.abs(c).max()
    mid = (np.floor(c[:, 1] / scale * 1e12) + 0.5) / 1e12
    copies = []
    for side in (-1.0, 1.0):
        cc = c.copy()
        cc[:, 1] = (mid + side * 1e-15) * scale
        copies.append(cc)
    cc = np.vstack(copies)
    norm = np.linalg.norm(cc, axis=1)
    return dataclasses.replace(fs, normals=cc / norm[:, None], offsets=1.0 / norm)


def test_rows_equal_up_to_round_off_keep_their_facet(designs):
    """A group of rows equal up to round-off that the 12-digit merge splits must keep one member.

    Found across BLAS kernels: on one CPU such a pair of rows "dominated" each other within the
    tolerance, both were dropped, and S3 (so the grasp quality) came out too large by up to 21 %.
    """
    pyr = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=8, cone="inscribed"))
    hs = np.hstack([pyr.normals, np.zeros((8, 1))])
    fingers = [_split_duplicates(f) for p in designs[:40] for f in p]
    got = s3batch.contact_sets(fingers, pyr)
    assert sum(g is not None for g in got) >= 0.7 * len(fingers)  # the vectorised path is used
    for fs, g in zip(fingers, got):
        rvol = grasp.contact_hull(fs.normals, fs.offsets, 0.5 * fs.miv * grasp.NORMAL, hs)[3]
        if g is not None:
            assert g[3] == pytest.approx(rvol, rel=1e-9)


def test_a_wrongly_dropped_row_sends_the_finger_to_qhull(designs, monkeypatch):
    """The containment certificate: with a needed row pruned, S3 is never wrong, only left to Qhull."""
    pyr = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=8, cone="inscribed"))
    hs = np.hstack([pyr.normals, np.zeros((8, 1))])
    gen = np.asarray(pyr.generators, float)
    caught = 0
    for fs in [f for p in designs[:10] for f in p]:
        rvol = grasp.contact_hull(fs.normals, fs.offsets, 0.5 * fs.miv * grasp.NORMAL, hs)[3]
        C, R = s3batch._candidate_rows([fs], gen)
        for drop in range(int(R[0])):
            keep = [j for j in range(int(R[0])) if j != drop]
            with monkeypatch.context() as m:
                m.setattr(s3batch, "_candidate_rows", lambda fingers, g, C=C, R=R, keep=keep: (C[:, keep], R - 1))
                got = s3batch.contact_sets([fs], pyr)[0]
            if got is None:
                caught += 1
            else:
                assert got[3] == pytest.approx(rvol, rel=1e-9)
    assert caught > 0


# ------------------------------------------------------------------ repeated fingers (cache)

def test_crossover_grid(designs):
    """10 x 10 grid of 10 index and 10 thumb designs: each finger is shared by 10 pairs."""
    idx = [p[0] for p in designs[0:200:20]]
    th = [p[1] for p in designs[5:200:20]]
    pairs = [(a, b) for a in idx for b in th]
    assert_same(pairs, B.grasp_quality_batch(pairs))


def test_one_finger_fixed(designs):
    """MCMC-like: one fixed index finger with many thumbs, and one thumb with many index fingers."""
    fixed_i, fixed_t = designs[7]
    pairs = [(fixed_i, p[1]) for p in designs[:30]] + [(p[0], fixed_t) for p in designs[30:60]]
    assert_same(pairs, B.grasp_quality_batch(pairs))


def test_same_object_in_both_roles_and_duplicate_pairs(designs):
    a, b = designs[3]
    c = designs[100][1]
    pairs = [(a, b), (b, a), (a, a), (b, b), (a, b), (c, a), (a, c), (a, b)]
    got = B.grasp_quality_batch(pairs)
    assert_same(pairs, got)
    assert got[0].value == got[4].value == got[7].value
    # swapping the fingers is a symmetry (test_quality), also through the role-dependent cache
    assert got[1].value == pytest.approx(got[0].value, rel=1e-9)


# ------------------------------------------------------------------ degenerate cases

def test_degenerate_pairs_mixed_with_regular_ones(human_pair, designs):
    index, thumb = human_pair
    flat = ForceSet.from_basis(np.hstack([np.eye(3), -np.eye(3)]), np.ones((1, 6)))
    corner = ForceSet.from_basis(np.eye(3))
    pairs = [(flat, thumb), designs[0], (index, flat), (index, corner), (corner, flat), human_pair,
             (designs[1][0], corner)]
    got = B.grasp_quality_batch(pairs)
    assert_same(pairs, got)
    reasons = [g.degenerate for g in got]
    assert reasons[0].startswith("index force set has empty interior")
    assert reasons[2].startswith("thumb force set has empty interior")
    assert reasons[3].startswith("origin on the boundary of the thumb force set")
    assert reasons[1] is None and reasons[5] is None
    for g in got:
        if g.degenerate is not None:
            assert g.value == g.ball_radius == g.characteristic_length == g.volume == 0.0
            assert g.weakest_direction is None


@pytest.mark.parametrize("kw,reason", [(dict(mu=0.0), "mu = 0"),
                                       (dict(torsion_ratio=math.inf), "torsion_ratio = inf"),
                                       (dict(mu=1e-11), "index contact force set FFS ∩ cone has empty interior")])
def test_degenerate_settings(human_pair, designs, kw, reason):
    pairs, model = [human_pair, designs[2]], GraspModel.of(**kw)
    got = B.grasp_quality_batch(pairs, model)
    assert_same(pairs, got, model)
    assert all(g.degenerate is not None and g.degenerate.startswith(reason) for g in got)


def test_thumb_contact_set_without_interior(human_pair, designs, monkeypatch):
    """A thumb whose S3 is flat (forced here) gives the thumb reason; a flat index takes precedence."""
    index, thumb = human_pair
    real = grasp.contact_hull

    def flattened(normals, offsets, interior, pyr):
        s3, tri, a3, vol = real(normals, offsets, interior, pyr)
        if normals is thumb.normals:
            s3 = s3 * np.array([1.0, 1.0, 0.0])  # all vertices in a plane: rank 2
        return s3, tri, a3, vol

    monkeypatch.setattr(quality, "contact_hull", flattened)
    monkeypatch.setattr(quality, "_BLOCKS", weakref.WeakKeyDictionary())  # blocks cached with the real hull
    monkeypatch.setattr(B, "contact_hull", flattened)
    monkeypatch.setattr(B, "_QHULL_FREE_S3", False)  # S3 by contact_hull for every finger
    monkeypatch.setattr(B, "_S3_MEMO", weakref.WeakKeyDictionary())  # S3 kept from the real hull
    pairs = [(index, thumb), designs[0], (thumb, index)]
    got = B.grasp_quality_batch(pairs)
    assert_same(pairs, got)
    assert got[0].degenerate == "thumb contact force set FFS ∩ cone has empty interior"
    assert got[2].degenerate == "index contact force set FFS ∩ cone has empty interior"
    assert got[1].degenerate is None


def test_qhull_failure_raises_like_grasp_quality(human_pair):
    """Where grasp_quality raises (Qhull on a hopelessly thin cone), the batch raises the same error."""
    with pytest.raises(Exception) as ref:
        grasp_quality(*human_pair, GraspModel.of(mu=1e-16))
    with pytest.raises(type(ref.value)):
        B.grasp_quality_batch([human_pair], GraspModel.of(mu=1e-16))


# ------------------------------------------------------------------ API and bad input

def test_empty_batch_and_export():
    assert B.grasp_quality_batch([]) == []
    assert B.grasp_quality_batch(iter([])) == []
    assert handgrasp.grasp_quality_batch is B.grasp_quality_batch
    assert "grasp_quality_batch" in handgrasp.__all__


def test_accepts_any_iterable_of_tuples_or_lists(human_pair):
    got = B.grasp_quality_batch(p for p in [list(human_pair), tuple(human_pair)])
    assert got[0].value == got[1].value == grasp_quality(*human_pair).value


@pytest.mark.parametrize("kw", [
    dict(mu=-0.1), dict(mu=math.nan), dict(mu="0.5"), dict(cone_sides=2), dict(cone_sides=8.0),
    dict(cone_sides=True), dict(cone="outer"), dict(ball_radius=0.0), dict(ball_radius=math.inf),
    dict(torsion_ratio=0.0), dict(torsion_ratio=math.nan),
])
def test_bad_settings_same_message_as_grasp_quality(human_pair, kw):
    (word,) = kw
    with pytest.raises(ParameterError, match=rf"^parameter '{word}' = .* is not allowed: expected "):
        GraspModel.of(**kw)  # a bad setting cannot make a grasp model for the batch
    # what is not a grasp model is refused with grasp_quality's message, even for an empty batch
    with pytest.raises(ParameterError) as ref:
        grasp_quality(*human_pair, kw)
    for pairs in ([human_pair], []):
        with pytest.raises(ParameterError, match=r"^grasp_model must be a handgrasp.GraspModel") as got:
            B.grasp_quality_batch(pairs, kw)
        assert str(got.value) == str(ref.value)


def test_no_method_argument(human_pair):
    with pytest.raises(TypeError):
        B.grasp_quality_batch([human_pair], method="reference")


def test_bad_elements_name_their_position(human_pair):
    index, thumb = human_pair
    cases = [
        ([human_pair, (index,)], r"^pairs\[1\] must be an \(index, thumb\) pair"),
        ([human_pair, human_pair, (index, thumb, thumb)], r"^pairs\[2\] must be an \(index, thumb\) pair"),
        ([index], r"^pairs\[0\] must be an \(index, thumb\) pair.*ForceSet"),
        ([human_pair, (index.A, thumb)], r"^pairs\[1\]: index must be a handgrasp.ForceSet, got ndarray"),
        ([(index, None)], r"^pairs\[0\]: thumb must be a handgrasp.ForceSet, got NoneType"),
        ([human_pair, "ab"], r"^pairs\[1\] must be an \(index, thumb\) pair"),
        ([human_pair, {index: thumb}], r"^pairs\[1\] must be an \(index, thumb\) pair"),
    ]
    for pairs, msg in cases:
        with pytest.raises(ParameterError, match=msg):
            B.grasp_quality_batch(pairs)
    for bad in (5, None, index, human_pair):  # not an iterable of pairs
        with pytest.raises(ParameterError, match=r"^pairs"):
            B.grasp_quality_batch(bad)


def test_a_batch_whose_fingers_all_go_to_qhull_has_no_candidate_rows(designs):
    """Every finger of a batch left to Qhull (too many candidate rows): none certified, no crash.

    Found in a band seed of the other template reading at the Fig. 2 posture: a step-2 iteration
    whose only moving finger had more candidate rows than the vectorised path takes.
    """
    pyr = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=8, cone="inscribed"))
    fs = designs[0][0]
    k = np.arange(4000) + 0.5
    z = 1 - 2 * k / 4000
    phi = np.pi * (1 + 5 ** 0.5) * k
    sphere = np.c_[np.sqrt(1 - z ** 2) * np.cos(phi), np.sqrt(1 - z ** 2) * np.sin(phi), z]
    dense = dataclasses.replace(fs, normals=sphere, offsets=np.full(4000, 0.5 * fs.miv))
    C, R = s3batch._candidate_rows([dense], np.asarray(pyr.generators, float))
    assert R.tolist() == [0]
    assert s3batch.contact_sets([dense, dense], pyr) == [None, None]
