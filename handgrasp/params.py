"""Validation of user-facing parameters (notebook ``parameters`` cells, CLI, study configs).

A notebook's first code cell holds the paper's values; papermill may override
them with ``-p name value``.  The second cell calls :func:`validate`, so a wrong
type or an out-of-range value fails *in the first executed cells* with a
message naming the parameter and its allowed range.

Examples
--------
>>> spec = {"mu": Real(0.0, 5.0), "cone_sides": Int(3, 512), "cone": Choice("inscribed", "circumscribed")}
>>> validate({"mu": 0.5, "cone_sides": 8, "cone": "inscribed"}, spec)["cone_sides"]
8
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["Rule", "Real", "Int", "Choice", "Bool", "Str", "validate", "check_value", "describe_value",
           "real_array", "parse_value"]


class Rule:
    """What a parameter may be.

    ``check(value)`` returns the normalised value or raises ``TypeError``/``ValueError``;
    ``describe()`` says in words what is allowed.
    """

    def describe(self) -> str:  # pragma: no cover - every rule overrides it
        """What is allowed, in words (used in every error message)."""
        raise NotImplementedError

    def check(self, value: Any) -> Any:  # pragma: no cover
        """The normalised value; ``TypeError``/``ValueError`` if it is not allowed."""
        raise NotImplementedError


@dataclass(frozen=True)
class Real(Rule):
    """A real number in ``[low, high]`` (``None`` = unbounded); ``open_low`` excludes ``low``.

    NaN is never allowed, infinity only with ``allow_inf`` (then ``+inf`` is allowed in addition to
    the range). Complex numbers and booleans are rejected.
    """

    low: float | None = None
    high: float | None = None
    open_low: bool = False
    allow_inf: bool = False

    def describe(self) -> str:
        """What is allowed, in words."""
        lo = "-inf" if self.low is None else repr(self.low)
        hi = "inf" if self.high is None else repr(self.high)
        extra = " or inf" if self.allow_inf else ""
        return f"a real number in {'(' if self.open_low else '['}{lo}, {hi}]{extra}"

    def check(self, value: Any) -> float:
        """The normalised value, or ``TypeError``/``ValueError``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError
        v = float(value)
        if self.allow_inf and v == math.inf:
            return v
        if not math.isfinite(v):
            raise TypeError
        if self.low is not None and (v < self.low or (self.open_low and v == self.low)):
            raise ValueError
        if self.high is not None and v > self.high:
            raise ValueError
        return v


@dataclass(frozen=True)
class Int(Rule):
    """An integer in ``[low, high]`` (``None`` = unbounded)."""

    low: int | None = None
    high: int | None = None

    def describe(self) -> str:
        """What is allowed, in words."""
        lo = "-inf" if self.low is None else str(self.low)
        hi = "inf" if self.high is None else str(self.high)
        return f"an integer in [{lo}, {hi}]"

    def check(self, value: Any) -> int:
        """The normalised value, or ``TypeError``/``ValueError``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise TypeError
        v = int(value)
        if (self.low is not None and v < self.low) or (self.high is not None and v > self.high):
            raise ValueError
        return v


class Choice(Rule):
    """One of a fixed set of values."""

    def __init__(self, *options: Any) -> None:
        self.options = tuple(options)

    def describe(self) -> str:
        """What is allowed, in words."""
        return "one of " + ", ".join(repr(o) for o in self.options)

    def check(self, value: Any) -> Any:
        """The normalised value, or ``TypeError``/``ValueError``."""
        if isinstance(value, bool) or value not in self.options:
            raise ValueError
        return value


@dataclass(frozen=True)
class Bool(Rule):
    """``True`` or ``False``."""

    def describe(self) -> str:
        """What is allowed, in words."""
        return "True or False"

    def check(self, value: Any) -> bool:
        """The normalised value, or ``TypeError``/``ValueError``."""
        if not isinstance(value, bool):
            raise TypeError
        return value


@dataclass(frozen=True)
class Str(Rule):
    """Any non-empty string."""

    def describe(self) -> str:
        """What is allowed, in words."""
        return "a non-empty string"

    def check(self, value: Any) -> str:
        """The normalised value, or ``TypeError``/``ValueError``."""
        if not isinstance(value, str) or not value:
            raise TypeError
        return value


def validate(values: Mapping[str, Any], spec: Mapping[str, Any]) -> dict[str, Any]:
    """Check ``values`` against ``spec`` and return the normalised values.

    Parameters
    ----------
    values : mapping
        Parameter name → value (e.g. ``{k: globals()[k] for k in spec}`` in a notebook).
    spec : mapping
        Parameter name → one of :class:`Real`, :class:`Int`, :class:`Choice`, :class:`Bool`, :class:`Str`.

    Returns
    -------
    dict
        The values, converted (``int`` for Int, ``float`` for Real).

    Raises
    ------
    ParameterError
        Naming the parameter, the value received and what is allowed.  Unknown
        names (e.g. a typo in ``papermill -p``) are rejected too.
    """
    unknown = sorted(set(values) - set(spec))
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(sorted(spec))}"
        )
    missing = sorted(set(spec) - set(values))
    if missing:
        raise ParameterError(f"missing parameter(s) {', '.join(missing)}")
    out: dict[str, Any] = {}
    for name, rule in spec.items():
        value = values[name]
        try:
            out[name] = rule.check(value)
        except (TypeError, ValueError):
            raise ParameterError(
                f"parameter {name!r} = {value!r} ({type(value).__name__}) is not allowed: "
                f"expected {rule.describe()}"
            ) from None
    return out


def check_value(name: str, value: Any, rule: Rule) -> Any:
    """Validate one value (the same messages as :func:`validate`)."""
    return validate({name: value}, {name: rule})[name]


def describe_value(value: Any) -> str:
    """A short text form of a parameter value for tables and messages."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, default=str)
    return str(value)


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float array; :class:`ParameterError` for complex, boolean or non-numeric input.

    numpy would cast complex numbers to real silently (dropping the imaginary part) and read
    booleans as 0/1: both are mistakes of the caller, so both are refused by name.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be an array of real numbers, got {value!r}") from exc
    if raw.dtype.kind == "c" or (raw.dtype == object and any(isinstance(x, complex) for x in raw.ravel())):
        raise ParameterError(f"{name} must be real, got complex values {value!r}")
    if raw.dtype.kind == "b":
        raise ParameterError(f"{name} must be real numbers, got booleans {value!r}")
    try:
        return np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be an array of real numbers, got {value!r}") from exc


def parse_value(text: str) -> Any:
    """Parse a ``-p NAME VALUE`` value as papermill's command line does.

    ``True``/``False`` → bool, ``None`` → None, then int, then float, else the string itself. It lives
    here, not with the book's tools, so that ``handgrasp study -p`` works without papermill installed.

    Examples
    --------
    >>> [parse_value(t) for t in ("True", "None", "8", "5e-1", "inscribed")]
    [True, None, 8, 0.5, 'inscribed']
    """
    if text == "True":
        return True
    if text == "False":
        return False
    if text == "None":
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text
