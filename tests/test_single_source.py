"""One home per number: the paper's numbers live in ``data/`` and ``params/``, the defaults follow the scenario.

Two rules of the package, checked over every module of ``handgrasp``:

* **no copy of a published number**: a module-level constant (a number, or a number inside a dict,
  tuple or list, or in a class body) may not equal a number the paper prints
  (``data/paper_claims.csv``, read through :func:`handgrasp.published.claims`) or a value of the
  paper's scenario (``params/paper.yaml``, :data:`handgrasp.config.PAPER`), outside the modules that
  are those numbers' home (:data:`HOMES`);
* **no literal default for a scenario parameter**: a public function or method with a parameter
  named after a scenario parameter (a key of :data:`handgrasp.config.SPEC`, or one of the
  :data:`ALIASES` below) has ``None`` as its default (= the scenario's value, resolved inside) or a
  default read from the scenario, never a literal.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import math
import pkgutil
import textwrap
from decimal import Decimal
from pathlib import Path
from typing import Any

import pytest

import handgrasp
from handgrasp import config, published

PACKAGE_DIR = Path(handgrasp.__file__).parent

#: The modules allowed to hold the numbers: the scenario (config), what the paper prints (published)
#: and the data files' schemas (datafiles: column ranges and row counts of the files themselves).
HOMES = {"config.py", "published.py", "datafiles.py"}


# --------------------------------------------------------------------------------------------
# 1. no module keeps its own copy of a published number

def significant_digits(value: float) -> int:
    """Significant digits of a number in its shortest decimal form (24.0 -> 2, 2.89 -> 3, 1e-9 -> 1)."""
    if value == 0 or not math.isfinite(value):
        return 0
    return len(Decimal(repr(float(value))).normalize().as_tuple().digits)


def paper_numbers() -> dict[str, list[float]]:
    """``{"claims": [...], "scenario": [...]}``: the published claims' numbers and the scenario's."""
    c = published.claims()
    claims = [float(v) for col in ("paper_value", "paper_low", "paper_high") for v in c[col] if not math.isnan(v)]
    scenario = [float(v) for v in config.PAPER.values()
                if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return {"claims": claims, "scenario": scenario}


#: Words in a constant's name that announce published numbers (rule (b) of :func:`is_copy`).
PUBLISHED_NAMES = ("PAPER", "PUBLISHED")


def is_copy(target: str, value: int | float, numbers: dict[str, list[float]]) -> str | None:
    """Which kind of published number the literal ``value`` of constant ``target`` copies, or None.

    The rule (chosen so that the small numbers every module uses raise no false alarm):

    a. **by value**: any literal with **at least 3 significant digits** equal to a claim or a scenario
       value (2.89, 5.37, 764.0, 478.0, 13.2, 7.77, a seed): three equal digits are no coincidence.
       Shorter numbers are not compared by value alone: 0, 1, 2, 0.5, 8, 45.0 and 15.0 are as likely
       an index, a size, an angle or a unit factor as a paper number (45.0 deg equals the 45 % of a
       claim, 13 specimens the 13 % of another);
    b. **by name and value**: a float literal equal to a claim, held by a constant whose name says it
       keeps published numbers (``PAPER``, ``PUBLISHED``): the two-digit human grasp quality 24.0 in a
       ``PAPER`` dict. Integers are left out: ``PUBLISHED_COUNTS_3DOF`` holds another paper's routing
       counts (24, 88, ...), which meet the 24.0 N of a claim by chance.
    """
    v = float(value)
    named = any(w in target.upper() for w in PUBLISHED_NAMES)
    for kind, vals in numbers.items():
        if v not in vals:
            continue
        if significant_digits(v) >= 3 or (named and kind == "claims" and isinstance(value, float)):
            return kind
    return None


def _numbers_in(node: ast.AST) -> list[int | float]:
    out: list[int | float] = []
    for n in ast.walk(node):
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            out.append(n.value)
    return out


def module_constants(tree: ast.Module) -> list[tuple[int, str, int | float]]:
    """``(line, target, number)`` of every number in a module-level or class-level assignment."""
    out = []
    bodies = [tree.body] + [n.body for n in tree.body if isinstance(n, ast.ClassDef)]
    for body in bodies:
        for node in body:
            if isinstance(node, ast.Assign):
                target = ", ".join(ast.unparse(t) for t in node.targets)
            elif isinstance(node, ast.AnnAssign) and node.value is not None:
                target = ast.unparse(node.target)
            else:
                continue
            out.extend((node.lineno, target, v) for v in _numbers_in(node.value))
    return out


def copies_in(source: str, numbers: dict[str, list[float]]) -> list[str]:
    """The published numbers a module's source keeps as constants, one line each."""
    return [f"line {line}: {target} holds {value!r} (a {kind} value)"
            for line, target, value in module_constants(ast.parse(source))
            if (kind := is_copy(target, value, numbers)) is not None]


def test_the_rule_finds_a_copy_and_leaves_small_numbers_alone():
    numbers = paper_numbers()
    # the copies human.py held before the numbers had one home
    old = 'PAPER = {"index_miv": 2.89, "thumb_miv": 5.37, "grasp_quality": 24.0}\nSUM = 764.0\n'
    assert len(copies_in(old, numbers)) == 4
    assert copies_in("class Demo:\n    arms = (13.2, 7.77)\n", numbers)  # class bodies count
    # numbers that equal a paper value by chance: counts, unit factors, angles, another paper's counts
    assert copies_in("N = 13\nROUTINGS = 24\nX = (0, 1, 2, 0.5, 45.0, 10.0, 15.0, 1000, 24.0)\n"
                     "PUBLISHED_COUNTS_3DOF = {'N+1': 24, 'N+2a': 88}\n", numbers) == []


def test_no_module_keeps_its_own_copy_of_a_published_number():
    numbers = paper_numbers()
    found = []
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        if path.relative_to(PACKAGE_DIR).as_posix() in HOMES:
            continue
        found += [f"{path.relative_to(PACKAGE_DIR.parent)}: {c}"
                  for c in copies_in(path.read_text(encoding="utf-8"), numbers)]
    assert not found, ("published numbers kept outside their home (read them through handgrasp.published "
                       "or handgrasp.config):\n" + "\n".join(found))


# --------------------------------------------------------------------------------------------
# 2. no literal default for a scenario parameter

#: Parameter names that stand for a scenario parameter under another name, with the scenario keys
#: whose value such a default may have (a SPEC key stands for itself). Left out as too generic to
#: name one quantity: ``k`` (crossover's ``n_top`` / ``n_designs``, but also any "k best"), ``kind``
#: (a data column's kind or an SD reading) and ``sides``. ``object_radius`` is no longer any
#: library parameter's name (the grasp model's field is ``ball_radius``); it stays here so that the
#: old name cannot come back with a literal default of its own.
ALIASES: dict[str, tuple[str, ...]] = {
    "sigma_fraction": ("sigma_centres", "sigma_tensions", "diagnostic_sigma_tensions", "tension_demo_sigma"),
    "min_gain": ("min_relative_gain",),
    "object_radius": ("ball_radius",),
    "ratio": ("torsion_ratio",),
    "floors": ("miv_floor_index", "miv_floor_thumb"),
    "arms_mm": ("tension_demo_flexor_arm_mm", "tension_demo_extensor_arm_mm"),
    "n_iter": ("n_iter_centres", "n_iter_tensions", "tension_demo_iterations", "diagnostic_iterations"),
    "step_deg": ("posture_step_deg",),
    "unique": ("unique_structures",),
    "total": ("tension_sum_index", "tension_sum_thumb", "tension_demo_total"),
}
#: Scenario parameters a page's own parameter also feeds under the same name (the assumptions page's
#: small Monte Carlo runs take ``sensitivity_n_per_class`` designs from ``sensitivity_seed``).
ALSO_READS: dict[str, tuple[str, ...]] = {
    "n_per_class": ("sensitivity_n_per_class",),
    "seed": ("sensitivity_seed", "rounding_seed"),
}
#: Parameters that take the values of a sweep over a scenario parameter, not its value.
SWEEPS = {("handgrasp.assumptions.sensitivity_table", "cone_sides"),
          ("handgrasp.assumptions.cone_effect", "sides")}
#: Known literal defaults in modules outside this change's files (the figure code): each must still
#: be there (so the list shrinks as they are fixed) and no other may appear.
PENDING: set[tuple[str, str]] = set()


def scenario_keys(name: str) -> tuple[str, ...]:
    """The scenario keys a parameter called ``name`` stands for (empty: not a scenario parameter)."""
    own = (name,) if name in config.SPEC else ()
    return own + ALIASES.get(name, ()) + ALSO_READS.get(name, ())


def public_callables() -> list[tuple[str, Any]]:
    """``(qualified name, function)`` of every public function and method defined in ``handgrasp``."""
    out = []
    for info in pkgutil.walk_packages(handgrasp.__path__, "handgrasp."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj) or inspect.isfunction(getattr(obj, "__wrapped__", None)):
                out.append((f"{mod.__name__}.{name}", obj))
            elif inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    fn = getattr(member, "__func__", member)  # staticmethod / classmethod
                    if (mname == "__init__" or not mname.startswith("_")) and inspect.isfunction(fn):
                        out.append((f"{mod.__name__}.{name}.{mname}", fn))
    return out


def _default_nodes(fn: Any) -> dict[str, ast.expr]:
    """The default expressions of a function as written in its source, by parameter name.

    A dataclass's generated ``__init__`` has no source: its defaults are the class body's fields.
    """
    fn = inspect.unwrap(fn)
    try:
        source = inspect.getsource(fn)
    except OSError:
        owner = vars(inspect.getmodule(fn))[fn.__qualname__.split(".")[0]]
        body = ast.parse(textwrap.dedent(inspect.getsource(owner))).body[0]
        assert isinstance(body, ast.ClassDef), fn.__qualname__
        return {n.target.id: n.value for n in body.body
                if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and n.value is not None}
    tree = ast.parse(textwrap.dedent(source))
    node = next(n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)))
    a = node.args
    pos = a.posonlyargs + a.args
    out = dict(zip((p.arg for p in pos[len(pos) - len(a.defaults):]), a.defaults))
    out.update({p.arg: d for p, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None})
    return out


def _is_literal(node: ast.expr) -> bool:
    try:
        ast.literal_eval(node)
    except ValueError:
        return False
    return True


def literal_defaults(qualname: str, fn: Any) -> list[tuple[str, str]]:
    """``(parameter, why)`` for each scenario parameter of ``fn`` whose default is not the scenario's."""
    bad = []
    params = inspect.signature(fn).parameters
    nodes = None
    for p in params.values():
        keys = scenario_keys(p.name)
        if not keys or p.default is inspect.Parameter.empty or p.default is None or (qualname, p.name) in SWEEPS:
            continue
        nodes = nodes if nodes is not None else _default_nodes(fn)
        node = nodes.get(p.name)
        if node is not None and _is_literal(node):
            bad.append((p.name, f"literal default {ast.unparse(node)}"))
            continue
        want = [config.PAPER[k] for k in keys]
        got = p.default
        if not any(got == w or (isinstance(got, tuple) and list(got) == [config.PAPER[k] for k in keys])
                   for w in want):
            bad.append((p.name, f"default {got!r} is none of the scenario's {dict(zip(keys, want))}"))
    return bad


def test_the_default_rule_tells_a_literal_from_a_scenario_read(tmp_path):
    path = tmp_path / "demo_defaults.py"
    path.write_text(textwrap.dedent('''
        from handgrasp import config
        _MU = config.PAPER["mu"]
        def literal(x, index_contact_position=1.0, *, nonnegativity="iterate", mu=None): pass
        def from_scenario(mu=_MU, *, min_gain=config.PAPER["min_relative_gain"], sigma_fraction=None): pass
        def wrong_key(*, seed=config.PAPER["n_top"]): pass
    '''))
    spec = importlib.util.spec_from_file_location("demo_defaults", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert literal_defaults("demo.from_scenario", mod.from_scenario) == []
    assert [b[0] for b in literal_defaults("demo.literal", mod.literal)] == ["index_contact_position", "nonnegativity"]
    assert [b[0] for b in literal_defaults("demo.wrong_key", mod.wrong_key)] == ["seed"]


def test_no_public_signature_carries_a_literal_default_for_a_scenario_parameter():
    found = {(q, p): why for q, fn in public_callables() for p, why in literal_defaults(q, fn)}
    new = {k: v for k, v in found.items() if k not in PENDING}
    assert not new, ("scenario parameters with a default of their own (use None = the scenario's value, "
                     "resolved inside):\n" + "\n".join(f"{q}({p}): {why}" for (q, p), why in sorted(new.items())))
    fixed = PENDING - set(found)
    assert not fixed, f"no longer literal, remove from PENDING: {sorted(fixed)}"


@pytest.mark.parametrize("name", sorted(ALIASES))
def test_every_alias_names_scenario_parameters(name):
    assert name not in config.SPEC and set(ALIASES[name]) <= set(config.SPEC)
