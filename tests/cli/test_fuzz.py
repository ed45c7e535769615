"""The command line fuzzed: hypothesis over the commands, their options (taken from the real
parsers) and hostile values and files, in this process through `cli.main.main`.

The property, for every example: the command returns an exit code of the documented table (0, 1, 2),
prints no traceback, writes nothing outside the folder it was given to write into (`--out`, a
run folder given to `report` or `recover`), and changes nothing already there.

Left out because they are covered by their own tests with real processes, or start what a fuzz
cannot wait for: signals, `--live`/`--connect` (a viewer), `--workers`/`--scheduler` (a Dask
cluster), and the commands that run long studies whatever their options (`study`, `check`,
`off-design-study`, `tolerance-study`, `controller-study`), and `size-motor` and `optimize`, whose
options and files their own tests refuse and fuzz (tests/studies/test_motor_sizing_command.py;
tests/config/test_optimize_spec.py for the study files, tests/cli/test_optimize_command.py for bad
input). CI runs FUZZ_EXAMPLES examples with a fixed seed; `pytest -m nightly tests/cli/test_fuzz.py` runs NIGHTLY_EXAMPLES.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from scotch_yoke_sim.cli.main import _commands, _parser, main

FUZZ_EXAMPLES = 300
NIGHTLY_EXAMPLES = 3000
COMMANDS = ("run", "list", "show", "report", "view", "recover", "gains", "design")
LEFT_OUT = {"--live", "--connect", "--live-port", "--web-port", "--workers", "--scheduler", "--trust-scheduler", "--help"}
EXIT_CODES = {0, 1, 2}

TINY = """[scenario]
name = "tiny"
kind = "closed-loop"
expected = "not settled"
[run]
duration = 0.05
friction_start = 0.02
[controller]
T_P = 0.1
T_R = 0.1
"""
HOSTILE_FILES = {
    "tiny.toml": TINY,
    "sweep.toml": TINY.replace('name = "tiny"', 'name = "sweep"') + '[sweep]\nfield = "params.yoke_mass"\nvalues = [4.0, 5.0]\n',
    "deep.toml": TINY + "[sweep]\nfield = \"params.yoke_mass\"\nvalues = " + "[" * 3000 + "1" + "]" * 3000 + "\n",
    "huge.toml": TINY.replace("duration = 0.05", "duration = 1e308"),
    "nan.toml": TINY.replace("duration = 0.05", "duration = nan"),
    "garbage.toml": "\x00\xff\xfe[[[ not toml",
    "empty.toml": "",
    "name.toml": TINY.replace('name = "tiny"', 'name = "../../escape"'),
    "long.toml": TINY.replace('name = "tiny"', f'name = "{"n" * 300}"'),
}
NUMBERS = ["-1", "0", "1", "2", "3", "1e-300", "1e308", "inf", "-inf", "nan", "0.1", "abc", "", "9" * 40, "1,2"]
TEXTS = ["all", "0", "0,1", ",", "", "x" * 300, "yoke_mass", "params.yoke_mass", "spring_stiffness=1", "\u202e", "💥"]


def _tree(root: Path, skip: list[Path]) -> dict[str, tuple[int, str]]:
    """Every file under root but those under `skip`: relative path -> (size, sha256)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        dirnames[:] = [d for d in dirnames if not any((here / d) == s or s in (here / d).parents for s in skip)]
        for name in filenames:
            p = here / name
            if any(s in p.parents for s in skip):
                continue
            try:
                data = p.read_bytes()
            except OSError:
                continue
            out[str(p.relative_to(root))] = (len(data), hashlib.sha256(data).hexdigest())
    return out


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> Path:
    """Hostile files, a finished run folder, a truncated one, a folder that holds a run already."""
    root = tmp_path_factory.mktemp("fuzz")
    for name, text in HOSTILE_FILES.items():
        (root / name).write_bytes(text.encode("utf-8", "surrogateescape"))
    (root / "dir").mkdir()
    assert main(["run", str(root / "tiny.toml"), "--out", str(root / "done"), "-q"]) in (0, 1)
    run_dir = root / "done"  # one scenario of one run: its files in --out itself
    cut = root / "cut"
    shutil.copytree(run_dir, cut)
    data = (cut / "run.mcap").read_bytes()
    (cut / "run.mcap").write_bytes(data[: len(data) // 2])
    (root / "cwd").mkdir()
    return root


def _paths(root: Path) -> list[str]:
    return [str(root / n) for n in HOSTILE_FILES] + [
        str(root / "dir"), str(root / "missing.toml"), "/proc/x", "/proc/self/status", str(root / ("p" * 300)),
        str(root / "done"), str(root / "cut"), str(root), "tiny", "paper_nothing", "-", ""]


def _value(action: argparse.Action, root: Path) -> st.SearchStrategy[list[str]]:
    if action.nargs == 0:
        return st.just([])
    if action.type in (int, float):
        one = st.sampled_from(NUMBERS)
    elif action.type is Path or action.dest in ("files", "scenario", "run_dir", "file"):
        one = st.sampled_from(_paths(root))
    else:
        one = st.sampled_from(TEXTS + _paths(root)[:3])
    n = {None: 1, "?": 1, "+": None, 2: 2}.get(action.nargs, 1)  # type: ignore[arg-type]
    return st.lists(one, min_size=1, max_size=3) if n is None else st.lists(one, min_size=n, max_size=n)


def _actions(command: str) -> list[argparse.Action]:
    ap = _parser([command])
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return [a for a in sub.choices[command]._actions if not set(a.option_strings) & LEFT_OUT and a.dest != "help"]


@st.composite
def argv(draw, root: Path) -> tuple[list[str], Path]:
    command = draw(st.sampled_from(COMMANDS))
    args, out = [command], root / "outs" / f"o{draw(st.integers(0, 10**9))}"
    chance = draw(st.randoms(use_true_random=False))  # uniform, where hypothesis' own draws lean to the edges
    for action in _actions(command):
        if action.option_strings and chance.random() >= 0.2:  # each option in one example of five
            continue
        if action.dest == "files" and chance.random() < 0.5:  # half the runs get a file that runs
            values = [str(root / draw(st.sampled_from(["tiny.toml", "sweep.toml"])))]
        elif action.dest == "out":
            values = [draw(st.sampled_from([str(out), str(out), str(root / "done"), "/proc/x", str(root / ("p" * 300))]))]
        else:
            values = draw(_value(action, root))
        if not action.option_strings:
            if action.nargs == "?" and not draw(st.booleans()):
                continue
            args += values
        else:
            args += [draw(st.sampled_from(action.option_strings)), *values]
    if command == "design" and "--no-verify" not in args:
        args.append("--no-verify")  # its check simulates every design point: covered by tests/cli/test_design.py
    return args, out


def _allowed(args: list[str], out: Path, root: Path) -> list[Path]:
    """Where this command may write: its --out, the folder report/recover were given and the
    scenario folder above it (whose report and summary list that run), the default logs/ of the
    working folder."""
    allowed = [out, root / "cwd" / "logs"]
    if "--out" in args:
        allowed.append(Path(args[args.index("--out") + 1]))
    if args[0] in ("report", "recover") and len(args) > 1:
        allowed += [Path(args[1]), Path(args[1]).parent]
    return allowed


INTERNAL = re.compile(r"\b(scotch_yoke_sim|limits|sweep_spec|config|runner|rundir|metrics|recording|reports|studies|cli"
                      r"|sim|model|analytic|spring_design|interrupts|plugin|tables|settings)\.([A-Za-z_]\w*)")
REPRS = re.compile(r"\b(?:PosixPath|WindowsPath|Params|Numerics|LoopSettings|ControllerSettings|VerdictSettings|Scenario)\(")
FILE_SUFFIXES = {"json", "md", "html", "mcap", "rrd", "xml", "log", "png", "csv", "parquet", "toml", "part", "rows", "lock"}


def internal_names(text: str) -> list[str]:
    """Python-ish internal names in what a command said: a module's attribute (limits.X,
    sweep_spec.FIELDS, scotch_yoke_sim.runner...) or an object's repr (PosixPath('...')), where a
    user should read fields and options as they write them (params.yoke_mass, --out). File names
    (model.xml, run.mcap) are not internal names."""
    found = [m.group(0) for m in INTERNAL.finditer(text) if m.group(2) not in FILE_SUFFIXES]
    return found + REPRS.findall(text)


def test_the_leak_check_sees_internal_names_and_passes_what_users_write() -> None:
    assert internal_names("must be in [0.001, 10] s (limits.HORIZON_RANGE_S)") == ["limits.HORIZON_RANGE_S"]
    assert internal_names("not varied by a sweep (see sweep_spec.FIELDS)") == ["sweep_spec.FIELDS"]
    assert internal_names("cannot write PosixPath('/x')") == ["PosixPath("]
    assert internal_names("--set params.yoke_mass=6: [run] duration, run.mcap, model.xml, controller.T_P") == []


def _check(sandbox: Path, capsys, example: tuple[list[str], Path]) -> None:
    args, out = example
    allowed = _allowed(args, out, sandbox)
    before = _tree(sandbox, allowed)
    cwd = os.getcwd()
    os.chdir(sandbox / "cwd")
    try:
        try:
            code = main(args)
        except SystemExit as exc:  # argparse's own errors
            code = exc.code if isinstance(exc.code, int) else 2
    finally:
        os.chdir(cwd)
    said = capsys.readouterr()
    event(f"{args[0]} exit {code}")  # pytest --hypothesis-show-statistics: how the examples ended
    assert code in EXIT_CODES, (args, code, said.err[-1000:])
    assert "Traceback" not in said.err + said.out, (args, said.err[-3000:])
    leaked = internal_names(said.err + said.out)
    assert not leaked, (args, leaked, said.err[-1000:])  # fields and options as a user writes them
    assert _tree(sandbox, allowed) == before, (args, "wrote or changed files outside its folder")


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large])
@given(data=st.data())
def test_every_command_line_ends_with_an_exit_code_of_readme_and_no_traceback(sandbox, capsys, data) -> None:
    _check(sandbox, capsys, data.draw(argv(sandbox)))


@pytest.mark.nightly
@settings(max_examples=NIGHTLY_EXAMPLES, deadline=None, derandomize=False,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large])
@given(data=st.data())
def test_the_nightly_fuzz(sandbox, capsys, data) -> None:
    _check(sandbox, capsys, data.draw(argv(sandbox)))


def test_the_fuzz_knows_every_command() -> None:
    """A new command is either fuzzed or said to be left out, with the reason, above."""
    left_out = {"study", "check", "off-design-study", "tolerance-study", "controller-study", "size-motor", "optimize"}
    assert {c.name for c in _commands()} == set(COMMANDS) | left_out
