"""Reports made only from what a finished run folder holds: report.md and report.html.

`runner.folders.run_into_folders` writes a scenario's report through `write_scenario_report`, and
`scotch-yoke report DIR` calls the same function on a finished folder, so the report of a run
and its re-rendering are the same bytes. The inputs, all written by the run:

    <scenario>/scenario.json        the scenario as resolved (sweep included)
    <scenario>/summary.json         the runs in order: folder, verdict, figures ("runs")
    <scenario>/.../<run>/scenario.json, summary.json   each run's settings and figures
    <study>/study.json              a study's name and its scenarios in order

Tables are recomputed from the figures with the same functions the run used (report.py), so
a report re-rendered after a fix of a label shows the fix. A figure that summary.json stores as
null (inf: never settled, NaN: not measured) is restored from its "not_finite" entry.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

from . import comparison as report
from . import headline
from ..model.params import Params
from ..rundir.summary import SUMMARY_NAME, figures_of
from ..config.settings import CASES
from ..metrics.constant_speed import reductions
from ..rundir.run_folder import atomic_write_bytes
from ..rundir.run_folder import to_json
from ..errors import Error

SCENARIO_INDEX = SUMMARY_NAME
STUDY_INDEX = "study.json"
Block = tuple  # ("h", level, text) | ("p", text) | ("table", head, rows, right_from) | ("img", path, alt)
#               | ("details", summary, table block): collapsed in HTML


class ReportError(Error, ValueError):
    """A folder is not a finished run, scenario or study folder (a file is missing or unreadable)."""


def _read(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{path} is missing: not a finished scenario folder") from None
    except (OSError, ValueError) as exc:
        raise ReportError(f"{path} cannot be read: {exc}") from None


def params_of(resolved: dict[str, Any]) -> Params:
    """The Params of a resolved scenario (scenario.json), derived values dropped."""
    return Params(**{k: v for k, v in resolved["params"].items() if k != "derived"})


@dataclass
class RunView:
    label: str
    dir: Path
    summary: dict[str, Any]
    scenario: dict[str, Any]
    variant: str | None = None
    case: str | None = None

    @property
    def figures(self) -> dict[str, float]:
        return figures_of(self.summary)


@dataclass
class Section:
    """One results table (a constant-speed variant or a closed-loop run) and its figure files."""

    title: str | None
    rows: list[report.Row]
    figures: list[Path] = field(default_factory=list)
    notes: dict[str, str] = field(default_factory=dict)  # label: why its columns are not like for like


@dataclass
class ScenarioView:
    """What a scenario folder says: its resolved scenario, its runs in order, its tables."""

    dir: Path
    resolved: dict[str, Any]
    runs: list[RunView]
    sections: list[Section]
    designs: list[tuple[float, float]]

    @property
    def name(self) -> str:
        return self.resolved["name"]

    @property
    def swept(self) -> bool:
        return "sweep" in self.resolved

    def rows(self) -> list[report.Row]:
        """Every table row, labels prefixed with their variant where the scenario is swept."""
        out: list[report.Row] = []
        for s in self.sections:
            prefix = f"{s.title}: " if s.title and self.swept else ""
            out += [(prefix + r[0], *r[1:]) for r in s.rows]
        return out + [row for T_P, T_R in self.designs for row in report.design_rows(T_P, T_R)]


def load_scenario(sc_dir: Path) -> ScenarioView:
    """Read a finished scenario folder and rebuild its tables from the saved figures."""

    sc_dir = Path(sc_dir)
    resolved = _read(sc_dir / "scenario.json")
    index = _read(sc_dir / SCENARIO_INDEX)
    runs = []
    for label, entry in index.get("runs", {}).items():
        rdir = sc_dir / entry["dir"]
        runs.append(RunView(label, rdir, _read(rdir / SUMMARY_NAME), _read(rdir / "scenario.json"),
                            entry.get("variant"), entry.get("case")))
    runs.sort(key=lambda r: index["runs"][r.label].get("order", 0))
    sections: list[Section] = []
    designs: list[tuple[float, float]] = []
    if resolved["kind"] == "constant-speed":
        variants: dict[str, list[RunView]] = {}
        for r in runs:
            variants.setdefault(r.variant or "", []).append(r)
        for vname, vruns in variants.items():
            done = {r.case: r for r in vruns if r.summary.get("complete")}
            if not done:
                continue
            figs = {c.name: done[c.name].figures for c in CASES if c.name in done}
            red = reductions(figs) if {"unbalanced", "balanced", "balanced_friction"} <= set(figs) else None
            params = params_of(next(iter(done.values())).scenario)
            rows = report.constant_speed_rows(figs, red, with_paper=params == Params())
            vdir = next(iter(done.values())).dir.parent
            sections.append(Section(vname or None, rows, sorted(vdir.glob("*.png"))))
    else:
        for r in runs:
            s, params = r.summary, params_of(r.scenario)
            if s.get("complete"):
                run = r.scenario["run"]
                duty = run.get("duty") if run.get("reference") == "duty" else None
                rows = report.closed_loop_rows(r.label, r.figures, params, ideal=run["plant"] == "ideal",
                                               final_speed=None if not duty else float(duty[-1][1]))
            else:
                reason = str(s.get("reason")).splitlines()[0][:60]
                rows = [(f"{r.label}: ended early ({reason}) at t", "s", cast(float, s.get("t_end")), None, None)]
            rows = [(x[0].removeprefix(f"{r.label}: "), *x[1:]) for x in rows]
            sections.append(Section(r.label, rows, sorted(r.dir.glob("*.png")), headline.notes(rows, s)))
            c = r.scenario["controller"]
            if "type" not in c:  # the paper's controller (another type has no such design)
                designs.append((c["T_P"], c["T_R"]))
        designs = sorted(set(designs))
    return ScenarioView(sc_dir, resolved, runs, sections, designs)


# --- blocks: one model of the report, two renderings --------------------------------------

def _param_rows(resolved: dict[str, Any]) -> list[list[str]]:
    """The mechanism's parameters that differ from the paper's example (eq. 23): table, field,
    value, the paper's value."""
    paper = Params().resolved()
    rows = []
    params = dict(resolved["params"])
    derived = params.pop("derived", {})
    for k, v in params.items():
        if v != paper.get(k):
            rows.append(["params", k, _value(v), _value(paper.get(k))])
    for k, v in derived.items():
        if v != paper["derived"].get(k):
            rows.append(["params (derived)", k, _value(v), _value(paper["derived"].get(k))])
    return rows


def _setting_rows(resolved: dict[str, Any]) -> list[list[str]]:
    """Every other setting of the run: numerics, run, controller, verdict, sweep."""
    return [[table, k, _value(v)] for table in ("numerics", "run", "controller", "verdict", "sweep")
            for k, v in (resolved.get(table) or {}).items()]


def _value(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.10g}"
    if isinstance(v, list):
        return ", ".join(_value(x) for x in v)
    return str(v)


def _row_cells(rows: list[report.Row]) -> tuple[list[str], list[list[str]]]:
    keep = [i for i in (3, 4) if any(r[i] is not None for r in rows)]
    head = ["quantity", "unit", "simulated"] + [("analytic", "paper")[i - 3] for i in keep]
    head += ["sim/analytic - 1"] if 3 in keep else []
    body = [[r[0], r[1], report.fmt(r[2])] + [report.fmt(r[i]) for i in keep]
            + ([report._rel(r[2], r[3])] if 3 in keep else []) for r in rows]
    return head, body


def scenario_blocks(view: ScenarioView, level: int = 1, rel_to: Path | None = None) -> list[Block]:
    """The scenario's report: description, verdicts, results with their figures, parameters,
    controller designs. Image paths are relative to `rel_to` (the report's folder)."""
    rel_to = view.dir if rel_to is None else rel_to
    r = view.resolved
    blocks: list[Block] = [("h", level, view.name)]
    if r.get("description"):
        blocks.append(("p", r["description"]))
    for note in r.get("notes", []):  # e.g. a friction that would start after the run's end
        blocks.append(("p", f"Note: {note}"))
    blocks.append(("h", level + 1, "Verdicts"))
    vrows = []
    for run in view.runs:
        s = run.summary
        finished = "yes" if s.get("complete") else f"no: {str(s.get('reason')).splitlines()[0]}"
        vrows.append(_verdict_cells(run.label, s) + [finished])
    blocks.append(("table", ["run", "verdict", "expected", "as expected", "finished"], vrows, 99))
    for sec in view.sections:
        title = "Results" if sec.title is None or (not view.swept and r["kind"] == "constant-speed") \
            else f"Results: {sec.title}"
        blocks.append(("h", level + 1, title))
        if sec.rows:
            head, body = _row_cells(sec.rows)
            blocks.append(("table", head, body, 2))
        blocks += [("p", f"Note on \"{label}\": {text}.") for label, text in sec.notes.items()]
        for png in sec.figures:
            blocks.append(("img", _relpath(png, rel_to), png.stem.replace("_", " ")))
    if view.designs:
        blocks.append(("h", level + 1, "Controller design"))
        head, body = _row_cells([row for T_P, T_R in view.designs for row in report.design_rows(T_P, T_R)])
        blocks.append(("table", head, body, 2))
    blocks.append(("h", level + 1, "Parameters"))
    blocks.append(("p", f"Source: `{r.get('source', '-')}`; kind {r['kind']}; expected verdict {r.get('expected')}."))
    blocks += parameter_blocks(r)
    return blocks


def parameter_blocks(resolved: dict[str, Any]) -> list[Block]:
    """The Parameters section's body: the mechanism where it differs from the paper's example,
    then every setting, collapsed in HTML."""
    changed = _param_rows(resolved)
    if changed:
        blocks: list[Block] = [("p", "Where the mechanism differs from the paper's example (eq. 23); every other "
                                     "parameter is the paper's:"),
                               ("table", ["table", "field", "value", "paper's example"], changed, 99)]
    else:
        blocks = [("p", "The mechanism is the paper's example (eq. 23).")]
    blocks.append(("details", "Settings: numerics, run, controller, verdict" + (", sweep" if "sweep" in resolved else ""),
                   ("table", ["table", "field", "value"], _setting_rows(resolved), 99)))
    return blocks


def answer_blocks(views: list[ScenarioView]) -> list[Block]:
    """The top of a study's report: the headline table (paper, closed form, simulated) with a
    note on every row that is not like for like, and every run's verdict."""
    cells, texts = headline.numbered([row for v in views for row in headline.headline_rows(v)])
    blocks: list[Block] = [("h", 2, "The answer"),
                           ("table", ["quantity", "unit", "paper", "closed form", "simulated", "note"], cells, 2)]
    blocks += [("p", text) for text in texts]
    runs = [(f"{v.name}/{run.label}" if run.label != v.name else v.name, run.summary) for v in views for run in v.runs]
    expected = sum(1 for _, s in runs if s.get("as_expected"))
    blocks.append(("h", 2, "Verdicts"))
    blocks.append(("p", f"{expected} of {len(runs)} runs got the verdict their scenario expects."))
    blocks.append(("table", ["run", "verdict", "expected", "as expected"], [_verdict_cells(name, s) for name, s in runs], 99))
    return blocks


def _verdict_cells(label: str, summary: dict[str, Any]) -> list[str]:
    """A run's row of a verdict table: label, verdict, expected verdict, whether it is the expected one."""
    return [label, str(summary.get("verdict")), str(summary.get("expected")), "yes" if summary.get("as_expected") else "**NO**"]


def _relpath(p: Path, base: Path) -> str:
    try:
        return p.relative_to(base).as_posix()
    except ValueError:
        return p.as_posix()


def to_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for b in blocks:
        if b[0] == "h":
            out.append("#" * b[1] + " " + b[2])
        elif b[0] == "p":
            out.append(b[1])
        elif b[0] == "img":
            out.append(f"![{b[2]}]({b[1]})")
        elif b[0] == "details":
            out.append(f"**{b[1]}**\n\n" + to_markdown([b[2]]).rstrip("\n"))
        else:
            _, head, rows, right_from = b
            esc = lambda c: str(c).replace("|", "\\|")  # noqa: E731
            out.append("\n".join(["| " + " | ".join(head) + " |",
                                  "|" + "|".join("---:" if i >= right_from else "---" for i in range(len(head))) + "|",
                                  *("| " + " | ".join(esc(c) for c in row) + " |" for row in rows)]))
    return "\n\n".join(out) + "\n"


def to_html(blocks: list[Block], title: str, base: Path) -> str:
    """A self-contained page: the figures inlined as base64 PNG (relative to `base`)."""
    out = [f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:70em;margin:auto}table{border-collapse:collapse}"
           "td,th{border:1px solid #ccc;padding:2px 6px}td.r{text-align:right}img{max-width:100%}</style>",
           "</head><body>"]
    for b in blocks:
        if b[0] == "h":
            out.append(f"<h{min(b[1], 6)}>{html.escape(b[2])}</h{min(b[1], 6)}>")
        elif b[0] == "p":
            out.append(f"<p>{html.escape(b[1].replace('`', ''))}</p>")
        elif b[0] == "img":
            data = base64.b64encode((base / b[1]).read_bytes()).decode("ascii")
            out.append(f'<p><img alt="{html.escape(b[2])}" src="data:image/png;base64,{data}"></p>')
        elif b[0] == "details":  # collapsed until clicked
            inner = to_html([b[2]], "", base)
            body = inner[inner.index("<body>") + 6:inner.index("</body>")]
            out.append(f"<details><summary>{html.escape(b[1])}</summary>{body}</details>")
        else:
            _, head, rows, right_from = b
            out.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
            for row in rows:
                cells = "".join(f'<td{" class=r" if i >= right_from else ""}>{html.escape(str(c).replace("**", ""))}</td>'
                                for i, c in enumerate(row))
                out.append(f"<tr>{cells}</tr>")
            out.append("</table>")
    out.append("</body></html>\n")
    return "\n".join(out)


def _write(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def write_scenario_report(sc_dir: Path) -> ScenarioView:
    """Write <scenario>/report.md and report.html from the folder's files; return what was read."""
    view = load_scenario(sc_dir)
    blocks = scenario_blocks(view)
    _write(view.dir / "report.md", to_markdown(blocks))
    _write(view.dir / "report.html", to_html(blocks, view.name, view.dir))
    return view


def write_study_index(out: Path, name: str, scenario_names: list[str]) -> None:
    """<study>/study.json: the study's name and scenario folders, in order."""

    _write(Path(out) / STUDY_INDEX, to_json({"name": name, "scenarios": scenario_names}) + "\n")


def write_study_report(out: Path) -> list[ScenarioView]:
    """Write <study>/report.md and report.html (every scenario's report) from the folder's files."""
    out = Path(out)
    index = _read(out / STUDY_INDEX)
    views = [load_scenario(out / n) for n in index["scenarios"] if (out / n / SCENARIO_INDEX).is_file()]
    blocks: list[Block] = [("h", 1, index["name"])] + answer_blocks(views)
    for v in views:
        blocks += scenario_blocks(v, level=2, rel_to=out)
    _write(out / "report.md", to_markdown(blocks))
    _write(out / "report.html", to_html(blocks, index["name"], out))
    return views
