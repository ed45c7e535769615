"""The figure catalogue (metrics.catalogue): every figure the runs make is declared once, with a
unit, a description and a time base, and the sweep tables carry them."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

import scotch_yoke_sim as sy
from scotch_yoke_sim.metrics.catalogue import Figure, declare, declared, lookup
from scotch_yoke_sim.metrics.constant_speed import reductions
from scotch_yoke_sim.reports.sweep_table import Row, figure_unit, write_table


def test_every_figure_of_the_papers_runs_is_declared(paper_runs) -> None:
    made = {k for _, _, figures in paper_runs.values() for k in figures}
    made |= set(reductions({name: f for name, (_, _, f) in paper_runs.items()}))
    for name in ("paper_closed_loop", "paper_ideal_plant"):
        sc = sy.with_values(name, {"run.duration": 0.5, "run.friction_start": 0.2})
        made |= set(sy.run_scenario(sc).run.figures)
    missing = sorted(n for n in made if lookup(n) is None)
    assert not missing, f"figures made by runs but not declared in metrics.catalogue: {missing}"


def test_times_have_a_time_base_and_prefixes_are_stripped() -> None:
    figures = declared()
    assert figures["speed_settle_1pct"].time_base == "event" and figures["t_end"].time_base == "run"
    assert all(f.unit == "s" for f in figures.values() if f.time_base)
    assert lookup("balanced_friction.friction_mean_sim") is figures["friction_mean_sim"]
    assert lookup("reduction.joint_A_sim").unit == "%" and lookup("nope") is None and figure_unit("nope") == ""
    with pytest.raises(ValueError, match="time base is a time"):
        Figure("x", "N", "a force", "event")
    with pytest.raises(ValueError, match="declared already"):
        declare(Figure("speed_dip", "N", "not the speed dip"))


def test_parquet_fields_carry_unit_description_and_time_base(tmp_path) -> None:
    row = Row("v", {}, "settled", True, None, {"speed_settle_1pct": 1.5, "balanced.F01_max_sim": 197.4})
    parquet, _ = write_table([row], tmp_path, "t")
    schema = pq.read_schema(parquet)
    meta = {f.name: {k.decode(): v.decode() for k, v in (f.metadata or {}).items()} for f in schema}
    assert meta["speed_settle_1pct"] == {"unit": "s", "time_base": "event",
                                         "description": lookup("speed_settle_1pct").description}
    assert meta["balanced.F01_max_sim"]["unit"] == "N" and "joint O" in meta["balanced.F01_max_sim"]["description"]
    assert meta["verdict"] == {"unit": ""}
