"""What a finished sweep prints and its report opens with: verdict counts, the variants with the
kind's main figures, and each figure's extreme variants."""

import math

from scotch_yoke_sim.reports.sweep_summary import (
    COLUMNS_MAX,
    ROWS_MAX,
    extremes,
    shown_figures,
    summary_table,
    variants_table,
    variants_text,
    verdict_counts,
    verdict_line,
)
from scotch_yoke_sim.reports.sweep_table import Row


def rows():
    return [Row("m=4.5", {"params.yoke_mass": 4.5}, "settled", True, None, {"speed_dip": 1.2, "M03_max_last_s": 0.1}),
            Row("m=5.0", {"params.yoke_mass": 5.0}, "settled", True, None, {"speed_dip": 0.9, "M03_max_last_s": math.nan}),
            Row("m=5.5", {"params.yoke_mass": 5.5}, "oscillating", True, None, {"speed_dip": 1.5, "M03_max_last_s": 0.4}),
            Row("m=6.0", {"params.yoke_mass": 6.0}, "diverged", False, "diverged: ...", {})]


def test_verdicts_are_counted_most_common_first():
    assert verdict_counts(rows()) == "2 settled, 1 oscillating, 1 diverged"


def test_each_figure_has_its_smallest_and_largest_variant_over_the_finite_values():
    found = {e[0]: e for e in extremes(rows())}
    assert found["speed_dip"][2:] == (0.9, "m=5.0", 1.5, "m=5.5")
    assert found["M03_max_last_s"][2:] == (0.1, "m=4.5", 0.4, "m=5.5")  # NaN left out
    assert found["speed_dip"][1] == "rad/s"  # the catalogue's unit
    table = summary_table(rows())
    assert table.splitlines()[0].split() == ["figure", "unit", "min", "variant", "max", "variant"]
    assert any(line.split()[:1] == ["speed_dip"] and "m=5.0" in line and "m=5.5" in line for line in table.splitlines())


def test_a_sweep_where_nothing_completed_says_so():
    assert summary_table([rows()[3]]) == "(no figures: no variant completed)"


def test_the_verdict_line_counts_the_expected_verdict():
    assert verdict_line(rows(), "settled") == "2 of 4 variants settled (2 settled, 1 oscillating, 1 diverged)"


def cs_rows(n: int) -> list[Row]:
    """Constant-speed rows: a spring mismatch of i %, the balanced case's rail moment growing with it."""
    return [Row(f"grid-{i:04d}", {"params.spring_factor_upper_left": 1 + i / 200}, "held", True, None,
                {"balanced.M03_max_sim": 0.2467 * i + 2e-5, "balanced.F01_max_sim": 197.39, "unbalanced.M03_max_sim": 24.67,
                 "balanced.F23_max_sim": 4e-4}) for i in range(n)]


def test_a_small_sweeps_variants_get_a_column_each_with_the_kinds_main_figures():
    head, body, note = variants_table(cs_rows(3), "constant-speed")
    assert head == ["quantity", "unit", "grid-0000", "grid-0001", "grid-0002"] and note == ""
    assert [r[0] for r in body] == ["params.spring_factor_upper_left", "verdict", "balanced.F01_max_sim",
                                    "balanced.M03_max_sim"]  # catalogue.MAIN's figures the rows have, in its order
    assert body[-1] == ["balanced.M03_max_sim", "N m", "2e-05", "0.24672", "0.49342"]
    assert shown_figures(cs_rows(3), "closed-loop") == []  # a closed-loop run has no rail moment
    text = variants_text(cs_rows(3), "constant-speed").splitlines()
    assert text[0].split() == head and text[-1].split() == ["balanced.M03_max_sim", "N", "m", "2e-05", "0.24672", "0.49342"]


def test_a_large_sweep_lists_a_row_per_variant_up_to_its_limit():
    many = cs_rows(COLUMNS_MAX + 1)
    head, body, note = variants_table(many, "constant-speed")
    assert head == ["variant", "params.spring_factor_upper_left", "verdict", "balanced.F01_max_sim [N]",
                    "balanced.M03_max_sim [N m]"]
    assert len(body) == len(many) and note == ""
    head, body, note = variants_table(cs_rows(ROWS_MAX + 5), "constant-speed")
    assert len(body) == ROWS_MAX and note == f"the first {ROWS_MAX} of {ROWS_MAX + 5} variants; every variant is a row of the table"
    assert variants_text(cs_rows(ROWS_MAX + 5), "constant-speed").endswith(f"({note})")
    incomplete = [Row("x", {"controller.T_P": 0.1}, "diverged", False, "diverged", {})]
    assert variants_table(incomplete, "closed-loop")[1] == [["controller.T_P", "s", "0.1"], ["verdict", "", "diverged (ended early)"]]
