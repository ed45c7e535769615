"""README's Python examples, extracted and executed as a new user would run them (a fresh
folder as the working directory), so the documentation cannot drift from the code; the first
one's printed figures must equal its run's summary.json."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def _execute(code: str, cwd: Path) -> str:
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(here)
    return out.getvalue()


def test_readme_has_the_python_examples() -> None:
    blocks = python_blocks()
    assert len(blocks) >= 3, blocks
    assert "sy.run_scenario(" in blocks[0] and "sy.run_sweep(" in blocks[1] and "sy.analytic" in blocks[2]


def test_first_example_prints_the_figures_of_its_summary_json(tmp_path: Path) -> None:
    printed = _execute(python_blocks()[0], tmp_path)
    [summary_path] = (tmp_path / "logs" / "api-example").glob("*/*/summary.json")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    lines = printed.splitlines()
    assert lines[0] == summary["verdict"] == "settled", printed  # what README's comment says it reaches
    figures = dict(re.findall(r"^(\w+(?:\.\w+)?) = (.+)$", printed, flags=re.M))
    assert len(figures) == 4, printed
    for name, text in figures.items():
        want = summary["figures"][name]
        got = float(text)
        assert (want is None and not math.isfinite(got)) or got == want, (name, got, want, printed)
    assert "10001 samples at full rate" in printed  # the last second, both ends: 1 s at 10 kHz + 1
    assert "run.mcap" in printed and "run.rrd" in printed and "summary.json" in printed


def test_other_examples_run(tmp_path: Path) -> None:
    sweep, closed_forms = python_blocks()[1:3]
    printed = _execute(sweep, tmp_path)
    assert "'variant': 'T_P=0.1', 'verdict': 'settled'" in printed, printed  # as README's comment says
    assert "'variant': 'T_P=0.2', 'verdict': 'oscillating'" in printed, printed
    assert "paper_closed_loop.parquet" in printed, printed
    import pyarrow.parquet as pq

    [table] = (tmp_path / "logs" / "api-sweep").rglob("paper_closed_loop.parquet")
    rows = pq.read_table(table).select(["variant", "verdict", "speed_dip"]).to_pylist()
    assert str(rows) in printed, (rows, printed)  # the printed rows are the file's
    printed = _execute(closed_forms, tmp_path)
    assert "k = 4934.8 N/m" in printed and "g1 = 1.7321, g2 = 1.8612, K = 7.198, 21.408, 26.833" in printed, printed
    assert "np.float64" not in printed, printed  # plain numbers


def test_compile_model_example_runs(tmp_path: Path) -> None:
    (block,) = [b for b in python_blocks() if "sy.compile_model(" in b]
    printed = _execute(block, tmp_path)
    assert printed.startswith("after 0.010 s: phi' = 31.41"), printed  # 10 pi rad/s, the run's start
    assert list(tmp_path.iterdir()) == []
