"""`run SWEEP.toml --workers 2`: a sweep on a real Dask LocalCluster into one table."""

import pytest

from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.cli.main import main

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


SMALL = """
[scenario]
name = "small"
kind = "closed-loop"
[run]
duration = 0.6
friction_start = 0.2
[verdict]
hold = 0.1
[sweep]
field = "params.yoke_mass"
values = [4.5, 5.0, 5.5]
"""


def test_a_sweep_runs_batched_by_itself_and_records_the_chosen_variants(tmp_path, capsys):
    """`run SWEEP.toml`, no flag: the batched path (a table); --record-variants runs the chosen
    ones again as single runs with recordings, whose summaries equal their rows exactly (one
    step kernel for both)."""
    import json
    import math

    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    out = tmp_path / "out"
    code = main(["run", str(f), "--record-variants", "0,yoke_mass=5.5", "--out", str(out)])
    rows = {r["variant"]: r for r in tables.read_table(out / "small" / "small.parquet").to_pylist()}
    assert len(rows) == 3 and code == (0 if all(r["verdict"] == "settled" for r in rows.values()) else 1)
    recorded = sorted(p.name for p in (out / "small").iterdir() if (p / "summary.json").is_file())
    assert recorded == ["yoke_mass=4.5", "yoke_mass=5.5"]
    for name in recorded:
        assert (out / "small" / name / "run.mcap").is_file() and (out / "small" / name / "run.rrd").is_file()
        summary = json.loads((out / "small" / name / "summary.json").read_text())
        row = rows[name]
        assert summary["verdict"] == row["verdict"]
        for k, v in summary["figures"].items():  # summary.json writes a figure that is not finite as null
            assert row[k] == v if v is not None else not math.isfinite(row[k]), k
    assert not (out / "small" / "yoke_mass=5.0").exists()  # not chosen: in the table only


@pytest.mark.parametrize("spec, message", [
    ("7", "index 7 is not a variant"), ("yoke_mass=9", "'yoke_mass=9' is not a variant"), (",", "separated by commas")])
def test_record_variants_that_are_not_variants_are_refused_before_anything_runs(tmp_path, capsys, spec, message):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    out = tmp_path / "out"
    assert main(["run", str(f), "--record-variants", spec, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err and not out.exists()
    assert main(["run", str(f), "--record-variants", "0", "--no-record", "--out", str(out)]) == 2
    assert main(["run", str(f), "--record-variants", "0", "--one-by-one", "--out", str(out)]) == 2
    assert not out.exists()


def test_ctrl_c_stops_a_batched_sweep_at_once_and_writes_no_half_table(tmp_path):
    """SIGINT to the real command while its batches step side by side: exit 130 within seconds
    (each batch stops at its next controller tick), no table, no folder."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    f = tmp_path / "long.toml"
    f.write_text(SMALL.replace("duration = 0.6", "duration = 60.0").replace('name = "small"', 'name = "long"'))
    out = tmp_path / "out"
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "run", str(f), "--threads", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    deadline = time.monotonic() + 120
    while not any("batched here" in line for line in lines):
        assert proc.poll() is None, f"the command ended first: {lines}"
        assert time.monotonic() < deadline, f"no start line: {lines}"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    code = proc.wait(timeout=60)
    reader.join(timeout=10)
    assert code == 130, lines
    assert any("interrupted (Ctrl-C)" in line for line in lines), lines
    assert not any("Traceback" in line for line in lines), lines
    assert not (out / "long" / "long.parquet").exists() and not (out / "long" / "long.csv").exists()


def test_recording_more_variants_than_a_command_may_run_is_refused_naming_the_option(tmp_path, capsys):
    values = ", ".join(str(4.0 + i * 1e-3) for i in range(1001))
    f = tmp_path / "many.toml"
    f.write_text(SMALL.replace('name = "small"', 'name = "many"').replace("values = [4.5, 5.0, 5.5]", f"values = [{values}]"))
    out = tmp_path / "out"
    assert main(["run", str(f), "--record-variants", "all", "--out", str(out)]) == 2
    assert "--record-variants 'all': 1001 variants to record, more than 1000" in capsys.readouterr().err
    assert not out.exists()
