"""Scenario and study files by path or shipped name; the wrong command says which to use."""

import pytest

from scotch_yoke_sim.model import resources
from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.config.files import resolve
from scotch_yoke_sim.config.scenario import ScenarioError


def test_a_shipped_name_resolves_and_a_name_ending_in_toml_is_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no scenarios/ folder here
    shipped = resources.shipped_scenarios()
    assert resolve("paper_closed_loop", "scenario") == shipped["paper_closed_loop"]
    with pytest.raises(ScenarioError, match="paper_study.toml: no such study file; the shipped scenario or study of "
                                            "that name is given without .toml: `paper_study`"):
        resolve("paper_study.toml", "study")  # a path (it ends in .toml), never the shipped study
    assert resolve("off_design", "scenario") == shipped["off_design"]  # a design study's, in scenarios/studies/
    assert shipped["off_design"].parent.name == "studies" and shipped["tolerance"].parent.name == "studies"
    assert resolve("spring_mismatch", "scenario") == shipped["spring_mismatch"] and shipped["spring_mismatch"].parent.name == "sweeps"


def test_an_unknown_name_suggests_a_shipped_one(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError, match='did you mean "paper_closed_loop"') as exc:
        resolve("paper_closed_lop", "scenario")
    assert "scotch-yoke list" in str(exc.value)


def test_run_on_a_study_and_study_on_a_scenario_name_the_other_command(capsys):
    shipped = resources.shipped_scenarios()
    assert main(["run", str(shipped["paper_study"])]) == 2
    assert "scotch-yoke study" in capsys.readouterr().err
    assert main(["study", "paper_closed_loop"]) == 2
    assert "scotch-yoke run paper_closed_loop" in capsys.readouterr().err
