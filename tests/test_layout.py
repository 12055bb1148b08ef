"""The shape of the code base: one-way imports and a repository that explains itself."""

import ast
import re
import subprocess
import sys
from pathlib import Path

from handgrasp.paths import ROOT

PACKAGE = ROOT / "handgrasp"


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _top_level_imports(path: Path) -> set[str]:
    """handgrasp modules imported at module level (what runs when the module is imported)."""
    name = _module(path)
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = pkg.split(".")[:len(pkg.split(".")) - node.level + 1]
            mod = ".".join(base + ([node.module] if node.module else []))
            for a in node.names:
                sub = f"{mod}.{a.name}"
                is_mod = (ROOT / sub.replace(".", "/")).with_suffix(".py").exists() or (ROOT / sub.replace(".", "/")).is_dir()
                out.add(sub if is_mod else mod)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "handgrasp")
    return out - {name}


def _graph() -> dict[str, set[str]]:
    """Module -> modules it imports at top level; an import of a package stands for the modules
    its ``__init__`` imports (a package ``__init__`` only re-exports)."""
    raw = {_module(p): _top_level_imports(p) for p in PACKAGE.rglob("*.py")}
    packages = {_module(p) for p in PACKAGE.rglob("__init__.py")}

    def expand(d: str, seen: frozenset = frozenset()) -> set[str]:
        if d not in packages:
            return {d}
        return {x for e in raw.get(d, ()) - seen for x in expand(e, seen | {d})}

    return {m: {x for d in deps for x in expand(d)} - {m} for m, deps in raw.items() if m not in packages}


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One cycle of a directed graph (empty if there is none), by depth-first search."""
    colour: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str]:
        colour[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if colour.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d in graph and colour.get(d) is None:
                found = visit(d)
                if found:
                    return found
        stack.pop()
        colour[m] = 2
        return []

    for m in sorted(graph):
        if colour.get(m) is None:
            found = visit(m)
            if found:
                return found
    return []


def test_the_cycle_finder_finds_cycles():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_no_import_cycle_between_modules():
    cycle = find_cycle(_graph())
    assert cycle == [], "import cycle: " + " -> ".join(cycle)



#: What ``import handgrasp.cli`` must not load: the book's tools (only build, archive and pin use
#: them) and sympy (only ``verify_admissible``). Each would add a fifth to every command's start-up.
LAZY_MODULES = ("papermill", "nbformat", "sympy", "handgrasp.book", "handgrasp.symbolic")


def loaded_by(imports: str, modules: tuple[str, ...]) -> list[str]:
    """Which of ``modules`` a fresh interpreter has loaded after the statement ``imports``."""
    code = f"import sys; {imports}; print([m for m in {modules!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return ast.literal_eval(out.strip())


def test_the_command_line_starts_without_the_book_tools_or_sympy():
    loaded = loaded_by("import handgrasp, handgrasp.cli", LAZY_MODULES)
    assert loaded == [], f"import handgrasp.cli loaded {loaded}"
    import handgrasp
    from handgrasp.symbolic import verify_admissible

    assert handgrasp.verify_admissible is verify_admissible  # still there, on first use


#: What a book page's kernel must not load: the tools that run, read and write notebooks (only the
#: build uses them). Every page imports the book's facts, downloads or prose modules.
PAGE_LAZY_MODULES = ("papermill", "nbformat", "nbclient")


def test_a_book_pages_imports_leave_out_the_notebook_tools():
    loaded = loaded_by("from handgrasp.book import downloads, facts, prose, environment", PAGE_LAZY_MODULES)
    assert loaded == [], f"a book page's imports loaded {loaded}"


#: How the developers' notes outside this repository are named (the shared folder beside the checkout,
#: the method and fast-path notes, the style guide), as patterns; a mention of any of them, even
#: without its extension, is a reference a user of this repository cannot follow.
OUTSIDE_DOCUMENTS = (r"\.\./" + "shared", "method" + r"\.md", "fast-" + "metrics", "style" + r"\.md")


def test_outside_document_patterns_find_mentions():
    pattern = re.compile("|".join(OUTSIDE_DOCUMENTS))
    assert pattern.search("see fast-" + "metrics 4.3") and pattern.search("../" + "shared/paper")
    assert not pattern.search("see the book's methods (§ fast-inradius)")


def test_no_reference_to_documents_outside_the_repository():
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    pattern = re.compile("|".join(OUTSIDE_DOCUMENTS))
    hits = [f for f in files if f not in ("environment.lock", "tests/test_layout.py")
            and (ROOT / f).is_file() and pattern.search((ROOT / f).read_text(encoding="utf-8", errors="ignore"))]
    assert hits == [], hits


DOC_ROLE = re.compile(r"\{doc\}`(?:[^`<]*<)?([^`<>]+)>?`")


def _doc_targets(text: str) -> list[str]:
    return [m.group(1).strip() for m in DOC_ROLE.finditer(text)]


def test_doc_role_parser_reads_both_forms():
    assert _doc_targets("see {doc}`methods` and {doc}`the chapter <../design_search>`.") == [
        "methods", "../design_search"]


def test_every_doc_link_names_a_page_of_the_book():
    """A ``{doc}`` link in a book page or notebook names an existing page (notebooks live in book/figures/).

    Sphinx reports a dangling link only when the whole book is built; this finds it in a second.
    """
    book = ROOT / "book"
    pages = {p.relative_to(book).with_suffix("").as_posix() for p in book.glob("*.md")}
    pages |= {"figures/" + p.stem for p in (ROOT / "notebooks").glob("*.ipynb")}
    sources = [(p, "") for p in book.glob("*.md")] + [(p, "figures") for p in (ROOT / "notebooks").glob("*.ipynb")]
    dangling = []
    for path, docdir in sources:
        for target in _doc_targets(path.read_text(encoding="utf-8")):
            if target.startswith("/"):
                resolved = target.lstrip("/")
            else:
                resolved = (Path(docdir) / target).as_posix()
                parts: list[str] = []
                for part in resolved.split("/"):
                    if part == "..":
                        if parts:
                            parts.pop()
                    elif part not in ("", "."):
                        parts.append(part)
                resolved = "/".join(parts)
            if resolved not in pages:
                dangling.append(f"{path.relative_to(ROOT)}: {target}")
    assert dangling == [], dangling
