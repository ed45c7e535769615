"""The package's architecture, checked from its source: imports point one way down the layers
(docs/architecture.md), no module imports itself back through others, the public API never reaches
the command line, and controllers/ stays free of MuJoCo and of the rest of the package.

Every import counts: at the top, inside functions and under TYPE_CHECKING. The checker is
tested on a small package made here, so that it is known to catch what it looks for.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "scotch_yoke_sim"
SOURCES = {PACKAGE: ROOT / "scotch_yoke_sim", f"{PACKAGE}.controllers": ROOT / "controllers"}

LAYERS = (
    ("_version", "errors", "registry"),  # foundation: imports nothing of the package but each other
    ("controllers",),  # control design, free of MuJoCo (installed as scotch_yoke_sim.controllers)
    ("models", "scenarios"),  # data: the MJCF and the shipped scenario files
    ("model",),  # parameters, closed forms, the compiled plant, the trace's columns
    ("metrics",),  # figures of merit streamed from the trace, verdicts
    ("sizing",),  # motors and bearings: their limits, verdicts, rating lives
    ("config",),  # scenarios: typed settings, loader, sweeps, limits
    ("sim",),  # the step kernel, back ends, the run loop, OS interrupts
    ("rundir",),  # run folders and their files
    ("recording",),  # MCAP and Rerun
    ("reports",),  # tables, plots, report.md/html
    ("runner",),  # single runs, batched sweeps, Dask
    ("studies",),  # spring design, off-design, tolerance, controller
    ("", "api", "results"),  # the public API ("" is the package's __init__)
    ("cli", "__main__"),  # the command line
)
"""Lowest first: a module may import its own layer and the layers below it."""

HEAVY = ("mujoco", "rerun", "matplotlib", "pyarrow", "dask", "distributed")


def modules(sources: dict[str, Path]) -> dict[str, Path]:
    """{dotted module name: file} of every module under the given packages."""
    found = {}
    for package, folder in sources.items():
        for f in sorted(folder.rglob("*.py")):
            parts = [package, *f.relative_to(folder).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = f
    return found


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The modules `name` imports (absolute names; for `from pkg import x`, pkg.x where x is a module)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for a in node.names:
                out.add(f"{base}.{a.name}" if f"{base}.{a.name}" in known else base)
    return out


def graph(sources: dict[str, Path]) -> dict[str, set[str]]:
    """{module: the package's modules it imports}."""
    known = modules(sources)
    return {m: {t for t in imports(m, f, known) if t in known and t != m} for m, f in known.items()}


def layer_of(module: str, package: str = PACKAGE) -> int:
    rest = module[len(package) + 1:] if module != package else ""
    head = rest.split(".")[0]
    for k, names in enumerate(LAYERS):
        if head in names:
            return k
    raise AssertionError(f"{module}: in no layer of LAYERS (add its folder there and to docs/architecture.md)")


def upward(g: dict[str, set[str]], package: str = PACKAGE) -> list[str]:
    """Imports from a lower layer to a higher one."""
    return sorted(f"{m} -> {t}" for m, ts in g.items() for t in ts
                  if layer_of(t, package) > layer_of(m, package))


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected groups of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return found


def reaches(g: dict[str, set[str]], start: str, prefix: str) -> list[str]:
    """A chain of imports from `start` to a module under `prefix`, or []."""
    seen, todo = {start: [start]}, [start]
    while todo:
        m = todo.pop()
        for t in sorted(g.get(m, ())):
            if t not in seen:
                seen[t] = seen[m] + [t]
                if t == prefix or t.startswith(prefix + "."):
                    return seen[t]
                todo.append(t)
    return []


# -- the package ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def package_graph() -> dict[str, set[str]]:
    return graph(SOURCES)


def test_every_module_is_in_a_layer(package_graph) -> None:
    for m in package_graph:
        layer_of(m)


def test_no_import_points_up_the_layers(package_graph) -> None:
    assert upward(package_graph) == []


def test_no_import_circle(package_graph) -> None:
    assert cycles(package_graph) == []


@pytest.mark.parametrize("public", [PACKAGE, f"{PACKAGE}.api", f"{PACKAGE}.results"])
def test_public_api_never_reaches_the_command_line(package_graph, public) -> None:
    assert reaches(package_graph, public, f"{PACKAGE}.cli") == []


def test_controllers_are_free_of_mujoco_and_of_the_package() -> None:
    known = modules(SOURCES)
    for m, f in known.items():
        if not m.startswith(f"{PACKAGE}.controllers"):
            continue
        for t in imports(m, f, known):
            assert t.split(".")[0] not in HEAVY, f"{m} imports {t}"
            assert not t.startswith(PACKAGE) or t.startswith(f"{PACKAGE}.controllers"), f"{m} imports {t}"


# -- the checker, on a package made to break each rule -------------------------------------------

def _toy(tmp_path: Path, files: dict[str, str]) -> dict[str, set[str]]:
    root = tmp_path / PACKAGE
    for rel, text in {"__init__.py": "", **files}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return graph({PACKAGE: root})


def test_checker_finds_an_upward_import(tmp_path) -> None:
    g = _toy(tmp_path, {"model/__init__.py": "", "model/plant.py": "from ..sim import loop\n",
                        "sim/__init__.py": "", "sim/loop.py": "def f():\n    from ..model import plant\n"})
    assert upward(g) == [f"{PACKAGE}.model.plant -> {PACKAGE}.sim.loop"]


def test_checker_finds_a_circle_also_through_type_checking(tmp_path) -> None:
    g = _toy(tmp_path, {"config/__init__.py": "", "config/a.py": "from . import b\n",
                        "config/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .c import X\n",
                        "config/c.py": "from .a import Y\n"})
    assert cycles(g) == [[f"{PACKAGE}.config.a", f"{PACKAGE}.config.b", f"{PACKAGE}.config.c"]]


def test_checker_finds_the_api_reaching_the_command_line(tmp_path) -> None:
    g = _toy(tmp_path, {"api.py": "from .runner import folders\n", "runner/__init__.py": "",
                        "runner/folders.py": "def f():\n    from ..cli.execute import preflight\n",
                        "cli/__init__.py": "", "cli/execute.py": ""})
    assert reaches(g, f"{PACKAGE}.api", f"{PACKAGE}.cli") == [f"{PACKAGE}.api", f"{PACKAGE}.runner.folders",
                                                              f"{PACKAGE}.cli.execute"]

