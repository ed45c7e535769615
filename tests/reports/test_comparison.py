"""Report tables: empty columns left out, never-settled times in words, the actual design speed."""

import math

from scotch_yoke_sim.reports import comparison as report
from scotch_yoke_sim.model.params import Params


def test_a_table_without_paper_values_has_no_paper_column():
    rows = [("peak", "N", 1.0, 1.0, None), ("settle", "s", math.inf, None, None)]
    text = report.text_table(rows)
    assert "paper" not in text and "not settled" in text and "inf" not in text
    md = report.markdown_table(rows)
    assert md.splitlines()[0] == "| quantity | unit | simulated | analytic | sim/analytic - 1 |"
    assert "analytic" not in report.text_table([("x", "-", 1.0, None, None)])


def test_labels_name_the_design_speed_that_ran():
    f = {k: 0.1 for k in ("t_event", "speed_dip", "speed_dip_rel", "speed_settle_1pct", "speed_settle_0.1pct",
                          "speed_settle_0.01pct", "speed_error_mean_last_s", "speed_ripple_rms", "torque_mean_last_s",
                          "torque_rms_last_s", "friction_mean_last_s", "D_hat_mean_last_s", "F01_max_last_s",
                          "F01_min_last_s", "F21_max_last_s", "F21_min_last_s")}
    assert "of 10 pi at t" in report.closed_loop_rows("r", f, Params())[2][0]
    assert "of w = 25 rad/s at t" in report.closed_loop_rows("r", f, Params(design_speed=25.0))[2][0]


def test_custom_mechanisms_get_no_paper_values():
    figs = {"balanced": {k: 1.0 for k in ("F01_min_sim", "F01_min_analytic", "F01_max_sim", "F01_max_analytic",
                                          "F21_min_sim", "F21_min_analytic", "F21_max_sim", "F21_max_analytic",
                                          "F23_max_sim", "F03_max_sim", "torque_peak_sim", "spring_pair_force_max",
                                          "spring_pair_force_max_analytic", "spring_x_max_error")}}
    assert all(r[4] is None for r in report.constant_speed_rows(figs, None, with_paper=False))
    assert any(r[4] == 197.39 for r in report.constant_speed_rows(figs, None, with_paper=True))
