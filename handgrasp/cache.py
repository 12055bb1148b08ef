"""Content-addressed stage cache and checkpoints of the study.

A stage's **key** is the SHA-256 of the canonical JSON of

* the stage name,
* the stage's parameters (only those it depends on),
* the seed,
* the code it runs: :func:`code_sources` follows the stage function's references (the helper
  functions it calls and the ``handgrasp`` modules it uses, with everything they import) and
  hashes each module's syntax tree without docstrings, so a comment, a docstring or a module the
  stage never reaches (plotting, the book, the command line) does not rerun it,
  (:data:`NOT_CODE` excepted: parameter values enter the key as values),
* the SHA-256 of every file in ``data/`` (the papers' claims and digitised figures only for the
  summary),
* the keys of the upstream stages.

Each finished stage folder holds a ``manifest.json`` (written last, atomically, checksummed)
listing its inputs and output files. A stage is *cached* when the manifest reads back valid,
its key equals the expected key and every listed output passes
:func:`handgrasp.storage.read_result`. Otherwise :func:`status` says why it must be recomputed:
no results yet, parameters changed (with the old → new values), library source changed (with
the files), data changed, an upstream stage changed, or a results file is corrupted.

Checkpoints of an unfinished stage live in ``<stage>/.checkpoints/<key>/``: a checkpoint made
under another key is never reused. They are deleted once the stage's manifest is written.

A stage is never computed twice in one results tree: :func:`index_stage` notes which folder holds
a finished stage's key (``<tree>/.stage-keys/<key>``), and a study that needs the same key in
another folder copies it (:func:`copy_stage`; e.g. the human hand's stage, which every scenario
with the same grasp model shares, or a calibration candidate equal to the calibrated reading).
"""

from __future__ import annotations

import ast
import fnmatch
import hashlib
import importlib
import importlib.util
import inspect
import json
import shutil
import sys
import textwrap
import types
from collections.abc import Callable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any, cast

import pandas as pd

from . import faults
from .errors import ResultsFileError
from .paths import DATA_DIR
from .provenance import canonical_json, record
from .storage import atomic_write_bytes, meta_path, read_json, read_result, read_table, write_json, write_table

__all__ = [
    "source_hash",
    "module_closure",
    "code_sources",
    "source_hashes",
    "data_hashes",
    "stage_key",
    "inputs",
    "status",
    "write_manifest",
    "index_stage",
    "indexed_stage",
    "copy_stage",
    "KEY_INDEX",
    "Checkpoints",
]

PACKAGE_DIR = Path(__file__).resolve().parent
PACKAGE = "handgrasp"

#: Files in ``data/`` that describe rather than feed the computation. A provenance record is checked
#: when its table loads (a wrong one is an error, never another result), so editing its prose must
#: not rerun a stage.
DATA_EXCLUDE = ("README.md", "*.provenance.json")

MANIFEST = "manifest.json"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class _StripDocstrings(ast.NodeTransformer):
    def _strip(self, node: Any) -> Any:
        self.generic_visit(node)
        body = getattr(node, "body", None) or []
        first = body[0] if body else None
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
            node.body = body[1:] or [ast.Pass()]
        return node

    visit_Module = visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _strip


#: Where the syntax-tree results of source texts are kept between processes (beside the bytecode).
TEXT_CACHE_DIR = PACKAGE_DIR / "__pycache__" / "handgrasp-sources"


@lru_cache(maxsize=1)
def _text_cache_tag() -> str:
    # a result read back must be one this interpreter and this file's code would compute
    return hashlib.sha256((sys.version + "\0" + Path(__file__).read_text(encoding="utf-8")).encode()).hexdigest()[:16]


def _by_text(kind: str, text: str, compute: Callable[[str], Any], valid: Callable[[Any], bool]) -> Any:
    """``compute(text)``, a pure function of the source text, kept in :data:`TEXT_CACHE_DIR`.

    Every process that computes a stage key (each book page, worker and command) parses the same
    modules: a result is stored once under the SHA-256 of the text, the interpreter's version and
    this module's own code, so an edited file, another Python or a changed hashing rule is never
    served an old result. An unreadable entry, or one whose value fails ``valid``, is computed
    again; a folder that cannot be written only costs the time.
    """
    path = TEXT_CACHE_DIR / _text_cache_tag() / f"{kind}-{hashlib.sha256(text.encode()).hexdigest()}.json"
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(stored, dict) and stored.get("kind") == kind and valid(stored["value"]):
            return stored["value"]
    except (OSError, ValueError, KeyError):
        pass
    value = compute(text)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, json.dumps({"kind": kind, "value": value}).encode())
    except OSError:
        pass
    return value


def _source_hash(text: str) -> str:
    tree = _StripDocstrings().visit(ast.parse(textwrap.dedent(text)))
    return hashlib.sha256(ast.dump(tree, include_attributes=False).encode()).hexdigest()


@lru_cache(maxsize=None)
def source_hash(text: str) -> str:
    """SHA-256 of Python source by meaning: its syntax tree without docstrings.

    Comments and layout never enter a syntax tree, so documentation edits do not change it.
    Cached by the text itself (a pure function of it), in the process and between processes
    (:func:`_by_text`): every stage key of a study hashes the same modules, and parsing them
    dominated the cost of computing a key.
    """
    return cast(str, _by_text("source_hash", text, _source_hash, _is_sha256))


def _is_sha256(value: Any) -> bool:
    return isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value)


def _is_import_list(value: Any) -> bool:
    def statement(st: Any) -> bool:
        if not isinstance(st, list):
            return False
        if len(st) == 2:  # import a, b
            return st[0] == 0 and _is_str_list(st[1])
        # from <level dots><module> import a, b
        return (len(st) == 3 and isinstance(st[0], int) and st[0] >= 0 and isinstance(st[1], str)
                and _is_str_list(st[2]))
    return isinstance(value, list) and all(statement(st) for st in value)


def _is_str_list(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(x, str) for x in value)


def _module_file(name: str) -> Path | None:
    mod = sys.modules.get(name) or importlib.import_module(name)
    f = getattr(mod, "__file__", None)
    return Path(f).resolve() if f else None


def _rel(path: Path) -> str:
    return path.relative_to(PACKAGE_DIR).as_posix()


def _is_module(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, AttributeError, ValueError):
        return False


def _import_statements(text: str) -> list[list[Any]]:
    """Every import statement of a module's text.

    ``[0, [names]]`` for ``import``, ``[level, module, [names]]`` for ``from``.
    """
    out: list[list[Any]] = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            out.append([0, [a.name for a in node.names]])
        elif isinstance(node, ast.ImportFrom):
            out.append([node.level, node.module or "", [a.name for a in node.names]])
    return out


@lru_cache(maxsize=None)
def _imports_of(name: str) -> tuple[str, ...]:
    """``handgrasp`` modules imported anywhere in module ``name`` (static: its syntax tree)."""
    path = _module_file(name)
    if path is None:
        return ()
    statements = _by_text("imports", path.read_text(encoding="utf-8"), _import_statements, _is_import_list)
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for st in statements:
        if len(st) == 2:
            found.update(a for a in st[1] if a.split(".")[0] == PACKAGE)
            continue
        level, module, names = st
        if level:
            base = pkg.split(".")
            base = base[:len(base) - level + 1]
            mod = ".".join(base + ([module] if module else []))
        else:
            mod = module
        if mod.split(".")[0] != PACKAGE:
            continue
        for a in names:
            sub = f"{mod}.{a}"
            found.add(sub if _is_module(sub) else mod)
    # A submodule import also runs its package's __init__, but a package __init__ here only
    # re-exports names: it is a dependency only where its own names are used (``mod`` above).
    found.discard(name)
    return tuple(sorted(found))


def module_closure(name: str) -> set[str]:
    """Module ``name`` and every ``handgrasp`` module it imports, transitively (names)."""
    seen: set[str] = set()
    todo = [name]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(_imports_of(m))
    return seen


def _names_in(source: str) -> list[str]:
    tree = ast.parse(textwrap.dedent(source))
    node = tree.body[0]
    body = node.body if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else [node]
    defaults: list[ast.expr | None] = ([*node.args.defaults, *node.args.kw_defaults]
                                       if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else [])
    return sorted({n.id for part in list(body) + [d for d in defaults if d is not None] for n in ast.walk(part)
                   if isinstance(n, ast.Name)})


def _names(fn: Callable) -> set[str]:
    """Names a function's body uses (annotations are not code that runs)."""
    return set(_by_text("names", inspect.getsource(fn), _names_in, _is_str_list))


#: Modules whose source is not part of any key: the parameter registry and its rules (every value a
#: stage uses is in its key, resolved: see :func:`handgrasp.study.schema.stage_params`, so adding a
#: page's parameter does not rerun the study), the executor (how jobs are run never changes what
#: they compute: results are tested identical for any number of workers and schedulers) and the
#: fault injection of the tests.
NOT_CODE = ("handgrasp.config", "handgrasp.params", "handgrasp.executor", "handgrasp.faults")


def code_sources(fn: Callable) -> dict[str, str]:
    """``{file: source hash}`` of the code a function runs.

    The function itself and every function of its own module it refers to are hashed by their
    own source (``<file>:<qualname>``); every ``handgrasp`` module or object of another module it
    refers to brings that module's :func:`module_closure`, each module hashed whole
    (:func:`source_hash`).
    """
    out: dict[str, str] = {}
    modules: set[str] = set()
    todo, seen = [fn], set()
    while todo:
        f = inspect.unwrap(todo.pop())  # a decorated function (functools.wraps) by its own source
        if f in seen:
            continue
        seen.add(f)
        # a function of the package always has a source file (getsourcefile is None only for builtins)
        path = Path(cast(str, inspect.getsourcefile(f))).resolve()
        out[f"{_rel(path)}:{f.__qualname__}"] = source_hash(inspect.getsource(f))
        for name in _names(f):
            obj = f.__globals__.get(name)
            if isinstance(obj, types.ModuleType):
                if obj.__name__.split(".")[0] == PACKAGE:
                    modules.add(obj.__name__)
            elif getattr(obj, "__module__", "").split(".")[0] == PACKAGE:
                if obj.__module__ == f.__module__ and inspect.isfunction(obj):
                    todo.append(obj)
                else:
                    modules.add(obj.__module__)
    for name in sorted({c for m in modules for c in module_closure(m)} - set(NOT_CODE)):
        mpath = _module_file(name)
        if mpath is not None:
            out[_rel(mpath)] = source_hash(mpath.read_text(encoding="utf-8"))
    return dict(sorted(out.items()))


def source_hashes(package_dir: Path = PACKAGE_DIR) -> dict[str, str]:
    """``{relative path: source hash}`` of every Python file of the package (for reports and tests)."""
    return {p.relative_to(package_dir).as_posix(): source_hash(p.read_text(encoding="utf-8"))
            for p in sorted(package_dir.rglob("*.py"))}


def data_hashes(data_dir: Path = DATA_DIR) -> dict[str, str]:
    """``{file name: sha256}`` of every file under ``data/``."""
    if not data_dir.is_dir():
        return {}
    return {p.relative_to(data_dir).as_posix(): _sha(p) for p in sorted(data_dir.rglob("*"))
            if p.is_file() and not any(fnmatch.fnmatchcase(p.name, pat) for pat in DATA_EXCLUDE)}


def inputs(stage: str, params: Mapping[str, Any], seed: int | None, upstream: Mapping[str, str],
           sources: Mapping[str, str] | None = None, data: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Everything a stage's key is made of, as a JSON-serialisable dict."""
    return {
        "stage": stage,
        "params": dict(params),
        "seed": seed,
        "sources": dict(source_hashes() if sources is None else sources),
        "data": dict(data_hashes() if data is None else data),
        "upstream": dict(upstream),
    }


def stage_key(inp: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of :func:`inputs`."""
    return hashlib.sha256(canonical_json(inp).encode()).hexdigest()


def _diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    out = []
    for k in sorted(set(old) | set(new)):
        if k not in old:
            out.append(f"{k} added")
        elif k not in new:
            out.append(f"{k} removed")
        elif canonical_json(old[k]) != canonical_json(new[k]):
            out.append(f"{k} {old[k]!r} → {new[k]!r}")
    return out


def status(stage_dir: Path, inp: Mapping[str, Any]) -> tuple[bool, str]:
    """Is the stage in ``stage_dir`` cached for inputs ``inp``? ``(True, "cached (key …)")`` or ``(False, reason)``."""
    key = stage_key(inp)
    mpath = Path(stage_dir) / MANIFEST
    if not mpath.exists():
        return False, "no results yet"
    try:
        man, _ = read_json(mpath)
    except ResultsFileError as exc:
        return False, f"results file corrupted: {exc}"
    if man.get("key") != key:
        old = man.get("inputs", {})
        reasons = []
        d = _diff(old.get("params", {}), inp["params"])
        if d:
            reasons.append("parameters changed (" + "; ".join(d) + ")")
        if old.get("seed") != inp["seed"]:
            reasons.append(f"seed changed ({old.get('seed')} → {inp['seed']})")
        d = _diff(old.get("sources", {}), inp["sources"])
        if d:
            reasons.append("library source changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        d = _diff(old.get("data", {}), inp["data"])
        if d:
            reasons.append("data changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        d = _diff(old.get("upstream", {}), inp["upstream"])
        if d:
            reasons.append("upstream changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        return False, "; ".join(reasons) or "key changed"
    for name in man.get("files", []):
        try:
            read_result(Path(stage_dir) / name)
        except ResultsFileError as exc:
            return False, f"results file corrupted: {exc}"
    return True, f"cached (key {key[:8]}…)"


#: Folder of a results tree naming, per stage key, the stage folder that holds it.
KEY_INDEX = ".stage-keys"


def index_stage(tree: Path, key: str, stage_dir: Path) -> None:
    """Note that ``stage_dir`` (a folder inside the results tree ``tree``) holds the finished stage ``key``."""
    atomic_write_bytes(Path(tree) / KEY_INDEX / key, Path(stage_dir).relative_to(tree).as_posix().encode())


def indexed_stage(tree: Path, key: str, inp: Mapping[str, Any]) -> Path | None:
    """The folder of ``tree`` that holds the stage with inputs ``inp`` (key ``key``), cached; else None."""
    try:
        rel = (Path(tree) / KEY_INDEX / key).read_text()
    except (OSError, UnicodeDecodeError):
        return None
    src = Path(tree) / rel
    return src if status(src, inp)[0] else None


def copy_stage(src: Path, dst: Path) -> None:
    """Copy a finished stage's outputs, their sidecars and its manifest (last) from ``src`` to ``dst``.

    Every file is written atomically and the manifest last, so ``dst`` is either not finished or
    holds the whole stage, byte for byte as ``src``.
    """
    man, _ = read_json(Path(src) / MANIFEST)
    Path(dst).mkdir(parents=True, exist_ok=True)
    for name in [*man["files"], MANIFEST]:
        a, b = Path(src) / name, Path(dst) / name
        for f, g in ((a, b), (meta_path(a), meta_path(b))):
            atomic_write_bytes(g, f.read_bytes())


def write_manifest(stage_dir: Path, inp: Mapping[str, Any], files: list[str]) -> str:
    """Record a finished stage (after its outputs are written); return its key."""
    key = stage_key(inp)
    man = {"stage": inp["stage"], "key": key, "files": sorted(files), "inputs": dict(inp)}
    write_json(Path(stage_dir) / MANIFEST, man, record(inp["params"], inp["seed"], stage=inp["stage"], key=key))
    return key


class Checkpoints:
    """Atomic, checksummed JSON checkpoints of one stage run, scoped by its key.

    Parameters
    ----------
    stage_dir : Path
        The stage's results folder.
    key : str
        The stage key; checkpoints live in ``stage_dir/.checkpoints/<key[:16]>/``.
    """

    def __init__(self, stage_dir: Path, key: str, log: Callable[[str], None] | None = None):
        self.stage_dir = Path(stage_dir)
        self.stage = self.stage_dir.name
        # where the fault injection of the tests sees it: a band seed's stage (<study>/bands/seeds/<seed>/
        # <stage>), which runs beside the study's own, is "band/<stage>", so "step1/…" means the study's
        self.where = f"band/{self.stage}" if self.stage_dir.parts[-4:-2] == ("bands", "seeds") else self.stage
        self.root = Path(stage_dir) / ".checkpoints"
        self.dir = self.root / key[:16]
        self.key = key
        self.log = log

    def path(self, name: str) -> Path:
        """File of the JSON checkpoint ``name``."""
        return self.dir / f"{name}.json"

    def save(self, name: str, obj: Any) -> None:
        """Save a JSON checkpoint (atomically, checksummed)."""
        write_json(self.path(name), obj, {"stage_key": self.key, "checkpoint": name}, compact=True)
        faults.after_checkpoint(self.where, name)

    def load(self, name: str) -> Any | None:
        """The checkpoint ``name``, or None if absent; a corrupted one is reported and ignored."""
        p = self.path(name)
        if not p.exists():
            return None
        try:
            obj, _ = read_json(p)
        except ResultsFileError as exc:
            if self.log:
                self.log(f"  checkpoint {name} ignored: {exc}")
            return None
        return obj

    def require(self, name: str) -> Any:
        """The checkpoint ``name``, which must exist.

        One that vanished after it was saved means that another process is using the folder (or a
        disk failure): an error, never a silent ``None``.
        """
        obj = self.load(name)
        if obj is None:
            raise ResultsFileError(f"checkpoint {name} of {self.stage_dir} vanished or broke after it was saved: "
                                   "is another process using this results folder?")
        return obj

    def save_table(self, name: str, df: pd.DataFrame) -> None:
        """Save a table checkpoint ``<name>.csv`` (atomically, checksummed)."""
        write_table(self.dir / f"{name}.csv", df, {"stage_key": self.key, "checkpoint": name})
        faults.after_checkpoint(self.where, name)

    def load_table(self, name: str) -> pd.DataFrame | None:
        """A table checkpoint, or None if absent; a corrupted one is reported and ignored."""
        p = self.dir / f"{name}.csv"
        if not p.exists():
            return None
        try:
            return read_table(p)[0]
        except ResultsFileError as exc:
            if self.log:
                self.log(f"  checkpoint {name} ignored: {exc}")
            return None

    def require_table(self, name: str) -> pd.DataFrame:
        """The table checkpoint ``name``, which must exist (see :meth:`require`)."""
        df = self.load_table(name)
        if df is None:
            raise ResultsFileError(f"checkpoint {name}.csv of {self.stage_dir} vanished or broke after it was "
                                   "saved: is another process using this results folder?")
        return df

    def discard(self, name: str) -> None:
        """Delete a checkpoint and its sidecar (absent ones are fine)."""
        for p in (self.path(name), self.path(name).with_name(self.path(name).name + ".meta.json")):
            p.unlink(missing_ok=True)

    def clear(self) -> None:
        """Remove every checkpoint of the stage (all keys)."""
        shutil.rmtree(self.root, ignore_errors=True)
