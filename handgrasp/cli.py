"""The ``handgrasp`` command (also ``python -m handgrasp``): every subcommand's arguments.

Subcommands
-----------
build   the cached study, every notebook (papermill) and the HTML book
archive one dated, checksummed archive of the built book with its results and data
pin     pin nbval reference outputs into a source notebook
study   the robot design study (Monte Carlo, crossover, two greedy MCMC steps; cached, resumable)
human   the human-hand grasp quality
evaluate  score a hand-design file (designs/*.yaml): grasp quality, MIVs, floors, weakest wrench
search  design search past the paper's protocol on Dask (greedy baseline vs. local search, same budget)
params  every parameter of the scenarios: default, allowed values, unit, meaning

Errors are one line on stderr, ``error: …``, with exit status 2 (bad input), 1 (a failed step, such
as a Dask scheduler lost mid-way), 130 (interrupted by Ctrl-C or SIGTERM; rerun the same command to
resume) or 141 (stdout closed, e.g. piped into ``head``). No traceback is printed for an expected
failure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

from . import config, human, study
from . import design as hand_design
from .errors import HandgraspError, ParameterError
from .executor import (
    DEFAULT_WORKER_TIMEOUT,
    WAIT_REPORT_SECONDS,
    SchedulerLostError,
    Terminated,
    check_worker_timeout,
    terminate_on_sigterm,
    worker_timeout,
)
from .params import describe_value, parse_value
from .paths import require_checkout
from .provenance import record
from .settings import GraspModel
from .study.schema import STAGES


def _book_tools() -> Any:
    """The book's tools (:mod:`handgrasp.book`), imported on first use.

    They need papermill and nbformat (the ``paper`` extra), only build, archive and pin use them, and
    importing papermill would slow every other command's start-up.
    """
    from . import book

    return book


#: Subcommands that work on the repository itself (notebooks, book), not on an installed package alone.
NEEDS_CHECKOUT = ("build", "archive", "pin")

__all__ = ["main", "build_parser"]


class _ParamAction(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        name, value = values
        items = list(getattr(namespace, self.dest) or [])  # never mutate the shared default
        items.append((name, parse_value(value)))
        setattr(namespace, self.dest, items)


def _add_param_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("-f", "--file", default=None, metavar="FILE",
                   help="parameter file (YAML) of the scenario (default: params/paper.yaml)")
    p.add_argument("-p", "--parameter", dest="param", nargs=2, metavar=("NAME", "VALUE"), action=_ParamAction,
                   default=[], help="override one parameter (value parsed like papermill: True/False/None, int, "
                   "float, else string); repeatable; `handgrasp params` lists them")


def _scenario_source(args: argparse.Namespace, quick_name: str = "quick") -> str:
    if getattr(args, "quick", False):
        if args.file:
            raise ParameterError("give either --quick or -f FILE, not both")
        return quick_name
    return args.file or "paper"


# --------------------------------------------------------------------------------------------- build

def _cmd_build(args: argparse.Namespace) -> int:
    book = _book_tools()
    try:
        book.build(scenario=_scenario_source(args), overrides=dict(args.param), only=args.only or None,
                   workers=args.workers, jobs=args.jobs, html=not args.no_html, pin_after=args.pin,
                   archive=args.archive)
    except book.BuildError as exc:
        print(f"handgrasp build FAILED: {exc}", file=sys.stderr)
        if exc.figures_updated:
            print("book/figures/ holds this run's executed notebooks; fix the book and rerun.", file=sys.stderr)
        else:
            print("book/figures/ and book/_build/html were left as they were.", file=sys.stderr)
        return 1
    return 0


def _add_build(sub: Any) -> None:
    p = sub.add_parser("build", help="run the study, every notebook (papermill) and build the book",
                       description="Run the cached study, execute every notebooks/*.ipynb with papermill into a "
                       "staging folder, move them into book/figures/ only if all succeed, then build the HTML book "
                       "(book/_build/html/index.html) with warnings as errors.")
    p.add_argument("--quick", action="store_true", help="the small scenario params/quick.yaml (same as -f quick)")
    _add_param_options(p)
    p.add_argument("--only", nargs="+", metavar="NAME", default=[], help="run only these notebooks (and environment)")
    p.add_argument("--workers", type=int, default=None, help="worker processes for the study (default: all cores)")
    p.add_argument("--jobs", type=int, default=None, metavar="N", help="notebooks executed at the same time "
                   "(default: all cores; the book is the same for any N)")
    p.add_argument("--no-html", action="store_true", help="run the notebooks but do not build the book")
    p.add_argument("--pin", action="store_true", help="afterwards re-pin every notebook's key numbers "
                   "(full paper-scale build only)")
    p.add_argument("--archive", action="store_true", help="afterwards write the dated archive of the book, its "
                   "results and data with a checksum file (same as `handgrasp archive`)")
    p.set_defaults(func=_cmd_build)


# --------------------------------------------------------------------------------------------- archive

def _cmd_archive(args: argparse.Namespace) -> int:
    from .book.archive import DEFAULT_OUT, archive, verify_archive

    book = _book_tools()
    if args.verify:
        info = verify_archive(args.verify)
        print(f"{args.verify}: every checksum matches (commit {str(info.get('commit'))[:7]}, "
              f"built {info.get('built')})")
        return 0
    try:
        archive(out_dir=args.out or DEFAULT_OUT, seed_studies=args.seed_studies)
    except book.BuildError as exc:
        print(f"handgrasp archive FAILED: {exc}", file=sys.stderr)
        return 1
    return 0


def _add_archive(sub: Any) -> None:
    p = sub.add_parser("archive", help="one dated archive of the built book, its results and data, with checksums",
                       description="Write artifacts/handgrasp-book-<date>-<commit>.tar.gz: the built HTML book "
                       "(book/_build/html), the study results it shows, data/, notebooks/, params/, BUILD.json and "
                       "SHA256SUMS; plus <archive>.sha256. Run it after `handgrasp build` (and `pytest`, whose "
                       "result the book's test badge then shows).")
    p.add_argument("--out", default=None, metavar="DIR", help="folder for the archive (default: artifacts/)")
    p.add_argument("--seed-studies", action="store_true", help="also include the per-seed studies behind the "
                   "seed band (results/<scenario>/bands/seeds, large)")
    p.add_argument("--verify", default=None, metavar="ARCHIVE", help="check an archive's SHA256SUMS instead")
    p.set_defaults(func=_cmd_archive)


# --------------------------------------------------------------------------------------------- pin

def _cmd_pin(args: argparse.Namespace) -> int:
    book_pin = _book_tools().pinning
    if args.all:
        if args.src or args.executed:
            raise ParameterError("pin: give either --all or SRC EXECUTED, not both")
        for name in book_pin.pin_all():
            print(f"pinned notebooks/{name}.ipynb from book/figures/{name}.ipynb")
        return 0
    if not (args.src and args.executed):
        raise ParameterError("pin: give SRC EXECUTED (source notebook, papermill output) or --all")
    n = book_pin.pin(args.src, args.executed)
    overrides = book_pin.read_notebook(args.executed).metadata.get("papermill", {}).get("parameters") or {}
    extra = {k: v for k, v in overrides.items() if not (k == "scenario" and v == "paper")}
    if extra:
        print(f"warning: {args.executed} was run with parameters {extra}; the pinned numbers will not match the "
              "notebook's defaults and nbval will fail", file=sys.stderr)
    print(f"pinned {n} cell(s) of {args.src} from {args.executed}; all other outputs cleared")
    return 0


def _add_pin(sub: Any) -> None:
    p = sub.add_parser("pin", help="copy the nbval-check-output cells' outputs from an executed notebook into its "
                       "source", description="Copy outputs + execution_count of the cells tagged nbval-check-output "
                       "from a papermill-executed notebook into the source notebook; clear every other cell's outputs.")
    p.add_argument("src", nargs="?", help="source notebook, e.g. notebooks/fig1_human_hand.ipynb (rewritten)")
    p.add_argument("executed", nargs="?", help="papermill output of that notebook")
    p.add_argument("--all", action="store_true", help="re-pin every notebook from book/figures/ (after a paper-scale "
                   "build)")
    p.set_defaults(func=_cmd_pin)


# --------------------------------------------------------------------------------------------- study

def _cmd_study(args: argparse.Namespace) -> int:
    if args.file and args.config is not None:
        raise ParameterError("give either --config NAME or -f FILE, not both")
    scen = config.load(args.file or args.config or "paper", **dict(args.param))
    stages = None if args.stages is None else [s.strip() for s in args.stages.split(",") if s.strip()]
    with worker_timeout(_seconds(args.worker_timeout)):
        root = study.run_study(scen, out=args.out, workers=args.workers, force=args.force, stages=stages,
                               progress=False if args.no_progress else None, wait=args.wait,
                               scheduler=args.scheduler)
    print(f"results in {root}")
    return 0


def _add_study(sub: Any) -> None:
    p = sub.add_parser("study", help="robot design study: Monte Carlo, crossover, MCMC (cached, resumable)",
                       description="Run the cached, resumable design study (Monte Carlo → crossover → step 1 → "
                       "step 2 → convergence → summary).")
    p.add_argument("--config", default=None, help="named scenario: paper (default), quick, test")
    _add_param_options(p)
    p.add_argument("--out", default=None, help="results folder (default: results/<scenario>/)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the jobs on Dask: 'local' (a local cluster of --workers processes) or the address of "
                        "a scheduler whose workers see the results folder; results do not depend on it")
    _add_worker_timeout(p)
    p.add_argument("--force", action="store_true", help="recompute every stage even if cached")
    p.add_argument("--stages", default=None, help=f"comma-separated stages to run (with their upstream): "
                   f"{', '.join(STAGES)}")
    p.add_argument("--wait", action="store_true", help="if another study uses the folder, wait for it (default: "
                   "refuse)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_study)


# --------------------------------------------------------------------------------------------- human

def _cmd_human(args: argparse.Namespace) -> int:
    given = {"mu": args.mu, "torsion_ratio": args.torsion_ratio, "cone_sides": args.cone_sides, "cone": args.cone,
             "ball_radius": args.ball_radius}
    model = GraspModel.of(None, **given)
    grasp = model.as_dict()
    numbers = human.human_hand_numbers(model, method=args.method)
    if args.json:
        out = {**numbers, "params": {**grasp, "method": args.method},
               "paper": {k: human.PAPER[k] for k in ("index_miv", "thumb_miv", "grasp_quality")}}
        print(json.dumps(out, indent=1, allow_nan=False))
        return 0
    print(f"human hand, {grasp['cone_sides']}-sided {grasp['cone']} pyramid, mu {grasp['mu']}, "
          f"torsion ratio {grasp['torsion_ratio']}, ball radius {grasp['ball_radius']} m, {args.method}")
    rows = [("index MIV", "index_miv"), ("thumb MIV", "thumb_miv"), ("largest-ball radius", "ball_radius"),
            ("characteristic length", "characteristic_length"), ("grasp quality", "grasp_quality")]
    for label, key in rows:
        paper = f"   (paper {human.PAPER[key]:.2f} N)" if key in human.PAPER else ""
        print(f"  {label:<22} {numbers[key]:8.3f} N{paper}")
    return 0


def _add_human(sub: Any) -> None:
    g = config.PAPER
    p = sub.add_parser("human", help="human-hand grasp quality from the cadaveric basis vectors",
                       description="Grasp quality of the human index-thumb pinch of a 6 cm ball (IJRR Fig. 1, 9), "
                       "from the cadaveric basis vectors.")
    p.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    p.add_argument("--mu", type=float, default=g["mu"], help=f"Coulomb friction coefficient (paper: {g['mu']})")
    p.add_argument("--cone-sides", type=int, default=g["cone_sides"],
                   help=f"sides of the friction pyramid (paper: {g['cone_sides']})")
    p.add_argument("--cone", default=g["cone"], help="inscribed (paper) or circumscribed pyramid")
    p.add_argument("--torsion-ratio", type=float, default=g["torsion_ratio"],
                   help="linear / torsional friction ratio, in the scaled wrench space (paper: 7)")
    p.add_argument("--ball-radius", type=float, default=g["ball_radius"], help="ball radius in m (paper: 0.03)")
    p.add_argument("--method", default="fast", choices=("fast", "reference"),
                   help="fast (exact, ms) or reference (6-D Qhull oracle, slow)")
    p.set_defaults(func=_cmd_human)


# --------------------------------------------------------------------------------------------- evaluate

def _cmd_evaluate(args: argparse.Namespace) -> int:
    d = hand_design.load_design(args.design)
    res = hand_design.evaluate(d)
    written: list[str] = []
    if args.figures:
        from .plotting import design as design_plot  # matplotlib only when figures are asked for

        rec = record(hand_design.to_mapping(d), seed=None, design=d.name, design_file=str(args.design))
        figs = design_plot.design_figures(hand_design.plot_inputs(d))
        stem = os.path.splitext(os.path.basename(args.design))[0]
        written = [str(p) for p in design_plot.save_figures(figs, args.figures, stem, rec)]
    if args.json:
        print(json.dumps({**res, "figures": written}, indent=1, allow_nan=False))
        return 0
    g = res["grasp"]
    print(f"design {res['name']!r} (kind {res['kind']}, {res['source']})")
    print(f"  grasp: mu {g['mu']}, torsion ratio {g['torsion_ratio']}, {g['cone_sides']}-sided {g['cone']} "
          f"pyramid, ball radius {g['ball_radius']} m")
    if res["degenerate"]:
        print(f"  degenerate: {res['degenerate']}")
    rows = [("grasp quality", "grasp_quality"), ("largest-ball radius", "ball_radius"),
            ("characteristic length", "characteristic_length")]
    for label, key in rows:
        print(f"  {label:<24} {res[key]:8.3f} N")
    for f in ("index", "thumb"):
        met = "met" if res[f"{f}_floor_met"] else "NOT met"
        print(f"  {f + ' MIV':<24} {res[f + '_miv']:8.3f} N   human floor {res['miv_floor_' + f]:g} N: {met}")
    wd = res["weakest_direction"]
    if wd is not None:
        comps = ", ".join(f"{round(v, 3) + 0.0:+.3f}" for v in wd)  # + 0.0: no "-0.000" for round-off
        print(f"  weakest wrench direction ({', '.join(res['weakest_direction_labels'])}) = ({comps})")
        print(f"    {res['weakest_direction_summary']}")
    for f, info in res.get("fingers", {}).items():
        print(f"  {f}: {info['n_tendons']} tendons, maximal tensions sum {info['tension_sum_N']:.1f} N "
              f"(structure from {info['structure']})")
    for p in written:
        print(f"  wrote {p}")
    return 0


def _add_evaluate(sub: Any) -> None:
    p = sub.add_parser("evaluate", help="score a hand-design file (YAML): grasp quality, MIVs, human floors",
                       description="Validate a hand-design file (format: handgrasp.design, examples in designs/) "
                       "and print its grasp quality GQ = r_ball + CL, both MIVs, whether the human MIV floors are "
                       "met and the weakest wrench direction.")
    p.add_argument("design", help="design file, e.g. designs/intuitive_2n.yaml")
    p.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    p.add_argument("--figures", default=None, metavar="DIR",
                   help="also write PNGs of the force sets, routings and tensions into DIR")
    p.set_defaults(func=_cmd_evaluate)


# --------------------------------------------------------------------------------------------- search

def _positive_int(name: str, text: str | None) -> int | None:
    """``--NAME`` as an integer ≥ 1 (one-line ParameterError otherwise)."""
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1 or str(value) != text.strip().lstrip("+"):
        raise ParameterError(f"--{name} {text!r} is not allowed: expected an integer ≥ 1")
    return value


def _seconds(text: str | None) -> float | None:
    """``--worker-timeout`` as a number of seconds > 0 (one-line SchedulerError otherwise)."""
    return None if text is None else check_worker_timeout(text)


def _add_worker_timeout(p: argparse.ArgumentParser) -> None:
    p.add_argument("--worker-timeout", default=None, metavar="SECONDS",
                   help="with --scheduler ADDRESS: how long the cluster may have no worker (before the work, or "
                   "after every worker left) before the command stops with an error; meanwhile 'waiting for workers "
                   f"at ADDRESS: 0 connected' is printed every {WAIT_REPORT_SECONDS:g} s (default: "
                   f"{DEFAULT_WORKER_TIMEOUT:g})")


def _cmd_search(args: argparse.Namespace) -> int:
    from . import search  # Dask and the optimisers only for this command
    from .errors import SearchError

    if args.file and args.config is not None:
        raise ParameterError("give either --config NAME or -f FILE, not both")
    if args.workers is not None and args.scheduler is not None:
        raise SearchError("give either --workers N (a local Dask cluster) or --scheduler ADDRESS (an existing "
                          "one), not both")
    workers, budget = _positive_int("workers", args.workers), _positive_int("budget", args.budget)
    if budget is not None:
        config.check("search_budget", budget)
    scen = config.load(args.file or args.config or "paper", **dict(args.param))
    root = search.run_search(scen, out=args.out, workers=workers, scheduler=args.scheduler, budget=budget,
                             force=args.force, progress=False if args.no_progress else None, wait=args.wait,
                             worker_timeout=_seconds(args.worker_timeout))
    res = json.loads((root / "search.json").read_text())  # just written or verified (never recomputed here)
    c = res["comparison"]
    print(f"budget: {res['budget']['per_optimiser']} grasp-quality evaluations per optimiser")
    for opt, info in res["optimisers"].items():
        gq = info["best_gq"]
        print(f"  {opt:<8} best GQ {'-' if gq is None else f'{gq:.3f} N'} ({len(info['restarts'])} restarts, "
              f"{info['used']} evaluations)")
    if c.get("local_evaluations_to_greedy_best") is not None:
        print(f"  local search reached the greedy best after {c['local_evaluations_to_greedy_best']} evaluations")
    print(f"results in {root}")
    return 0


def _add_search(sub: Any) -> None:
    p = sub.add_parser("search", help="design search past the paper's protocol (greedy baseline vs. local "
                       "search at the same budget; Dask)",
                       description="Search the paper's design space (routings within the templates, joint centres, "
                       "tension distributions; tension sums and human MIV floors) with the paper's greedy protocol "
                       "and a many-start constrained local search, each with the same budget of grasp-quality "
                       "evaluations, on a local Dask cluster (--workers) or an existing one (--scheduler). Cached "
                       "and resumable; writes DIR/search.json.")
    p.add_argument("--config", default=None, help="named scenario: paper (default), quick, test")
    _add_param_options(p)
    p.add_argument("--out", default=None, metavar="DIR", help="results folder (default: results/<scenario>/search/)")
    p.add_argument("--workers", default=None, metavar="N", help="worker processes of a local Dask cluster (default: "
                   "all cores; 1 = this process only)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="address of an existing Dask scheduler, "
                   "e.g. tcp://host:8786 (instead of --workers)")
    p.add_argument("--budget", default=None, metavar="N", help="grasp-quality evaluations per optimiser "
                   "(default: the scenario's search_budget)")
    _add_worker_timeout(p)
    p.add_argument("--force", action="store_true", help="recompute even if cached")
    p.add_argument("--wait", action="store_true", help="if another search uses the folder, wait for it")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_search)


# --------------------------------------------------------------------------------------------- params

def _cmd_params(args: argparse.Namespace) -> int:
    rows = config.describe()
    if args.file:
        scen = config.load(args.file)
        for r in rows:
            r["value"] = scen[r["parameter"]]
    if args.json:
        print(json.dumps(rows, indent=1, default=str))
        return 0
    for r in rows:
        unit = f" {r['unit']}" if r["unit"] else ""
        shown = describe_value(r["value"]) if "value" in r else None  # the default is shown the same way
        value = f" (here: {shown})" if shown is not None and shown != r["default"] else ""
        print(f"{r['parameter']:<30} {r['default']}{unit}{value}\n    {r['meaning']}; allowed: {r['allowed']}")
    return 0


def _add_params(sub: Any) -> None:
    p = sub.add_parser("params", help="list every parameter: default (params/paper.yaml), allowed values, meaning")
    p.add_argument("-f", "--file", default=None, help="also show the values of this parameter file (validated)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_params)


# --------------------------------------------------------------------------------------------- calibrate

def _cmd_calibrate(args: argparse.Namespace) -> int:
    from .calibration import fit  # the fit only for this command

    if args.file and args.config is not None:
        raise ParameterError("give either --config NAME or -f FILE, not both")
    scen = config.load(args.file or args.config or "paper", **dict(args.param))
    workers = _positive_int("workers", args.workers)
    with worker_timeout(_seconds(args.worker_timeout)):
        res = fit.run_fit(scen, out=args.out, workers=workers, scheduler=args.scheduler, force=args.force,
                          wait=args.wait)
    print(f"objective J {res['J_start']:.4g} at the scenario's inputs, {res['J']:.4g} fitted "
          f"({res['n_evaluations']} candidates)")
    for name, v in res["inputs"].items():
        ident = res["identifiability"]["inputs"][name]
        print(f"  {name:<24} {res['start'][name]:>8.4g} → {v:>8.4g}   near-best {ident['near_low']:.4g} … "
              f"{ident['near_high']:.4g}{'  (pinned)' if ident['pinned'] else ''}")
    if args.write_scenario:
        print(f"scenario written: {fit.write_scenario(res, args.write_scenario)}")
    print(f"results in {fit.calibration_dir(scen, args.out)}")
    return 0


def _add_calibrate(sub: Any) -> None:
    p = sub.add_parser("calibrate", help="fit the robot posture and contacts to the paper's pre-optimisation "
                       "numbers (cached, resumable)",
                       description="Fit the unpublished robot inputs (posture angles inside the Shadow limits, each "
                       "fingertip's contact position and tilt) to the calibration set of "
                       "data/calibration_targets.csv by a differential evolution; the held-out claims never enter. "
                       "Writes DIR/fit.json (inputs, residuals, identifiability profiles) and DIR/history.csv.")
    p.add_argument("--config", default=None, help="named scenario: paper (default), quick, test")
    _add_param_options(p)
    p.add_argument("--out", default=None, metavar="DIR",
                   help="results folder (default: results/<scenario>/calibration/)")
    p.add_argument("--workers", default=None, metavar="N", help="worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="'local' (a Dask cluster of --workers "
                   "processes) or the address of an existing Dask scheduler")
    _add_worker_timeout(p)
    p.add_argument("--write-scenario", default=None, metavar="FILE", help="also write the fitted inputs as a "
                   "scenario file (e.g. params/calibrated.yaml) with the fit's record beside it")
    p.add_argument("--force", action="store_true", help="recompute even if cached")
    p.add_argument("--wait", action="store_true", help="if another fit uses the folder, wait for it")
    p.set_defaults(func=_cmd_calibrate)


# --------------------------------------------------------------------------------------------- main

_ADDERS: tuple[Callable[[Any], None], ...] = (_add_build, _add_archive, _add_pin, _add_study, _add_human,
                                               _add_evaluate, _add_search, _add_calibrate, _add_params)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``handgrasp`` command."""
    parser = argparse.ArgumentParser(prog="handgrasp",
                                     description="Reproduce Inouye & Valero-Cuevas (IJRR 2013): study, notebooks "
                                     "and book.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in _ADDERS:
        add(sub)
    return parser


def _quiet_stdout() -> None:
    # stdout went away (e.g. `| head`): silence the final flush instead of a second traceback
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _check_book_tools(args: argparse.Namespace) -> None:
    """``build``, ``archive`` and ``pin`` need the checkout and the book's tools: one line if either is missing."""
    if not (args.command == "archive" and args.verify):  # checking a downloaded archive needs no checkout
        require_checkout(f"handgrasp {args.command}")
    try:
        _book_tools()
    except ImportError as exc:  # an install without the extra: every other command still works
        missing = exc.name or str(exc)
        raise HandgraspError(f"handgrasp {args.command} needs the book's tools ({missing} is not installed): "
                             "pip install 'handgrasp[paper]', or set up the checkout as its README says") from None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``handgrasp`` command; returns its exit status."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    terminate_on_sigterm()
    try:
        if args.command in NEEDS_CHECKOUT:
            _check_book_tools(args)
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        _quiet_stdout()
        return 141
    except (KeyboardInterrupt, Terminated) as exc:
        what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        print(f"{what}: rerun the same command to resume from the last checkpoints", file=sys.stderr)
        return 130
    except SchedulerLostError as exc:  # not bad input: a step failed, and a rerun resumes it
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except HandgraspError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"error: {exc.strerror or exc}{where}", file=sys.stderr)
        try:
            sys.stdout.flush()
        except OSError:  # stdout itself failed (e.g. a full disk): do not fail again at exit
            _quiet_stdout()
        return 2
