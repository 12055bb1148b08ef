"""Numbers as the book's prose shows them: one value, or a range that collapses when its ends agree.

A range whose two ends print the same at the chosen precision ("10.788–10.788 N") reads as a typo
and hides the fact that the values coincide. :func:`span` prints such a range as a single value
and says so; notebooks glue its result (``glue("xo_range", prose.span(lo, hi, ".3f", "N"))``).
"""

from __future__ import annotations

import math
from typing import Any

from ..published import paper_value  # the one reading of a claim's number, re-exported for the prose

__all__ = ["number", "span", "pair", "plural", "agree", "of", "rounds_to", "paper_value", "paper_span"]


def number(value: Any, fmt: str = ".2f", unit: str = "") -> str:
    """``value`` formatted with ``fmt`` and followed by ``unit`` (``"–"`` for a missing value).

    Examples
    --------
    >>> number(10.7883, ".2f", "N")
    '10.79 N'
    >>> number(float("nan"), ".2f", "N")
    '–'
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    text = format(float(value), fmt) if not isinstance(value, str) else value
    if not unit:
        return text
    return f"{text} {unit}" if unit != "%" else f"{text} %"


def span(lo: Any, hi: Any, fmt: str = ".2f", unit: str = "", *, same: str = "all") -> str:
    """A range ``lo–hi`` with its unit, or a single value when both ends print the same.

    Parameters
    ----------
    lo, hi : float
        The ends of the range.
    fmt : str
        Format specification of each end (e.g. ``".3f"``, ``".1f"``).
    unit : str
        Unit printed once, after the range (``"N"``, ``"%"`` or ``""``).
    same : str
        Word used when the ends coincide, e.g. ``"all"`` gives ``"10.788 N (all equal)"``;
        ``""`` prints the bare value.

    Examples
    --------
    >>> span(19.3, 20.8, ".1f", "N")
    '19.3–20.8 N'
    >>> span(10.7881, 10.7884, ".3f", "N")
    '10.788 N (all equal)'
    """
    a, b = number(lo, fmt), number(hi, fmt)
    if a == b:
        text = number(lo, fmt, unit)
        return f"{text} ({same} equal)" if same and a != "–" else text
    return f"{a}–{number(hi, fmt, unit)}"


def pair(first: Any, second: Any, fmt: str = ".2f", unit: str = "", *, word: str = "and") -> str:
    """Two values ``"a and b"``; ``"a (both)"`` when they print the same.

    Examples
    --------
    >>> pair(9.961, 9.957, ".2f", "N")
    '9.96 N (both)'
    >>> pair(9.96, 13.6, ".2f", "N")
    '9.96 N and 13.60 N'
    """
    a, b = number(first, fmt, unit), number(second, fmt, unit)
    return f"{a} (both)" if a == b else f"{a} {word} {b}"


def plural(n: Any, word: str, many: str | None = None) -> str:
    """``"1 perturbation"``, ``"3 perturbations"``: a count with its noun in the right number.

    Examples
    --------
    >>> plural(1, "perturbation")
    '1 perturbation'
    >>> plural(2, "study", "studies")
    '2 studies'
    """
    k = int(n)
    return f"{k} {word if k == 1 else (many or word + 's')}"


def agree(n: Any, one: str, many: str) -> str:
    """The verb (or any word) that agrees with the count ``n``: ``one`` for 1, else ``many``.

    Examples
    --------
    >>> f"{plural(1, 'perturbation')} {agree(1, 'was', 'were')} reflected"
    '1 perturbation was reflected'
    >>> f"{of(3, 8)} {agree(3, 'is', 'are')} consistent"
    '3 of 8 are consistent'
    """
    return one if int(n) == 1 else many


def of(k: Any, n: Any, word: str = "", many: str | None = None) -> str:
    """``"9 of 9 designs"``, or ``"all 9 designs"`` / ``"none of the 9 designs"`` at the ends.

    Examples
    --------
    >>> of(8, 10, "design")
    '8 of 10 designs'
    >>> of(9, 9, "diameter")
    'all 9 diameters'
    >>> of(1, 1, "design")
    'the one design'
    """
    k, n = int(k), int(n)
    noun = "" if not word else " " + (word if n == 1 else (many or word + "s"))
    if n == 1 and k == 1:
        return f"the one{noun}"
    if k == n:
        return f"all {n}{noun}"
    if k == 0:
        return f"none of the {n}{noun}"
    return f"{k} of {n}{noun}"


def rounds_to(value: float, shown: str, fmt: str) -> bool:
    """Whether ``value`` printed with ``fmt`` reads ``shown`` (a rounding statement, checked).

    Examples
    --------
    >>> rounds_to(2.8846, "2.89", ".2f")
    False
    >>> rounds_to(2.8846, "2.88", ".2f")
    True
    """
    return format(float(value), fmt) == shown


def paper_span(claim_id: str, fmt: str = ".1f", unit: str = "") -> str:
    """The paper's value of a claim as prose: ``"34.8 N"`` or ``"19.3–20.8 N"``."""
    v = paper_value(claim_id)
    return span(v[0], v[1], fmt, unit, same="") if isinstance(v, tuple) else number(v, fmt, unit)
