"""Linearised Coulomb friction cone (the friction pyramid) in a finger's contact frame.

Paper nouns: **friction cone** with coefficient mu (IJRR: mu = 0.5), linearised as the convex hull of
K vectors on the perimeter of the cone base plus the origin (T-RO section II-A-3: an *inscribed*
pyramid, K = 8). The **feasible object force set (FOFS)** of a finger is ``FFS ∩ pyramid``.

Convention (fixed here, in one place). Contact frame: x = inward contact normal n, z = proximal
(object +X for both fingers), y = ulnar. Edge generators point at angles ``theta_k = 2 pi k / K``
measured from +z towards +y, so one edge lies along the proximal axis; facet normals sit at
``theta_k + pi / K``. ``"inscribed"``: edges on the circle of radius mu (facets at mu cos(pi/K));
``"circumscribed"``: facets tangent to that circle (edges at radius mu / cos(pi/K)). For K
divisible by 4 this is the phase of ``method.md`` section 2.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

__all__ = ["FrictionPyramid", "friction_pyramid", "CONE_KINDS"]

CONE_KINDS = ("inscribed", "circumscribed")

_N = np.array([1.0, 0.0, 0.0])   # inward normal (palmar axis x)
_T1 = np.array([0.0, 0.0, 1.0])  # proximal axis z: the first edge generator's tangential direction
_T2 = np.array([0.0, 1.0, 0.0])  # ulnar axis y


@dataclass(frozen=True, eq=False)
class FrictionPyramid:
    """A K-sided friction pyramid ``{f : normals @ f <= 0}`` in the contact frame.

    Attributes
    ----------
    mu : float
        Coulomb coefficient of the circle the pyramid approximates.
    sides : int
        K.
    kind : str
        ``"inscribed"`` or ``"circumscribed"``.
    normals : (K, 3) array
        Unit outward facet normals (facet k between edges k and k+1).
    generators : (K, 3) array
        Edge directions, scaled to unit normal component (``generators[:, 0] == 1``).
    """

    mu: float
    sides: int
    kind: str
    normals: np.ndarray
    generators: np.ndarray


def friction_pyramid(mu=0.5, sides=8, kind="inscribed"):
    """Linearised friction cone around the contact normal (contact-frame x axis).

    Parameters
    ----------
    mu : float
        Coulomb friction coefficient, >= 0. ``mu = 0`` gives the ray along the normal.
    sides : int
        Number of facets K >= 3.
    kind : {"inscribed", "circumscribed"}

    Returns
    -------
    FrictionPyramid
    """
    if (isinstance(mu, bool) or not isinstance(mu, (int, float, np.integer, np.floating))
            or not np.isfinite(mu) or mu < 0):
        raise ParameterError(f"mu must be a finite number >= 0, got {mu!r}")
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or sides < 3:
        raise ParameterError(f"cone_sides must be an integer >= 3, got {sides!r}")
    if kind not in CONE_KINDS:
        raise ParameterError(f"cone must be one of {CONE_KINDS}, got {kind!r}")
    K = int(sides)
    half = np.pi / K
    theta = 2 * np.pi * np.arange(K) / K
    rho = mu if kind == "inscribed" else mu / np.cos(half)   # edge radius at unit normal force
    mu_e = mu * np.cos(half) if kind == "inscribed" else mu  # facet radius at unit normal force
    gen = _N + rho * (np.cos(theta)[:, None] * _T1 + np.sin(theta)[:, None] * _T2)
    phi = theta + half
    nrm = np.cos(phi)[:, None] * _T1 + np.sin(phi)[:, None] * _T2 - mu_e * _N
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    for a in (gen, nrm):
        a.setflags(write=False)
    return FrictionPyramid(float(mu), K, kind, nrm, gen)
