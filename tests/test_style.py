"""Habits that keep the code readable, checked on every test run: ruff's pyflakes and pycodestyle
rules and mypy (both configured in pyproject.toml) pass, the public API is a literal list, the package says it
is typed, and functions and modules stay short (docs/architecture.md: at most 60 lines a function,
400 a module)."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = (ROOT / "scotch_yoke_sim", ROOT / "controllers")
FUNCTION_MAX, MODULE_MAX = 60, 400


def _files():
    for folder in SOURCES:
        yield from sorted(folder.rglob("*.py"))


def test_ruff_is_clean() -> None:
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if ruff is None:
        pytest.fail("ruff is not installed: it is in the [test] extras (pip install -e '.[test]')")
    res = subprocess.run([ruff, "check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr


def test_mypy_is_clean(tmp_path) -> None:
    mypy = shutil.which("mypy", path=str(Path(sys.executable).parent)) or shutil.which("mypy")
    if mypy is None:
        pytest.fail("mypy is not installed: it is in the [test] extras (pip install -e '.[test]')")
    res = subprocess.run([mypy, "--cache-dir", str(tmp_path / "cache")], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr


def test_public_api_is_a_literal_list_and_typed() -> None:
    tree = ast.parse((ROOT / "scotch_yoke_sim" / "__init__.py").read_text(encoding="utf-8"))
    (value,) = [n.value for n in tree.body if isinstance(n, ast.Assign) and
                any(isinstance(t, ast.Name) and t.id == "__all__" for t in n.targets)]
    assert isinstance(value, ast.List) and all(isinstance(e, ast.Constant) for e in value.elts)
    assert (ROOT / "scotch_yoke_sim" / "py.typed").is_file()


def _lengths():
    functions, modules = {}, {}
    for f in _files():
        rel = f.relative_to(ROOT).as_posix()
        text = f.read_text(encoding="utf-8")
        modules[rel] = len(text.splitlines())
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions[f"{rel}:{node.name}"] = max(functions.get(f"{rel}:{node.name}", 0),
                                                      node.end_lineno - node.lineno + 1)
    return functions, modules


def test_functions_and_modules_stay_short() -> None:
    functions, modules = _lengths()
    long_f = {k: v for k, v in functions.items() if v > FUNCTION_MAX}
    long_m = {k: v for k, v in modules.items() if v > MODULE_MAX}
    assert not long_f, f"functions over {FUNCTION_MAX} lines: {long_f}"
    assert not long_m, f"modules over {MODULE_MAX} lines: {long_m}"
