"""Two-finger pinch geometry: contacts, frames, contact force/wrench sets and the grasp map.

Paper nouns (IJRR section 2.1; T-RO section II-A): a ball of radius r (6 cm diameter) pinched by the
**index** finger on top and the **thumb** at the bottom; each finger's **feasible object force set**
(FOFS, here ``S3 = FFS ∩ friction pyramid``); the **soft-finger contact** set
``S4 = {(f, m) : f in S3, |m| <= mu_rot (n . f)}`` with ``mu_rot = mu / torsion_ratio``; the
**object wrench set** ``W = G S4`` of each finger; the **grasp wrench set** ``GWS = W_index ⊕ W_thumb``.

Units: torques are scaled by ``lambda = 1 / r`` so that every wrench coordinate is in N; the
torsion m in contact coordinates is already scaled (physical torsion / r), and ``mu_rot`` is
dimensionless in that scaled space (``method.md`` section 2.6).

Contact coordinates of a finger: ``c = (f_x, f_y, f_z, m)`` with f in its contact frame
(x = inward normal, y, z = proximal). Frames (finger -> object): index x->-Z, y->+Y, z->+X at
``(0, 0, +r)``; thumb x->+Z, y->+Y, z->+X at ``(0, 0, -r)``. (The thumb map is a reflection; by the
invariances of ``method.md`` section 2.8 only "x = inward normal" matters.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection

from .forceset import ForceSet
from .friction import FrictionPyramid

__all__ = ["Contact", "pinch_contacts", "grasp_map", "contact_force_set", "contact_hull",
           "soft_contact_vertices", "NORMAL"]

#: The inward normal in every contact frame.
NORMAL = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class Contact:
    """A contact on the ball.

    Attributes
    ----------
    name : str
    position : (3,) array
        Contact point d in the object frame (m).
    normal : (3,) array
        Inward unit normal n in the object frame.
    rotation : (3, 3) array
        Contact frame -> object frame (columns: images of the contact x, y, z axes).
    """

    name: str
    position: np.ndarray
    normal: np.ndarray
    rotation: np.ndarray


def pinch_contacts(ball_radius=0.03):
    """Index and thumb contacts of the antipodal pinch.

    Parameters
    ----------
    ball_radius : float
        r (m).

    Returns
    -------
    (Contact, Contact)
        index, thumb.
    """
    r = float(ball_radius)
    ex, ey, ez = np.eye(3)
    index = Contact("index", r * ez, -ez, np.column_stack([-ez, ey, ex]))
    thumb = Contact("thumb", -r * ez, ez, np.column_stack([ez, ey, ex]))
    return index, thumb


def grasp_map(contact, ball_radius):
    """6 x 4 map from soft-contact coordinates (f, m) to the scaled object wrench.

    ``G (f, m) = (Q f, lambda d x (Q f) + m n)`` with ``lambda = 1 / ball_radius``.

    Parameters
    ----------
    contact : Contact
    ball_radius : float
        r (m), the torque scale length.

    Returns
    -------
    (6, 4) array
    """
    Q, d, n = contact.rotation, contact.position, contact.normal
    skew = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    G = np.zeros((6, 4))
    G[:3, :3] = Q
    G[3:, :3] = skew @ Q / ball_radius
    G[3:, 3] = n
    return G


def contact_force_set(ffs_normals, ffs_offsets, interior_point, pyramid: FrictionPyramid):
    """Vertices of ``S3 = FFS ∩ pyramid`` (the FOFS) in the contact frame.

    Parameters
    ----------
    ffs_normals : (K, 3) array
        Unit normals of an H-representation of the FFS (redundant rows allowed).
    ffs_offsets : (K,) array
    interior_point : (3,) array
        A point strictly inside both the FFS and the pyramid, e.g. ``delta * NORMAL`` with
        ``0 < delta < MIV`` (the pyramid apex, the origin, is a vertex of S3).
    pyramid : FrictionPyramid

    Returns
    -------
    (V, 3) array
        Deduplicated vertices (N); the apex (origin) is among them.
    """
    pyr_hs = np.hstack([pyramid.normals, np.zeros((len(pyramid.normals), 1))])
    return contact_hull(ffs_normals, ffs_offsets, interior_point, pyr_hs)[0]


def contact_hull(ffs_normals, ffs_offsets, interior_point, pyramid_halfspaces):
    """S3 = FFS ∩ pyramid: vertices and the boundary triangulation of their 3-D hull.

    Parameters
    ----------
    ffs_normals, ffs_offsets, interior_point :
        As in :func:`contact_force_set`.
    pyramid_halfspaces : (K, 4) array
        ``[pyramid.normals, 0]`` (Qhull halfspace rows ``a . f + 0 <= 0``).

    Returns
    -------
    vertices : (V, 3) array
        Deduplicated vertices (the same array :func:`contact_force_set` returns).
    triangles : (T, 3) int array
        Boundary triangles as indices into ``vertices``.
    normals : (T, 3) array
        Their unit outward normals.
    volume : float
        vol_3(S3).
    """
    hs = np.vstack([np.hstack([ffs_normals, -np.asarray(ffs_offsets)[:, None]]), pyramid_halfspaces])
    pts = HalfspaceIntersection(hs, np.asarray(interior_point, dtype=float)).intersections
    # Degenerate vertices (many planes through the apex) are reported once per dual facet; a 3-D
    # hull keeps one copy of each extreme point. Its triangulation is reused (indices remapped).
    hull = ConvexHull(pts)
    keep = hull.vertices
    idx = np.empty(len(pts), dtype=int)
    idx[keep] = np.arange(len(keep))
    return pts[keep], idx[hull.simplices], hull.equations[:, :3], float(hull.volume)


def soft_contact_vertices(s3_vertices, mu_rot):
    """Vertices of the soft-finger contact set S4 in contact coordinates (f, m).

    For fixed f the torsion fibre is ``[-mu_rot n.f, +mu_rot n.f]``, linear in f, so the vertices
    of S4 lie over vertices of S3: ``(v, +mu_rot n.v)`` and ``(v, -mu_rot n.v)``; the apex
    (``n.v = 0``) is kept once.

    Parameters
    ----------
    s3_vertices : (V, 3) array
        Contact-frame forces (N).
    mu_rot : float
        Scaled torsional coefficient, ``mu / torsion_ratio``.

    Returns
    -------
    (V', 4) array
    """
    v = np.asarray(s3_vertices, dtype=float)
    fn = v @ NORMAL
    scale = max(np.max(np.abs(v)), 1e-300)
    apex = np.abs(fn) <= 1e-12 * scale
    top = np.hstack([v, (mu_rot * fn)[:, None]])
    bot = np.hstack([v[~apex], (-mu_rot * fn[~apex])[:, None]])
    return np.vstack([top, bot])
