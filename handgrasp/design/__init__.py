"""Hand-design files: a robot hand (or the human hand) described in YAML, validated and scored.

Paper nouns (IJRR sections 2.1-2.3): a **design** of the index-thumb pinch is, per finger, its
kinematics (link lengths, grasp posture), its **structure matrix** (tendon routing: which side of
which joint each tendon crosses) with the **joint diameters** and normalised **centres of rotation**
u that turn it into moment arms, its **maximal tendon tensions** F0 and its contact geometry; plus the
grasp settings (friction, torsion, friction pyramid, ball radius). It is scored by the paper's
**grasp quality** GQ = r_ball + CL and the fingers' **MIV**s, compared with the human **MIV floors**.

File format (YAML; every field is checked, unknown keys are errors)::

    kind: robot              # robot (default) or human
    name: my hand            # optional label (default: the file's stem)
    description: ...         # optional free text
    grasp:                   # optional; every key defaults to params/paper.yaml
      mu: 0.5                #   Coulomb friction, [0, 5]
      torsion_ratio: 7.0     #   linear / rotational friction, (0, 1e12] or .inf
      cone_sides: 8          #   facets of the friction pyramid, 3..512
      cone: inscribed        #   inscribed | circumscribed
      ball_radius: 0.03      #   m, (0.001, 1]
    index:                   # robot only; 4 joints: MCP ab-ad, MCP flex, PIP, DIP
      links_m: [0.0, 0.045, 0.025, 0.026]  # m, link after each joint (0: next axis at the same point)
      posture_deg: [0, -0.1, 44.9, 46.1]   # deg, inside the Shadow joint limits (IJRR Fig. 2)
      joint_diameters_mm: [10.9, 21.0, 9.25, 5.14]  # mm (IJRR Table 1 by default)
      signs:                               # one row per joint, proximal -> distal, one column per tendon
        - "+ - 0 0 0 0 0 0"                #   + flexion/abduction side, - extension/adduction, 0 not crossed
        - ...
      centres: [0, 0, 0, 0]                # u in [-1, 1] per joint (0 = centred)
      tensions_N: [95.5, ...]              # N, one per tendon, > 0
      contact_position: 0.973              # fraction of the distal link, (0, 1]
      contact_tilt_deg: 28.8               # deg, [-60, 60]
    thumb:                   # 5 joints: CMC ab-ad, CMC flex, MP ab-ad, MP flex, IP
      ...

Instead of ``signs`` (+ ``joint_diameters_mm`` + ``centres``) a finger may give ``moment_arms_mm``
directly: one row per joint of signed moment arms (mm; positive = flexion/abduction side, 0 = not
crossed). ``signs`` also accepts the compact study form ``"++---/0+-+-/..."`` (rows joined by ``/``)
or rows as lists of -1/0/+1. ``kind: human`` takes only ``name``, ``description`` and ``grasp``: the
hand is the cadaveric basis vectors of :mod:`handgrasp.human` (VC00 index, P04 thumb). Omitted
finger fields default to the paper's scenario (``params/paper.yaml``: posture, contact geometry), the
Shadow link lengths (:data:`handgrasp.kinematics.LINK_AFTER_JOINT`), IJRR Table 1 diameters and
centred joints; ``tensions_N`` and the structure (``signs`` or ``moment_arms_mm``) are required.

Every error is a :class:`~handgrasp.errors.DesignFileError` whose message names the file, the field
(for example ``index.tensions_N[3]``), the value and what is allowed. The routing must be admissible
(Lee & Tsai 1991, :func:`handgrasp.structure.is_admissible`) at the given joint centres.

One job per module, imports one way: :mod:`~handgrasp.design.format` (the types :class:`Design`,
:class:`FingerSpec`, the allowed keys and the fields' ranges) <- :mod:`~handgrasp.design.reading`
(:func:`load_design`, :func:`parse_design`) <- :mod:`~handgrasp.design.writing`
(:func:`from_finger_designs`, :func:`to_mapping`, :func:`dump_design`); :mod:`~handgrasp.design.format`
<- :mod:`~handgrasp.design.scoring` (:func:`forcesets`, :func:`evaluate`, :func:`describe_direction`)
<- :mod:`~handgrasp.design.tables` (:func:`plot_inputs`, :func:`design_tables`: what the figures and
the book page show). Every public name is re-exported here: ``handgrasp.design.load_design`` etc.
"""

from __future__ import annotations

from .format import FINGER_KEYS, KINDS, TOP_KEYS, Design, FingerSpec
from .reading import load_design, parse_design
from .scoring import WRENCH_LABELS, describe_direction, evaluate, forcesets
from .tables import design_tables, plot_inputs
from .writing import dump_design, from_finger_designs, to_mapping

__all__ = [
    "KINDS",
    "TOP_KEYS",
    "FINGER_KEYS",
    "WRENCH_LABELS",
    "FingerSpec",
    "Design",
    "load_design",
    "parse_design",
    "from_finger_designs",
    "to_mapping",
    "dump_design",
    "forcesets",
    "evaluate",
    "describe_direction",
    "plot_inputs",
    "design_tables",
]
