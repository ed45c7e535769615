"""Hostile input to the commands and the API (issue 18): deeply nested TOML and values, an
over-long --out, out-of-range `gains` options. Each ends with exit 2 and one error line naming
the file or option and what is allowed: no traceback, nothing written. The commands run as real
processes (`python -m scotch_yoke_sim`), on real files."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import scotch_yoke_sim as sy
from scotch_yoke_sim.config import limits

DEPTH = 5000  # far deeper than tomllib (and Python's recursion limit) can parse


def command(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def assert_refused(res: subprocess.CompletedProcess, *words: str) -> str:
    """Exit 2, no traceback, one error line holding every word; returns that line."""
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr + res.stdout, res.stderr[-2000:]
    errors = [line for line in res.stderr.splitlines() if line.startswith("scotch-yoke: error:")]
    assert len(errors) == 1, res.stderr[-2000:]
    for word in words:
        assert word in errors[0], (word, errors[0][:500])
    return errors[0]


def nested(depth: int) -> str:
    return "[" * depth + "1.0" + "]" * depth


@pytest.fixture
def deep_files(tmp_path: Path) -> dict[str, Path]:
    scenario = tmp_path / "deep.toml"
    scenario.write_text('[scenario]\nname = "deep"\nkind = "constant-speed"\n[sweep]\n'
                        f'field = "params.design_speed"\nvalues = {nested(DEPTH)}\n')
    study = tmp_path / "deep_study.toml"
    study.write_text(f'[study]\nname = "deep"\nscenarios = {nested(DEPTH)}\n')
    return {"scenario": scenario, "study": study}


@pytest.mark.parametrize("args", [("run", "{scenario}"), ("show", "{scenario}"), ("study", "{scenario}"),
                                  ("study", "{study}"), ("run", "{study}")])
def test_deeply_nested_toml_is_refused_naming_the_file(deep_files, tmp_path, args):
    argv = [a.format(**{k: str(v) for k, v in deep_files.items()}) for a in args]
    out = [] if args[0] == "show" else ["--out", str(tmp_path / "out")]
    assert_refused(command(*argv, *out, cwd=tmp_path), argv[1], "nested too deeply")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.toml", "deep_study.toml"]  # nothing written


def test_the_api_refuses_deep_nesting_with_a_scenario_error(deep_files):
    with pytest.raises(sy.ScenarioError, match="nested too deeply"):
        sy.load_scenario(deep_files["scenario"])
    value: object = 1.0
    for _ in range(DEPTH):
        value = [value]
    tables = {"scenario": {"name": "deep", "kind": "constant-speed"}, "sweep": {"field": "params.design_speed",
                                                                                "values": value}}
    with pytest.raises(sy.ScenarioError, match=f"more than {limits.NESTING_MAX}"):
        sy.load_scenario(tables)
    with pytest.raises(sy.ScenarioError, match=f"more than {limits.NESTING_MAX}"):
        sy.with_values("paper_constant_speed", {"scenario.description": value})


OUT_COMMANDS = [("run", "paper_constant_speed"), ("study",), (), ("off-design-study",), ("tolerance-study",),
                ("controller-study",), ("size-motor",)]


@pytest.mark.parametrize("args", OUT_COMMANDS, ids=lambda a: " ".join(a) or "bare")
@pytest.mark.parametrize("too_long", ["component", "path"])
def test_an_over_long_out_is_refused_naming_out_and_the_limit(tmp_path, args, too_long):
    out = "a" * 300 if too_long == "component" else "/".join(["b" * 200] * 25)  # 300 bytes; 5024 bytes
    line = assert_refused(command(*args, "--out", out, cwd=tmp_path), "--out", "255" if too_long == "component"
                          else "4096")
    assert len(line) < 400  # the path is not printed whole
    assert list(tmp_path.iterdir()) == []  # nothing written (no logs/ either)


def test_the_api_refuses_an_over_long_out_before_it_runs(tmp_path):
    with pytest.raises(sy.OutputError, match="out=: the folder name .* is 300 bytes long, more than 255"):
        sy.run_scenario("paper_constant_speed", out=tmp_path / ("a" * 300))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, option", [(("--tp", "1e308", "--tr", "1e308"), "--tp"), (("--tp", "1e-300"), "--tp"),
                                          (("--tr", "1e-300"), "--tr"), (("--tr", "nan"), "--tr"),
                                          (("--tp=-inf",), "--tp"), (("--tr", "2e4"), "--tr")])
def test_gains_options_have_the_loaders_bounds(tmp_path, args, option):
    lo, hi = limits.HORIZON_RANGE_S
    assert_refused(command("gains", *args, cwd=tmp_path), option, f"[{lo:g}, {hi:g}] s")


def test_gains_at_the_ends_of_the_bounds(tmp_path):
    lo, hi = limits.HORIZON_RANGE_S
    res = command("gains", "--tp", repr(lo), "--tr", repr(hi), cwd=tmp_path)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
    assert f"T_P = {lo:g} s" in res.stdout and f"T_R = {hi:g} s" in res.stdout


# --- smaller ones (issue 18, defect 10) -------------------------------------------------------


@pytest.mark.parametrize("record", ["no", 0, None, "False"])
def test_run_scenario_checks_the_type_of_record(tmp_path, record):
    with pytest.raises(TypeError, match=r"record = .* is not allowed: must be True or False"):
        sy.run_scenario("paper_constant_speed", out=tmp_path / "o", record=record)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("changes", ["str", ["params.yoke_mass"], 7.0])
def test_with_values_needs_a_mapping_of_changes(changes):
    with pytest.raises(TypeError, match=r"changes = .* is not allowed: must be a mapping \{'table.key': value\}"):
        sy.with_values("paper_constant_speed", changes)


def test_a_huge_description_is_refused_with_its_bound(tmp_path):
    big = "a" * 50_000_000
    with pytest.raises(sy.ScenarioError, match=rf"description is 50000000 characters long, more than "
                                               rf"{limits.DESCRIPTION_MAX_CHARS}$"):
        sy.load_scenario({"scenario": {"name": "x", "kind": "closed-loop", "description": big}})
    path = tmp_path / "big.toml"
    path.write_text(f'[scenario]\nname = "big"\nkind = "closed-loop"\ndescription = "{big}"\n')
    assert_refused(command("run", str(path), "--out", str(tmp_path / "out"), cwd=tmp_path), str(path), "description",
                   str(limits.DESCRIPTION_MAX_CHARS))
    assert not (tmp_path / "out").exists()
    sy.load_scenario({"scenario": {"name": "x", "kind": "closed-loop", "description": "a" * limits.DESCRIPTION_MAX_CHARS}})


@pytest.mark.parametrize("steps", [1e300, 1001])
def test_constraint_timeconst_steps_has_an_upper_bound(steps):
    with pytest.raises(sy.ScenarioError, match=r"constraint_timeconst_steps = .* must be a finite number in \[2, 1000\]"):
        sy.with_values("paper_constant_speed", {"numerics.constraint_timeconst_steps": steps})
    with pytest.raises(sy.ScenarioError, match=r"constraint_timeconst_steps = inf is not allowed: must be a finite"):
        sy.with_values("paper_constant_speed", {"numerics.constraint_timeconst_steps": float("inf")})
    sy.with_values("paper_constant_speed", {"numerics.constraint_timeconst_steps": 1000})


# Where each command creates folders: --out itself, and for a sweep or a study a folder per scenario
# inside it. Each hostile thing where such a folder goes is refused before anything runs: exit 2, one
# error line naming the path and what is wrong, nothing written (no traceback: a dangling link used
# to reach `mkdir` in runner/sweep_folder.py).
FOLDER_COMMANDS = [(("run", "paper_constant_speed"), None), (("run", "spring_mismatch"), "spring_mismatch"),
                   (("study",), "paper_constant_speed"), ((), "paper_constant_speed"), (("off-design-study",), None),
                   (("tolerance-study",), None), (("size-motor",), None), (("controller-study", "--quick"), None),
                   (("optimize",), None)]
HOSTILE = {"dangling link": ("is a symbolic link to", "which does not exist"),
           "link to a file": ("is a symbolic link to the file",), "file": ("is a file, not a folder",),
           "not writable": ("is not writable",)}
_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
# root passes every permission check through CAP_DAC_OVERRIDE: the command then runs without it
_NO_DAC = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", "--inh-caps=-dac_override,-dac_read_search"]


def tree(root: Path) -> list[tuple[str, str]]:
    """Every entry under `root` (links not followed), with its kind and mode."""
    found = []
    for d, dirs, files in os.walk(root):
        for n in dirs + files:
            p = Path(d) / n
            st = p.lstat()
            found.append((str(p.relative_to(root)), f"{stat.S_IFMT(st.st_mode):o} {stat.S_IMODE(st.st_mode):o}"))
    return sorted(found)


def make_hostile(where: Path, kind: str) -> Path:
    """`kind` at `where` (the path a folder is to be created at); returns the path the message names."""
    if kind == "dangling link":
        where.symlink_to(where.parent / "gone")
    elif kind == "link to a file":
        (where.parent / "plain.txt").write_text("a file\n")
        where.symlink_to(where.parent / "plain.txt")
    elif kind == "file":
        where.write_text("a file\n")
    else:
        where.parent.chmod(0o555)
        return where.parent
    return where


# (command, folder inside --out, where the hostile thing is): "inside" only for the commands that
# make a folder of their own inside --out
FOLDER_CASES = [pytest.param(args, inner, place, id=f"{place}-{' '.join(args) or '(bare)'}")
                for args, inner in FOLDER_COMMANDS for place in ("out", "inside") if place == "out" or inner]


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX links and permissions")
@pytest.mark.parametrize("kind", list(HOSTILE))
@pytest.mark.parametrize("args, inner, place", FOLDER_CASES)
def test_a_hostile_path_where_a_folder_goes_is_refused_naming_it(tmp_path, args, inner, place, kind):
    if kind == "not writable" and _ROOT and shutil.which("setpriv") is None:
        pytest.skip("as root, needs util-linux setpriv to drop CAP_DAC_OVERRIDE")
    work = tmp_path / "work"
    work.mkdir()
    if place == "out":
        (work / "parent").mkdir()
        out = work / "parent" / "out"
        named = make_hostile(out, kind)
    else:
        out = work / "out"
        out.mkdir()
        named = make_hostile(out / inner, kind)
    before = tree(work)
    prefix = _NO_DAC if kind == "not writable" and _ROOT else []
    try:
        res = subprocess.run([*prefix, sys.executable, "-m", "scotch_yoke_sim", *args, "--out", str(out)], cwd=tmp_path,
                             capture_output=True, text=True, timeout=300)
        assert_refused(res, str(named), *HOSTILE[kind])
        assert tree(work) == before  # nothing written, nothing removed
    finally:
        if kind == "not writable":
            named.chmod(0o755)  # so that pytest can remove tmp_path
