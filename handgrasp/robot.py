"""Robotic finger designs: structure matrix + centres + tensions -> finger force set -> hand quality.

Paper nouns (IJRR sections 2.2-2.3, 3.1): a **design** of a tendon-driven robotic finger is its
structure (sign) matrix, its joints' normalised **centres of rotation** u and its **maximal tendon
tensions** F0; its **finger force set** (FFS) and **MIV**; the **grasp quality** GQ of the index-thumb
pinch; the **intuitive 2N design** (2N tendons that each control only flexion-extension or only
ad-abduction, symmetric moment arms, equal tensions).

The FFS of a robotic finger (book § methods-ffs, the "strong sense", zero fingertip torque)::

    FFS = { (J_v^T)^+ R F0 a  :  N_l^T R F0 a = 0,  0 <= a <= 1 }

built as ``ForceSet.from_basis(A=(J_v^T)^+ R F0, C=N_l^T R F0)`` with R in m, F0 in N and J_v in m, so
forces are in N in the finger's contact frame (:mod:`handgrasp.kinematics`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from . import config, human, kinematics, structure
from .errors import ParameterError
from .forceset import ForceSet, forcesets_from_basis
from .params import real_array
from .quality import GraspQuality, grasp_quality
from .settings import ContactGeometry, GraspModel, resolve_contact

__all__ = [
    "FINGERS",
    "N_JOINTS",
    "MIV_FLOOR",
    "TENSION_SUM",
    "INTUITIVE_VARIANTS",
    "FingerDesign",
    "joint_diameters",
    "moment_arm_matrix",
    "arms_forceset",
    "finger_jacobian",
    "finger_forceset",
    "finger_forcesets",
    "hand_quality",
    "intuitive_2n",
    "note_admissible",
]

FINGERS = kinematics.FINGERS
N_JOINTS = config.N_JOINTS
#: Human MIVs (N), IJRR section 2.2: the floors every optimised design must meet (paper scenario).
MIV_FLOOR = config.MIV_FLOOR
#: Sum of the maximal tendon tensions (N), IJRR section 2.2 (the human muscles' sums; paper scenario).
TENSION_SUM = config.TENSION_SUM
#: Intuitive 2N variants: "ijrr" = IJRR wording (flexion tendons do not cross ab-ad joints),
#: "asb12" = the naive ASB-2012 matrix (every flexion tendon also crosses the ab-ad joints, +/-1).
INTUITIVE_VARIANTS = ("ijrr", "asb12")

moment_arm_matrix = structure.moment_arm_matrix


def joint_diameters(finger: str) -> np.ndarray:
    """IJRR Table 1 joint diameters (mm) of a finger, (N,) read-only array (from :mod:`handgrasp.human`)."""
    if finger not in FINGERS:
        raise ParameterError(f"finger must be one of {FINGERS}, got {finger!r}")
    return _table1()[finger]


@lru_cache(maxsize=1)
def _table1() -> dict[str, np.ndarray]:
    # handgrasp.human reads and checks data/paper_table1.csv; read it once per process.
    out: dict[str, np.ndarray] = {}
    for f, d in human.table1_diameters().items():
        a = np.array(d, dtype=float)
        a.setflags(write=False)
        out[f] = a
    return out


@lru_cache(maxsize=4096)
def _sign_admissible(finger: str, shape: tuple[int, ...], raw: bytes) -> bool:
    if (shape, raw) in _KNOWN_ADMISSIBLE:
        return True
    S = np.frombuffer(raw, dtype=np.int64).reshape(shape)
    return structure.is_admissible(S)


#: Sign patterns already found admissible by ``structure.is_admissible_batch`` (default "lp" test)
#: elsewhere in this process, e.g. by the Monte Carlo's rejection sampler, so that constructing their
#: FingerDesign does not repeat the same (deterministic) test. Bounded; cleared when full.
_KNOWN_ADMISSIBLE: set[tuple[tuple[int, ...], bytes]] = set()
_KNOWN_ADMISSIBLE_MAX = 200_000


def note_admissible(signs: npt.ArrayLike) -> None:
    """Record a sign matrix that ``structure.is_admissible_batch(..., null_test="lp")`` accepted."""
    S = np.ascontiguousarray(signs, dtype=np.int64)
    if len(_KNOWN_ADMISSIBLE) >= _KNOWN_ADMISSIBLE_MAX:
        _KNOWN_ADMISSIBLE.clear()
    _KNOWN_ADMISSIBLE.add((S.shape, S.tobytes()))


@dataclass(frozen=True, eq=False)
class FingerDesign:
    """One robotic finger design (immutable; arrays are read-only copies).

    Parameters
    ----------
    finger : {"index", "thumb"}
    signs : (N, m) int array of -1/0/+1
        Structure (sign) matrix, rows proximal -> distal (:data:`handgrasp.kinematics.JOINT_NAMES`).
        Must be admissible (Lee & Tsai) as a sign pattern: otherwise :class:`InadmissibleError`.
    centres : (N,) array
        Normalised centres of rotation u in [-1, 1] (0 = centred joint).
    tensions : (m,) array
        Maximal tendon tensions F0 (N), finite and > 0 (any split; the paper keeps the sum fixed).

    Notes
    -----
    Admissibility is checked on the sign pattern (equivalently R at u = 0: R = diag(D/2) signs).
    Shifting the centres changes the two sides' arms unequally and can, in principle, destroy the
    positive null vector; such an R gives a force set with the origin on its boundary, reported by
    :func:`finger_forceset` as ``ForceSet.degenerate`` (MIV 0), never silently.
    """

    finger: str
    signs: np.ndarray
    centres: np.ndarray
    tensions: np.ndarray

    def __post_init__(self) -> None:
        if self.finger not in FINGERS:
            raise ParameterError(f"finger must be one of {FINGERS}, got {self.finger!r}")
        n = N_JOINTS[self.finger]
        S = real_array(f"{self.finger} signs", self.signs)
        if S.ndim != 2 or S.shape[0] != n or S.shape[1] < n + 1:
            raise ParameterError(
                f"{self.finger} signs must have shape ({n}, m) with m >= {n + 1}, got {np.shape(self.signs)}")
        if not structure.all_in(S, (-1, 0, 1)):
            raise ParameterError(f"signs entries must be -1, 0 or +1, got {S!r}")
        S = S.astype(np.int64)
        m = S.shape[1]
        u = real_array(f"{self.finger} centres", self.centres).reshape(-1)
        if u.shape != (n,) or not np.all(np.isfinite(u)) or np.any(np.abs(u) > 1.0):
            raise ParameterError(f"{self.finger} centres must be {n} values in [-1, 1], got {self.centres!r}")
        F = real_array(f"{self.finger} tensions", self.tensions).reshape(-1)
        if F.shape != (m,) or not np.all(np.isfinite(F)) or np.any(F <= 0):
            raise ParameterError(f"tensions must be {m} finite values > 0 (N), got {self.tensions!r}")
        if not _sign_admissible(self.finger, S.shape, S.tobytes()):
            structure.check_admissible(S, what=f"{self.finger} sign matrix {structure.signs_to_string(S)}")
        for name, arr in (("signs", S), ("centres", u), ("tensions", F)):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_tendons(self) -> int:
        """int: number of tendons m."""
        return self.signs.shape[1]

    @classmethod
    def equal_tensions(cls, finger: str, signs: npt.ArrayLike, centres: npt.ArrayLike | None = None,
                       total: float | None = None) -> FingerDesign:
        """Design with equal maximal tensions ``total / m`` (default :data:`TENSION_SUM`) and u = 0."""
        if finger not in FINGERS:
            raise ParameterError(f"finger must be one of {FINGERS}, got {finger!r}")
        m = np.shape(signs)[1] if np.ndim(signs) == 2 else 0
        total = TENSION_SUM[finger] if total is None else float(total)
        if centres is None:
            centres = np.zeros(N_JOINTS[finger])
        # cast: typing only. The fields are typed as what __post_init__ stores (read-only arrays);
        # the generated __init__ accepts any array_like, which __post_init__ converts and checks.
        return cls(finger, cast(np.ndarray, signs), cast(np.ndarray, centres), np.full(m, total / max(m, 1)))

    def replace(self, **changes: Any) -> FingerDesign:
        """A copy with some fields changed (validated again).

        Changing only ``centres`` and/or ``tensions`` (a chain's proposal) validates just those:
        the routing, already checked, is shared.
        """
        if changes and set(changes) <= {"centres", "tensions"}:
            n, m = self.signs.shape
            new = object.__new__(FingerDesign)
            for name, arr in (("finger", self.finger), ("signs", self.signs)):
                object.__setattr__(new, name, arr)
            u = real_array(f"{self.finger} centres", changes.get("centres", self.centres)).reshape(-1)
            if u.shape != (n,) or not np.all(np.isfinite(u)) or np.any(np.abs(u) > 1.0):
                raise ParameterError(f"{self.finger} centres must be {n} values in [-1, 1], got {changes['centres']!r}")
            F = real_array(f"{self.finger} tensions", changes.get("tensions", self.tensions)).reshape(-1)
            if F.shape != (m,) or not np.all(np.isfinite(F)) or np.any(F <= 0):
                raise ParameterError(f"tensions must be {m} finite values > 0 (N), got {changes['tensions']!r}")
            for name, arr in (("centres", u), ("tensions", F)):
                arr.setflags(write=False)  # real_array returned a fresh copy
                object.__setattr__(new, name, arr)
            return new
        kw: dict[str, Any] = dict(finger=self.finger, signs=self.signs, centres=self.centres, tensions=self.tensions)
        kw.update(changes)
        return FingerDesign(**kw)

    def moment_arms(self, diameters_mm: npt.ArrayLike | None = None) -> np.ndarray:
        """R (N, m) in m for this design (Table 1 diameters unless given)."""
        D = joint_diameters(self.finger) if diameters_mm is None else diameters_mm
        return moment_arm_matrix(self.signs, D, self.centres)


@lru_cache(maxsize=256)
def _jacobian_parts(finger: str, posture_key: tuple[float, ...] | None, contact: ContactGeometry,
                    links: tuple[float, ...] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    J = kinematics.contact_jacobian(finger, None if posture_key is None else np.array(posture_key),
                                    contact=contact, links=links)
    P = np.linalg.pinv(J.T)  # (3, N): (J_v^T)^+
    Nl = kinematics.left_null_space(J)  # (N, N-3)
    for a in (P, Nl):
        a.setflags(write=False)
    return J, P, Nl


def finger_jacobian(finger: str, posture: npt.ArrayLike | None = None, *, contact: ContactGeometry | None = None,
                    links: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(J_v, (J_v^T)^+, N_l)`` of a finger at a posture (deg), contact geometry and link lengths (m), cached.

    ``links`` = None keeps the Shadow link lengths (:data:`handgrasp.kinematics.LINK_AFTER_JOINT`);
    ``contact`` = None the paper scenario's contact geometry.
    """
    key = None if posture is None else tuple(float(a) for a in kinematics.check_posture(finger, posture))
    # None stays None in the cache key, so the default path is exactly the one without links
    links_key = None if links is None else kinematics.check_links(finger, links)
    return _jacobian_parts(finger, key, resolve_contact(finger, contact), links_key)


def finger_forceset(design: FingerDesign, *, posture: npt.ArrayLike | None = None,
                    diameters_mm: npt.ArrayLike | None = None, contact: ContactGeometry | None = None,
                    links: npt.ArrayLike | None = None) -> ForceSet:
    r"""Finger force set of a robotic finger design.

    Parameters
    ----------
    design : FingerDesign
    posture : (N,) array_like or None
        Joint angles (deg); default :data:`handgrasp.kinematics.DEFAULT_POSTURE`.
    diameters_mm : (N,) array_like or None
        Joint diameters (mm); default IJRR Table 1.
    contact : ContactGeometry or None
        The finger's contact geometry (:func:`handgrasp.kinematics.forward_kinematics`); ``None`` =
        the paper scenario's.
    links : (N,) array_like or None
        Link lengths (m), one after each joint; default the Shadow lengths
        (:data:`handgrasp.kinematics.LINK_AFTER_JOINT`).

    Returns
    -------
    ForceSet
        ``{(J_v^T)^+ R F0 a : N_l^T R F0 a = 0, 0 <= a <= 1}`` in the contact frame (N).

    Raises
    ------
    PostureError
        Posture outside the joint limits or singular.

    Notes
    -----
    With the contact Jacobian :math:`J_v` (3 x N), an orthonormal basis :math:`N_l` of
    :math:`\ker J_v` (:func:`handgrasp.kinematics.left_null_space`), the moment-arm matrix
    :math:`R` (N x m, m) and :math:`F_0 = \operatorname{diag}(\text{tensions})` (N),

    .. math::

        \mathrm{FFS} = \{ (J_v^{\mathsf T})^{+} R F_0 a :\ N_l^{\mathsf T} R F_0 a = 0,\
                          0 \le a \le 1 \},

    i.e. :meth:`handgrasp.forceset.ForceSet.from_basis` with :math:`A = (J_v^{\mathsf T})^{+} R F_0`
    and :math:`C = N_l^{\mathsf T} R F_0`: the joint torques :math:`\tau = R F_0 a` must be
    balanced by a fingertip force alone, :math:`\tau = J_v^{\mathsf T} f` (book § methods-ffs).
    """
    if not isinstance(design, FingerDesign):
        raise ParameterError(f"design must be a FingerDesign, got {type(design).__name__}")
    return arms_forceset(design.finger, design.moment_arms(diameters_mm), design.tensions, posture=posture,
                         contact=contact, links=links)


def arms_forceset(finger: str, moment_arms: npt.ArrayLike, tensions: npt.ArrayLike, *,
                  posture: npt.ArrayLike | None = None, contact: ContactGeometry | None = None,
                  links: npt.ArrayLike | None = None) -> ForceSet:
    """The finger force set of given moment arms and maximal tensions: :func:`finger_forceset` after R.

    For a finger whose moment-arm matrix R (N x m, m) is known directly (a design file with
    ``moment_arms_mm``) rather than built from signs, diameters and centres; ``posture``,
    ``contact`` and ``links`` as in :func:`finger_forceset`, ``tensions`` (m,) in N.
    """
    _, P, Nl = finger_jacobian(finger, posture, contact=contact, links=links)
    RF = np.asarray(moment_arms, float) * np.asarray(tensions, float)[None, :]  # (N, m), N m per unit activation
    return ForceSet.from_basis(P @ RF, Nl.T @ RF)


def finger_forcesets(designs: Sequence[FingerDesign], *, posture: npt.ArrayLike | None = None,
                     diameters_mm: npt.ArrayLike | None = None, contact: ContactGeometry | None = None,
                     links: npt.ArrayLike | None = None) -> list[ForceSet]:
    """Finger force sets of many designs of one finger in one posture, each equal to :func:`finger_forceset`.

    Parameters
    ----------
    designs : sequence of FingerDesign
        Designs of the same finger (any routings and tendon counts).
    posture, diameters_mm, contact, links
        Shared by every design, as in :func:`finger_forceset`.

    Returns
    -------
    list of ForceSet
        In input order, bit for bit the results of :func:`finger_forceset`
        (:func:`handgrasp.forceset.forcesets_from_basis`).

    Raises
    ------
    ParameterError
        A design that is not a FingerDesign, or designs of different fingers.
    PostureError
        Posture outside the joint limits or singular.
    """
    if not designs:
        return []
    for k, d in enumerate(designs):
        if not isinstance(d, FingerDesign):
            raise ParameterError(f"designs[{k}] must be a FingerDesign, got {type(d).__name__}")
    finger = designs[0].finger
    if any(d.finger != finger for d in designs):
        raise ParameterError(f"designs must all be of one finger, got {sorted({d.finger for d in designs})}")
    _, P, Nl = finger_jacobian(finger, posture, contact=contact, links=links)
    D = joint_diameters(finger) if diameters_mm is None else diameters_mm
    As: list[np.ndarray | None] = [None] * len(designs)
    Cs: list[np.ndarray | None] = [None] * len(designs)
    by_m: dict[int, list[int]] = {}
    for k, d in enumerate(designs):
        by_m.setdefault(d.n_tendons, []).append(k)
    for idx in by_m.values():
        R = structure.moment_arm_matrices(np.stack([designs[k].signs for k in idx]), D,
                                          np.stack([designs[k].centres for k in idx]))  # (B, N, m)
        F = np.stack([designs[k].tensions for k in idx])  # (B, m)
        RF = R * F[:, None, :]  # (B, N, m), N m per unit activation
        for k, A, C in zip(idx, P @ RF, Nl.T @ RF):
            As[k], Cs[k] = A, C
    return forcesets_from_basis(cast("list[np.ndarray]", As), Cs)


def hand_quality(index_design: FingerDesign, thumb_design: FingerDesign, *,
                 index_posture: npt.ArrayLike | None = None, thumb_posture: npt.ArrayLike | None = None,
                 index_contact: ContactGeometry | None = None, thumb_contact: ContactGeometry | None = None,
                 index_links: npt.ArrayLike | None = None, thumb_links: npt.ArrayLike | None = None,
                 grasp_model: GraspModel | None = None, method: str = "fast") -> tuple[GraspQuality, float, float]:
    """Grasp quality of the index-thumb pinch of two robotic finger designs.

    Parameters
    ----------
    index_design, thumb_design : FingerDesign
    index_posture, thumb_posture : array_like or None
        Joint angles (deg); defaults are the paper scenario's (the posture IJRR Fig. 2 draws).
    index_contact, thumb_contact : ContactGeometry or None
        Contact geometry of each finger (:func:`finger_forceset`); ``None`` = the paper scenario's.
        Together with the postures, :func:`handgrasp.settings.hand_geometry` gives them from a scenario.
    index_links, thumb_links : array_like or None
        Link lengths (m) of each finger (:func:`finger_forceset`); defaults are the Shadow lengths.
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).
    method : {"fast", "reference"}
        As in :func:`handgrasp.grasp_quality`.

    Returns
    -------
    (GraspQuality, float, float)
        The grasp quality and the index and thumb MIVs (N).
    """
    for name, d, f in (("index_design", index_design, "index"), ("thumb_design", thumb_design, "thumb")):
        if not isinstance(d, FingerDesign) or d.finger != f:
            raise ParameterError(f"{name} must be a FingerDesign of the {f}, got {d!r}")
    fi = finger_forceset(index_design, posture=index_posture, links=index_links, contact=index_contact)
    ft = finger_forceset(thumb_design, posture=thumb_posture, links=thumb_links, contact=thumb_contact)
    return grasp_quality(fi, ft, grasp_model, method=method), fi.miv, ft.miv


def intuitive_2n(finger: str, variant: str = "ijrr", total: float | None = None) -> FingerDesign:
    """The intuitive 2N design of a finger (IJRR section 3; book § methods-templates).

    Tendon pair k (columns 2k, 2k+1: +, -) terminates on joint k.

    * ``"ijrr"`` (default, IJRR wording): ab-ad pairs cross only ab-ad joints, flexion pairs only
      flexion joints (index ab row ``[+ - 0 0 0 0 0 0]``).
    * ``"asb12"``: the naive ASB-2012 matrix, every pair crosses every joint up to its own (+, -).

    Moment arms symmetric (u = 0) and equal tensions ``total / 2N`` (default :data:`TENSION_SUM`).

    Returns
    -------
    FingerDesign
    """
    if finger not in FINGERS:
        raise ParameterError(f"finger must be one of {FINGERS}, got {finger!r}")
    if variant not in INTUITIVE_VARIANTS:
        raise ParameterError(f"variant must be one of {INTUITIVE_VARIANTS}, got {variant!r}")
    n = N_JOINTS[finger]
    kinds = kinematics.JOINT_TYPES[finger]
    S = np.zeros((n, 2 * n), dtype=int)
    for k in range(n):
        for i in range(k + 1):
            if variant == "asb12" or (kinds[i] == "ab") == (kinds[k] == "ab"):
                S[i, 2 * k], S[i, 2 * k + 1] = 1, -1
    return FingerDesign.equal_tensions(finger, S, total=total)
