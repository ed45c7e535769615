"""MkDocs hook: the command reference, generated from the command's own parser.

A page holding the line `<!-- scotch-yoke: command reference -->` gets, in its place, every
command's `--help` as the installed `scotch-yoke` prints it (80 columns), so the reference
cannot drift from the options."""

from __future__ import annotations

import contextlib
import io
import os
from typing import Any

MARKER = "<!-- scotch-yoke: command reference -->"


def command_reference() -> str:
    """Markdown: `scotch-yoke --help`, then each command's `--help`, in the registry's order."""
    os.environ["COLUMNS"] = "80"  # argparse wraps to the terminal's width; fixed for the page
    from scotch_yoke_sim.cli import main

    parts = []
    for argv in ([], *([c.name] for c in main._commands())):
        parts += [f"## scotch-yoke {' '.join(argv)}".rstrip() + "\n", "```text\n" + _help(main.main, argv) + "```\n"]
    return "\n".join(parts)


def _help(command: Any, argv: list[str]) -> str:
    """What `scotch-yoke ARGV --help` prints (argparse exits 0 after printing it)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            command([*argv, "--help"])
        except SystemExit as exc:
            assert exc.code == 0, (argv, exc.code)
    return out.getvalue()


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return markdown.replace(MARKER, command_reference()) if MARKER in markdown else markdown
