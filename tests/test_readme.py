"""README as a new user meets it: short, its links and pictures there, its command lines
accepted by the real parser, its Python example run in a fresh folder printing the figures of
the run's summary.json."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from docs_blocks import README, ROOT, command_lines, execute, fenced
from scotch_yoke_sim.cli import main

README_MAX_LINES = 250  # issue 20: the depth lives in docs/


def test_readme_is_short() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines (at most {README_MAX_LINES}: move depth to docs/)"


def test_readme_holds_the_two_commands_ci_runs() -> None:
    text = README.read_text(encoding="utf-8")
    study = "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/scotch-yoke"
    tests = 'python3 -m venv .venv && .venv/bin/pip install -e ".[test]" && .venv/bin/python -m pytest'
    assert f"    {study}\n" in text and f"    {tests}\n" in text
    assert (ROOT / ".ci" / "run").read_text(encoding="utf-8").rstrip().endswith(tests)  # CI runs exactly README's


def test_readme_links_and_pictures_exist() -> None:
    targets = re.findall(r"\]\(([^)#\s]+)", README.read_text(encoding="utf-8"))
    assert any(t.endswith(".png") for t in targets) and any(t.startswith("docs/") for t in targets)
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert missing == [], missing


@pytest.mark.parametrize("page", [README, ROOT / "docs" / "python.md"], ids=["README", "docs-python"])
def test_first_example_prints_the_figures_of_its_summary_json(page: Path, tmp_path: Path) -> None:
    printed = execute(fenced(page, "python")[0], tmp_path, page.name)
    [summary_path] = (tmp_path / "logs" / "api-example").glob("*/*/summary.json")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    lines = printed.splitlines()
    assert lines[0] == summary["verdict"] == "settled", printed  # what the comment says it reaches
    figures = dict(re.findall(r"^(\w+(?:\.\w+)?) = (.+)$", printed, flags=re.M))
    assert len(figures) == 4, printed
    for name, text in figures.items():
        want = summary["figures"][name]
        got = float(text)
        assert (want is None and not math.isfinite(got)) or got == want, (name, got, want, printed)
    assert "10001 samples at full rate" in printed  # the last second, both ends: 1 s at 10 kHz + 1
    assert "run.mcap" in printed and "run.rrd" in printed and "summary.json" in printed


def test_readme_command_lines_parse() -> None:
    commands = command_lines(README)
    assert len(commands) >= 8, commands
    for argv in commands:
        try:
            main._parser(argv).parse_args(argv)
        except SystemExit as exc:
            assert exc.code == 0, f"README shows `scotch-yoke {' '.join(argv)}`, which the parser refuses"


QUICK = {"list", "show", "gains", "check", "design"}  # the tour's commands that only print (seconds each)


def test_readme_tour_commands_that_only_print_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    ran = []
    for argv in command_lines(README):
        if argv[0] in QUICK:
            assert main.main(argv) == 0, (argv, capsys.readouterr())
            ran.append(argv[0])
    assert set(ran) == QUICK, ran
    assert list(tmp_path.iterdir()) == []  # they print; they write nothing


def test_what_it_finds_is_what_the_constant_speed_run_measures() -> None:
    """README's table of results: each simulated cell is the shipped run's figure as printed."""
    import scotch_yoke_sim as sy
    from scotch_yoke_sim.metrics.constant_speed import reductions

    text = README.read_text(encoding="utf-8")
    table = text[text.index("## What it finds"):text.index("## A tour of the commands")]
    f = {run.name: run.figures for run in sy.run_scenario("paper_constant_speed").runs}
    red = reductions(f)
    b, bf = f["balanced"], f["balanced_friction"]
    cells = [f"{f['unbalanced']['torque_amplitude_sim']:.4f}", f"{b['F01_min_sim']:.4f} to {b['F01_max_sim']:.4f}",
             f"{b['F21_min_sim']:.4f} to {b['F21_max_sim']:.4f}",
             f"{bf['torque_mean_sim']:.4f} (range {2 * bf['torque_amplitude_sim']:.0e})".replace("e-05", "e-5"),
             f"{red['input_torque_sim']:.2f}", f"{red['joint_A_sim']:.2f}"]
    for cell in cells:
        assert f"| {cell} |" in table, (cell, table)
