"""The original Monte Carlo over structure matrices (IJRR section 2.3.1, Fig. 3, Fig. 6 left).

For each design class (N+1, N+2, N+3, 2N) draw ``n_per_class`` hand designs. A hand design is an
admissible index sign matrix and an admissible thumb sign matrix of the same class, each obtained by
filling the class template with random +-1 and redrawing until admissible, with centred joints
(u = 0) and equal maximal tensions (764/m N, 478/m N). Each design's finger MIVs and hand grasp
quality are computed. The MIV floors are *reported*, not imposed (``method.md`` G11).

Reproducibility: design k of class c uses its own stream
``SeedSequence(seed, spawn_key=(c, k))`` (= ``SeedSequence(seed).spawn(4)[c].spawn(K)[k]`` for any
K > k), where c is the class's position in :data:`handgrasp.structure.CLASSES`; the index and the
thumb take the two children of that stream. A design therefore does not depend on the other
designs, on ``n_per_class``, on the classes requested, on their order or on the number of workers.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pandas as pd

from . import robot, structure
from .errors import ParameterError
from .executor import map_ordered
from .params import Choice, Int, Real

__all__ = [
    "MONTE_CARLO_SPEC",
    "MONTE_CARLO_DEFAULTS",
    "MODEL_KEYS",
    "COLUMNS",
    "draw_admissible",
    "design_streams",
    "run_monte_carlo",
    "signs_from_string",
    "paper_fig6",
    "admissibility_trace",
]

signs_from_string = structure.signs_from_string

#: Defaults of the paper-scale run (IJRR: 1000 designs per class) and of the grasp model.
MONTE_CARLO_DEFAULTS = {
    "n_per_class": 1000,
    "seed": 2013,
    "mu": 0.5,
    "torsion_ratio": 7.0,
    "cone_sides": 8,
    "cone": "inscribed",
    "ball_radius": 0.03,
    "null_test": "lp",
}
#: Validation spec (``handgrasp.params.validate``) for notebooks and the study.
MONTE_CARLO_SPEC = {
    "n_per_class": Int(1, 100000),
    "seed": Int(0, 2**63 - 1),
    "mu": Real(0.0, None, open_low=True),
    "torsion_ratio": Real(0.0, None, open_low=True),
    "cone_sides": Int(3, 512),
    "cone": Choice("inscribed", "circumscribed"),
    "ball_radius": Real(0.0, None, open_low=True),
    "null_test": Choice("lp", "linprog", "svd"),
}
#: Keyword arguments of :func:`run_monte_carlo` beyond the sampling ones.
MODEL_KEYS = ("mu", "torsion_ratio", "cone_sides", "cone", "ball_radius", "null_test",
              "index_posture", "thumb_posture", "terminations", "max_draws")
_GRASP_KEYS = ("mu", "torsion_ratio", "cone_sides", "cone", "ball_radius")

#: Output columns, in order.
COLUMNS = ("class", "design", "n_tendons_index", "n_tendons_thumb", "index_signs", "thumb_signs",
           "index_draws", "thumb_draws", "index_miv", "thumb_miv", "index_meets_floor",
           "thumb_meets_floor", "floors_met", "r_ball", "cl", "gq", "degenerate", "degenerate_reason")

#: Draws per block when searching for an admissible fill (a fixed block size keeps the stream use,
#: hence the result, independent of anything but the design's own stream).
_BLOCK = 64
#: First sub-batch of the full test (then doubling); any sizes give the same first admissible draw.
_SUB = 2


def draw_admissible(template, rng, *, null_test="lp", max_draws=1_000_000):
    """Fill a template with random +-1 until the result is admissible.

    Parameters
    ----------
    template : (N, m) 0/1 array
    rng : numpy.random.Generator
    null_test : {"lp", "linprog", "svd"}
    max_draws : int
        Give up (ParameterError) after this many draws: the template admits (almost) nothing.

    Returns
    -------
    signs : (N, m) int array
        The first admissible draw of the sequence (draws are generated in blocks of 64 and tested
        vectorised; the result is the first admissible one in draw order).
    draws : int
        Its 1-based position in the sequence: the number of draws needed until admissible.
    """
    T = structure._check_template(template)
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    drawn = 0
    while drawn < max_draws:
        block = structure._fill_signs(T, rng, size=_BLOCK)  # = random_signs(template, rng, 64)
        # Row-sign condition and the {-1,0,1}^N separating-direction certificate on the whole block
        # (cheap, exact necessary conditions: they only skip draws the full test would reject), then
        # the full test on the survivors in draw order, a few at a time, stopping at the first
        # admissible one.
        cand = np.flatnonzero(structure._row_signs_ok(block))
        cand = cand[structure._no_ternary_separator(block[cand])]
        start, size = 0, _SUB
        while start < cand.size:
            sub = cand[start:start + size]
            hit = sub[structure.is_admissible_batch(block[sub], null_test=null_test)]
            if hit.size:
                return block[hit[0]], drawn + int(hit[0]) + 1
            start, size = start + size, 2 * size
        drawn += _BLOCK
    raise ParameterError(f"no admissible fill of template {template.tolist()} in {max_draws} draws")


def design_streams(seed, class_index, k):
    """``(index_ss, thumb_ss)``: the two SeedSequences of design ``k`` of class ``class_index``."""
    return tuple(np.random.SeedSequence(seed, spawn_key=(int(class_index), int(k))).spawn(2))


def _one_design(seed, ci, k, model):
    cls = structure.CLASSES[ci]
    terms = model.get("terminations") or {}
    row = {"class": cls, "design": k}
    designs = {}
    for finger, ss in zip(("index", "thumb"), design_streams(seed, ci, k)):
        t = (terms.get(finger) or {}).get(cls, structure.TERMINATIONS[finger][cls])
        T = structure.template_from_termination(t, robot.N_JOINTS[finger])
        signs, draws = draw_admissible(T, np.random.default_rng(ss), null_test=model["null_test"],
                                       max_draws=model["max_draws"])
        if model["null_test"] == "lp":  # the FingerDesign check is this same test: skip repeating it
            robot._note_admissible(signs)
        designs[finger] = robot.FingerDesign.equal_tensions(finger, signs)
        row[f"n_tendons_{finger}"] = int(signs.shape[1])
        row[f"{finger}_signs"] = structure.signs_to_string(signs)
        row[f"{finger}_draws"] = draws
    gq, miv_i, miv_t = robot.hand_quality(designs["index"], designs["thumb"],
                                          index_posture=model["index_posture"],
                                          thumb_posture=model["thumb_posture"],
                                          **{key: model[key] for key in _GRASP_KEYS})
    row.update(index_miv=float(miv_i), thumb_miv=float(miv_t),
               index_meets_floor=bool(miv_i >= robot.MIV_FLOOR["index"]),
               thumb_meets_floor=bool(miv_t >= robot.MIV_FLOOR["thumb"]))
    row["floors_met"] = row["index_meets_floor"] and row["thumb_meets_floor"]
    row.update(r_ball=float(gq.ball_radius), cl=float(gq.characteristic_length), gq=float(gq.value),
               degenerate=gq.degenerate is not None, degenerate_reason=gq.degenerate or "")
    return row


def _run_chunk(args):
    seed, tasks, model = args
    return [_one_design(seed, ci, k, model) for ci, k in tasks]


def _model(kwargs):
    unknown = sorted(set(kwargs) - set(MODEL_KEYS))
    if unknown:
        raise ParameterError(f"unknown Monte Carlo parameter(s) {unknown}; allowed: {', '.join(MODEL_KEYS)}")
    from .params import validate

    base = {k: kwargs.get(k, MONTE_CARLO_DEFAULTS[k]) for k in _GRASP_KEYS + ("null_test",)}
    spec = {k: MONTE_CARLO_SPEC[k] for k in base}
    model = validate(base, spec)
    from .kinematics import check_posture

    for finger in ("index", "thumb"):
        p = kwargs.get(f"{finger}_posture")
        model[f"{finger}_posture"] = None if p is None else tuple(float(a) for a in check_posture(finger, p))
        robot.finger_jacobian(finger, model[f"{finger}_posture"])  # fail early on a singular posture
    terms = kwargs.get("terminations")
    if terms is not None:
        if not isinstance(terms, dict) or not set(terms) <= {"index", "thumb"}:
            raise ParameterError("terminations must be {'index': {class: t}, 'thumb': {class: t}}")
        for finger, table in terms.items():
            for cls, t in table.items():
                if cls not in structure.CLASSES:
                    raise ParameterError(f"terminations: unknown class {cls!r}; allowed {structure.CLASSES}")
                structure.template_from_termination(t, robot.N_JOINTS[finger])  # validates
        terms = {f: {c: tuple(int(v) for v in t) for c, t in tab.items()} for f, tab in terms.items()}
    model["terminations"] = terms
    md = kwargs.get("max_draws", 1_000_000)
    if isinstance(md, bool) or not isinstance(md, (int, np.integer)) or md < 1:
        raise ParameterError(f"max_draws must be an integer >= 1, got {md!r}")
    model["max_draws"] = int(md)
    return model


def run_monte_carlo(*, n_per_class=1000, classes=structure.CLASSES, seed=MONTE_CARLO_DEFAULTS["seed"],
                    workers=None, progress=None, chunk_size=25, **model_kwargs):
    """Random admissible hand designs per class and their MIVs and grasp quality.

    Parameters
    ----------
    n_per_class : int
        Designs per class (paper: 1000).
    classes : sequence of str
        Subset of :data:`handgrasp.structure.CLASSES`, each at most once.
    seed : int
        Root seed (>= 0). Design k of class c uses ``SeedSequence(seed, spawn_key=(c, k))``.
    workers : int or None
        Processes (``concurrent.futures.ProcessPoolExecutor``); ``None`` = ``os.cpu_count()``;
        1 = run in this process. The result is identical for every value.
    progress : bool or None
        tqdm progress bar on stderr; ``None`` = only when stderr is a terminal.
    chunk_size : int
        Designs per task sent to a worker.
    **model_kwargs
        ``mu``, ``torsion_ratio``, ``cone_sides``, ``cone``, ``ball_radius`` (grasp model, see
        :func:`handgrasp.grasp_quality`), ``null_test`` ("lp" | "linprog" | "svd"), ``index_posture``,
        ``thumb_posture`` (deg), ``terminations`` (``{"index": {class: t}, "thumb": {...}}`` overrides of
        :data:`handgrasp.structure.TERMINATIONS`), ``max_draws``.

    Returns
    -------
    pandas.DataFrame
        One row per design, columns :data:`COLUMNS`: ``class``, ``design`` (k), tendon counts, the sign
        matrices as strings (:func:`signs_from_string` inverts them), draws needed until admissible,
        ``index_miv``/``thumb_miv`` (N), whether each meets :data:`handgrasp.robot.MIV_FLOOR` and
        both (``floors_met``), ``r_ball``, ``cl``, ``gq`` (N), ``degenerate`` (bool) and its reason.
        Rows ordered by class (as given) and k. Degenerate designs are kept and flagged, never dropped.

    Raises
    ------
    ParameterError
        Bad arguments (named), e.g. unknown class or model keyword.
    PostureError
        A posture outside the joint limits or singular.
    """
    n = validate_int("n_per_class", n_per_class, 1)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
    seed = int(seed)
    classes = tuple(classes) if not isinstance(classes, str) else (classes,)
    if not classes or len(set(classes)) != len(classes) or not set(classes) <= set(structure.CLASSES):
        raise ParameterError(f"classes must be distinct values from {structure.CLASSES}, got {classes!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    workers = validate_int("workers", workers, 1)
    chunk_size = validate_int("chunk_size", chunk_size, 1)
    model = _model(model_kwargs)
    tasks = [(structure.CLASSES.index(c), k) for c in classes for k in range(n)]
    chunks = [(seed, tasks[i:i + chunk_size], model) for i in range(0, len(tasks), chunk_size)]
    show = sys.stderr.isatty() if progress is None else bool(progress)
    rows = [row for chunk in map_ordered(_run_chunk, chunks, workers=workers, progress=show,
                                         desc="Monte Carlo designs") for row in chunk]
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return df


def validate_int(name, value, low):
    """``int(value)`` if it is an integer >= low, else ParameterError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


PAPER_FIG6_COLUMNS = ("target", "quantity", "class", "whisker_low_N", "q1_N", "median_N", "q3_N",
                      "whisker_high_N", "value_N", "type", "note")


def paper_fig6(data_dir=None):
    """The paper's digitised Fig. 6 statistics (``data/paper_fig6.csv``, method.md 8: T7, T9-T16, T21).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`PAPER_FIG6_COLUMNS`; numbers in N (NaN where not readable).

    Raises
    ------
    DataFileError
        Missing file or provenance record, wrong columns, or box statistics out of order.
    """
    import json

    from .errors import DataFileError
    from .paths import DATA_DIR

    d = DATA_DIR if data_dir is None else data_dir
    from pathlib import Path

    path = Path(d) / "paper_fig6.csv"
    prov = path.with_name("paper_fig6.provenance.json")
    try:
        json.loads(prov.read_text())
        df = pd.read_csv(path, dtype={"class": str, "note": str})
    except (OSError, ValueError) as exc:
        raise DataFileError(f"{path}: cannot read the file or its provenance record ({exc})") from exc
    if tuple(df.columns) != PAPER_FIG6_COLUMNS:
        raise DataFileError(f"{path.name}: columns {list(df.columns)}; expected {list(PAPER_FIG6_COLUMNS)}")
    box = df[["whisker_low_N", "q1_N", "median_N", "q3_N", "whisker_high_N"]].to_numpy(float)
    for row, vals in zip(df["target"], box):
        v = vals[~np.isnan(vals)]
        if np.any(np.diff(v) < 0):
            raise DataFileError(f"{path.name}: row {row}: box statistics must be non-decreasing, got {vals}")
    return df


def admissibility_trace(template, rng, *, null_test="lp", max_draws=100_000):
    """Every draw of :func:`draw_admissible`'s sequence up to the first admissible one, with verdicts.

    Parameters
    ----------
    template : (N, m) 0/1 array
    rng : numpy.random.Generator
        Consumed exactly as :func:`draw_admissible` would (same blocks), so the last entry is the
        matrix it returns.

    Returns
    -------
    list of dict
        ``draw`` (1-based), ``signs`` ((N, m) array), ``admissible`` (bool), ``failed`` (names of the
        failed conditions), ``detail`` (their messages).
    """
    out = []
    while len(out) < max_draws:
        block = structure.random_signs(template, rng, size=_BLOCK)
        for s in block:
            conds = structure.admissibility_conditions(s, null_test=null_test)
            ok = bool(structure.is_admissible(s, null_test=null_test))
            bad = [c for c in conds if not c.holds]
            out.append({"draw": len(out) + 1, "signs": s, "admissible": ok,
                        "failed": [c.name for c in bad], "detail": "; ".join(c.detail for c in bad)})
            if ok:
                return out
    raise ParameterError(f"no admissible fill in {max_draws} draws")


def _figure_spec():
    from .params import Str

    return {"config": Str()}


#: ``fig6a_monte_carlo`` and ``fig7_routings`` notebooks: the study configuration to read
#: (checked against ``handgrasp.study.CONFIGS`` by ``load_stage``).
FIGURE_SPEC = _figure_spec()
