"""`run SWEEP.toml --workers 2`: a sweep on a real Dask LocalCluster into one table."""

import pytest

from scotch_yoke_sim import tables
from scotch_yoke_sim.cli import main

GRID = """
[scenario]
name = "grid"
kind = "closed-loop"
expected = "settled"
[run]
duration = 2.5
friction_start = 0.5
[sweep.product]
"params.yoke_mass" = [4.0, 5.0]
"controller.T_P" = [0.1, 0.2]
"""


@pytest.mark.slow
def test_a_sweep_on_two_local_workers_writes_one_table(tmp_path, capsys):
    f = tmp_path / "grid.toml"
    f.write_text(GRID)
    out = tmp_path / "out"
    code = main(["run", str(f), "--workers", "2", "--chunk-size", "1", "--out", str(out)])
    table = tables.read_table(out / "grid" / "grid.parquet").to_pylist()
    assert [r["variant"] for r in table] == ["grid-0000", "grid-0001", "grid-0002", "grid-0003"]
    assert sorted(r["chunk"] for r in table) == [0, 1, 2, 3] and len({r["worker"] for r in table}) == 2
    assert {(r["params.yoke_mass"], r["controller.T_P"]) for r in table} == {(4.0, 0.1), (4.0, 0.2), (5.0, 0.1), (5.0, 0.2)}
    assert all(r["complete"] for r in table)
    assert code == (0 if all(r["verdict"] == "settled" for r in table) else 1)
    assert (out / "grid" / "grid.csv").is_file() and list((out / "grid").glob("*.png"))


def test_workers_need_a_sweep_and_refuse_before_anything_runs(tmp_path, capsys):
    f = tmp_path / "one.toml"
    f.write_text('[scenario]\nname = "one"\nkind = "closed-loop"\n[run]\nduration = 1.0\nfriction_start = 0.5\n')
    out = tmp_path / "out"
    assert main(["run", str(f), "--workers", "2", "--out", str(out)]) == 2
    assert "has no [sweep]" in capsys.readouterr().err and not out.exists()
    assert main(["run", str(f), "--workers", "0", "--out", str(out)]) == 2 and not out.exists()
    assert main(["run", str(f), "--batched", "--out", str(out)]) == 2 and not out.exists()


def test_a_batched_sweep_here_gives_the_table_of_the_cluster(tmp_path):
    f = tmp_path / "grid.toml"
    f.write_text(GRID)
    code = main(["run", str(f), "--batched", "--threads", "2", "--out", str(tmp_path / "here")])
    here = tables.read_table(tmp_path / "here" / "grid" / "grid.parquet").to_pylist()
    assert [r["variant"] for r in here] == ["grid-0000", "grid-0001", "grid-0002", "grid-0003"]
    assert code in (0, 1) and all(r["complete"] for r in here)
