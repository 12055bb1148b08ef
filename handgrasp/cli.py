"""The ``handgrasp`` command (also ``python -m handgrasp``): a thin router.

Subcommands
-----------
build   run the study cache, every notebook (papermill) and the book (see :mod:`handgrasp.book`)
pin     pin nbval reference outputs into a source notebook (see :func:`handgrasp.book.pin`)
human   the human-hand grasp quality (delegates to ``handgrasp.human.cli``)
study   the robot design study (delegates to ``handgrasp.study.cli``)
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

__all__ = ["main"]

#: Subcommands whose arguments are parsed by another module's ``cli(argv)``.
DELEGATED = {
    "human": ("handgrasp.human", "human-hand grasp quality (options: --json --mu --cone-sides --cone --torsion-ratio)"),
    "study": ("handgrasp.study", "robot design study: Monte Carlo, MCMC, cached results"),
}


def _delegate(module: str, argv: list[str]) -> int:
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module:
            print(f"error: {module} is not available in this checkout", file=sys.stderr)
            return 2
        raise
    rc = mod.cli(argv)
    return int(rc or 0)


def build_parser() -> argparse.ArgumentParser:
    from . import book

    parser = argparse.ArgumentParser(
        prog="handgrasp",
        description="Reproduce Inouye & Valero-Cuevas (IJRR 2013): study, notebooks and book.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    book.add_build_parser(sub)
    book.add_pin_parser(sub)
    for name, (_module, help_text) in DELEGATED.items():
        p = sub.add_parser(name, help=help_text, add_help=False)
        p.add_argument("args", nargs=argparse.REMAINDER)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # Delegated subcommands get their arguments untouched (including --help).
    if argv and argv[0] in DELEGATED:
        return _delegate(DELEGATED[argv[0]][0], argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
