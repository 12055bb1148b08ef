"""The one strict YAML reader of the package's input files (parameter files and design files).

PyYAML implements YAML 1.1, whose rules surprise people who type numbers: ``5e-1`` and ``1e-9``
(no decimal point) are read as *strings*, ``yes``/``no``/``on``/``off`` as booleans, ``010`` as the
octal 8, ``1:30`` as the sexagesimal 90 and ``2024-01-01`` as a date; and a key given twice in one
mapping silently keeps the last value. :func:`load_yaml` reads the YAML 1.2 core schema instead:

* null: ``~``, ``null``, ``Null``, ``NULL`` or nothing;
* booleans: ``true``/``True``/``TRUE``, ``false``/``False``/``FALSE`` (nothing else);
* integers: ``[-+]?[0-9]+`` (decimal, even with leading zeros), ``0o17``, ``0x1F``;
* reals: ``[-+]?(.[0-9]+ | [0-9]+(.[0-9]*)?)([eE][-+]?[0-9]+)?`` (so ``1e-9``, ``5e-1``, ``.5``,
  ``+1.``), ``.inf``, ``-.inf``, ``.nan``;
* everything else is a string; no dates, no merge keys (``<<``).

A key given twice in one mapping is an error naming the key and both lines. Every node's position
and source text are kept (:class:`Spans`), so a value with the wrong type can be reported with the
text the user wrote rather than with its Python form.
"""

from __future__ import annotations

import re
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Any

import yaml

__all__ = ["Span", "Spans", "StrictLoader", "load_yaml", "dump_yaml", "kind_of", "YAMLInputError"]

Path_ = tuple[Hashable, ...]


class YAMLInputError(Exception):
    """Not valid (strict) YAML; ``line`` is 1-based (None if unknown). Callers re-raise it as their named error."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message)
        self.line = line


@dataclass(frozen=True)
class Span:
    """Where a node was written: its first line (1-based) and its text as typed."""

    line: int
    text: str


class Spans(dict[Path_, Span]):
    """``{path: Span}`` of every node of a document; a path is a tuple of keys and list indices."""

    def at(self, path: Path_) -> Span | None:
        """The span of ``path``, or None when the value did not come from the file (a default)."""
        return self.get(tuple(path))


_CORE = {
    "tag:yaml.org,2002:null": (r"~|null|Null|NULL|", list("~nN") + [""]),
    "tag:yaml.org,2002:bool": (r"true|True|TRUE|false|False|FALSE", list("tTfF")),
    "tag:yaml.org,2002:int": (r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", list("-+0123456789")),
    "tag:yaml.org,2002:float": (r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                                r"|[-+]?(\.inf|\.Inf|\.INF)|\.nan|\.NaN|\.NAN", list("-+.0123456789")),
}


class StrictLoader(yaml.SafeLoader):
    """A SafeLoader (no arbitrary objects) with the YAML 1.2 core schema and no duplicate keys."""

    yaml_implicit_resolvers: dict[Any, Any] = {}  # filled below with the core schema only


_IMPLICIT = {tag: re.compile(rf"^(?:{regexp})$") for tag, (regexp, _) in _CORE.items()}
for _tag, (_, _first) in _CORE.items():
    StrictLoader.add_implicit_resolver(_tag, _IMPLICIT[_tag], _first)


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)  # "010" is ten (YAML 1.1 would read the octal 8)


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = str(loader.construct_scalar(node)).lower()
    if text.endswith(".inf"):
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    return float(text)


def _construct_bool(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> bool:
    return str(loader.construct_scalar(node)).lower() == "true"


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    first_line: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, Hashable):
            raise YAMLInputError(f"line {key_node.start_mark.line + 1}: a key must be a plain value, got "
                                 f"{kind_of(key)}", key_node.start_mark.line + 1)
        line = key_node.start_mark.line + 1
        if key in first_line:
            raise YAMLInputError(f"line {line}: key {key!r} is given twice (first on line {first_line[key]}); "
                                 "each key may appear once per mapping", line)
        first_line[key] = line
    return loader.construct_mapping(node, deep=deep)


StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
StrictLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)
StrictLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
# YAML 1.1 only: a date is text here, and `<<` an ordinary (hence unknown) key
StrictLoader.yaml_constructors = {k: v for k, v in StrictLoader.yaml_constructors.items()
                                  if k not in ("tag:yaml.org,2002:timestamp", "tag:yaml.org,2002:merge")}


def _spans(node: yaml.Node | None, text: str, path: Path_, out: Spans, loader: StrictLoader) -> None:
    if node is None:
        return
    out[path] = Span(node.start_mark.line + 1, " ".join(text[node.start_mark.index:node.end_mark.index].split()))
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if isinstance(key, Hashable):
                _spans(value_node, text, path + (key,), out, loader)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _spans(item, text, path + (i,), out, loader)


def load_yaml(text: str) -> tuple[Any, Spans]:
    """Read one YAML document by the strict rules of this module.

    Parameters
    ----------
    text : str
        The document.

    Returns
    -------
    data : object
        Plain Python values (dict, list, str, int, float, bool, None).
    spans : Spans
        Line and source text of every node, by path (``()`` is the document itself).

    Raises
    ------
    YAMLInputError
        Not valid YAML (the message says where), more than one document, or a key given twice in
        one mapping (naming the key and both lines).
    """
    loader = StrictLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
        spans = Spans()
        _spans(node, text, (), spans, loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = mark.line + 1 if mark is not None else None
        where = f"line {line}, column {mark.column + 1}: " if mark is not None else ""
        context = f"{exc.context}: " if exc.context else ""
        raise YAMLInputError(f"{where}{context}{exc.problem}", line) from None
    except yaml.YAMLError as exc:
        raise YAMLInputError(" ".join(str(exc).split())) from None
    finally:
        loader.dispose()
    return data, spans


class _StrictDumper(yaml.SafeDumper):
    """SafeDumper that quotes every string the strict reader would read as something else."""


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
    # PyYAML quotes what YAML 1.1 would misread ("yes", "1.5"); "1e-9" it writes bare, and the core
    # schema then reads a number: quote whatever the strict reader resolves to a non-string
    if any(regexp.match(value) for regexp in _IMPLICIT.values()):
        return dumper.represent_scalar("tag:yaml.org,2002:str", value, style="'")
    return dumper.represent_str(value)


_StrictDumper.add_representer(str, _represent_str)


def dump_yaml(data: Any) -> str:
    """``data`` as YAML that :func:`load_yaml` reads back equal (block style, keys in their order)."""
    return yaml.dump(data, Dumper=_StrictDumper, sort_keys=False, default_flow_style=None, width=120,
                     allow_unicode=True)


#: What a value read from YAML is called in messages, by type (bool before int: a bool is an int).
_KIND_WORDS = ((bool, "a boolean"), (int, "an integer"), (float, "a real number"), (str, "text"),
               (list, "a list"), (dict, "a mapping"))


def kind_of(value: Any) -> str:
    """How YAML read a value, in words (for messages: ``"text"``, ``"an integer"``, ...)."""
    if value is None:
        return "null"
    return next((words for kind, words in _KIND_WORDS if isinstance(value, kind)), type(value).__name__)
