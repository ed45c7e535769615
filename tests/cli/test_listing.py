"""`scotch-yoke list`: every shipped file with its kind and description."""

import json

from scotch_yoke_sim.model import resources
from scotch_yoke_sim.cli.main import main


def test_list_names_every_shipped_scenario_and_study(capsys):
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for name in resources.shipped_scenarios():
        assert name in text
    assert "Start-up from rest" in text and "study" in text


def test_list_json_parses(capsys):
    assert main(["list", "--json"]) == 0
    items = {i["name"]: i for i in json.loads(capsys.readouterr().out)}
    assert items["paper_study"]["kind"] == "study" and "start_up" in items["paper_study"]["scenarios"]
    assert items["paper_ideal_plant"]["kind"] == "closed-loop"
    assert items["off_design"]["kind"] == "constant-speed" and "off_design" not in items["paper_study"]["scenarios"]
    assert items["spring_mismatch"]["kind"] == "constant-speed"  # the example sweep (scenarios/sweeps/)
    assert "spring_mismatch" not in items["paper_study"]["scenarios"] and "mismatch" in items["spring_mismatch"]["description"]
