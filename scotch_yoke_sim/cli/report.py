"""`scotch-yoke report DIR`: re-render a finished run's, scenario's or study's figures and
report from the files in its folder, without simulating.

- a study folder (study.json): every scenario's, then the study's report.md and report.html;
- a scenario folder (scenario.json and summary.json listing its runs): its figures and report;
- a run folder (summary.json of one run): its scenario folder's, the folder above.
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
from ..rundir.find import folders_below
from .console import Console


def scenario_dirs(folder: Path) -> tuple[list[Path], bool]:
    """The scenario folders to re-render, and whether `folder` is a study."""
    if (folder / STUDY_INDEX).is_file():
        index = json.loads((folder / STUDY_INDEX).read_text(encoding="utf-8"))
        return [folder / n for n in index["scenarios"]], True
    for d in (folder, folder.parent, folder.parent.parent):
        if _scenario_dir(d):
            return [d], False
    below = folders_below(folder, _scenario_dir, depth=1) if folder.is_dir() else []
    if below:  # the folder a `run` printed: its scenarios' folders
        return below, False
    raise ReportError(f"{folder} is not a finished run, scenario or study folder "
                      f"(no {STUDY_INDEX}, and no scenario.json with a {SCENARIO_INDEX} listing runs)")


def _scenario_dir(d: Path) -> bool:
    return (d / "scenario.json").is_file() and (d / SCENARIO_INDEX).is_file() and "runs" in _json(d / SCENARIO_INDEX)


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
        dirs, study = scenario_dirs(folder)
        if len(dirs) > 1 and not study:
            console.info(f"{folder} holds {len(dirs)} scenario folders: " + ", ".join(_rel(d, folder) for d in dirs))
        for d in dirs:
            drawn = redraw_figures(d) if figures else []
            write_scenario_report(d)
            written.append({"folder": str(d), "files": ["report.md", "report.html"],
                            "figures": [_rel(f, d) for f in drawn]})
            console.info(f"{d}: report.md, report.html" + (f", {len(drawn)} figures from run.mcap" if drawn else
                                                          " (no run.mcap: figures kept as they were)" if figures else ""))
            for f in drawn:
                console.detail(f"  {f}")
        if study:
            write_study_report(folder)
            written.append({"folder": str(folder), "files": ["report.md", "report.html"], "figures": []})
            console.info(f"{folder}: report.md, report.html")
    except ReportError as exc:
        console.error(str(exc))
        return 2
    except RecordingError as exc:  # a run.mcap cut short or altered: its figures cannot be redrawn
        console.error(f"{exc}; `scotch-yoke report --no-figures {folder}` rewrites the reports and keeps the figures")
        return 2
    console.document({"folder": str(folder), "study": study, "written": written})
    n_figures = sum(len(w["figures"]) for w in written)
    console.final(f"{folder}: {len(written)} report{'s' * (len(written) != 1)} rewritten"
                  + (f", {n_figures} figures redrawn" if figures else ", figures kept (--no-figures)"))
    return 0


def _rel(path: Path, folder: Path) -> str:
    try:
        return path.relative_to(folder).as_posix() or "."
    except ValueError:
        return str(path)


def run(args: argparse.Namespace, console: Console) -> int:
    return command(args.run_dir, console, not args.no_figures)
