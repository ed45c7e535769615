"""A finished sweep's report.md and report.html, made only from the files of its folder, with the
machinery of the runs' and studies' reports (reports.folder: blocks, to_markdown, to_html).

    out/<name>/sweep.json             the sweep: its resolved scenario, its form, its table's file
                                      and plain (not figure) columns
    out/<name>/<name>.parquet, .csv   one row per variant (reports.sweep_table)
    out/<name>/<name>-<figure>.png    a plot per main figure (reports.sweep_plots)
    out/<name>/scenario.json, summary.json, <variant>/...   the variants recorded as single runs
                                      (--record-variants), if any
    out/<name>/report.md, report.html written here

The report opens with the answer, the same content the command prints (reports.sweep_summary:
the verdicts counted, the variants with their verdicts and the kind's main figures, each
figure's extreme variants), then a plot per main figure of the kind (metrics.catalogue.MAIN:
the rail moment M03 for constant speed; a closed-loop sweep's report says it has none), the
recorded variants' results, the parameters. `write_sweep` writes a finished sweep's files
(runner.sweep_folder, the API's one-by-one table); `scotch-yoke report FOLDER` calls
`write_sweep_report` on a sweep's folder, so the report and its re-rendering are the same bytes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from ..config.scenario import Scenario
from ..metrics.catalogue import BY_KIND, MAIN, lookup, main_figures, split
from ..rundir.run_folder import atomic_write_bytes, to_json
from ..rundir.summary import SUMMARY_NAME
from . import sweep_summary as summary
from .folder import Block, ReportError, ScenarioView, load_scenario, parameter_blocks, scenario_blocks, to_html, to_markdown
from .sweep_plots import plot_path, write_figure_plots
from .sweep_table import Row, figure_unit, read_rows, write_table

SWEEP_INDEX = "sweep.json"


@dataclass
class SweepView:
    """What a sweep's folder says: its index (sweep.json), its rows, its recorded variants."""

    dir: Path
    index: dict[str, Any]
    rows: list[Row]
    recorded: ScenarioView | None

    @property
    def scenario(self) -> dict[str, Any]:
        return self.index["scenario"]

    @property
    def name(self) -> str:
        return self.scenario["name"]

    @property
    def kind(self) -> str:
        return self.scenario["kind"]


def is_sweep_folder(d: Path) -> bool:
    """Whether `d` holds a finished sweep's index and table."""
    try:
        index = json.loads((d / SWEEP_INDEX).read_text(encoding="utf-8"))
        return isinstance(index, dict) and (d / index["table"]).is_file()
    except (OSError, ValueError, KeyError, TypeError):
        return False


def write_sweep(rows: Sequence[Row], folder: Path, scenario: Scenario, ran: str = "batched") -> tuple[Path, Path]:
    """A finished sweep's files in `folder`: its plots, sweep.json, its table (Parquet, CSV) and
    its report; each written atomically (RecordingError when one cannot be). `ran`: how its
    variants ran, as the report says it ("batched", "one by one"). Returns the table's two paths."""
    folder = Path(folder)
    form = scenario.sweep.form if scenario.sweep else None
    _plots(rows, folder, scenario.name, scenario.kind, form)
    index = {"scenario": scenario.resolved(), "form": form,
             "table": f"{scenario.name}.parquet", "extra": list(dict.fromkeys(k for r in rows for k in r.extra)),
             "ran": ran}
    atomic_write_bytes(folder / SWEEP_INDEX, (to_json(index) + "\n").encode())
    parquet, csv = write_table(rows, folder, scenario.name)
    write_sweep_report(folder)
    return parquet, csv


def redraw_plots(folder: Path) -> list[Path]:
    """Draw a finished sweep's plots again from its table; return the files."""
    view = load_sweep(folder)
    return _plots(view.rows, view.dir, view.name, view.kind, view.index.get("form"))


def _plots(rows: Sequence[Row], folder: Path, name: str, kind: str, form: str | None) -> list[Path]:
    """A plot per main figure of the kind the rows have (reports.sweep_plots)."""
    return write_figure_plots(rows, folder, name, form == "monte-carlo", summary.shown_figures(rows, kind))


def load_sweep(folder: Path) -> SweepView:
    """Read a finished sweep's folder (ReportError when a file is missing or unreadable)."""
    folder = Path(folder)
    try:
        index = json.loads((folder / SWEEP_INDEX).read_text(encoding="utf-8"))
        _check_index(index, folder / SWEEP_INDEX)
        rows = read_rows(folder / index["table"], index["extra"])
    except FileNotFoundError as exc:
        raise ReportError(f"{exc.filename} is missing: not a finished sweep folder") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        if isinstance(exc, ReportError):
            raise
        raise ReportError(f"{folder / SWEEP_INDEX} or its table cannot be read: {exc}") from None
    recorded = None
    if (folder / "scenario.json").is_file() and (folder / SUMMARY_NAME).is_file():
        recorded = load_scenario(folder)
    return SweepView(folder, index, rows, recorded)


def _check_index(index: Any, path: Path) -> None:
    """ReportError naming what a sweep.json lacks (its scenario's name and kind, table, extra)."""
    if not isinstance(index, dict):
        raise ReportError(f"{path}: not a sweep index (a JSON object with scenario, table and extra)")
    sc = index.get("scenario")
    if not isinstance(sc, dict) or not isinstance(sc.get("name"), str) or sc.get("kind") not in MAIN:
        raise ReportError(f"{path}: scenario = {str(sc)[:60]} is not allowed: must be the resolved scenario, "
                          f"with its name and kind ({', '.join(MAIN)})")
    if not isinstance(index.get("table"), str) or "/" in index["table"] or not isinstance(index.get("extra"), list):
        raise ReportError(f"{path}: table and extra must be the table's file name and a list of its plain columns")


def write_sweep_report(folder: Path) -> Path:
    """Write <sweep>/report.md and report.html from the folder's files; return report.md."""
    view = load_sweep(folder)
    blocks = sweep_blocks(view)
    atomic_write_bytes(view.dir / "report.html", to_html(blocks, view.name, view.dir).encode("utf-8"))
    return atomic_write_bytes(view.dir / "report.md", to_markdown(blocks).encode("utf-8"))


def sweep_blocks(view: SweepView) -> list[Block]:
    """The report: the answer, the plots, the recorded variants, the parameters, the files."""
    sc, rows = view.scenario, view.rows
    blocks: list[Block] = [("h", 1, view.name)]
    if sc.get("description"):
        blocks.append(("p", sc["description"]))
    form = {"values": "one field", "grid": "a grid", "monte-carlo": "Monte Carlo"}.get(view.index.get("form") or "", "")
    blocks.append(("p", f"A {view.kind} sweep of {len(rows)} variants ({form}) from `{sc.get('source', '-')}`, "
                        f"run {view.index.get('ran', 'batched')}; expected verdict {sc.get('expected')}."))
    blocks += answer_blocks(rows, view.kind, str(sc.get("expected")))
    blocks += plot_blocks(view)
    if view.recorded is not None:
        blocks += recorded_blocks(view)
    blocks.append(("h", 2, "Parameters"))
    blocks += parameter_blocks(sc)
    n = len({k for r in rows for k in r.figures})
    blocks.append(("h", 2, "Files"))
    blocks.append(("p", f"`{view.index['table']}` and `{view.name}.csv`: one row per variant (its varied values, "
                        f"verdict, how it ended, every figure: {n}), units in the Parquet schema; `scotch-yoke report` on "
                        "this folder writes this report again from them."))
    return blocks


def answer_blocks(rows: Sequence[Row], kind: str, expected: str) -> list[Block]:
    """The answer, as the command prints it (reports.sweep_summary): verdicts, variants, extremes."""
    head, body, note = summary.variants_table(rows, kind)
    blocks: list[Block] = [("h", 2, "Answer"), ("p", f"{summary.verdict_line(rows, expected)}."),
                           ("h", 3, "Variants"),
                           ("p", f"Each variant's varied values, verdict and the main figures of a {kind} run."),
                           ("table", head, body, 2 if head[:2] == ["quantity", "unit"] else 1)]
    if note:
        blocks.append(("p", f"({note}.)"))
    found = summary.extremes(rows)
    blocks.append(("h", 3, "Extremes"))
    if not found:
        blocks.append(("p", "No figures: no variant completed."))
        return blocks
    blocks.append(("p", f"Each figure's smallest and largest value over the variants where it is finite "
                        f"(over its {len(rows)} variants), and those variants."))
    cells = [[n, u, summary.cell(lo), vlo, summary.cell(hi), vhi] for n, u, lo, vlo, hi, vhi in found]
    blocks.append(("table", ["figure", "unit", "min", "variant", "max", "variant"], cells, 2))
    return blocks


def plot_blocks(view: SweepView) -> list[Block]:
    """A plot per main figure of the kind the rows have, each under its name, unit and description;
    which main figures the kind has, which it lacks, and which are the other kinds'."""
    kind, rows = view.kind, view.rows
    shown = summary.shown_figures(rows, kind)
    names = lambda fs: ", ".join(_named(f) for f in fs)  # noqa: E731
    blocks: list[Block] = [("h", 2, "Plots")]
    text = f"The main figures of a {kind} run (metrics.catalogue.MAIN), each against the varied fields: {names(shown)}."
    missing = [f for f in main_figures(kind) if f not in shown]
    if missing:
        text += f" Not in this sweep's table (their case did not run, or no variant completed): {names(missing)}."
    own = {f.name for f in BY_KIND.get(kind, ())}
    others = {k: [f for f in fs if split(f)[1] not in own] for k, fs in MAIN.items() if k != kind}
    for k, fs in others.items():
        if fs:
            text += f" A {kind} run does not measure {names(fs)}: those are {k} figures, and no plot is drawn for them."
    blocks.append(("p", text))
    for f in shown:
        png = plot_path(view.dir, view.name, f)
        declared = lookup(f)
        blocks.append(("h", 3, _named(f)))
        if declared is not None:
            blocks.append(("p", declared.description[0].upper() + declared.description[1:] + "."))
        blocks.append(("img", png.name, f"{view.name}: {f}") if png.is_file() else
                      ("p", "(no plot: `scotch-yoke report` on this folder draws it)"))
    return blocks


def recorded_blocks(view: SweepView) -> list[Block]:
    """The variants recorded as single runs (--record-variants): their verdicts, results, figures."""
    assert view.recorded is not None
    inner = scenario_blocks(view.recorded, level=2, rel_to=view.dir)
    start = next((i for i, b in enumerate(inner) if b[0] == "h" and b[2] == "Verdicts"), len(inner))
    end = next((i for i, b in enumerate(inner) if b[0] == "h" and b[2] == "Parameters"), len(inner))
    names = ", ".join(dict.fromkeys(r.variant or r.label for r in view.recorded.runs)) or "-"
    return [("h", 2, "Recorded variants"),
            ("p", f"Run again as single runs with their recordings (--record-variants: {names}), "
                  "the same step kernel as the table's rows: their figures equal their rows'.")] + inner[start:end]


def _named(figure: str) -> str:
    unit = figure_unit(figure)
    return f"{figure} [{unit}]" if unit and unit != "1" else figure


__all__ = ["SWEEP_INDEX", "SweepView", "answer_blocks", "is_sweep_folder", "load_sweep", "plot_blocks",
           "redraw_plots", "sweep_blocks", "write_sweep", "write_sweep_report"]
