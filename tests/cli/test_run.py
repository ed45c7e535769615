"""`scotch-yoke run`: one value changed on the command line (--set, --duration) runs the changed
scenario, recorded as changed; a bad value exits 2 with nothing written."""

import json

from scotch_yoke_sim.cli.main import main


def test_run_with_set_and_duration_runs_the_changed_scenario(tmp_path):
    out = tmp_path / "out"
    code = main(["run", "paper_closed_loop", "--duration", "1.5", "--set", "run.friction_start=0.5",
                 "--set", "params.yoke_mass=6", "--no-record", "--out", str(out)])
    assert code in (0, 1)  # (a 1.5 s run may not settle: the verdict says so, the exit code follows)
    run = next(p.parent for p in out.rglob("model.xml"))  # the run's own folder
    data = json.loads((run / "summary.json").read_text())
    assert abs(data["t_end"] - 1.5) < 1e-9 and data["complete"]
    scenario = json.loads((run / "scenario.json").read_text())
    assert scenario["run"]["duration"] == 1.5 and scenario["params"]["yoke_mass"] == 6


def test_run_with_a_bad_set_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "paper_closed_loop", "--set", "params.yoke_mas=6", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "with --set params.yoke_mas=6: [params]: unknown parameter(s) yoke_mas (did you mean" in err
    assert not out.exists()
