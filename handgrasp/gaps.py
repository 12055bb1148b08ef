"""The gaps of the reproduction in words: the assumptions chapter's gap table.

What the paper leaves open (gaps G1-G15, :data:`GAPS`), the default used here, and how much it
matters, formatted from the results of :mod:`handgrasp.assumptions` (which computes them and
writes no prose).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from . import kinematics
from .assumptions import torsion_readings
from .settings import GraspModel, hand_geometry

__all__ = ["GAPS", "gap_table"]


def _posture_text() -> str:
    p, L, c = kinematics.DEFAULT_POSTURE, kinematics.LINK_AFTER_JOINT, hand_geometry()
    parts = []
    for f in kinematics.FINGERS:
        links = "/".join(f"{1000 * x:g}" for x in L[f] if x > 0)
        angles = ", ".join(f"{n} {a:g}°" for n, a in zip(kinematics.JOINT_NAMES[f], p[f]))
        position, tilt = c[f"{f}_contact"].contact_position, c[f"{f}_contact"].contact_tilt_deg
        parts.append(f"{f}: links {links} mm; {angles}; contact at {position:g} of the distal link from its joint, "
                     f"normal tilted {tilt:g}° toward the tip")
    return ("Read from IJRR Fig. 2, which draws the posture and the fingertip contacts without printing them "
            "(data/fig2_posture.csv): idealised chains with Shadow link lengths (" + "; ".join(parts)
            + "); the joints the drawing cannot show keep the human cadaver values. Release 0.2.0's reading, "
            "the cadaver postures with both contacts at the end of the distal link and normals perpendicular "
            "to it, is the preset params/cadaver.yaml")


def _torsion_text(settings: Mapping[str, Any]) -> str:
    r = torsion_readings(GraspModel.of(settings))
    return (f"mu_rot = mu/{settings['torsion_ratio']:g} in the scaled wrench space, i.e. a physical torsion "
            f"coefficient of {r['gamma_mm'].iloc[0]:.2f} mm")


#: The fifteen gaps: what the paper leaves open and the default used here.
#: ``effect`` is the qualitative statement of a gap that is not quantified; quantified gaps get
#: their effect from :func:`gap_table`.
GAPS: tuple[dict[str, Any], ...] = (
    {"gap": "G1", "open": "The robot's grasp posture and fingertip contacts: joint angles of the Shadow index and "
                          "thumb holding the ball and where each touches it, hence the Jacobians and the contact "
                          "normals", "default": None},
    {"gap": "G2", "open": "Which Shadow joint is which thumb joint, and the row order of R",
     "default": "Rows proximal to distal: index (MCP ab-ad, MCP flex, PIP, DIP); thumb (CMC ab-ad, CMC flex, "
                "MP ab-ad, MP flex, IP)",
     "effect": "Fixes the meaning of the templates; a convention with no free number"},
    {"gap": "G3", "open": "The N+2 and N+3 templates (index) and all thumb templates",
     "default": "Read from the drawn designs (IJRR Figs. 3, 6, 7, 9): every extra tendon ends just proximal of "
                "the last joint, the next a joint further proximal (preset 'figures'; the earlier reading "
                "'spread' is kept)"},
    {"gap": "G4", "open": "How 'a strictly positive null-space vector exists' is tested",
     "default": "A linear program; the SVD basis-vector test the text describes is an option"},
    {"gap": "G5", "open": "The 'intuitive' 2N design",
     "default": "Flexor tendons with zero ab-adduction moment arms (the paper's wording)"},
    {"gap": "G6", "open": "Units of the 'ratio 7' between linear and rotational friction", "default": None},
    {"gap": "G7", "open": "Linearisation of the friction cone", "default": None},
    {"gap": "G8", "open": "Whether the feasible object force sets were simplified (to about 12 vertices)",
     "default": "No simplification",
     "effect": "None for the reference numbers; simplification would only trade accuracy (the T-RO paper reports "
               "its size) for speed, which the exact fast method does not need. Not modelled"},
    {"gap": "G9", "open": "Unrounded means of the cadaveric data",
     "default": "The published tables as printed (two to three significant figures)"},
    {"gap": "G10", "open": "Details of the greedy searches: finger order, reflection formula, proposal shape, "
                           "random numbers",
     "default": "Index finger first, then the thumb; reflection x -> 2b - x until inside; isotropic Gaussian steps; "
                "steps that break an MIV floor are rejected; explicit seeds",
     "effect": "Changes individual chains, not the reported ranges; the convergence figure shows the spread over "
               "seeds"},
    {"gap": "G11", "open": "Whether the 4000 Monte Carlo designs were filtered by MIV",
     "default": "Not filtered; the fraction meeting both human MIVs is reported"},
    {"gap": "G12", "open": "Sign convention of a joint-centre shift",
     "default": "A positive shift enlarges the flexion (abduction) moment arms",
     "effect": "A convention; no effect on results"},
    {"gap": "G13", "open": "The exact routings and centres of the paper's optimised designs",
     "default": "Not recoverable: only drawings and tension bars are printed",
     "effect": "Optimised designs are compared by distribution and range, not one by one"},
    {"gap": "G14", "open": "Random seeds and the specific 4000 designs",
     "default": "Not published; this package's seeds are parameters",
     "effect": "Comparisons are statistical (quartiles, ranges)"},
    {"gap": "G15", "open": "Origin of the torques", "default": "The centre of the ball",
     "effect": "With lambda = 1/r and antipodal contacts, the grasp quality does not depend on the hand's "
               "global pose"},
)


def _lo_hi(x: Any, default: float) -> str:
    """``"3.90–4.10 N (default 4.00 N)"``; one value when every case prints the same ("7.36–7.36 N" reads as a typo)."""
    lo, hi = f"{float(np.min(x)):.2f}", f"{float(np.max(x)):.2f}"
    if lo == hi:
        return f"{lo} N in every case (the default included)"
    return f"{lo}–{hi} N (default {float(default):.2f} N)"


def gap_table(*, settings: Mapping[str, Any], posture: pd.DataFrame, ratio: pd.DataFrame,
              templates: pd.DataFrame, counts: pd.DataFrame, null_tests: pd.DataFrame,
              intuitive: Mapping[str, float], torsion: pd.DataFrame, cone: pd.DataFrame,
              rounding: Mapping[str, float], floors: pd.DataFrame,
              contact: pd.DataFrame | None = None) -> pd.DataFrame:
    """The chapter's gap table: what is open, the default, and how much it matters (computed).

    Every number in the ``how much it matters`` column is formatted from the arguments (outputs of
    the functions of :mod:`handgrasp.assumptions`); the qualitative gaps carry the statements of :data:`GAPS`.

    Returns
    -------
    DataFrame
        Columns ``#``, ``what the paper leaves open``, ``default used here``, ``how much it matters``.
    """
    s = dict(settings)
    pi = posture["intuitive_2n_gq"]
    pm = posture["median_all"]
    defaults = {
        "G1": _posture_text(),
        "G6": _torsion_text(s),
        "G7": f"{'Inscribed' if s['cone'] == 'inscribed' else 'Circumscribed'} pyramid with {s['cone_sides']} sides, "
              f"phase 0, height larger than any feasible normal force",
    }
    n = len(posture) - 1
    a = floors[floors["class"] == "all"].iloc[0]
    eff = {
        "G1": (f"Drawn (Fig. 2), not printed. With the default posture and contacts the paper-scale class "
               f"medians are {ratio['ratio'].min():.0%}–{ratio['ratio'].max():.0%} of the paper's. Over {n} "
               f"postures with flexion angles moved: random-design median {_lo_hi(pm, pm.iloc[0])}, intuitive "
               f"2N GQ {_lo_hi(pi, pi.iloc[0])}"
               + ("" if contact is None else
                  f". Over {len(contact) - 1} posture and contact variants (whole studies, release 0.2.0's "
                  f"cadaver reading among them): best optimised GQ "
                  f"{_lo_hi(contact['step2_max'], contact['step2_max'].iloc[0])}")
               + ". The calibration chapter fits the posture and contacts to the paper's pre-optimisation "
                 "numbers"),
        "G3": "; ".join(f"{finger} {cls} median GQ over {len(g)} termination vectors "
                        f"{_lo_hi(g['median_N'], g['median_N'].iloc[0])}"
                        for (finger, cls), g in templates.groupby(["finger", "class"], sort=False)),
        "G4": ("3-DOF admissible counts LP " + "/".join(str(int(x)) for x in counts["lp"]) + ", SVD "
               + "/".join(str(int(x)) for x in counts["svd"]) + ", published "
               + "/".join(str(int(x)) for x in counts["published"])
               + f"; random-design median {null_tests['median_all'].iloc[0]:.2f} N (LP) vs "
               f"{null_tests['median_all'].iloc[1]:.2f} N (SVD)"),
        "G5": (f"Intuitive 2N GQ {intuitive['ijrr']:.2f} N (IJRR wording) vs {intuitive['asb12']:.2f} N (ASB12 "
               f"matrix): {intuitive['ijrr'] - intuitive['asb12']:+.2f} N"),
        "G6": ("Human GQ " + ", ".join(f"{g:.1f}" for g in torsion["grasp_quality_N"])
               + " N for the readings torsion_ratio = " + ", ".join(f"{t:g}" for t in torsion["torsion_ratio"])
               + " (default first)"),
        "G7": ("Human GQ " + "; ".join(f"{k} {c}: {g:.2f} N" for k, c, g in
                                       zip(cone["cone_sides"], cone["cone"], cone["grasp_quality_N"]))
               + ". Pyramid phase not varied (no engine option)"),
        "G9": (f"Human GQ SD {rounding['gq_sd']:.2f} N over {int(rounding['n_draws'])} perturbed data sets "
               f"(95 % within {rounding['gq_lo']:.2f}–{rounding['gq_hi']:.2f} N)"),
        "G11": (f"{a['floors_met']:.1%} of the {a['n']} designs meet both floors; overall median "
                f"{a['median_all_N']:.2f} N, {a['median_floors_met_N']:.2f} N if only those were kept"),
    }
    rows = []
    for g in GAPS:
        rows.append({"#": g["gap"], "what the paper leaves open": g["open"],
                     "default used here": g["default"] if g["default"] is not None else defaults[g["gap"]],
                     "how much it matters": eff.get(g["gap"], g.get("effect", ""))})
    return pd.DataFrame(rows)
