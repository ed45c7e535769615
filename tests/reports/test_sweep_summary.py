"""What a finished sweep prints: verdict counts, and each figure's extreme variants."""

import math

from scotch_yoke_sim.reports.sweep_summary import extremes, summary_table, verdict_counts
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
