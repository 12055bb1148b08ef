"""Tests of the linearised friction cone (pyramid) and of FFS ∩ pyramid (the FOFS, S3)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from handgrasp.forceset import ForceSet
from handgrasp.friction import friction_pyramid
from handgrasp.grasp import NORMAL, contact_force_set, soft_contact_vertices
from handgrasp.settings import GraspModel


@pytest.mark.parametrize("K", [3, 4, 5, 8, 13, 64])
@pytest.mark.parametrize("kind", ["inscribed", "circumscribed"])
def test_generators_lie_on_facets(K, kind):
    """Every edge generator lies on exactly two facets, and inside all others."""
    p = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=K, cone=kind))
    assert (p.mu, p.cone_sides, p.cone) == (0.5, K, kind)
    vals = p.generators @ p.normals.T  # (K edges, K facets)
    on = np.abs(vals) < 1e-12
    assert (on.sum(axis=1) == 2).all()
    assert (vals[~on] < 0).all()
    assert np.allclose(np.linalg.norm(p.normals, axis=1), 1.0)
    assert np.allclose(p.generators[:, 0], 1.0)


@pytest.mark.parametrize("K", [3, 4, 8, 16])
def test_inscribed_and_circumscribed_radii(K):
    """Inscribed: edges on the circle |t| = mu; circumscribed: facets tangent to it."""
    mu = 0.7
    ins = friction_pyramid(GraspModel.of(mu=mu, cone_sides=K, cone="inscribed"))
    assert np.allclose(np.linalg.norm(ins.generators[:, 1:], axis=1), mu)
    cir = friction_pyramid(GraspModel.of(mu=mu, cone_sides=K, cone="circumscribed"))
    # distance from the axis to facet k at unit normal force = mu (tangency)
    a = cir.normals
    tang = a[:, 1:] / np.linalg.norm(a[:, 1:], axis=1, keepdims=True)
    # facet: a_t . t + a_n * 1 = 0 -> distance along tang = -a_n / |a_t|
    assert np.allclose(-a[:, 0] / np.linalg.norm(a[:, 1:], axis=1), mu)
    assert tang.shape == (K, 2)


def test_first_edge_along_proximal_axis():
    """Convention: one edge generator along the contact frame z (proximal, object +X)."""
    p = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=7))
    assert np.allclose(p.generators[0], [1.0, 0.0, 0.5])


def test_symmetric_pyramid_volume():
    """A big box cut by the pyramid and the plane f_x <= H is a pyramid of known volume.

    The FFS is the box [-1, H] x [-L, L]^2 with L > mu H / cos(pi/K), so S3 = {0 <= f_x <= H} ∩
    pyramid: volume H * base / 3, base = regular K-gon of circumradius mu H (inscribed) or of
    inradius mu H (circumscribed).
    """
    H, L, mu = 3.0, 10.0, 0.5
    A = np.hstack([np.diag([H, L, L]), -np.diag([1.0, L, L])])
    box = ForceSet.from_basis(A)
    for K in (3, 4, 6, 8, 32):
        for kind in ("inscribed", "circumscribed"):
            R = mu * H
            base = (K / 2 * R ** 2 * np.sin(2 * np.pi / K)) if kind == "inscribed" \
                else K * R ** 2 * np.tan(np.pi / K)
            s3 = contact_force_set(box.normals, box.offsets, 0.5 * box.miv * NORMAL,
                                   friction_pyramid(GraspModel.of(mu=mu, cone_sides=K, cone=kind)))
            assert ConvexHull(s3).volume == pytest.approx(H * base / 3, rel=1e-12)
            assert len(s3) == K + 1  # apex + K base corners
            assert np.isclose(np.linalg.norm(s3, axis=1).min(), 0.0)


def test_s4_vertices():
    s3 = np.array([[0.0, 0, 0], [2.0, 0.5, 0], [1.0, 0, -0.5]])
    s4 = soft_contact_vertices(s3, 0.1)
    assert s4.shape == (5, 4)  # apex once
    assert sorted(np.round(s4[:, 3], 12)) == [-0.2, -0.1, 0.0, 0.1, 0.2]


@pytest.mark.parametrize("mu,K,kind,word", [
    (-0.1, 8, "inscribed", "mu"), (np.nan, 8, "inscribed", "mu"), (np.inf, 8, "inscribed", "mu"),
    ("0.5", 8, "inscribed", "mu"), (0.5, 2, "inscribed", "cone_sides"),
    (0.5, 8.0, "inscribed", "cone_sides"), (0.5, True, "inscribed", "cone_sides"),
    (0.5, 8, "outer", "cone"),
])
def test_bad_input(mu, K, kind, word):
    with pytest.raises(ValueError, match=rf"^parameter '{word}' = .* is not allowed: expected "):
        friction_pyramid(GraspModel.of(mu=mu, cone_sides=K, cone=kind))
