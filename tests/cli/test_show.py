"""`scotch-yoke show`: the resolved TOML loads back to the same scenario; JSON has the design."""

import dataclasses
import json

import pytest

from scotch_yoke_sim.model import resources
from scotch_yoke_sim.cli.main import main
from scotch_yoke_sim.config.scenario import load

SCENARIOS = [n for n, p in resources.shipped_scenarios().items() if n != "paper_study"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_show_round_trips_every_shipped_scenario(name, tmp_path, capsys):
    assert main(["show", name]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "shown.toml"
    f.write_text(text)
    original = load(resources.shipped_scenarios()[name])
    assert load(f) == dataclasses.replace(original, source=str(f))
    assert "# derived: r_S1 = 0.05, I_S1 = 0.0025, x_max = 0.1, k = 4934.802201" in text


def test_show_round_trips_a_sweep_of_a_custom_file(tmp_path, capsys):
    src = tmp_path / "s.toml"
    src.write_text('[scenario]\nname = "m"\nkind = "constant-speed"\n[params]\nyoke_mass = 7.0\n'
                   '[sweep]\nfield = "params.design_speed"\nvalues = [25.0, 40.0]\n')
    assert main(["show", str(src)]) == 0
    f = tmp_path / "shown.toml"
    f.write_text(capsys.readouterr().out)
    assert load(f) == dataclasses.replace(load(src), source=str(f))


@pytest.mark.parametrize("sweep", [
    '[sweep.product]\n"params.yoke_mass" = [4.0, 5.0]\n"params.design_speed" = [25.0, 31.4]\n'
    '[sweep.zip]\n"params.spring_factor_upper_left" = [1.0, 1.02]\n"params.spring_factor_upper_right" = [1.0, 0.98]\n',
    '[sweep]\nsamples = 4\nseed = 7\n[sweep.random]\n"params.yoke_mass" = { distribution = "normal", rel_std = 0.02 }\n'
    '"params.block_mass" = { distribution = "uniform", low = 0.4, high = 0.6 }\n',
], ids=["grid", "monte-carlo"])
def test_show_round_trips_every_form_of_sweep(sweep, tmp_path, capsys):
    src = tmp_path / "s.toml"
    src.write_text('[scenario]\nname = "m"\nkind = "constant-speed"\n' + sweep)
    assert main(["show", str(src)]) == 0
    f = tmp_path / "shown.toml"
    f.write_text(capsys.readouterr().out)
    assert load(f) == dataclasses.replace(load(src), source=str(f))
    assert load(f).sweep.rows == load(src).sweep.rows  # the same variants, drawn values included


def test_show_json_holds_derived_values_and_the_design(capsys):
    assert main(["show", "paper_ideal_plant", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["params"]["derived"]["k"] == pytest.approx(4934.8022)
    (design,) = data["design"]
    assert design["g1"] == pytest.approx(3 ** 0.5) and design["k3"] == pytest.approx(12 * 5 ** 0.5)
    assert design["regulator_natural_frequencies"][0]["zeta"] == pytest.approx(2 ** -0.5)
    assert "# design T_P = 1 s" not in json.dumps(data)


def test_show_with_set_prints_the_changed_scenario_which_loads_back(tmp_path, capsys):
    assert main(["show", "paper_closed_loop", "--set", "params.yoke_mass=6", "--set", "controller.mode=paper",
                 "--duration", "6"]) == 0
    text = capsys.readouterr().out
    assert "with --set params.yoke_mass=6 --set controller.mode=paper --duration 6" in text.splitlines()[0]
    f = tmp_path / "shown.toml"
    f.write_text(text)
    s = load(f)
    assert s.params.yoke_mass == 6.0 and s.controller.mode == "paper" and s.loop.duration == 6.0


def test_show_with_a_bad_set_exits_2_naming_the_file_and_the_option(capsys):
    assert main(["show", "paper_closed_loop", "--set", "run.duration=abc"]) == 2
    err = capsys.readouterr().err
    assert "error: paper_closed_loop with --set run.duration=abc: [run] duration = 'abc' is not allowed" in err
