"""`scotch-yoke report DIR`: re-render a finished run's, scenario's, sweep's or study's figures
and report from the files in its folder, without simulating.

- a study folder (study.json): every scenario's, then the study's report.md and report.html;
- a scenario folder (scenario.json and summary.json listing its runs): its figures and report
  (the folder `run NAME` printed is one; a closed loop's holds its one run too);
- a sweep folder (sweep.json and its table, reports.sweep_report): its plots from the table, its
  recorded variants' figures, its report;
- a run folder (summary.json of one run): its scenario folder's, the folder above;
- a folder above them (logs/, or one holding several): every study and scenario inside, said.
Figures are redrawn from each run's run.mcap (every column at the recording rate); a run
recorded with --no-record keeps the figures it has. The tables come from the summary.json
figures through the same functions the run used, so an unchanged folder gets its report.md
back byte for byte.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import RecordingError
from ..recording.mcap_reader import read_trace
from ..reports import plots
from ..reports.folder import (
    SCENARIO_INDEX,
    STUDY_INDEX,
    ReportError,
    load_scenario,
    params_of,
    write_scenario_report,
    write_study_report,
)
from ..reports.sweep_report import SWEEP_INDEX, is_sweep_folder, redraw_plots, write_sweep_report
from ..rundir.find import top_folders_below
from .console import Console


def targets(folder: Path) -> list[Path]:
    """The study and scenario folders to re-render for `folder`: itself (a study or a scenario),
    the scenario of a run folder (the folder above, or the one above that), or every study and
    scenario folder below it (not those within a study, which it re-renders)."""
    if _study_dir(folder):
        return [folder]
    for d in (folder, folder.parent, folder.parent.parent):
        if _scenario_dir(d):
            return [d]
    below = top_folders_below(folder, lambda d: _study_dir(d) or _scenario_dir(d)) if folder.is_dir() else []
    if below:
        return below
    raise ReportError(f"{folder} is not a finished run, scenario, sweep or study folder, and holds none "
                      f"(no {STUDY_INDEX}, no {SWEEP_INDEX} with its table, and no scenario.json with a "
                      f"{SCENARIO_INDEX} listing runs)")


def scenario_dirs(folder: Path) -> tuple[list[Path], bool]:
    """The scenario folders of a study or scenario folder (`targets`), and whether it is a study."""
    if _study_dir(folder):
        index = json.loads((folder / STUDY_INDEX).read_text(encoding="utf-8"))
        return [folder / n for n in index["scenarios"]], True
    return [folder], False


def _study_dir(d: Path) -> bool:
    return (d / STUDY_INDEX).is_file()


def _scenario_dir(d: Path) -> bool:
    """A scenario's folder, or a finished sweep's (which may hold recorded variants' runs too)."""
    return is_sweep_folder(d) or (d / "scenario.json").is_file() and (d / SCENARIO_INDEX).is_file() \
        and "runs" in _json(d / SCENARIO_INDEX)


def _json(p: Path) -> dict:
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def redraw_figures(sc_dir: Path) -> list[Path]:
    """Redraw a scenario folder's figures from its runs' MCAP files; return the files drawn."""

    view = load_scenario(sc_dir)
    drawn: list[Path] = []
    if view.resolved["kind"] == "constant-speed":
        groups: dict[Path, dict] = {}
        for r in view.runs:
            if r.summary.get("complete") and (r.dir / "run.mcap").is_file():
                groups.setdefault(r.dir.parent, {})[r.case] = (r, read_trace(r.dir / "run.mcap"))
        for vdir, runs in groups.items():
            first = next(iter(runs.values()))[0]
            title = view.name + (f" {first.variant}" if first.variant else "")
            drawn += plots.constant_speed_figures(vdir, params_of(first.scenario), {k: v[1] for k, v in runs.items()}, title)
    else:
        for r in view.runs:
            if (r.dir / "run.mcap").is_file():
                trace = read_trace(r.dir / "run.mcap")
                if trace.n > 1:
                    title = view.name if r.label == view.name else f"{view.name} {r.label}"
                    drawn += plots.closed_loop_figures(r.dir, trace, title)
    return drawn


def command(folder: Path, console: Console, figures: bool = True) -> int:
    """Re-render the folder's reports (and figures): a line per scenario folder, the study's, then
    the final line; --json: the folders and files rewritten."""
    written: list[dict] = []
    try:
        found = targets(folder)
        if found[0] != folder and found[0] not in folder.parents:  # a folder above them: say what is inside
            console.info(f"{folder} holds {len(found)} finished folder{'s' * (len(found) != 1)}: "
                         + ", ".join(_rel(d, folder) for d in found))
        for target in found:
            written += _render(target, console, figures)
    except ReportError as exc:
        console.error(str(exc))
        return 2
    except RecordingError as exc:  # a run.mcap cut short or altered: its figures cannot be redrawn
        console.error(f"{exc}; `scotch-yoke report --no-figures {folder}` rewrites the reports and keeps the figures")
        return 2
    console.document({"folder": str(folder), "written": written})
    n_figures = sum(len(w["figures"]) for w in written)
    console.final(f"{folder}: {len(written)} report{'s' * (len(written) != 1)} rewritten"
                  + (f", {n_figures} figures redrawn" if figures else ", figures kept (--no-figures)"))
    return 0


def _render(target: Path, console: Console, figures: bool) -> list[dict]:
    """Re-render a study or scenario folder; what was written, per folder."""
    dirs, study = scenario_dirs(target)
    written = []
    for d in dirs:
        if is_sweep_folder(d):  # its plots from its table, its recorded variants' figures from run.mcap
            recorded = (d / SCENARIO_INDEX).is_file()
            drawn = (redraw_plots(d) + (redraw_figures(d) if recorded else [])) if figures else []
            write_sweep_report(d)
            written.append({"folder": str(d), "files": ["report.md", "report.html"], "figures": [_rel(f, d) for f in drawn]})
            console.info(f"{d}: report.md, report.html" + (f", {len(drawn)} plots from its table and run.mcap" if drawn else ""))
            continue
        drawn = redraw_figures(d) if figures else []
        write_scenario_report(d)
        written.append({"folder": str(d), "files": ["report.md", "report.html"], "figures": [_rel(f, d) for f in drawn]})
        console.info(f"{d}: report.md, report.html" + (f", {len(drawn)} figures from run.mcap" if drawn else
                                                      " (no run.mcap: figures kept as they were)" if figures else ""))
        for f in drawn:
            console.detail(f"  {f}")
    if study:
        write_study_report(target)
        written.append({"folder": str(target), "files": ["report.md", "report.html"], "figures": []})
        console.info(f"{target}: report.md, report.html")
    return written


def _rel(path: Path, folder: Path) -> str:
    try:
        return path.relative_to(folder).as_posix() or "."
    except ValueError:
        return str(path)


def run(args: argparse.Namespace, console: Console) -> int:
    return command(args.run_dir, console, not args.no_figures)
