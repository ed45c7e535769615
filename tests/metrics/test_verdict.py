"""Verdicts: from figures, from real runs that fail in the ways a user met, and at the command."""

import json
import math
import subprocess
import sys

import pytest

from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.metrics.verdict import (VerdictSettings, VerdictSettingsError, closed_loop_verdict,
                                             constant_speed_verdict, expected_verdict)
from scotch_yoke_sim.model.params import Params

W = 10 * math.pi


def figures(settle=0.5, t_event=4.0, t_end=20.0, e_min=-0.01, e_max=0.01, crossings=10.0):
    return {"speed_settle_verdict_band": settle, "t_event": t_event, "t_end": t_end, "t_last_window": t_end - 1.0,
            "speed_error_min_last_s": e_min, "speed_error_max_last_s": e_max,
            "speed_error_crossings_last_s": crossings}


def test_closed_loop_verdicts_from_figures():
    s = VerdictSettings(band=0.01, hold=1.0, oscillation=0.01)
    assert closed_loop_verdict(figures(), s, True, None, W) == "settled"
    assert closed_loop_verdict(figures(settle=15.5), s, True, None, W) == "not settled"  # back 0.5 s before the end
    assert closed_loop_verdict(figures(settle=15.0), s, True, None, W) == "settled"  # exactly `hold` before it
    assert closed_loop_verdict(figures(settle=math.inf, e_min=-5, e_max=5), s, True, None, W) == "oscillating"
    assert closed_loop_verdict(figures(settle=math.inf, e_min=-5, e_max=5, crossings=1), s, True, None, W) == "not settled"
    assert closed_loop_verdict(figures(settle=math.inf, e_min=-0.1, e_max=0.1), s, True, None, W) == "not settled"
    # the last second still holds the response to the disturbance: not settled, not oscillating
    assert closed_loop_verdict(figures(settle=math.inf, e_min=-5, e_max=5, t_event=19.5), s, True, None, W) == "not settled"
    assert closed_loop_verdict({}, s, False, "diverged: at t = 3 s ...", W) == "diverged"
    assert closed_loop_verdict({}, s, False, "interrupted (Ctrl-C) at t = 1 s", W) == "incomplete"


def test_constant_speed_verdict_and_expected_words():
    s = VerdictSettings(speed_tolerance=1e-3)
    assert constant_speed_verdict({"speed_max_deviation": 0.9e-3 * W}, s, True, None, W) == "held"
    assert constant_speed_verdict({"speed_max_deviation": 1.1e-3 * W}, s, True, None, W) == "not held"
    assert expected_verdict("completes", "closed-loop") == "settled"
    assert expected_verdict("completes", "constant-speed") == "held"
    assert expected_verdict("diverges", "closed-loop") == "diverged"
    with pytest.raises(ValueError, match="must be one of held, not held, diverged"):
        expected_verdict("oscillating", "constant-speed")
    with pytest.raises(VerdictSettingsError, match="hold = -1"):
        VerdictSettings(hold=-1)


@pytest.mark.slow
@pytest.mark.parametrize("controller, want", [
    (ControllerSettings(T_P=0.2, T_R=0.05), ("oscillating", "not settled")),  # the observer far ahead of the regulator
    (ControllerSettings(mode="paper", T_P=1.0, T_R=1.0), ("oscillating", "diverged")),  # tau = u on the real inertia
    (ControllerSettings(T_P=0.1, T_R=0.1), ("settled",)),
])
def test_failed_closed_loops_are_not_reported_as_settled(controller, want):
    result, _ = run_closed_loop(Params(), controller, LoopSettings(duration=6.0, friction_start=1.0))
    assert result.verdict in want


@pytest.mark.slow
def test_the_command_warns_and_exits_1_when_a_verdict_is_not_the_expected_one(tmp_path):
    scenario = tmp_path / "swing.toml"
    scenario.write_text('[scenario]\nname = "swing"\nkind = "closed-loop"\n'
                        '[run]\nduration = 5.0\nfriction_start = 1.0\n'
                        '[controller]\nmode = "paper"\nT_P = 1.0\nT_R = 1.0\n')
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(scenario), "--out", str(out), "--no-record"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 1, proc.stderr
    assert "WARNING: swing/swing: verdict oscillating, expected settled" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())  # one run: in --out itself
    assert summary["complete"] is True and summary["verdict"] == "oscillating" and summary["as_expected"] is False
    scenario.write_text(scenario.read_text().replace('kind = "closed-loop"', 'kind = "closed-loop"\nexpected = "oscillating"'))
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(scenario), "--out", str(tmp_path / "again"),
                           "--no-record"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "WARNING" not in proc.stdout, proc.stdout + proc.stderr
