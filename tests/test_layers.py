"""The layers of DESIGN.md section 2 hold: imports go one way and no package has a cycle.

The import graph is read from the source (``ast``, every ``import`` in a module, at any
depth, so imports inside functions count too). ``from package import name`` depends on
the module ``package.name`` when there is one, else on ``package`` itself; importing a
submodule is not counted as depending on its parent package's ``__init__``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mrlsp_env", "agents", "benchmarks")
#: ``(lower, higher)``: ``lower`` must never import ``higher``.
FORBIDDEN = {("mrlsp_env", "agents"), ("mrlsp_env", "benchmarks"), ("agents", "benchmarks")}
#: The biggest Python source file, and Rust file, allowed [lines].
MAX_PYTHON_LINES = 600
MAX_RUST_LINES = 800


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            if "results" in path.relative_to(ROOT).parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
        for stub in (ROOT / package).rglob("*.pyi"):  # compiled extension modules
            out[".".join(stub.relative_to(ROOT).with_suffix("").parts)] = stub
    return out


def import_graph() -> dict[str, set[str]]:
    """``{module: modules of the three packages it imports}``."""
    modules = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    edges: dict[str, set[str]] = {m: set() for m in modules}
    for module, path in modules.items():
        if path.suffix == ".pyi":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
                    for _ in range(node.level - 1):
                        package = package.rpartition(".")[0]
                    base = f"{package}.{base}" if base else package
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                    for a in node.names
                ]
            else:
                continue
            for target in targets:
                found = resolve(target)
                if found and found != module:
                    edges[module].add(found)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_checker_sees_an_upward_import_and_a_cycle():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}
    assert cycles(edges) == [["a", "b", "c"]]
    graph = import_graph()
    # Known edges, so the graph is not trivially empty.
    assert "mrlsp_env.maps.world" in graph["mrlsp_env.maps.office"]
    assert "mrlsp_env._core" in graph["mrlsp_env.grid"]
    assert "agents.frontier_agent" in graph["agents.optimistic"]


def test_imports_go_one_way():
    upward = sorted(
        (a, b)
        for a, targets in import_graph().items()
        for b in targets
        if (a.split(".")[0], b.split(".")[0]) in FORBIDDEN
    )
    assert not upward, f"imports against the layers (lower -> higher): {upward}"


def test_no_package_has_an_import_cycle():
    assert not cycles(import_graph())


@pytest.mark.parametrize(
    ("pattern", "limit"),
    [("**/*.py", MAX_PYTHON_LINES), ("crates/**/*.rs", MAX_RUST_LINES)],
)
def test_no_source_file_is_over_the_size_limit(pattern, limit):
    roots = [ROOT / p for p in (*PACKAGES, "tests", "examples", "scripts")]
    if pattern.endswith(".rs"):
        files = sorted(ROOT.glob(pattern))
    else:
        files = sorted(f for r in roots for f in r.rglob("*.py"))
    files = [f for f in files if "target" not in f.parts and "results" not in f.parts]
    assert files
    long = {
        str(f.relative_to(ROOT)): n
        for f in files
        if (n := len(f.read_text(encoding="utf-8").splitlines())) > limit
    }
    assert not long, f"files over {limit} lines; split them by responsibility: {long}"


def test_readme_layout_names_every_module():
    import fnmatch
    import re

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("## Layout", 1)[1].split("```")[1]
    tokens = set(re.findall(r"[\w*./-]+", block))
    patterns = [t for t in tokens if "*" in t]

    def named(name: str) -> bool:
        return name in tokens or any(fnmatch.fnmatch(name, p) for p in patterns)

    missing = []
    for package in PACKAGES:
        assert f"{package}/" in tokens, f"{package}/ is not in the README's Layout"
        for path in sorted((ROOT / package).iterdir()):
            if path.name.startswith(("_", ".")) or path.name in ("results", "__pycache__"):
                continue
            if path.suffix == ".py" and not named(path.name):
                missing.append(f"{package}/{path.name}")
            if path.is_dir() and not named(f"{path.name}/"):
                missing.append(f"{package}/{path.name}/")
    for folder in ("crates/mrlsp-core/", "crates/mrlsp-py/", "docs/", "tests/", "examples/"):
        if folder not in tokens:
            missing.append(folder)
    assert not missing, f"the README's Layout section does not name: {missing}"
