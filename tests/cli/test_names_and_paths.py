"""A shipped name and a path are never confused (config.files.is_path): an argument ending in .toml
or holding a / is a file's path, any other a shipped scenario's, study's or optimisation study's
name, whatever the working folder holds. `off-design-study --out off_design` once exited 2: it
made the folder off_design, then read that folder as the scenario off_design. The commands run as
real processes in a working folder of their own (tmp_path)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from scotch_yoke_sim.config.files import is_path, resolve
from scotch_yoke_sim.config.scenario import ScenarioError
from scotch_yoke_sim.model import resources


def scotch_yoke(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def occupy(where: Path, name: str, kind: str) -> None:
    """A folder, or a file without .toml that is no TOML at all, named `name` in `where`."""
    if kind == "folder":
        (where / name).mkdir()
        (where / name / "x.txt").write_text("not a scenario\n")
    else:
        (where / name).write_text("this is not [TOML\n")


def test_off_design_study_writes_into_a_folder_named_like_its_scenario(tmp_path):
    res = scotch_yoke("off-design-study", "--out", "off_design", "--points", "3", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    out = tmp_path / "off_design"
    assert (out / "report.md").is_file() and (out / "off_design.parquet").is_file()
    assert "off_design: cannot be read" not in res.stderr


@pytest.mark.parametrize("kind", ["folder", "file"])
def test_a_study_reads_its_shipped_scenario_whatever_the_folder_holds(tmp_path, kind):
    occupy(tmp_path, "off_design", kind)
    res = scotch_yoke("off-design-study", "--points", "3", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert (tmp_path / "out" / "report.md").is_file()


@pytest.mark.parametrize("kind", ["folder", "file"])
@pytest.mark.parametrize("command, name, refused", [
    (("tolerance-study", "--samples", "0"), "tolerance", "samples = 0 is not allowed"),
    (("size-motor", "--cycles", "1"), "paper_constant_speed", "--cycles 1 is not allowed"),
])
def test_the_other_studies_get_past_their_scenario_to_the_next_option(tmp_path, kind, command, name, refused):
    """Each study reads its (default, shipped) scenario first, its other options after: a bad option
    later on the line is what it refuses, not the folder or file of the scenario's name."""
    occupy(tmp_path, name, kind)
    res = scotch_yoke(*command, cwd=tmp_path)
    assert res.returncode == 2 and refused in res.stderr, res.stderr[-2000:]
    assert "cannot be read" not in res.stderr


@pytest.mark.parametrize("kind", ["folder", "file"])
def test_show_and_design_read_the_shipped_scenario(tmp_path, kind):
    occupy(tmp_path, "paper_constant_speed", kind)
    shipped = resources.shipped_scenarios()["paper_constant_speed"]
    res = scotch_yoke("show", "paper_constant_speed", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert f"resolved from {shipped} " in res.stdout.splitlines()[0]
    res = scotch_yoke("design", "paper_constant_speed", "--no-verify", "--json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    assert json.loads(res.stdout)["mechanism"] == str(shipped)


@pytest.mark.parametrize("kind", ["folder", "file"])
def test_run_reads_the_shipped_scenario(tmp_path, kind):
    occupy(tmp_path, "paper_constant_speed", kind)
    res = scotch_yoke("run", "paper_constant_speed", "--set", "run.cycles=2", "--set", 'run.cases=["balanced"]',
                      "--out", "out", "-q", cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    written = json.loads((tmp_path / "out" / "scenario.json").read_text())
    assert written["name"] == "paper_constant_speed"  # the shipped one, which the folder or file here is not
    assert written["source"] == 'paper_constant_speed with --set run.cycles=2 --set run.cases=["balanced"]'


@pytest.mark.parametrize("kind", ["folder", "file"])
@pytest.mark.parametrize("name, want", [("paper_study", "study"), ("off_design", "scenario"), ("band_k_star", "optimize")])
def test_resolve_takes_a_bare_word_as_a_shipped_name(tmp_path, monkeypatch, kind, name, want):
    monkeypatch.chdir(tmp_path)
    occupy(tmp_path, name, kind)
    shipped = resources.shipped_optimizations() if want == "optimize" else resources.shipped_scenarios()
    assert resolve(name, want) == shipped[name]


def test_a_path_is_a_path_and_a_word_that_is_no_shipped_name_says_how_to_give_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = (resources.shipped_scenarios()["paper_constant_speed"]).read_text()
    (tmp_path / "mine").write_text(text)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine").write_text(text)
    (tmp_path / "paper_closed_loop.toml").write_text(text)
    assert resolve("./mine", "scenario") == Path("./mine")
    assert resolve("sub/mine", "scenario") == Path("sub/mine")
    assert resolve(str(tmp_path / "mine"), "scenario") == tmp_path / "mine"
    assert resolve(Path("mine"), "scenario") == Path("mine")  # a Path object is a path
    assert resolve("paper_closed_loop.toml", "scenario") == Path("paper_closed_loop.toml")  # the file here, by path
    with pytest.raises(ScenarioError, match=r"mine: no such scenario file, and no shipped scenario or study of that "
                                            r"name; 'mine' in the working folder is not read: .* e.g. ./mine"):
        resolve("mine", "scenario")
    with pytest.raises(ScenarioError, match="paper_ideal_plant.toml: no such scenario file; the shipped scenario or study of "
                                            "that name is given without .toml: `paper_ideal_plant`"):
        resolve("paper_ideal_plant.toml", "scenario")
    assert [is_path(a) for a in ("off_design", "off_design.toml", "x.TOML", "./off_design", "a/b", Path("off_design"))] \
        == [False, True, True, True, True, True]


def test_every_command_taking_a_scenario_or_study_says_the_rule_in_its_help(tmp_path):
    for command in ("run", "show", "study", "design", "optimize", "off-design-study", "tolerance-study", "size-motor"):
        res = scotch_yoke(command, "--help", cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        flat = " ".join(res.stdout.split())
        assert " ".join(resources.PATH_RULE.split()) in flat, (command, flat[-1500:])
    doc = " ".join((Path(__file__).parents[2] / "docs" / "commands.md").read_text().split())
    assert " ".join(resources.PATH_RULE.split()) in doc


@pytest.mark.parametrize("kind", ["folder", "file"])
def test_size_motor_reads_the_shipped_duty_whatever_the_folder_holds(tmp_path, kind):
    """--duty and --catalogue follow the same rule (a .csv or .toml ending or a / makes a path): a
    folder or file named band_duty in the working folder is not the duty; the next input, a
    catalogue name that is not shipped, is what the command refuses."""
    occupy(tmp_path, "band_duty", kind)
    res = scotch_yoke("size-motor", "--duty", "band_duty", "--catalogue", "no_such_catalogue", cwd=tmp_path)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "--catalogue no_such_catalogue: no shipped catalogue of that name" in res.stderr
    assert "band_duty" not in res.stderr and not (tmp_path / "logs").exists()


def test_a_duty_or_catalogue_is_a_path_by_its_ending_or_a_slash_else_a_shipped_name(tmp_path, monkeypatch):
    from scotch_yoke_sim.studies.inputs import InputError
    from scotch_yoke_sim.studies.motor_sizing_command import shipped_or_path

    monkeypatch.chdir(tmp_path)
    occupy(tmp_path, "band_duty", "folder")
    shipped = resources.shipped_file(resources.DRIVES_DIR, "band_duty.csv")
    assert shipped_or_path("band_duty", resources.DRIVES_DIR, ".csv", "--duty") == shipped
    assert shipped_or_path("band_duty.csv", resources.DRIVES_DIR, ".csv", "--duty") == Path("band_duty.csv")
    assert shipped_or_path("./band_duty", resources.DRIVES_DIR, ".csv", "--duty") == Path("band_duty")
    assert shipped_or_path("d/x.toml", resources.DRIVES_DIR, ".csv", "--duty") == Path("d/x.toml")
    with pytest.raises(InputError, match=r'--duty band_dut: no shipped duty of that name \(did you mean "band_duty"\?\) '
                                         r"\(shipped: band_duty\); a file's path ends in .csv or holds a / \(./band_dut\)"):
        shipped_or_path("band_dut", resources.DRIVES_DIR, ".csv", "--duty")
    catalogue = resources.shipped_file(resources.CATALOGUES_DIR, "example_catalogue.toml")
    assert shipped_or_path("example_catalogue", resources.CATALOGUES_DIR, ".toml", "--catalogue") == catalogue
