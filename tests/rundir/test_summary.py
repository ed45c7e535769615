"""summary.json's one owner (rundir.summary): the fields of a finished and of a recovered run, in
order, not-finite figures as null with their names kept, and the reader restoring them."""

from __future__ import annotations

import json
import math

from scotch_yoke_sim.rundir.run_folder import RunFolder
from scotch_yoke_sim.rundir.summary import figures_of, read_summary, run_summary, write_run_summary

FIGURES = {"speed_dip": 0.25, "speed_settle_1pct": math.inf, "F01_max_last_s": math.nan}
HEAD = ["scenario", "run", "complete", "reason", "verdict", "expected", "as_expected"]


def test_a_finished_and_a_recovered_run_share_one_shape(tmp_path) -> None:
    common = dict(scenario="s", run="r", complete=False, reason="stopped", verdict="incomplete", expected="settled",
                  as_expected=False, figures=FIGURES)
    ended = run_summary(**common, ended={"verdict_settings": {}, "t_end": 1.0, "samples_full_rate": 3, "wall_seconds": 0.1})
    recovered = run_summary(**common, recorded={"rows": 3}, figures_error="ValueError: short")
    assert list(ended) == HEAD + ["verdict_settings", "t_end", "samples_full_rate", "wall_seconds", "figures", "not_finite"]
    assert list(recovered) == HEAD + ["recovered", "recorded", "figures", "not_finite", "figures_error"]
    assert ended["figures"] == {"speed_dip": 0.25, "speed_settle_1pct": None, "F01_max_last_s": None}
    assert ended["not_finite"] == {"speed_settle_1pct": "inf", "F01_max_last_s": "nan"}
    folder = RunFolder.create(tmp_path, "r")
    write_run_summary(folder, ended)
    back = read_summary(folder.dir)
    assert back == json.loads(json.dumps(ended))  # strict JSON: no inf or NaN in the file
    figs = figures_of(back)
    assert figs["speed_dip"] == 0.25 and figs["speed_settle_1pct"] == math.inf and math.isnan(figs["F01_max_last_s"])


def test_figures_renamed_since_are_read_under_their_new_name() -> None:
    assert figures_of({"figures": {"speed_settle_01pct": 2.5}}) == {"speed_settle_0.1pct": 2.5}
