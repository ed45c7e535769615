"""Habits that keep the code readable, checked on every test run: ruff's pyflakes and pycodestyle
rules and mypy (both configured in pyproject.toml) pass, the public API is a literal list, the package says it
is typed, and functions and modules stay short (README, Layout: at most 60 lines a function,
400 a module). The few that are longer today are listed with their length; a listed one may
only shrink, and a new one may not appear."""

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

LONG_FUNCTIONS = {  # debts carried from before the redesign (issue 16): split them when touched
    "scotch_yoke_sim/recording/mcap_recorder.py:_register_channels": 80,
    "scotch_yoke_sim/recording/mcap_recorder.py:_write_scene": 72,
    "scotch_yoke_sim/recording/recover.py:repair_mcap": 63,
    "scotch_yoke_sim/recording/rerun_recorder.py:_log_static": 90,
    "scotch_yoke_sim/recording/viewer.py:view": 76,
    "controllers/velocity.py:__init__": 84,
}
LONG_MODULES = {
    "scotch_yoke_sim/recording/mcap_recorder.py": 566,
    "scotch_yoke_sim/recording/rerun_recorder.py": 569,
    "controllers/velocity.py": 415,
}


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
    new = {k: v for k, v in long_f.items() if k not in LONG_FUNCTIONS}
    grown = {k: (v, LONG_FUNCTIONS[k]) for k, v in long_f.items() if k in LONG_FUNCTIONS and v > LONG_FUNCTIONS[k]}
    assert not new, f"functions over {FUNCTION_MAX} lines: {new}"
    assert not grown, f"listed long functions that grew (now, listed): {grown}"
    new = {k: v for k, v in long_m.items() if k not in LONG_MODULES}
    grown = {k: (v, LONG_MODULES[k]) for k, v in long_m.items() if k in LONG_MODULES and v > LONG_MODULES[k]}
    assert not new, f"modules over {MODULE_MAX} lines: {new}"
    assert not grown, f"listed long modules that grew (now, listed): {grown}"
