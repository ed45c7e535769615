"""The study registry: a study is a module in this folder and one `register_study` line.

A study runs many simulations for one question (springs off their design speed, manufacturing
tolerances, controller horizons) and writes a table, plots and report.md into one output folder.
Its module (`StudyType.module`) defines

    add_arguments(parser)   its options (argparse); or, for a `scotch-yoke NAME --help` that
                            imports none of the study, a function of a light module named by
                            `StudyType.options` (the shipped studies': studies.options)
    plan(args) -> Plan      every option checked, nothing written yet; raises InputError
                            (studies.inputs), ScenarioError or ParameterError naming the option

and `Plan` (below) says what it will simulate, runs it and writes its files. The command line
(cli.study_command) turns each registered study into a `scotch-yoke NAME` command: the same
progress bar, the same console lines, and the exit code from `Outcome.ok` (0 every check holds,
1 one does not, 2 bad input). Studies import nothing of the command line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Protocol

from ..registry import Registry

Level = Literal["result", "warning", "error"]


@dataclass(frozen=True)
class Outcome:
    """What a finished study says: console lines (level, text) in order, and whether every check
    held (the exit code: 0 when ok, 1 when not)."""

    ok: bool
    lines: list[tuple[Level, str]] = field(default_factory=list)


class Plan(Protocol):
    """A study with its options checked (from `plan(args)`), nothing simulated or written."""

    name: str  # the progress bar's name
    out: Path  # the output folder, checked; while the study runs it exists, holding only the command's lock (rundir.lock)
    seconds: float  # simulated time of all its runs [s], for the progress bar

    def describe(self) -> str:
        """One line: what will run and where it is written."""
        ...

    def simulate(self, progress: Callable[[float], None]) -> Any:
        """Run every simulation; `progress(t)` with the simulated seconds done so far."""
        ...

    def write(self, result: Any, wall_seconds: float) -> Outcome:
        """Write the table, plots and report.md into `out`; the console lines and the verdict."""
        ...


@dataclass(frozen=True)
class StudyType:
    """A study's command: its name (`scotch-yoke NAME`), the module that defines `add_arguments`
    and `plan` (an importable name, imported only when the command runs), one line of help, and
    what its exit codes mean ("closed-form": every figure against its closed form; "checks").
    `options`, "module:function", names where its options come from instead of the module's
    add_arguments: a light module, so that parsing them (`--help`) imports none of the study."""

    name: str
    module: str
    help: str
    exit_codes: Literal["closed-form", "checks"] = "closed-form"
    options: str = ""

STUDIES: Registry[StudyType] = Registry("study")


def register_study(study: StudyType) -> None:
    """Add a study: `scotch-yoke <study.name>` then runs it (ValueError for a name taken already)."""
    STUDIES.register(study.name, study)


for _study in (
    StudyType("off-design-study", "scotch_yoke_sim.studies.off_design_command", "springs tuned for one speed, "
              "driven across a range of speeds (batched, against the closed forms)",
              options="scotch_yoke_sim.studies.options:off_design"),
    StudyType("tolerance-study", "scotch_yoke_sim.studies.tolerance_command", "manufacturing tolerances: Monte "
              "Carlo (batched), percentiles and which tolerance costs the most",
              options="scotch_yoke_sim.studies.options:tolerance"),
    StudyType("controller-study", "scotch_yoke_sim.studies.controller_command", "controller study: T_P = T_R, "
              "controller rate and encoder on the MuJoCo plant, stability by simulation and by the linearised "
              "loop's poles", exit_codes="checks", options="scotch_yoke_sim.studies.options:controller"),
    StudyType("size-motor", "scotch_yoke_sim.studies.motor_sizing_command", "motor and bearings for a speed or a "
              "duty cycle: unbalanced, eq. 14, band k* and RMS-optimal springs (batched), each motor's verdict, "
              "ISO 281 lives", exit_codes="checks", options="scotch_yoke_sim.studies.options:size_motor"),
):
    STUDIES.register(_study.name, _study, fixed=True)


__all__ = ["STUDIES", "Outcome", "Plan", "StudyType", "register_study"]
