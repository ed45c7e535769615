"""studies.registry: a study added from outside the package (a module of its own and one
`register_study` line) becomes a `scotch-yoke` command, planned, simulated and written by
cli.study_command, with the exit codes of every study."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from scotch_yoke_sim.cli import main as cli
from scotch_yoke_sim.studies.registry import STUDIES, StudyType, register_study

TOY = textwrap.dedent('''
    """A toy study: the balanced constant-speed case, its peak |F01| at joint O against the closed form."""
    import json
    from dataclasses import dataclass
    from pathlib import Path

    import scotch_yoke_sim as sy
    from scotch_yoke_sim.model.analytic import balanced_reactions
    from scotch_yoke_sim.model.params import Params
    from scotch_yoke_sim.studies.inputs import InputError, checked_out
    from scotch_yoke_sim.studies.registry import Outcome


    def add_arguments(p):
        p.add_argument("--tolerance", type=float, default=1e-3, help="relative tolerance")
        p.add_argument("--out", type=Path, default=None)


    @dataclass
    class Plan:
        out: Path
        tolerance: float
        name: str = "toy"
        seconds: float = 0.4

        def describe(self):
            return f"toy study writing to {self.out}"

        def simulate(self, progress):
            sc = sy.with_values("paper_constant_speed", {"run.cases": ["balanced"]})
            result = sy.run_scenario(sc, out=None)
            progress(self.seconds)
            return result.runs[0].figures["F01_max_sim"]

        def write(self, F01_max, wall):
            closed = balanced_reactions(Params())[0]
            self.out.mkdir(parents=True, exist_ok=True)  # the command holds its lock in it already
            (self.out / "toy.json").write_text(json.dumps({"F01_max": F01_max, "closed_form": closed}))
            ok = abs(F01_max - closed) <= self.tolerance * closed
            return Outcome(ok, [("result", f"peak |F01| {F01_max:.6g} N, closed form {closed:.6g} N")])


    def plan(args):
        if not args.tolerance > 0:
            raise InputError(f"--tolerance {args.tolerance!r} is not allowed: must be > 0")
        return Plan(checked_out(args, "toy"), args.tolerance)
''')


@pytest.fixture
def toy_study(tmp_path, monkeypatch):
    (tmp_path / "toy_study_module.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    register_study(StudyType("toy-study", "toy_study_module", "a toy study"))
    yield
    STUDIES.unregister("toy-study")


def test_a_study_registered_from_outside_the_package_runs_as_a_command(toy_study, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["toy-study", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "peak |F01|" in printed and (out / "toy.json").exists()


def test_its_exit_codes_are_those_of_every_study(toy_study, tmp_path, capsys):
    assert cli.main(["toy-study", "--tolerance", "-1", "--out", str(tmp_path / "bad")]) == 2  # bad input
    assert "--tolerance -1.0 is not allowed" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    # a tolerance no simulation meets: the study finishes, writes its files, and says it failed
    assert cli.main(["toy-study", "--tolerance", "1e-15", "--out", str(tmp_path / "strict")]) == 1
    assert (tmp_path / "strict" / "toy.json").exists()


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc")
def test_a_study_whose_folder_cannot_be_made_exits_2_before_it_simulates(toy_study, capsys):
    """/proc passes the folder checks (it exists and is writable by its owner) but refuses a new
    folder: the command's lock (rundir.lock) cannot make it, so nothing is simulated; an error
    naming the folder, not a traceback."""
    assert cli.main(["toy-study", "--out", "/proc/scotch-yoke-no-such-folder"]) == 2
    err = capsys.readouterr().err
    assert "cannot take the output folder /proc/scotch-yoke-no-such-folder" in err
    assert "Traceback" not in err and "simulat" not in err


def test_a_study_name_is_registered_once_and_the_shipped_ones_stay():
    with pytest.raises(ValueError, match="registered already"):
        register_study(StudyType("tolerance-study", "x", "again"))
    with pytest.raises(KeyError):
        STUDIES.unregister("off-design-study")
    assert STUDIES.names() == ["off-design-study", "tolerance-study", "controller-study", "size-motor"]
