"""MkDocs hook: the command reference, generated from the command's own parser.

A page holding the line `<!-- scotch-yoke: command reference -->` gets, in its place, every
command's `--help` as the installed `scotch-yoke` prints it (80 columns), so the reference
cannot drift from the options."""

from __future__ import annotations

import os
from typing import Any

MARKER = "<!-- scotch-yoke: command reference -->"


def command_reference() -> str:
    """Markdown: `scotch-yoke --help`, then each command's `--help`, in the registry's order."""
    os.environ["COLUMNS"] = "80"  # argparse wraps to the terminal's width; fixed for the page
    from scotch_yoke_sim.cli import main

    parts = ["## scotch-yoke\n", "```text\n" + main._parser([]).format_help() + "```\n"]
    for command in main._commands():
        parser = main._parser([command.name])
        sub = next(a for a in parser._subparsers._group_actions if a.choices)  # the subcommands
        parts += [f"## scotch-yoke {command.name}\n", "```text\n" + sub.choices[command.name].format_help() + "```\n"]
    return "\n".join(parts)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return markdown.replace(MARKER, command_reference()) if MARKER in markdown else markdown
