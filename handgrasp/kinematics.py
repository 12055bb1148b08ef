"""Kinematics of the robot fingers: Shadow-Hand index (4 DOF) and thumb (5 DOF).

Paper nouns (IJRR section 2.2, Fig. 2): the robotic **index** finger (MCP ad-abduction, MCP flexion,
PIP, DIP) and **thumb** (CMC ad-abduction, CMC flexion, MP ad-abduction, MP flexion, IP), with Shadow
Dexterous Hand link lengths, in the **grasp posture** around the 6 cm ball, and the translational
fingertip **Jacobian** ``J_v`` (3 x N) that maps joint velocities to fingertip velocity, so that
joint torques are ``tau = J_v^T f`` for a fingertip force ``f``.

Model (book § methods-frames; gaps G1/G2 of the assumptions chapter):

* Idealised serial chains with Shadow link lengths: index 45 / 25 / 26 mm, thumb 38 / 32 / 27.5 mm.
  Ad-abduction and flexion axes of a universal joint intersect (index MCP, thumb CMC and MP).
* Finger base frame: ``x0`` = distal direction of the straight finger, ``z0`` = palmar (the pad side),
  ``y0 = z0 x x0`` completes a right-handed frame. An "ab" joint rotates about the current palmar axis
  ``z``, a "flex" joint about the current ``-y`` axis, so that positive flexion turns the finger toward
  its pad. Angles are in **degrees** everywhere in the public API.
* Contact frame (the frame of every finger force set): ``x`` = palmar normal of the distal phalanx
  (the inward contact normal), ``z`` = proximal along the distal phalanx, ``y = z x x`` (right-handed;
  equals the distal phalanx's lateral axis). ``contact_position`` (fraction of the distal link from
  its joint; 1 = its end) and ``contact_tilt_deg`` (normal turned toward the tip about the lateral
  axis) place the contact on the distal link, per finger (gap G1 of the assumptions chapter).
* The grasp posture and contacts are **not printed** in the paper; it draws them (IJRR Fig. 2). The
  default is that drawing as read into ``data/fig2_posture.csv`` (``params/paper.yaml``): index ab 0,
  MCP -0.1, PIP 44.9, DIP 46.1 deg, contact at 0.973 of the distal link tilted 28.8 deg; thumb CMC ab
  45, CMC flex 0, MP ab 0, MP flex 10.3, IP 21.5 deg, contact 0.884 / 32.8 deg (the joints a projection
  cannot show keep the human cadaver values). ``params/cadaver.yaml`` is the human cadaver posture
  (VC00, P04) with contacts at the tips. The first joint's angle never changes ``J_v`` expressed in the
  contact frame (the whole chain rotates about that joint's own axis).
* Joint limits from the Shadow Dexterous Hand description (``sr_description`` hand xacro), mapped
  index (FFJ4, FFJ3, FFJ2, FFJ1) and thumb (THJ5, THJ4, THJ3, THJ2, THJ1).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from . import config
from .errors import ParameterError, PostureError
from .params import real_array
from .settings import ContactGeometry, resolve_contact

__all__ = [
    "FINGERS",
    "JOINT_NAMES",
    "JOINT_TYPES",
    "LINK_AFTER_JOINT",
    "JOINT_LIMITS",
    "DEFAULT_POSTURE",
    "MAX_CONDITION",
    "Chain",
    "check_posture",
    "check_links",
    "forward_kinematics",
    "contact_jacobian",
    "left_null_space",
    "PINCH_ROTATION",
    "grasp_placement",
]

FINGERS = config.FINGERS

#: Joint names, proximal -> distal; also the row order of every structure matrix.
JOINT_NAMES = {
    "index": ("MCP ab-ad", "MCP flex", "PIP", "DIP"),
    "thumb": ("CMC ab-ad", "CMC flex", "MP ab-ad", "MP flex", "IP"),
}
#: "ab" = rotation about the current palmar axis, "flex" = about the current -y axis.
JOINT_TYPES = {
    "index": ("ab", "flex", "flex", "flex"),
    "thumb": ("ab", "flex", "ab", "flex", "flex"),
}
#: Length (m) of the link following each joint (0 where the next axis passes through the same point).
LINK_AFTER_JOINT = {
    "index": (0.0, 0.045, 0.025, 0.026),
    "thumb": (0.0, 0.038, 0.0, 0.032, 0.0275),
}
#: Joint limits (deg), (low, high) per joint: Shadow FFJ4..FFJ1 and THJ5..THJ1.
JOINT_LIMITS = config.JOINT_LIMITS
#: Default grasp posture (deg): the paper scenario's (``params/paper.yaml``: as drawn in IJRR Fig. 2).
DEFAULT_POSTURE = {f: config.posture(f) for f in FINGERS}
#: Largest accepted condition number sigma_max / sigma_min of J_v. Beyond it the finger force set
#: becomes needle-like (forces of order 1e3 x the weakest direction) and the posture is called singular.
MAX_CONDITION = 1.0e3


def _finger(finger: str) -> str:
    if finger not in FINGERS:
        raise ParameterError(f"finger must be one of {FINGERS}, got {finger!r}")
    return finger


def check_posture(finger: str, posture: npt.ArrayLike | None = None) -> np.ndarray:
    """Validate a posture and return it as a float array (deg).

    Parameters
    ----------
    finger : {"index", "thumb"}
    posture : (N,) array_like of float or None
        Joint angles in degrees, proximal -> distal; ``None`` = :data:`DEFAULT_POSTURE`.

    Returns
    -------
    (N,) float array (deg)

    Raises
    ------
    ParameterError
        Wrong length or non-finite values.
    PostureError
        An angle outside :data:`JOINT_LIMITS` (the message names the joint and its range).
    """
    finger = _finger(finger)
    if posture is None:
        posture = DEFAULT_POSTURE[finger]
    q = real_array(f"{finger} posture", posture).reshape(-1)
    n = len(JOINT_NAMES[finger])
    if q.shape != (n,):
        raise ParameterError(f"{finger} posture must have {n} angles (deg) {JOINT_NAMES[finger]}, got {posture!r}")
    if not np.all(np.isfinite(q)):
        raise ParameterError(f"posture angles must be finite, got {posture!r}")
    for name, angle, (lo, hi) in zip(JOINT_NAMES[finger], q, JOINT_LIMITS[finger]):
        if not lo <= angle <= hi:
            raise PostureError(
                f"{finger} {name} angle {angle:g} deg is outside the joint limits [{lo:g}, {hi:g}] deg")
    return q


def check_links(finger: str, links: npt.ArrayLike | None = None) -> tuple[float, ...]:
    """Validate link lengths (m, one per joint, 0 where the next axis passes through the same point).

    ``None`` gives :data:`LINK_AFTER_JOINT`. The distal link (the last) must be longer than 0.

    Raises
    ------
    ParameterError
        Wrong count, a negative or non-finite length, or a zero distal link.
    """
    finger = _finger(finger)
    if links is None:
        return LINK_AFTER_JOINT[finger]
    n = len(JOINT_NAMES[finger])
    L = real_array(f"{finger} links", links).reshape(-1)
    if L.shape != (n,) or not np.all(np.isfinite(L)) or np.any(L < 0) or not L[-1] > 0:
        raise ParameterError(f"{finger} links must be {n} finite lengths >= 0 (m), one after each joint "
                             f"{JOINT_NAMES[finger]}, the distal one > 0; got {links!r}")
    return tuple(float(x) for x in L)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about unit ``axis`` by ``angle`` (rad), Rodrigues."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


_LOCAL_AXIS = {"ab": np.array([0.0, 0.0, 1.0]), "flex": np.array([0.0, -1.0, 0.0])}


@dataclass(frozen=True, eq=False)
class Chain:
    """Forward kinematics of one finger (finger base frame, m).

    Attributes
    ----------
    finger : str
    posture : (N,) array
        Joint angles (deg).
    joint_origins : (N, 3) array
        Point on each joint axis (m).
    joint_axes : (N, 3) array
        Unit joint axes (positive rotation = abduction / flexion).
    points : (P, 3) array
        Polyline base -> tip through the distinct joint centres (m), for drawing.
    tip : (3,) array
        Contact point (m).
    contact_frame : (3, 3) array
        Columns: contact x (palmar normal of the distal phalanx), y, z (proximal), base frame.
    """

    finger: str
    posture: np.ndarray
    joint_origins: np.ndarray
    joint_axes: np.ndarray
    points: np.ndarray
    tip: np.ndarray
    contact_frame: np.ndarray


def forward_kinematics(finger: str, posture: npt.ArrayLike | None = None, *, contact: ContactGeometry | None = None,
                       links: npt.ArrayLike | None = None) -> Chain:
    r"""Joint positions, axes, contact point and contact frame of a finger.

    Parameters
    ----------
    finger : {"index", "thumb"}
    posture : (N,) array_like or None
        Joint angles (deg), proximal -> distal; ``None`` = the default posture (the paper scenario's).
    contact : ContactGeometry or None
        The finger's contact geometry (:class:`handgrasp.settings.ContactGeometry`): where the
        contact lies along the distal link (``contact_position``, a fraction of its length from its
        joint, 1 = the end of the link) and how its normal is turned about the distal lateral axis
        (``contact_tilt_deg``, toward the tip for positive angles); ``None`` = the paper scenario's.
    links : (N,) array_like or None
        Link lengths (m); default :data:`LINK_AFTER_JOINT`.

    Returns
    -------
    Chain

    Notes
    -----
    With the distal link's palmar, lateral and distal unit vectors :math:`(n, l, d)`, the contact
    point is :math:`p = p_{\mathrm{end}} - (1 - s) L_N d` and the contact frame, for the tilt
    :math:`\theta`, is :math:`x = \cos\theta\, n + \sin\theta\, d`, :math:`y = l`,
    :math:`z = \sin\theta\, n - \cos\theta\, d` (right-handed; :math:`\theta = 0` gives
    :math:`z` proximal).
    """
    q = np.deg2rad(check_posture(finger, posture))
    c = resolve_contact(finger, contact)
    s, tilt = c.contact_position, c.contact_tilt_deg
    L = check_links(finger, links)
    Rm = np.eye(3)
    p = np.zeros(3)
    origins, axes, points = [], [], [p.copy()]
    for kind, angle, length in zip(JOINT_TYPES[finger], q, L):
        axis = Rm @ _LOCAL_AXIS[kind]
        origins.append(p.copy())
        axes.append(axis)
        Rm = Rm @ _rot(_LOCAL_AXIS[kind], angle)
        if length > 0.0:
            p = p + length * (Rm @ np.array([1.0, 0.0, 0.0]))
            points.append(p.copy())
    normal, lateral, distal = Rm[:, 2], Rm[:, 1], Rm[:, 0]
    tip = p - (1.0 - s) * L[-1] * distal
    th = np.deg2rad(tilt)
    frame = np.column_stack([np.cos(th) * normal + np.sin(th) * distal, lateral,
                             np.sin(th) * normal - np.cos(th) * distal])  # x = normal, y = lateral, z ~ proximal
    return Chain(finger, np.rad2deg(q), np.array(origins), np.array(axes), np.array(points), tip, frame)


@lru_cache(maxsize=256)
def _jacobian_cached(finger: str, posture_key: tuple[float, ...], max_condition: float,
                     contact: ContactGeometry, links: tuple[float, ...]) -> np.ndarray:
    # keyed by the (frozen, validated) contact itself: equal geometries share one entry
    chain = forward_kinematics(finger, np.array(posture_key), contact=contact, links=links)
    Jb = np.cross(chain.joint_axes, chain.tip - chain.joint_origins).T  # (3, N), base frame
    J = chain.contact_frame.T @ Jb
    s = np.linalg.svd(J, compute_uv=False)
    what = f"{finger} posture {tuple(float(a) for a in posture_key)} deg"
    if (contact.contact_position, contact.contact_tilt_deg) != (1.0, 0.0):
        what += (f" (contact at {contact.contact_position:g} of the distal link, "
                 f"normal tilted {contact.contact_tilt_deg:g} deg)")
    if s[-1] <= 1e-12 * max(s[0], 1e-300):
        raise PostureError(
            f"{what} is singular: J_v has rank < 3 (singular values {np.array2string(s, precision=4)} m)")
    cond = s[0] / s[-1]
    if cond > max_condition:
        raise PostureError(f"{what} is nearly singular: cond(J_v) = {cond:.3g} > {max_condition:g}")
    J.setflags(write=False)
    return J


def contact_jacobian(finger: str, posture: npt.ArrayLike | None = None, *, contact: ContactGeometry | None = None,
                     links: npt.ArrayLike | None = None, max_condition: float = MAX_CONDITION) -> np.ndarray:
    r"""Translational fingertip Jacobian ``J_v`` in the finger's contact frame.

    Parameters
    ----------
    finger : {"index", "thumb"}
    posture : (N,) array_like or None
        Joint angles (deg); ``None`` = :data:`DEFAULT_POSTURE`.
    contact, links
        The contact geometry and link lengths of :func:`forward_kinematics`.
    max_condition : float
        Largest accepted condition number (default :data:`MAX_CONDITION`).

    Returns
    -------
    (3, N) read-only array (m)
        Column i = contact-point velocity (contact frame) per unit angular velocity of joint i
        (rad/s). Cached per (finger, posture, contact, links).

    Raises
    ------
    PostureError
        Posture outside the joint limits, rank J_v < 3, or cond(J_v) > ``max_condition``.
    ParameterError
        A contact geometry or link length out of range.

    Notes
    -----
    With the joint axes :math:`\omega_i` and points :math:`o_i` on them, the contact point
    :math:`p` (all in the finger base frame) and the contact frame :math:`F = [x\ y\ z]` (columns,
    base frame),

    .. math::

        J_v = F^{\mathsf T} \big[ \omega_1 \times (p - o_1)\ \cdots\ \omega_N \times (p - o_N) \big]
        \in \mathbb{R}^{3 \times N},
        \qquad \dot p_{\mathrm{contact}} = J_v \dot q, \qquad \tau = J_v^{\mathsf T} f,

    accepted only if :math:`\sigma_3 > 10^{-12} \sigma_1` and
    :math:`\sigma_1 / \sigma_3 \le` ``max_condition`` (book § methods-frames).
    """
    q = check_posture(finger, posture)
    c = resolve_contact(finger, contact)
    return _jacobian_cached(finger, tuple(float(a) for a in q), float(max_condition), c, check_links(finger, links))


def left_null_space(J: npt.ArrayLike) -> np.ndarray:
    r"""Orthonormal basis ``N_l`` (N x (N-3)) of the left null space of ``J^T`` (i.e. ``J N_l = 0``).

    Parameters
    ----------
    J : (3, N) array

    Returns
    -------
    (N, N-3) array
        Joint-torque directions that no fingertip force can balance: the static-equilibrium
        compatibility conditions are ``N_l^T tau = 0``.

    Notes
    -----
    .. math::

        \operatorname{range} N_l = \ker J = \{ x \in \mathbb{R}^N : J x = 0 \}
        = (\operatorname{range} J^{\mathsf T})^{\perp}, \qquad N_l^{\mathsf T} N_l = I_{N-3},

    taken from the last :math:`N - 3` right singular vectors of :math:`J` (assumed rank 3).
    """
    J = np.asarray(J, dtype=float)
    _, _, Vt = np.linalg.svd(J)
    return Vt[3:].T.copy()


#: Contact frame -> object frame of each finger in the pinch (ball centre at the origin, index on top
#: at +Z, thumb at the bottom at -Z; both proximal axes toward +X so the fingers come from one palm).
PINCH_ROTATION = {
    "index": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    "thumb": np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
}


def grasp_placement(finger: str, posture: npt.ArrayLike | None = None, ball_radius: float | None = None, *,
                    contact: ContactGeometry | None = None, links: npt.ArrayLike | None = None) -> np.ndarray:
    """A finger's chain placed on the ball, for drawing (object frame, m).

    ``ball_radius`` (m) and ``contact`` (:class:`handgrasp.settings.ContactGeometry`): ``None`` = the
    paper scenario's (``params/paper.yaml``).

    The contact frame is put at the pinch contact (index ``(0, 0, +r)``, thumb ``(0, 0, -r)``) with its
    x axis (palmar normal) pointing at the ball centre. Only this contact geometry enters the grasp
    model; where the finger bases end up is a consequence of the assumed posture.

    Returns
    -------
    (P, 3) array
        Base -> tip polyline through the joint centres (m).
    """
    chain = forward_kinematics(finger, posture, contact=contact, links=links)
    Q = PINCH_ROTATION[finger]
    r = float(config.PAPER["ball_radius"]) if ball_radius is None else ball_radius
    at = np.array([0.0, 0.0, r if finger == "index" else -r])
    local = (chain.points - chain.tip) @ chain.contact_frame  # rows in contact coordinates
    return at + local @ Q.T
