"""One convention across the commands, read off the real parser (every subcommand it has, not a
hand list): --json, -q and -v on each with one help text; --json's stdout is one JSON document,
also when given before the command; -q prints the final line only; every --help shows a default
at most once, no line twice, and exit-code text that names only files the command writes (its
`Command.writes`, the one place a command's outputs are stated)."""

from __future__ import annotations

import argparse
import fnmatch
import json
import re
from pathlib import Path

import pytest

from scotch_yoke_sim.cli.main import _commands, _parser, main
from scotch_yoke_sim.cli.options import LEVEL_HELP

SHORT = '[scenario]\nname = "short"\nkind = "constant-speed"\n[run]\ncases = ["balanced"]\n'
FILE = re.compile(r"[\w*<>.-]*\w\.(?:json|md|html|mcap|rrd|parquet|csv|png|xml|log|txt)\b")
LEVELS = {"--json": "json", "--quiet": "quiet", "--verbose": "verbose"}


def subcommands() -> dict[str, argparse.ArgumentParser]:
    """Every subcommand of the parser, each with its options (the parser adds a command's options
    only for the command given)."""
    names = next(a for a in _parser([])._actions if isinstance(a, argparse._SubParsersAction)).choices
    out = {}
    for name in names:
        sub = next(a for a in _parser([name])._actions if isinstance(a, argparse._SubParsersAction))
        out[name] = sub.choices[name]
    return out


def level_helps(p: argparse.ArgumentParser) -> dict[str, str | None]:
    return {o: a.help for a in p._actions for o in a.option_strings if o in LEVELS}


def test_every_command_has_json_quiet_and_verbose_with_one_help_text():
    commands = subcommands()
    assert set(commands) == {c.name for c in _commands()}
    top = level_helps(_parser([]))  # given before the command: the same options
    assert top == {o: LEVEL_HELP[v] for o, v in LEVELS.items()}
    for name, p in commands.items():
        assert level_helps(p) == top, name
        short = {o for a in p._actions for o in a.option_strings}
        assert {"-q", "-v"} <= short, name


def _help(name: str | None, capsys, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "1000")  # one line an option: a default said twice is on one line
    with pytest.raises(SystemExit) as exc:
        main(([name] if name else []) + ["--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("command", _commands(), ids=lambda c: c.name)
def test_help_says_each_default_once_no_line_twice_and_only_files_the_command_writes(command, capsys, monkeypatch):
    text = _help(command.name, capsys, monkeypatch)
    for line in text.splitlines():
        assert line.count("default") <= 1, line
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    assert len(lines) == len(set(lines)), [x for x in lines if lines.count(x) > 1]
    codes = text[text.index("exit codes:"):]
    named = set(FILE.findall(codes))
    assert all(any(fnmatch.fnmatch(f, w) for w in command.writes) for f in named), (named, command.writes)
    writes = " ".join(text[text.index("\nwrites "):text.index("\n\nexit codes:")].split())
    assert writes.endswith(", ".join(command.writes) if command.writes else "it prints only"), writes


def test_design_help_names_no_file_and_the_bare_commands_help_is_the_studys(capsys, monkeypatch):
    design = _help("design", capsys, monkeypatch)
    assert not FILE.findall(design[design.index("exit codes:"):]) and "writes no file" in design
    study = next(c for c in _commands() if c.name == "study")
    top = _help(None, capsys, monkeypatch)
    assert study.epilog in top


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A short recorded run's folder (one constant-speed case, about a second)."""
    d = tmp_path_factory.mktemp("convention")
    (d / "short.toml").write_text(SHORT)
    assert main(["run", str(d / "short.toml"), "--out", str(d / "out"), "-q"]) == 0
    return d


def quick(folder: Path) -> list[list[str]]:
    """The quick commands, as a user types them (each well under a few seconds)."""
    return [["list"], ["show", "paper_closed_loop"], ["show", "paper_constant_speed", "--set", "run.cycles=3"],
            ["gains", "--tp", "0.5"], ["design", "--no-verify"], ["design", "--speed", "20"], ["check"],
            ["report", str(folder / "out"), "--no-figures"], ["view", str(folder / "out"), "--no-spawn"],
            ["run", str(folder / "short.toml"), "--no-record", "--out", str(folder / "again")]]


def test_json_output_is_one_document_given_after_or_before_the_command(finished, capsys):
    for argv in quick(finished):
        for position in ("after", "before"):
            if argv[0] == "run":  # a run writes into --out once
                argv = [*argv[:-1], str(finished / f"again-{position}")]
            args = [*argv, "--json"] if position == "after" else ["--json", *argv]
            assert main(args) == 0, args
            out = capsys.readouterr().out
            doc = json.loads(out)  # the whole of stdout: nothing else there
            assert doc, args


def test_quiet_prints_the_final_line_only_and_verbose_prints_more(finished, capsys):
    for argv in quick(finished):
        if argv[0] == "run":
            argv = [*argv[:-1], str(finished / "again-quiet")]
        assert main([*argv, "-q"]) == 0, argv
        said = capsys.readouterr()
        assert said.err == "" and len(said.out.splitlines()) == 1, (argv, said)
    assert main(["list"]) == 0
    normal = capsys.readouterr().out
    assert main(["list", "-v"]) == 0
    verbose = capsys.readouterr().out
    assert normal.splitlines()[-1] == verbose.splitlines()[-1] and len(verbose) > len(normal)
    assert "paper_closed_loop.toml" in verbose and "paper_closed_loop.toml" not in normal


def test_an_option_before_the_command_that_the_command_lacks_is_refused(capsys):
    assert main(["--out", "somewhere", "list"]) == 2
    err = capsys.readouterr().err
    assert "--out is not an option of `scotch-yoke list`" in err and not Path("somewhere").exists()
    assert main(["--no-record", "gains"]) == 2
    assert "--no-record is not an option of `scotch-yoke gains`" in capsys.readouterr().err


def test_bad_input_under_json_leaves_stdout_empty(capsys):
    assert main(["show", "paper_nothing", "--json"]) == 2
    said = capsys.readouterr()
    assert said.out == "" and "no such scenario file" in said.err
    assert main(["--json", "gains", "--tp", "0"]) == 2
    said = capsys.readouterr()
    assert said.out == "" and "--tp 0.0 is not allowed" in said.err


def test_an_output_folder_that_cannot_be_made_is_refused_before_anything_is_said_or_written(capsys):
    """Every command with --out (read off the parser): /proc/x cannot be made; the command exits 2
    naming it, and prints no "writing to" (nor anything else on stdout) before."""
    with_out = [name for name, p in subcommands().items() if any("--out" in a.option_strings for a in p._actions)]
    assert {"run", "study", "off-design-study", "tolerance-study", "controller-study", "size-motor"} <= set(with_out)
    for name in with_out:
        args = [name, *(["paper_closed_loop"] if name == "run" else []), "--out", "/proc/x"]
        assert main(args) == 2, args
        said = capsys.readouterr()
        assert said.out == "" and "/proc/x" in said.err and "Traceback" not in said.err, (args, said)
        assert not Path("/proc/x").exists()
