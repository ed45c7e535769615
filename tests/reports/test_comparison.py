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
    duty = report.closed_loop_rows("r", f, Params(), final_speed=8 * math.pi)  # a duty ending at 8 pi rad/s
    assert "of its reference at t" in duty[2][0]
    friction = {row[0]: row[3] for row in duty}["r: plant's friction torque, last second"]
    at_w0 = {row[0]: row[3] for row in report.closed_loop_rows("r", f, Params())}["r: plant's friction torque, last second"]
    assert 0.3 < friction < at_w0 < 0.49  # eq. 20 at the duty's last speed: the reactions grow with w^2


def test_custom_mechanisms_get_no_paper_values():
    figs = {"balanced": {k: 1.0 for k in ("F01_min_sim", "F01_min_analytic", "F01_max_sim", "F01_max_analytic",
                                          "F21_min_sim", "F21_min_analytic", "F21_max_sim", "F21_max_analytic",
                                          "F23_max_sim", "F03_max_sim", "torque_peak_sim", "spring_pair_force_max",
                                          "spring_pair_force_max_analytic", "spring_x_max_error")}}
    assert all(r[4] is None for r in report.constant_speed_rows(figs, None, with_paper=False))
    assert any(r[4] == 197.39 for r in report.constant_speed_rows(figs, None, with_paper=True))


def test_every_main_figure_of_a_constant_speed_run_has_a_row_the_balanced_rail_moment_among_them(paper_runs):
    """One figure list (metrics.catalogue.MAIN) for the sweep's table and the one-by-one table:
    each main figure has a row with its value; a 5 % left/right spring mismatch shows on the
    balanced case's M03 row, with its closed form, while the perfect set's is zero to rounding."""
    from scotch_yoke_sim.config.settings import Case
    from scotch_yoke_sim.metrics.catalogue import MAIN, split
    from scotch_yoke_sim.metrics.constant_speed import reductions
    from scotch_yoke_sim.runner.constant_speed import run_case

    figures = {name: f for name, (_, _, f) in paper_runs.items()}
    by_case = figures | {"reduction": reductions(figures)}
    rows = report.constant_speed_rows(figures, reductions(figures))
    for name in MAIN["constant-speed"]:
        case, figure = split(name)
        assert any(r[2] == by_case[case][figure] for r in rows), name
    [perfect] = [r for r in rows if r[0].startswith("balanced:") and "M03" in r[0]]
    assert perfect[2] < 1e-4 and report._rel(perfect[2], perfect[3]) == "-"  # no relative error against 5e-15
    assert len(rows) == len(set(r[0] for r in rows))  # no figure shown twice

    mismatch = Params(spring_factor_upper_left=1.025, spring_factor_upper_right=0.975,
                      spring_factor_lower_left=1.025, spring_factor_lower_right=0.975)
    _, _, f = run_case(Case("balanced", True, False), mismatch, cycles=2, record_rate_hz=None)
    [m03] = [r for r in report.constant_speed_rows({"balanced": f}, None, with_paper=False) if "M03" in r[0]]
    assert m03[1] == "N m" and m03[2] == f["M03_max_sim"] and m03[3] == f["M03_max_analytic"]
    assert m03[2] > 1.2 and abs(m03[2] / m03[3] - 1) < 1e-3


def test_a_closed_loop_table_has_a_row_for_every_main_figure():
    """A real short run: each main figure of a closed-loop run shows in its table (a settling
    time as the instant, t_event + the time after it)."""
    from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
    from scotch_yoke_sim.metrics.catalogue import MAIN, lookup
    from scotch_yoke_sim.runner.closed_loop import run_closed_loop

    _, f = run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1),
                           LoopSettings(duration=0.6, friction_start=0.2, record_rate_hz=None))
    rows = report.closed_loop_rows("r", f, Params())
    for name in MAIN["closed-loop"]:
        value = f[name] + (f["t_event"] if lookup(name).time_base == "event" else 0.0)
        assert any(r[2] == value for r in rows), name
    assert len(rows) == 13  # the table's own rows: every main figure is among them
