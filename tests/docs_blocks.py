"""What README and the docs show: their code blocks, the command lines in them, and a way to
execute a Python block as a new user would (a fresh folder as the working directory)."""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
from pathlib import Path

from scotch_yoke_sim.cli.main import _commands

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
SNIPPET = "--8<--"
COMMANDS = {c.name for c in _commands()}


def pages() -> list[Path]:
    """Every Markdown page of the docs site."""
    return sorted(DOCS.rglob("*.md"))


def fenced(path: Path, language: str) -> list[str]:
    """The fenced code blocks of one language in a Markdown file, in order (snippet includes,
    which pull a file in when the site is built, left out)."""
    blocks = re.findall(rf"^```{language}\n(.*?)^```", path.read_text(encoding="utf-8"), flags=re.S | re.M)
    return [b for b in blocks if not b.lstrip().startswith(SNIPPET)]


def command_lines(path: Path) -> list[list[str]]:
    """Every `scotch-yoke ...` command shown in a file (a code block's line, or inline), as argv
    without the program. Synopses (with [optional] parts, METAVARS or <placeholders>) are left
    out, and so are the descriptions that follow a command after two or more spaces or a #."""
    found = []
    for line in path.read_text(encoding="utf-8").splitlines():
        code = re.match(r"^\s*((?:\.venv/bin/)?scotch-yoke(?: .*)?)$", line)  # a line of a code block
        shown = [code.group(1)] if code else re.findall(r"`((?:\.venv/bin/)?scotch-yoke(?: [^`]*)?)`", line)  # inline
        for text in shown:
            if "[" in text or "..." in text or "<" in text:
                continue
            command = re.split(r"\s{2,}|\s#", text.split("scotch-yoke", 1)[1].strip())[0]
            argv = shlex.split(command)
            if any(re.fullmatch(r"[A-Z][A-Z0-9_]*", word) for word in argv):
                continue  # a synopsis
            if not code and len(argv) == 1 and argv[0] in COMMANDS:
                continue  # a command named in the text ("`scotch-yoke run` on a study file"), not run as shown
            found.append(argv)
    return found


def execute(code: str, cwd: Path, name: str) -> str:
    """Run a Python block in `cwd` as a script of its own; what it printed."""
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, name, "exec"), {"__name__": "__docs__"})
    finally:
        os.chdir(here)
    return out.getvalue()
