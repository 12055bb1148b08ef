"""The original Monte Carlo over structure matrices (IJRR section 2.3.1, Fig. 3, Fig. 6 left).

For each design class (N+1, N+2, N+3, 2N) draw ``n_per_class`` hand designs. A hand design is an
admissible index sign matrix and an admissible thumb sign matrix of the same class, each obtained by
filling the class template with random +-1 and redrawing until admissible, with centred joints
(u = 0) and equal maximal tensions (764/m N, 478/m N). Each design's finger MIVs and hand grasp
quality are computed. The MIV floors are *reported*, not imposed (gap G11 of the assumptions chapter).

Reproducibility: design k of class c uses its own stream
``SeedSequence(seed, spawn_key=(c, k))`` (= ``SeedSequence(seed).spawn(4)[c].spawn(K)[k]`` for any
K > k), where c is the class's position in :data:`handgrasp.structure.CLASSES`; the index and the
thumb take the two children of that stream. A design therefore does not depend on the other
designs, on ``n_per_class``, on the classes requested, on their order or on the number of workers.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config, robot, structure
from .batch import grasp_quality_batch
from .errors import ParameterError
from .executor import default_workers, map_ordered
from .kinematics import check_posture
from .params import Int, check_value
from .settings import GraspModel, resolve_contact, resolve_model

__all__ = [
    "MODEL_KEYS",
    "COLUMNS",
    "draw_admissible",
    "draw_admissible_many",
    "design_streams",
    "ROUTING_COLUMNS",
    "draw_routings",
    "run_monte_carlo",
    "signs_from_string",
    "admissibility_trace",
]

signs_from_string = structure.signs_from_string

#: Keyword arguments of :func:`run_monte_carlo` beyond the sampling ones (defaults: the paper scenario).
MODEL_KEYS = ("index_contact", "thumb_contact", "null_test", "index_posture", "thumb_posture", "terminations",
                                  "tension_sum_index", "tension_sum_thumb", "miv_floor_index", "miv_floor_thumb",
                                  "max_draws")

#: Columns of :func:`draw_routings`: each design's admissible sign matrices and the draws they took.
ROUTING_COLUMNS = ("class", "design", "n_tendons_index", "n_tendons_thumb", "index_signs", "thumb_signs",
                   "index_draws", "thumb_draws")
#: The keyword arguments the routings depend on (the rest of :data:`MODEL_KEYS` do not change a draw).
ROUTING_KEYS = ("null_test", "terminations", "max_draws")

#: Output columns, in order.
COLUMNS = ("class", "design", "n_tendons_index", "n_tendons_thumb", "index_signs", "thumb_signs",
           "index_draws", "thumb_draws", "index_miv", "thumb_miv", "index_meets_floor",
           "thumb_meets_floor", "floors_met", "r_ball", "cl", "gq", "degenerate", "degenerate_reason")

#: Draws per block when searching for an admissible fill (a fixed block size keeps the stream use,
#: hence the result, independent of anything but the design's own stream).
_BLOCK = 64
#: First sub-batch of the full test (then doubling); any sizes give the same first admissible draw.
_SUB = 2


def draw_admissible(template: np.ndarray, rng: np.random.Generator, *, null_test: str | None = None,
                    max_draws: int = 1_000_000) -> tuple[np.ndarray, int]:
    r"""Fill a template with random +-1 until the result is admissible.

    Parameters
    ----------
    template : (N, m) 0/1 array
    rng : numpy.random.Generator
    null_test : {"lp", "linprog", "svd"} or None
        ``None`` = the scenario's ``null_test`` (:func:`handgrasp.structure.is_admissible_batch`).
    max_draws : int
        Give up (ParameterError) after this many draws: the template admits (almost) nothing.

    Returns
    -------
    signs : (N, m) int array
        The first admissible draw of the sequence (draws are generated in blocks of 64 and tested
        vectorised; the result is the first admissible one in draw order).
    draws : int
        Its 1-based position in the sequence: the number of draws needed until admissible.

    Notes
    -----
    With the template :math:`T` and i.i.d. uniform signs :math:`\epsilon^{(d)}_{ij} \in \{-1, +1\}`,
    draw :math:`d` is :math:`S^{(d)} = \epsilon^{(d)} \circ T` (entrywise), and the result is

    .. math::

        (S^{(d^*)}, d^*), \qquad d^* = \min \{ d \ge 1 : S^{(d)} \text{ admissible} \}

    (:func:`handgrasp.structure.is_admissible`), a rejection sampler of the uniform distribution on
    the admissible fills of :math:`T`.
    """
    T = structure.check_template(template)
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    drawn = 0
    while drawn < max_draws:
        block = structure.fill_signs(T, rng, size=_BLOCK)  # = random_signs(template, rng, 64)
        # Row-sign condition and the {-1,0,1}^N separating-direction certificate on the whole block
        # (cheap, exact necessary conditions: they only skip draws the full test would reject), then
        # the full test on the survivors in draw order, a few at a time, stopping at the first
        # admissible one.
        cand = np.flatnonzero(structure.row_signs_ok(block))
        cand = cand[structure.no_ternary_separator(block[cand])]
        start, size = 0, _SUB
        while start < cand.size:
            sub = cand[start:start + size]
            hit = sub[structure.is_admissible_batch(block[sub], null_test=null_test)]
            if hit.size:
                return block[hit[0]], drawn + int(hit[0]) + 1
            start, size = start + size, 2 * size
        drawn += _BLOCK
    raise ParameterError(f"no admissible fill of template {template.tolist()} in {max_draws} draws")


def draw_admissible_many(templates: Sequence[np.ndarray], rngs: Sequence[np.random.Generator], *,
                         null_test: str | None = None, max_draws: int = 1_000_000) -> list[tuple[np.ndarray, int]]:
    """:func:`draw_admissible` of many (template, stream) pairs at once: each result is its own draw's.

    Every pair draws its blocks of 64 fills from its own stream exactly as :func:`draw_admissible`
    does (a next block only while no fill of the current one is admissible), and the first admissible
    fill in draw order is found by the same tests; only the tests of different pairs share calls
    (stacked by shape), so each result is that of :func:`draw_admissible` on its own.

    Parameters
    ----------
    templates : sequence of (N, m) 0/1 arrays
    rngs : sequence of numpy.random.Generator
        One stream per template.
    null_test, max_draws
        As in :func:`draw_admissible`.

    Returns
    -------
    list of (signs, draws)
        In input order.
    """
    if len(templates) != len(rngs):
        raise ParameterError(f"templates and rngs must have the same length, got {len(templates)} and {len(rngs)}")
    checked: dict[int, np.ndarray] = {}  # a template shared by many pairs is checked once (the list holds it)
    for T in templates:
        if id(T) not in checked:
            checked[id(T)] = structure.check_template(T)
    Ts = [checked[id(T)] for T in templates]
    for r in rngs:
        if not isinstance(r, np.random.Generator):
            raise ParameterError(f"rng must be a numpy.random.Generator, got {type(r).__name__}")
    out: list[tuple[np.ndarray, int] | None] = [None] * len(Ts)
    drawn = [0] * len(Ts)
    todo = list(range(len(Ts)))
    while todo:
        blocks = {i: structure.fill_signs(Ts[i], rngs[i], size=_BLOCK) for i in todo}
        cands: dict[int, np.ndarray] = {}
        for idx in _by_shape(todo, Ts):
            stack = np.concatenate([blocks[i] for i in idx])  # (G * 64, N, m)
            ok = structure.row_signs_ok(stack)
            ok[ok] = structure.no_ternary_separator(stack[ok])
            for g, i in enumerate(idx):
                cands[i] = np.flatnonzero(ok[g * _BLOCK:(g + 1) * _BLOCK])
        # the full test on the survivors in draw order, a few at a time (as draw_admissible), all pairs per call
        start, size = {i: 0 for i in todo}, _SUB
        open_ = [i for i in todo if cands[i].size]
        while open_:
            for idx in _by_shape(open_, Ts):
                subs = [cands[i][start[i]:start[i] + size] for i in idx]
                hit = structure.is_admissible_batch(np.concatenate([blocks[i][sub] for i, sub in zip(idx, subs)]),
                                                    null_test=null_test)
                pos = 0
                for i, sub in zip(idx, subs):
                    h = sub[hit[pos:pos + len(sub)]]
                    pos += len(sub)
                    if h.size:
                        out[i] = (blocks[i][h[0]], drawn[i] + int(h[0]) + 1)
            for i in open_:
                start[i] += size
            size *= 2
            open_ = [i for i in open_ if out[i] is None and start[i] < cands[i].size]
        for i in todo:
            drawn[i] += _BLOCK
        todo = [i for i in todo if out[i] is None]
        for i in todo:
            if drawn[i] >= max_draws:
                raise ParameterError(f"no admissible fill of template {Ts[i].tolist()} in {max_draws} draws")
    return cast("list[tuple[np.ndarray, int]]", out)


def _by_shape(items: Sequence[int], Ts: Sequence[np.ndarray]) -> list[list[int]]:
    groups: dict[tuple[int, ...], list[int]] = {}
    for i in items:
        groups.setdefault(Ts[i].shape, []).append(i)
    return list(groups.values())


def design_streams(seed: int, class_index: int, k: int) -> tuple[np.random.SeedSequence, ...]:
    """``(index_ss, thumb_ss)``: the two SeedSequences of design ``k`` of class ``class_index``."""
    return tuple(np.random.SeedSequence(seed, spawn_key=(int(class_index), int(k))).spawn(2))


def _draw_rows(seed: int, tasks: Sequence[tuple[int, int]], model: Mapping[str, Any]
               ) -> tuple[list[dict[str, Any]], list[tuple[np.ndarray, np.ndarray]]]:
    """The routing rows (:data:`ROUTING_COLUMNS`) of designs ``(ci, k)`` and their (index, thumb) sign matrices."""
    templates, rngs = [], []
    known: dict[tuple[str, int], np.ndarray] = {}  # one template per finger and class
    for ci, k in tasks:
        for finger, ss in zip(("index", "thumb"), design_streams(seed, ci, k)):
            if (finger, ci) not in known:
                known[finger, ci] = structure.template_from_termination(
                    model["terminations"][finger][structure.CLASSES[ci]], robot.N_JOINTS[finger])
            templates.append(known[finger, ci])
            rngs.append(np.random.default_rng(ss))
    draws = iter(draw_admissible_many(templates, rngs, null_test=model["null_test"], max_draws=model["max_draws"]))
    rows, matrices = [], []
    for ci, k in tasks:
        row: dict[str, Any] = {"class": structure.CLASSES[ci], "design": k}
        pair = []
        for finger in ("index", "thumb"):
            signs, n = next(draws)
            if model["null_test"] == "lp":  # the FingerDesign check is this same test: skip repeating it
                robot.note_admissible(signs)
            row[f"n_tendons_{finger}"] = int(signs.shape[1])
            row[f"{finger}_signs"] = structure.signs_to_string(signs)
            row[f"{finger}_draws"] = n
            pair.append(signs)
        rows.append(row)
        matrices.append((pair[0], pair[1]))
    return rows, matrices


def _routing_chunk(args: tuple[int, Sequence[tuple[int, int]], Mapping[str, Any]]) -> list[dict[str, Any]]:
    seed, tasks, model = args
    return _draw_rows(seed, tasks, model)[0]


def _designs_of(rows: Sequence[Mapping[str, Any]], matrices: Sequence[tuple[np.ndarray, np.ndarray]],
                model: Mapping[str, Any]) -> list[tuple[dict[str, Any], tuple[robot.FingerDesign, robot.FingerDesign]]]:
    """Each routing row's table row so far and its two finger designs (index, thumb), equal tensions."""
    out = []
    for r, signs in zip(rows, matrices):
        designs = [robot.FingerDesign.equal_tensions(f, S, total=model[f"tension_sum_{f}"])
                   for f, S in zip(("index", "thumb"), signs)]
        out.append(({c: r[c] for c in ROUTING_COLUMNS}, (designs[0], designs[1])))
    return out


def _run_chunk(args: tuple[int, Sequence[tuple[int, int]], Mapping[str, Any], Sequence[Mapping[str, Any]] | None,
                           bool]) -> list[dict[str, Any]]:
    # one batch evaluation per chunk (the chunks are fixed by chunk_size, not by the worker count,
    # so the batch composition, hence every bit, is the same for any number of workers)
    seed, tasks, model, given, checked = args
    routing, matrices = (_draw_rows(seed, tasks, model) if given is None
                         else (given, _admitted(given, model, checked)))
    drawn = _designs_of(routing, matrices, model)
    # the chunk's force sets of each finger in one call (bit for bit robot.finger_forceset)
    sets = [robot.finger_forcesets([pair[f] for _, pair in drawn], posture=model[f"{finger}_posture"],
                                   contact=model[f"{finger}_contact"])
            for f, finger in enumerate(("index", "thumb"))]
    pairs = list(zip(*sets))
    quals = grasp_quality_batch(pairs, model["grasp_model"])
    rows = []
    for (row, _), (fi, ft), gq in zip(drawn, pairs, quals):
        miv_i, miv_t = fi.miv, ft.miv
        row.update(index_miv=float(miv_i), thumb_miv=float(miv_t),
                   index_meets_floor=bool(miv_i >= model["miv_floor_index"]),
                   thumb_meets_floor=bool(miv_t >= model["miv_floor_thumb"]))
        row["floors_met"] = row["index_meets_floor"] and row["thumb_meets_floor"]
        row.update(r_ball=float(gq.ball_radius), cl=float(gq.characteristic_length), gq=float(gq.value),
                   degenerate=gq.degenerate is not None, degenerate_reason=gq.degenerate or "")
        rows.append(row)
    return rows


def _admitted(rows: Sequence[Mapping[str, Any]], model: Mapping[str, Any], checked: bool
              ) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (index, thumb) sign matrices of given routing rows, checked (templates, null test).

    Each matrix must fill its class's template of the model's terminations and, unless ``checked``
    (the sampler's own table read back intact), pass the model's null test: the same exact test the
    sampler applied, stacked, so that building the designs does not repeat it matrix by matrix.
    """
    null_test = model["null_test"]
    templates: dict[tuple[str, str], np.ndarray] = {}
    both = []
    for f in ("index", "thumb"):
        signs = [structure.signs_from_string(r[f"{f}_signs"]) for r in rows]
        both.append(signs)
        for r, S in zip(rows, signs):
            T = templates.get((f, r["class"]))
            if T is None:
                T = templates[f, r["class"]] = structure.template_from_termination(
                    model["terminations"][f][r["class"]], robot.N_JOINTS[f])
            if S.shape != T.shape or not np.array_equal(np.abs(S), T):
                raise ParameterError(f"routings: the {f} sign matrix {r[f'{f}_signs']} of design {r['class']} "
                                     f"#{r['design']} does not fill the {f} template {structure.signs_to_string(T)} "
                                     "of its class (drawn under other terminations?)")
        for shape in sorted({s.shape for s in signs}):
            idx = [i for i, s in enumerate(signs) if s.shape == shape]
            if not checked:
                ok = structure.is_admissible_batch(np.stack([signs[i] for i in idx]), null_test=null_test)
                if not ok.all():
                    bad = rows[idx[int(np.flatnonzero(~ok)[0])]]
                    raise ParameterError(f"routings: the {f} sign matrix {bad[f'{f}_signs']} of design "
                                         f"{bad['class']} #{bad['design']} is not admissible (null test {null_test!r})")
            if null_test == "lp":  # the FingerDesign check is this same test: skip repeating it
                for i in idx:
                    robot.note_admissible(signs[i])
    return list(zip(both[0], both[1]))


def _model(kwargs: Mapping[str, Any], grasp_model: GraspModel | None) -> dict[str, Any]:
    """The validated model settings: the given ones, the paper scenario's for the rest."""
    unknown = sorted(set(kwargs) - set(MODEL_KEYS))
    if unknown:
        raise ParameterError(f"unknown Monte Carlo parameter(s) {unknown}; allowed: grasp_model, "
                             f"{', '.join(MODEL_KEYS)}")
    keys = ("null_test", "terminations", "tension_sum_index", "tension_sum_thumb", "miv_floor_index",
            "miv_floor_thumb")
    model = {k: config.check(k, kwargs[k]) if k in kwargs else config.PAPER[k] for k in keys}
    model["terminations"] = config.PAPER.replace(terminations=model["terminations"]).terminations()
    for finger in ("index", "thumb"):
        p = kwargs.get(f"{finger}_posture")
        model[f"{finger}_posture"] = None if p is None else tuple(float(a) for a in check_posture(finger, p))
        model[f"{finger}_contact"] = resolve_contact(finger, kwargs.get(f"{finger}_contact"))
        # fail early on a singular posture
        robot.finger_jacobian(finger, model[f"{finger}_posture"], contact=model[f"{finger}_contact"])
    model["max_draws"] = check_value("max_draws", kwargs.get("max_draws", 1_000_000), Int(1, None))
    model["grasp_model"] = resolve_model(grasp_model)
    return model


def run_monte_carlo(*, n_per_class: int = config.PAPER["n_per_class"], classes: Sequence[str] | str = structure.CLASSES,
                    seed: int = config.PAPER["seed"], workers: int | None = None, progress: bool | None = None,
                    chunk_size: int = 50, scheduler: str | None = None, grasp_model: GraspModel | None = None,
                    routings: pd.DataFrame | None = None, routings_checked: bool = False,
                    **model_kwargs: Any) -> pd.DataFrame:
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
        Processes (:func:`handgrasp.executor.map_ordered`); ``None`` = every core;
        1 = run in this process. The result is identical for every value.
    progress : bool or None
        tqdm progress bar on stderr; ``None`` = only when stderr is a terminal.
    scheduler : str or None
        ``None`` (a process pool of ``workers``), ``"local"`` or a Dask scheduler's address
        (:func:`handgrasp.executor.map_ordered`). The result is identical for every value.
    chunk_size : int
        Designs per task sent to a worker, evaluated in one :func:`handgrasp.grasp_quality_batch`
        call. Results depend on it only through round-off (below 1e-12 relative); the study keeps
        the default.
    grasp_model : GraspModel or None
        The grasp model (:func:`handgrasp.grasp_quality`); ``None``: the paper scenario's.
    routings : DataFrame or None
        The designs' sign matrices already drawn (:func:`draw_routings` with the same ``seed``,
        ``n_per_class``, classes, ``terminations`` and ``null_test``): the draws do not depend on the
        postures, contacts, tensions or grasp model, so runs that vary only those can share them. Its
        rows for every requested class must be designs 0 .. n_per_class - 1; each matrix is checked
        against its class's template and the null test (one stacked call) before use. ``None``: draw
        them here. The result is identical either way.
    routings_checked : bool
        ``True`` when ``routings`` is :func:`draw_routings`' own table under the same null test, read
        back intact (the study's checksummed ``routings`` stage): its matrices are then not tested for
        admissibility again (their templates still are).
    **model_kwargs
        ``index_contact``, ``thumb_contact`` (:class:`handgrasp.settings.ContactGeometry`),
        ``null_test`` ("lp" | "linprog" | "svd"), ``index_posture``,
        ``thumb_posture`` (deg), ``terminations`` (a preset name or ``{"index": {class: t}, "thumb": {...}}``,
        see :data:`handgrasp.config.TERMINATION_PRESETS`), ``tension_sum_index``/``_thumb`` (N, split
        equally), ``miv_floor_index``/``_thumb`` (N, reported), ``max_draws``; defaults from the paper scenario.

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
    n, seed, classes, workers, plan = _plan(n_per_class, classes, seed, workers, chunk_size)
    model = _model(model_kwargs, grasp_model)
    given = None if routings is None else _routing_rows(routings, classes, n)
    chunks = [(seed, tasks, model, None if given is None else given[c][i:i + len(tasks)], bool(routings_checked))
              for c, i, tasks in plan]
    rows = _map(_run_chunk, chunks, workers, progress, scheduler, "Monte Carlo designs")
    return pd.DataFrame(rows, columns=list(COLUMNS))


def draw_routings(*, n_per_class: int = config.PAPER["n_per_class"], classes: Sequence[str] | str = structure.CLASSES,
                  seed: int = config.PAPER["seed"], workers: int | None = None, progress: bool | None = None,
                  chunk_size: int = 50, scheduler: str | None = None, **routing_kwargs: Any) -> pd.DataFrame:
    """The Monte Carlo's admissible sign matrices alone: the part of :func:`run_monte_carlo` that needs no geometry.

    Parameters
    ----------
    n_per_class, classes, seed, workers, progress, chunk_size, scheduler
        As in :func:`run_monte_carlo` (the same streams: design k of class c from
        ``SeedSequence(seed, spawn_key=(c, k))``).
    **routing_kwargs
        ``null_test``, ``terminations``, ``max_draws`` (:data:`ROUTING_KEYS`); defaults from the
        paper scenario.

    Returns
    -------
    pandas.DataFrame
        One row per design, columns :data:`ROUTING_COLUMNS`, equal to those columns of
        :func:`run_monte_carlo`'s table; pass it back as ``run_monte_carlo(routings=...)``.
    """
    unknown = sorted(set(routing_kwargs) - set(ROUTING_KEYS))
    if unknown:
        raise ParameterError(f"unknown routing parameter(s) {unknown}; allowed: {', '.join(ROUTING_KEYS)}")
    _, seed, _, workers, plan = _plan(n_per_class, classes, seed, workers, chunk_size)
    model = _model(routing_kwargs, None)
    rows = _map(_routing_chunk, [(seed, tasks, model) for _, _, tasks in plan], workers, progress, scheduler,
                "Monte Carlo routings")
    return pd.DataFrame(rows, columns=list(ROUTING_COLUMNS))


def _plan(n_per_class: int, classes: Sequence[str] | str, seed: int, workers: int | None, chunk_size: int
          ) -> tuple[int, int, tuple[str, ...], int, list[tuple[str, int, list[tuple[int, int]]]]]:
    """The checked sampling arguments and the chunks: ``(n, seed, classes, workers, [(class, first k, designs)])``.

    Chunks never span two classes, so a class's rows do not depend on which other classes run; their
    size is fixed by ``chunk_size``, never by the worker count.
    """
    n = config.check("n_per_class", n_per_class)
    seed = config.check("seed", seed)
    picked = tuple(classes) if not isinstance(classes, str) else (classes,)
    if not picked or len(set(picked)) != len(picked) or not set(picked) <= set(structure.CLASSES):
        raise ParameterError(f"classes must be distinct values from {structure.CLASSES}, got {classes!r}")
    workers = default_workers() if workers is None else check_value("workers", workers, Int(1, 1024))
    size = check_value("chunk_size", chunk_size, Int(1, None))
    plan = [(c, i, [(structure.CLASSES.index(c), k) for k in range(i, min(i + size, n))])
            for c in picked for i in range(0, n, size)]
    return n, seed, picked, workers, plan


def _map(fn: Any, chunks: Sequence[Any], workers: int, progress: bool | None, scheduler: str | None,
         desc: str) -> list[dict[str, Any]]:
    """The rows of every chunk, in chunk order (:func:`handgrasp.executor.map_ordered`)."""
    show = sys.stderr.isatty() if progress is None else bool(progress)
    return [row for chunk in map_ordered(fn, chunks, workers=workers, progress=show, scheduler=scheduler, desc=desc)
            for row in chunk]


def _routing_rows(routings: Any, classes: Sequence[str], n: int) -> dict[str, list[dict[str, Any]]]:
    """The rows of a routing table by class, designs 0 .. n - 1 in order, as plain Python values."""
    if not isinstance(routings, pd.DataFrame):
        raise ParameterError(f"routings must be a DataFrame of draw_routings, got {type(routings).__name__}")
    missing = [c for c in ROUTING_COLUMNS if c not in routings.columns]
    if missing:
        raise ParameterError(f"routings: missing column(s) {missing}; expected {list(ROUTING_COLUMNS)}")
    out = {}
    for c in classes:
        sub = routings[routings["class"] == c].sort_values("design", kind="stable")
        designs = [int(k) for k in sub["design"]]
        if designs != list(range(n)):
            raise ParameterError(f"routings: class {c} must hold designs 0 .. {n - 1} once each "
                                 f"(n_per_class = {n}), got {len(designs)} rows")
        out[c] = [{"class": c, "design": int(r["design"]), "n_tendons_index": int(r["n_tendons_index"]),
                   "n_tendons_thumb": int(r["n_tendons_thumb"]), "index_signs": str(r["index_signs"]),
                   "thumb_signs": str(r["thumb_signs"]), "index_draws": int(r["index_draws"]),
                   "thumb_draws": int(r["thumb_draws"])} for r in sub.to_dict("records")]
    return out


def admissibility_trace(template: npt.ArrayLike, rng: np.random.Generator, *, null_test: str | None = None,
                        max_draws: int = 100_000) -> list[dict[str, Any]]:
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
    out: list[dict[str, Any]] = []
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
