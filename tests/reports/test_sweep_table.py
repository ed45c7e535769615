"""Results tables: Parquet and CSV written atomically and read back equal (NaN and inf included),
units in the Parquet schema, every figure a run produces has a unit; the rows read back (the
sweep's plots: test_sweep_plots.py)."""

import csv
import json
import math

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.runner.closed_loop import run_closed_loop
from scotch_yoke_sim.config.settings import ControllerSettings, LoopSettings
from scotch_yoke_sim.runner.constant_speed import run_case
from scotch_yoke_sim.config.settings import CASES
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.reports.sweep_table import Row, figure_unit, read_rows, read_table, write_table

FIGURES = {"speed_dip": 0.125, "speed_settle_1pct": math.inf, "torque_rms_last_s": math.nan,
           "F01_max_last_s": 197.39116283919113, "D_hat_vs_friction": -1e-17, "t_end": 20.0}


def rows():
    out = []
    for i, (m, mode) in enumerate([(4.0, "torque-observer"), (5.0, "acceleration-observer"), (6.0, "torque-observer")]):
        figures = {k: (v * (i + 1) if math.isfinite(v) else v) for k, v in FIGURES.items()}
        out.append(Row(f"grid-{i:04d}", {"params.yoke_mass": m, "controller.mode": mode, "controller.seed": i},
                       "settled" if i != 2 else "diverged", i != 2, None if i != 2 else 'diverged: |phi\'| > 1000 rad/s, "x", at t = 3.2 s',
                       figures, {"worker": f"tcp://10.0.0.{i}:8786"}))
    out[0] = Row(**{**out[0].__dict__, "figures": {**out[0].figures, "speed_settle_1pct": -math.inf}})
    return out


def same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def expected_records():
    return [{"variant": r.name, **r.varied, "verdict": r.verdict, "complete": r.complete, "reason": r.reason,
             **r.extra, **r.figures} for r in rows()]


def assert_records_equal(got, want):
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert list(g) == list(w)
        assert all(same(g[k], w[k]) for k in w), (g, w)


def test_parquet_and_csv_read_back_the_same_values_nan_and_inf_included(tmp_path):
    parquet, csv_path = write_table(rows(), tmp_path / "out", "sweep")
    assert (parquet.name, csv_path.name) == ("sweep.parquet", "sweep.csv")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["sweep.csv", "sweep.parquet"]  # no .part left
    assert_records_equal(read_table(parquet).to_pylist(), expected_records())
    assert_records_equal(pq.read_table(parquet).to_pylist(), expected_records())  # pyarrow's own reader
    assert_records_equal(read_table(csv_path).to_pylist(), expected_records())
    assert read_table(csv_path).schema.types == read_table(parquet).schema.types
    # Python's csv module reads the same text: floats as written round-trip exactly
    with open(csv_path, newline="") as f:
        plain = list(csv.DictReader(f))
    for got, want in zip(plain, expected_records()):
        for k, v in want.items():
            if k in FIGURES or k == "params.yoke_mass":
                assert same(float(got[k]), float(v)), (k, got[k], v)
        assert got["reason"] == (want["reason"] or "")
    (tmp_path / "out" / "sweep.parquet").unlink()  # without the Parquet beside it: the values, types inferred
    assert all(same(a, b) for g, w in zip(read_table(csv_path).to_pylist(), expected_records())
               for a, b in zip(g.values(), w.values()))


def test_units_are_in_the_parquet_schema(tmp_path):
    parquet, _ = write_table(rows(), tmp_path, "sweep")
    table = read_table(parquet)
    units = tables.units(table)
    assert units == {"variant": "", "params.yoke_mass": "kg", "controller.mode": "", "controller.seed": "1",
                     "verdict": "", "complete": "", "reason": "", "worker": "", "speed_dip": "rad/s",
                     "speed_settle_1pct": "s", "torque_rms_last_s": "N m", "F01_max_last_s": "N",
                     "D_hat_vs_friction": "1", "t_end": "s"}
    assert json.loads(table.schema.metadata[b"units"]) == units
    assert table.schema.field("speed_dip").type == pa.float64() and table.schema.field("complete").type == pa.bool_()
    assert table.schema.field("controller.seed").type == pa.int64()


def test_rows_may_be_mappings_missing_figures_are_nan_and_mixed_values_stay_distinct(tmp_path):
    given = [{"name": "a", "varied": {"run.friction_start": 4.0}, "verdict": "settled", "complete": True, "reason": None,
              "figures": {"speed_dip": 0.1}},
             {"name": "b", "varied": {"run.friction_start": False}, "verdict": None, "complete": False,
              "reason": "interrupted", "figures": {}}]
    got = read_table(write_table(given, tmp_path, "t")[0]).to_pylist()
    assert [g["run.friction_start"] for g in got] == ["4.0", "False"]  # false is no friction, not 0.0 s
    assert got[0]["speed_dip"] == 0.1 and math.isnan(got[1]["speed_dip"]) and got[1]["verdict"] is None


def test_clashing_columns_and_unsafe_names_are_refused(tmp_path):
    r = Row("a", {}, "settled", True, None, {"worker": 1.0}, {"worker": "w"})
    with pytest.raises(ValueError, match=r"columns \['worker'\] appear twice"):
        tables.to_arrow([r])
    with pytest.raises(ValueError, match="table name '../x' is not allowed"):
        write_table([r.__class__("a", {}, "settled", True, None, {})], tmp_path, "../x")


def test_every_figure_a_run_produces_has_a_unit():
    """Real short runs, friction on: closed loop and every constant-speed case."""
    p = Params()
    loop = LoopSettings(duration=0.3, friction_start=0.1, record_rate_hz=None)
    _, figures = run_closed_loop(p, ControllerSettings(), loop)
    names = set(figures)
    for case in CASES:
        _, _, f = run_case(case, p, cycles=2)
        names |= {f"{case.name}.{k}" for k in f}
    assert "speed_settle_0.01pct" in names and "balanced_friction.friction_vs_eq20_max_rel_error" in names
    missing = sorted(n for n in names if not figure_unit(n))
    assert not missing
    assert figure_unit("speed_dip_rel") == "1" and figure_unit("speed_settle_0.01pct") == "s"
    assert figure_unit("balanced.F01_max_sim") == "N" and figure_unit("u_mean_last_s") == "rad/s^2"
    assert figure_unit("spring_pair_force_max") == "N" and figure_unit("spring_x_max_error") == "m"


def test_rows_read_back_from_the_table_equal_the_rows_written(tmp_path):
    """What a sweep's report is made from (reports.sweep_report): the Rows again, varied fields,
    extra columns and figures apart; a figure a row did not have reads as NaN."""
    written = rows()
    written.append(Row("grid-0003", {"params.yoke_mass": 7.0, "controller.mode": "torque-observer", "controller.seed": 3},
                       "diverged", False, "diverged: early", {}, {"worker": "tcp://10.0.0.3:8786"}))
    parquet, csv_path = write_table(written, tmp_path, "sweep")
    for path in (parquet, csv_path):
        back = read_rows(path, extra=["worker"])
        assert [r.name for r in back] == [r.name for r in written]
        for got, want in zip(back, written):
            assert got.varied == want.varied and got.extra == want.extra
            assert (got.verdict, got.complete, got.reason) == (want.verdict, want.complete, want.reason)
            assert list(got.figures) == list(FIGURES)
            assert all(same(got.figures[k], want.figures.get(k, math.nan)) for k in FIGURES), (got, want)
