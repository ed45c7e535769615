"""A sweep's PNG plots: one per figure (a panel per distinct varied field) or one per field (a
panel per figure), real PNG files; every legend drawn inside the figure and off the other panels."""

import dataclasses
import math

import matplotlib.image
import pytest

from scotch_yoke_sim.reports.plots import pyplot
from scotch_yoke_sim.reports.sweep_plots import (
    distinct_fields,
    field_plot,
    figure_plot,
    main_present,
    write_figure_plots,
    write_plots,
)
from scotch_yoke_sim.reports.sweep_table import Row

LONG = ("params.spring_factor_upper_left", "params.spring_factor_lower_right", "controller.T_P")


def grid_rows() -> list[Row]:
    """A 2 x 2 x 3 grid over fields with long names, a fourth field zipped with the first, and an
    incomplete variant: every panel has a legend of long entries."""
    out = []
    for i, (a, b, t) in enumerate((a, b, t) for a in (1.0, 1.05) for b in (0.95, 1.0) for t in (0.1, 0.2, 0.3)):
        varied = {LONG[0]: a, "params.spring_factor_upper_right": 2 - a, LONG[1]: b, LONG[2]: t}
        figures = {"speed_dip": a * b * t, "torque_rms_last_s": 0.48 + 0.01 * i, "balanced.M03_max_sim": abs(a - b)}
        out.append(Row(f"grid-{i:04d}", varied, "settled" if i != 5 else "diverged", i != 5, None, figures))
    return out


def test_one_png_per_figure_with_a_panel_per_distinct_field(tmp_path):
    rows = grid_rows()
    assert distinct_fields(rows) == [(LONG[0], ["params.spring_factor_upper_right"]), (LONG[1], []), (LONG[2], [])]
    assert main_present(rows) == ["speed_dip", "torque_rms_last_s", "balanced.M03_max_sim"]  # catalogue.MAIN's order
    paths = write_figure_plots(rows, tmp_path, "grid", monte_carlo=False)
    assert [p.name for p in paths] == ["grid-speed_dip.png", "grid-torque_rms_last_s.png", "grid-balanced.M03_max_sim.png"]
    assert write_figure_plots(rows, tmp_path / "none", "grid", False, ["F01_max_last_s"]) == []  # no variant has it
    for p in paths:
        image = matplotlib.image.imread(p)  # a real PNG
        assert image.shape[0] > 200 and image.shape[1] > 600
    assert not list(tmp_path.rglob("*.part"))


def test_plots_one_png_per_varied_field_and_histograms_for_monte_carlo(tmp_path):
    rows = grid_rows()
    grid = write_plots(rows, tmp_path / "grid", "sweep", monte_carlo=False)
    assert [p.name for p in grid] == [f"sweep-{f}.png" for f in (LONG[0], "params.spring_factor_upper_right", *LONG[1:])]
    mc_rows = [Row(f"mc-{i:04d}", {"params.yoke_mass": 5 + 0.01 * math.sin(i)}, "settled", True, None,
                   {"speed_dip": 0.1 + 0.001 * math.cos(i), "torque_rms_last_s": 0.5 + 0.01 * i}) for i in range(300)]
    mc = write_plots(mc_rows, tmp_path / "mc", "mc", monte_carlo=True, figures=["speed_dip", "torque_rms_last_s"])
    assert [p.name for p in mc] == ["mc-params.yoke_mass.png", "mc-histograms.png"]
    one = write_figure_plots(mc_rows, tmp_path / "mc", "mc", monte_carlo=True)
    assert [p.name for p in one] == ["mc-speed_dip.png", "mc-torque_rms_last_s.png"]  # each with its histogram
    drawn = [dataclasses.replace(r, varied={**r.varied, "controller.T_P": 0.1 + 0.001 * i}) for i, r in enumerate(mc_rows)]
    assert distinct_fields(drawn, monte_carlo=True) == [("params.yoke_mass", []), ("controller.T_P", [])]  # drawn apart
    assert distinct_fields(drawn)[0] == ("params.yoke_mass", ["controller.T_P"])  # as a grid: every value distinct, zipped
    for p in grid + mc + one:
        image = matplotlib.image.imread(p)
        assert image.shape[0] > 100 and image.shape[1] > 100


def _legends_inside(fig) -> int:
    """Assert every legend of `fig` lies within the figure, and off every panel but its own
    (a figure's legend: off every panel); return how many there are."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    panels = [ax for ax in fig.axes if ax.get_visible()]
    found = [(legend, None) for legend in fig.legends] + [(ax.get_legend(), ax) for ax in panels if ax.get_legend()]
    for legend, own in found:
        box = legend.get_window_extent(renderer)
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1, (box, page)
        for ax in panels:
            if ax is not own:
                assert not box.overlaps(ax.get_window_extent(renderer)), (legend, ax.get_title())
        if own is not None:
            frame = own.get_window_extent(renderer)
            assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
    return len(found)


@pytest.mark.parametrize("figure", ["speed_dip", "balanced.M03_max_sim"])
def test_each_figures_legends_stay_inside_the_figure_and_their_panel(figure):
    plt = pyplot()
    fig = figure_plot(plt, grid_rows(), figure, monte_carlo=False, name="a_sweep_with_a_long_name")
    try:
        assert _legends_inside(fig) == 3  # a panel per distinct field, each with its lines' legend
    finally:
        plt.close(fig)


def test_a_per_field_plots_legend_stays_inside_the_figure_off_the_panels():
    """The per-field plot's legend once, below its panels: the entries are the other fields'
    values (cut to 40 characters), and the incomplete variant's crosses."""
    plt = pyplot()
    rows = grid_rows()
    fig = field_plot(plt, rows, LONG[2], list(rows[0].varied), ["speed_dip", "torque_rms_last_s"], False, "sweep")
    try:
        assert _legends_inside(fig) == 1
        (legend,) = fig.legends
        labels = [t.get_text() for t in legend.get_texts()]
        assert len(labels) == 5 and labels[-1] == "incomplete" and all(len(t) <= 40 for t in labels), labels
    finally:
        plt.close(fig)
