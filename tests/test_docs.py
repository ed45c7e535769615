"""The docs site: it builds without a warning (`mkdocs build --strict`), its command reference
comes from the parser, every Python block runs and shows what it says, every command line
shown parses, and the notebook prints what the tutorial page says it prints."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from docs_blocks import DOCS, ROOT, command_lines, execute, fenced, pages
from scotch_yoke_sim.cli import main
from scotch_yoke_sim.model import plugin

NOTEBOOK = DOCS / "notebooks" / "first_hour.py"


def test_site_builds_without_warnings(tmp_path: Path) -> None:
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"), "-d", str(site)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)  # snippets: paths from the root
    assert done.returncode == 0, done.stderr[-3000:]
    assert "WARNING" not in done.stderr, done.stderr[-3000:]
    reference = (site / "reference" / "commands" / "index.html").read_text(encoding="utf-8")
    for command in main._commands():  # every command's own --help, from the parser
        assert f"usage: scotch-yoke {command.name}" in reference, command.name
    api = (site / "reference" / "api" / "index.html").read_text(encoding="utf-8")
    assert "run_scenario" in api and "with_values" in api and "Params" in api  # from the docstrings
    assert sorted(p.name for p in tmp_path.iterdir()) == ["site"] and not (ROOT / "site").exists()  # only where told


def test_every_page_is_in_the_navigation() -> None:
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for page in pages():
        assert page.relative_to(DOCS).as_posix() in nav, page


def test_python_examples_run_and_show_what_they_say(tmp_path: Path) -> None:
    _, sweep, closed_forms, compiled = fenced(DOCS / "python.md", "python")  # the first: test_readme
    printed = execute(sweep, tmp_path, "python.md")
    assert "'variant': 'T_P=0.1', 'verdict': 'settled'" in printed, printed  # as its comment says
    assert "'variant': 'T_P=0.2', 'verdict': 'oscillating'" in printed, printed
    [table] = (tmp_path / "logs" / "api-sweep").rglob("paper_closed_loop.parquet")
    rows = pq.read_table(table).select(["variant", "verdict", "speed_dip"]).to_pylist()
    assert str(rows) in printed, (rows, printed)  # the printed rows are the file's
    printed = execute(closed_forms, tmp_path, "python.md")
    assert "k = 4934.8 N/m" in printed and "g1 = 1.7321, g2 = 1.8612, K = 7.198, 21.408, 26.833" in printed, printed
    assert "np.float64" not in printed, printed  # plain numbers
    empty = tmp_path / "empty"
    empty.mkdir()
    printed = execute(compiled, empty, "python.md")
    assert list(empty.iterdir()) == []
    assert f"friction in the model: {plugin.available()}; over 0.300 s" in printed, printed
    assert deviation(printed) < 1e-9, printed  # the plain loop as written retraces the run to round-off


LARGEST = re.compile(r"the largest \|phi' - the run's phi'\| = (\S+) rad/s")


def deviation(printed: str) -> float:
    """The largest speed difference the compile_model block of python.md printed [rad/s]."""
    [found] = LARGEST.findall(printed)
    return float(found)


def test_the_plain_loop_of_python_md_with_the_friction_added_a_second_time_departs(tmp_path: Path) -> None:
    """The model carries the friction (the engine plugin): a loop that also adds the run's
    fric_O + fric_A to qfrc_applied applies it twice, and the crank's speed leaves the run's."""
    if not plugin.available():
        pytest.skip(f"the friction plugin is not available here: {plugin.why_not()}")
    compiled = fenced(DOCS / "python.md", "python")[3]
    guard = "    if not carried:"
    assert compiled.count(guard) == 1, compiled
    doubled = compiled.replace(guard, "    if True:")  # friction added on top of the model's
    printed = execute(doubled, tmp_path, "python.md")
    assert "friction in the model: True" in printed, printed
    assert deviation(printed) > 0.1, printed  # rad/s: the friction of 0.2 s counted twice


def test_the_plain_loop_of_python_md_without_the_plugin_adds_the_friction_and_retraces_the_run(tmp_path: Path) -> None:
    """SCOTCH_YOKE_PLUGIN=0: the model has no friction and the block's loop adds the run's own."""
    script = tmp_path / "block.py"
    script.write_text(fenced(DOCS / "python.md", "python")[3])
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, SCOTCH_YOKE_PLUGIN="0"))
    assert done.returncode == 0, done.stderr[-3000:]
    assert "friction in the model: False; over 0.300 s" in done.stdout, done.stdout
    assert deviation(done.stdout) < 1e-9, done.stdout


OTHER_EXAMPLES = [(page, i) for page in pages() if page.name != "python.md" for i, _ in enumerate(fenced(page, "python"))]


@pytest.mark.parametrize(("page", "i"), OTHER_EXAMPLES, ids=lambda x: x.name if isinstance(x, Path) else str(x))
def test_every_other_python_block_of_the_docs_runs(page: Path, i: int, tmp_path: Path) -> None:
    execute(fenced(page, "python")[i], tmp_path, page.name)  # python.md's, above, with what each prints


def test_notebook_prints_what_the_tutorial_shows(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, str(NOTEBOOK)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    [shown] = fenced(DOCS / "tutorial.md", "text")
    assert done.stdout == shown, done.stdout  # the page shows exactly what it prints
    assert list(tmp_path.iterdir()) == []  # in memory only
    F01_sim = [float(x) for x in re.search(r"\|F01\| from ([\d.]+) to ([\d.]+) N", done.stdout).groups()]
    F01_closed = float(re.search(r"closed form, balanced: \|F01\| = ([\d.]+) N", done.stdout).group(1))
    assert all(abs(f / F01_closed - 1) < 1e-4 for f in F01_sim)
    sim, closed = (float(x) for x in re.search(r"torque amplitude ([\d.]+) N m \(closed form ([\d.]+) N m\)", done.stdout).groups())
    assert abs(sim / closed - 1) < 1e-3


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(DOCS).as_posix())
def test_command_lines_parse(page: Path) -> None:
    for argv in command_lines(page):
        try:
            main._parser(argv).parse_args(argv)
        except SystemExit as exc:
            assert exc.code == 0, f"{page.name} shows `scotch-yoke {' '.join(argv)}`, which the parser refuses"


DEVELOPER_WORDING = re.compile(r"\bthe issue\b|\bissues? (?:asked|asks|wants|wanted|said|says)\b|\bissue \d+\b|"
                               r"\b(?:this|the|last|next) (?:round|session)\b", re.I)
"""How a work item's notes read ("The issue asked for ...", "issue 18", "this round"), never a
user's page; a link to a GitHub issue (".../issues/12") does not match."""


def test_the_docs_and_readme_are_written_for_users_not_as_work_notes() -> None:
    pages_ = [ROOT / "README.md", *sorted(DOCS.rglob("*.md")), *sorted(DOCS.rglob("*.py"))]
    found = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:120]}" for p in pages_
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if DEVELOPER_WORDING.search(line)]
    assert not found, "\n".join(found)
    assert DEVELOPER_WORDING.search("The issue asked for an exact observer")
    assert DEVELOPER_WORDING.search("hostile input (issue 18)") and DEVELOPER_WORDING.search("fixed this round")
    assert not DEVELOPER_WORDING.search("report it at https://github.com/o/r/issues/12, or open an issue")
