"""Linearised Coulomb friction cone (the friction pyramid) in a finger's contact frame.

Paper nouns: **friction cone** with coefficient mu (IJRR: mu = 0.5), linearised as the convex hull of
K vectors on the perimeter of the cone base plus the origin (T-RO section II-A-3: an *inscribed*
pyramid, K = 8). The **feasible object force set (FOFS)** of a finger is ``FFS ∩ pyramid``.

Convention (fixed here, in one place). Contact frame: x = inward contact normal n, z = proximal
(object +X for both fingers), y = ulnar. Edge generators point at angles ``theta_k = 2 pi k / K``
measured from +z towards +y, so one edge lies along the proximal axis; facet normals sit at
``theta_k + pi / K``. ``"inscribed"``: edges on the circle of radius mu (facets at mu cos(pi/K));
``"circumscribed"``: facets tangent to that circle (edges at radius mu / cos(pi/K)). For K
divisible by 4 this is also the phase of a generator along normalize(n x e_x) in the object frame
(book § methods-friction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .settings import GraspModel, resolve_model

__all__ = ["FrictionPyramid", "friction_pyramid", "CONE_KINDS"]

CONE_KINDS = ("inscribed", "circumscribed")
_N = np.array([1.0, 0.0, 0.0])   # inward normal (palmar axis x)
_T1 = np.array([0.0, 0.0, 1.0])  # proximal axis z: the first edge generator's tangential direction
_T2 = np.array([0.0, 1.0, 0.0])  # ulnar axis y


@dataclass(frozen=True, eq=False)
class FrictionPyramid:
    r"""A K-sided friction pyramid ``{f : normals @ f <= 0}`` in the contact frame.

    Attributes
    ----------
    mu : float
        Coulomb coefficient of the circle the pyramid approximates.
    cone_sides : int
        K.
    cone : str
        ``"inscribed"`` or ``"circumscribed"``.
    normals : (K, 3) array
        Unit outward facet normals (facet k between edges k and k+1).
    generators : (K, 3) array
        Edge directions, scaled to unit normal component (``generators[:, 0] == 1``).

    Notes
    -----
    The pyramid is the cone over its K edge generators :math:`e_k`, or equally the intersection of
    its K facet halfspaces (unit outward normals :math:`\nu_k`):

    .. math::

        P_K = \Big\{ \sum_{k=0}^{K-1} \lambda_k e_k : \lambda_k \ge 0 \Big\}
            = \{ f : \nu_k \cdot f \le 0,\ k = 0, \dots, K-1 \}.

    See :func:`friction_pyramid` for :math:`e_k` and :math:`\nu_k`.
    """

    mu: float
    cone_sides: int
    cone: str
    normals: np.ndarray
    generators: np.ndarray


def friction_pyramid(grasp_model: GraspModel | None = None) -> FrictionPyramid:
    r"""Linearised friction cone around the contact normal (contact-frame x axis).

    Parameters
    ----------
    grasp_model : GraspModel or None
        Its ``mu`` (``mu = 0`` gives the ray along the normal), ``cone_sides`` (K) and ``cone``
        (inscribed or circumscribed); ``None``: the paper scenario's.

    Returns
    -------
    FrictionPyramid

    Notes
    -----
    The Coulomb cone :math:`\{ f : \sqrt{f_y^2 + f_z^2} \le \mu f_x \}` is replaced by the K-sided
    pyramid with edges at the angles :math:`\theta_k = 2\pi k / K` (from +z towards +y) and facet
    normals at :math:`\theta_k + \pi / K`. With :math:`n = e_x` and
    :math:`t(\theta) = \cos\theta\, e_z + \sin\theta\, e_y`,

    .. math::

        e_k = n + \rho\, t(\theta_k), \qquad
        \nu_k \propto t(\theta_k + \pi/K) - \mu_e\, n, \qquad
        P_K = \{ f : \nu_k \cdot f \le 0 \ \forall k \},

    where the edge radius :math:`\rho` and the facet radius :math:`\mu_e` (the distance from the
    axis to a facet at unit normal force) are

    .. math::

        \text{inscribed:} \quad \rho = \mu, \ \mu_e = \mu \cos(\pi/K); \qquad
        \text{circumscribed:} \quad \rho = \mu / \cos(\pi/K), \ \mu_e = \mu

    (book § methods-friction).
    """
    g = resolve_model(grasp_model)
    mu, K, cone = g.mu, g.cone_sides, g.cone  # K: the pyramid's sides, the symbol of the formulas above
    half = np.pi / K
    theta = 2 * np.pi * np.arange(K) / K
    rho = mu if cone == "inscribed" else mu / np.cos(half)   # edge radius at unit normal force
    mu_e = mu * np.cos(half) if cone == "inscribed" else mu  # facet radius at unit normal force
    gen = _N + rho * (np.cos(theta)[:, None] * _T1 + np.sin(theta)[:, None] * _T2)
    phi = theta + half
    nrm = np.cos(phi)[:, None] * _T1 + np.sin(phi)[:, None] * _T2 - mu_e * _N
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    for a in (gen, nrm):
        a.setflags(write=False)
    return FrictionPyramid(float(mu), K, cone, nrm, gen)
