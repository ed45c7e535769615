"""`run SWEEP.toml --workers 2`: a sweep on a real Dask LocalCluster into one table."""

import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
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
    printed = capsys.readouterr().out
    assert "small, the extremes over its 3 variants:" in printed  # each figure's smallest and largest variant
    dips = {name: r["speed_dip"] for name, r in rows.items()}
    low, high = min(dips, key=dips.get), max(dips, key=dips.get)
    extremes = printed[printed.index("small, the extremes over its 3 variants:"):]  # (its variants' table is above)
    [line] = [x for x in extremes.splitlines() if x.split()[:2] == ["speed_dip", "rad/s"]]
    assert line.split()[3] == low and line.split()[5] == high, line  # the table's own extremes
    printed_figures = {x.split()[0] for x in printed.splitlines() if x.split()}
    finite = {k for r in rows.values() for k, v in r.items() if isinstance(v, float) and math.isfinite(v)}
    assert finite - {"params.yoke_mass"} <= printed_figures, finite - printed_figures  # every figure a line
    counts = ", ".join(f"{n} {v}" for v, n in __import__("collections").Counter(
        r["verdict"] for r in rows.values()).most_common())
    assert f"({counts}); table" in printed
    report = (out / "small" / "report.md").read_bytes()  # the sweep's, with the recorded variants' results
    md = report.decode()
    assert md.index("## Answer") < md.index("## Plots") < md.index("## Recorded variants") < md.index("## Parameters")
    assert "### Results: yoke_mass=4.5" in md and "### Results: yoke_mass=5.5" in md and "yoke_mass=5.0" in md
    assert "balanced.M03_max_sim [N m]" in md and "no plot is drawn for them" in md  # a closed-loop run has no M03
    assert not list((out / "small").glob("*M03*.png"))
    assert main(["report", str(out / "small" / "yoke_mass=4.5"), "--no-figures"]) == 0  # from a recorded run's folder
    assert (out / "small" / "report.md").read_bytes() == report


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


# --- never losing finished work: checkpointed rows, the partial table, --resume ----------------------

STEPS = """
[scenario]
name = "steps"
kind = "closed-loop"
[run]
duration = 0.2
friction_start = 0.1
record_rate_hz = false
[controller]
T_P = 0.1
T_R = 0.1
[sweep]
field = "controller.rate_hz"
values = [{values}]
"""
"""A sweep whose variants cannot step together (each its own controller rate: 10 kHz / k, a
whole number of physics steps a period): one batch each, so rows are kept one variant at a time
as the sweep goes. (Runs of other lengths would share a batch.)"""


def _steps_file(tmp_path, n: int = 40):
    f = tmp_path / "steps.toml"
    f.write_text(STEPS.format(values=", ".join(repr(1e4 / k) for k in range(1, n + 1))))
    return f


def _interrupted(f, out, parts: int, *options: str, sig: int | None = None) -> tuple[int, str]:
    """The real command, sent `sig` (SIGINT) once `parts` row files are kept; its exit code and output."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    rows_dir = out / "steps" / "steps.rows"
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "run", str(f), "--out", str(out), *options],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    deadline = time.monotonic() + 300
    while len(list(rows_dir.glob("rows-*.json"))) < parts:
        assert proc.poll() is None, f"the command ended before {parts} rows were kept: {lines}"
        assert time.monotonic() < deadline, f"no rows kept: {lines}"
        time.sleep(0.02)  # polling for the files the command writes
    proc.send_signal(signal.SIGINT if sig is None else sig)
    code = proc.wait(timeout=120)
    reader.join(timeout=10)
    return code, "".join(lines)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The steps sweep run whole (one thread): its exit code and table."""
    tmp = tmp_path_factory.mktemp("whole")
    f = _steps_file(tmp)
    code = main(["run", str(f), "--threads", "1", "--out", str(tmp / "full")])
    assert not (tmp / "full" / "steps" / "steps.rows").exists()  # a finished sweep leaves no checkpoint
    return code, tables.read_table(tmp / "full" / "steps" / "steps.parquet")


@pytest.mark.slow
@pytest.mark.parametrize("parts, threads", [(1, "1"), (3, "2"), (6, "1")])
def test_an_interrupted_sweep_keeps_its_rows_and_resumes_to_the_uninterrupted_table(tmp_path, uninterrupted,
                                                                                      parts, threads):
    whole_code, whole = uninterrupted
    f = _steps_file(tmp_path)

    out = tmp_path / "out"
    code, said = _interrupted(f, out, parts, "--threads", threads)
    assert code == 130 and "Traceback" not in said, said
    partial = tables.read_table(out / "steps" / "steps.partial.parquet")
    kept = partial.num_rows
    assert parts <= kept < whole.num_rows, said
    assert f"{kept} of {whole.num_rows} variants finished and kept" in said and "--resume" in said
    assert not (out / "steps" / "steps.parquet").exists()  # no table poses as the whole sweep
    names = set(partial.column("variant").to_pylist())
    assert partial.equals(whole.filter(pa.compute.is_in(whole.column("variant"), pa.array(sorted(names)))))

    assert main(["run", str(f), "--threads", threads, "--resume", str(out / "steps")]) == whole_code
    resumed = tables.read_table(out / "steps" / "steps.parquet")
    assert resumed.equals(whole, check_metadata=True)  # the same rows, the same values, bit for bit
    left = sorted(p.name for p in (out / "steps").iterdir())
    assert "steps.rows" not in left and "steps.partial.parquet" not in left and "steps.csv" in left


@pytest.mark.slow
def test_an_interrupted_sweep_on_two_dask_workers_resumes_to_the_same_rows(tmp_path, uninterrupted):
    whole_code, whole = uninterrupted
    f = _steps_file(tmp_path)
    out = tmp_path / "out"
    code, said = _interrupted(f, out, 2, "--workers", "2", "--chunk-size", "2")
    assert code == 130 and "Traceback" not in said, said
    assert main(["run", str(f), "--workers", "2", "--chunk-size", "2", "--resume", str(out / "steps")]) == whole_code
    resumed = tables.read_table(out / "steps" / "steps.parquet")
    provenance = ["chunk", "worker"]  # where each chunk ran: the only columns a cluster adds
    assert resumed.drop_columns(provenance).equals(whole)
    assert sorted(resumed.column("variant").to_pylist()) == sorted(whole.column("variant").to_pylist())


def _run_into(f, out, *options):
    assert main(["run", str(f), "--out", str(out), *options]) in (0, 1)
    return out


def test_resume_refuses_another_scenario_a_finished_sweep_and_a_wrong_folder(tmp_path, capsys):
    f = _steps_file(tmp_path, n=2)
    out = _run_into(f, tmp_path / "out", "--threads", "1")
    assert main(["run", str(f), "--resume", str(out / "steps")]) == 2
    assert "finished" in capsys.readouterr().err
    (out / "steps" / "steps.rows").mkdir()
    (out / "steps" / "steps.rows" / "sweep.json").write_text('{"fingerprint": "another"}')
    assert main(["run", str(f), "--resume", str(out / "steps")]) == 2
    assert "started from a different scenario" in capsys.readouterr().err
    assert main(["run", str(f), "--resume", str(out / "elsewhere")]) == 2
    assert "folder named steps" in capsys.readouterr().err
    assert main(["run", str(f), "--resume", str(tmp_path / "none" / "steps")]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert main(["run", str(f), "--one-by-one", "--resume", str(out / "steps")]) == 2
    assert not (tmp_path / "none").exists()


@pytest.mark.slow
def test_a_sweep_killed_outright_resumes_from_its_kept_rows(tmp_path, uninterrupted):
    """SIGKILL (the OOM killer): no partial table is written, but the rows kept so far are, and
    the killed command's lock is stale: --resume runs the rest into the uninterrupted table."""
    import signal

    whole_code, whole = uninterrupted
    f = _steps_file(tmp_path)
    out = tmp_path / "out"
    code, said = _interrupted(f, out, 2, "--threads", "1", sig=signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert len(list((out / "steps" / "steps.rows").glob("rows-*.json"))) >= 2
    assert main(["run", str(f), "--threads", "1", "--resume", str(out / "steps")]) == whole_code
    assert tables.read_table(out / "steps" / "steps.parquet").equals(whole, check_metadata=True)


def test_a_sweep_whose_table_does_not_fit_keeps_its_rows_and_resumes_once_there_is_room(capsys):
    """A 64 kB tmpfs takes the kept rows but not the table and plots: exit 1, the rows stay;
    remounted larger, --resume runs nothing again and writes the table."""
    import subprocess

    from conftest import tmpfs

    with tmpfs("64k") as disk:
        f = disk / "steps.toml"
        f.write_text(STEPS.format(values="10000.0, 5000.0, 2500.0"))
        out = disk / "out"
        assert main(["run", str(f), "--threads", "1", "--out", str(out)]) == 1
        err = capsys.readouterr().err
        assert "every variant ran, but its table could not be written" in err and "Traceback" not in err
        kept = sorted(p.name for p in (out / "steps" / "steps.rows").glob("rows-*.json"))
        assert len(kept) == 3 and not (out / "steps" / "steps.parquet").exists()
        subprocess.run(["mount", "-o", "remount,size=16m", str(disk)], check=True)
        assert main(["run", str(f), "--threads", "1", "--resume", str(out / "steps")]) in (0, 1)
        said = capsys.readouterr()
        assert "0 variants (3 kept from before)" in said.out + said.err
        assert tables.read_table(out / "steps" / "steps.parquet").num_rows == 3


def _md_tables(md: str) -> list[list[list[str]]]:
    """The Markdown tables of a report, each as rows of cells (the header first, no rule line)."""
    tables_found: list[list[list[str]]] = []
    current: list[list[str]] = []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            if not set(line) <= set("|-: "):
                current.append([c.strip() for c in line.strip()[1:-1].split(" | ")])
        elif current:
            tables_found.append(current)
            current = []
    return tables_found


def _printed_block(printed: str, start: str) -> list[list[str]]:
    """The whitespace-split lines of the table printed after the line ending in `start`."""
    lines = printed.splitlines()
    i = next(k for k, line in enumerate(lines) if line.endswith(start))
    block = []
    for line in lines[i + 1:]:
        if line.startswith("spring_mismatch"):
            break
        if line.strip() and not set(line) <= set("- "):
            block.append(line.split())
    return block


def test_the_shipped_sweep_reports_what_it_printed_with_a_plot_per_figure(shipped_sweep):
    """`scotch-yoke run spring_mismatch`: report.md and report.html open with the printed summary
    (the verdicts, the variants with their main figures, every figure's extremes), then a plot per
    main figure of a constant-speed run, the rail moment M03 among them, each PNG there."""
    import re

    from scotch_yoke_sim.metrics.catalogue import MAIN
    from scotch_yoke_sim.reports.sweep_table import read_rows

    out, proc, wall = shipped_sweep
    folder = out / "spring_mismatch"
    md = (folder / "report.md").read_text()
    printed = proc.stdout
    assert "spring_mismatch: 3 of 3 variants held (3 held); table" in printed and "\n\n3 of 3 variants held (3 held).\n\n" in md
    assert f"report {folder / 'report.md'}" in printed + proc.stderr
    variants, extremes = [t for t in _md_tables(md) if t[0][0] in ("quantity", "figure")][:2]
    assert variants[0] == ["quantity", "unit", "grid-0000", "grid-0001", "grid-0002"]
    split = lambda table: [[row[0], *row[1].split(), *row[2:]] for row in table]  # noqa: E731  (units: "N m")
    assert split(variants) == _printed_block(printed, ", its variants:")  # the same tables, cell for cell
    assert split(extremes) == _printed_block(printed, ", the extremes over its 3 variants:")
    assert len(extremes) > 90  # every figure of every case
    m03 = next(row for row in variants if row[0] == "balanced.M03_max_sim")
    rows = {r.name: r for r in read_rows(folder / "spring_mismatch.parquet")}
    assert m03[2:] == [f"{rows[v].figures['balanced.M03_max_sim']:.6g}" for v in ("grid-0000", "grid-0001", "grid-0002")]
    assert rows["grid-0000"].figures["balanced.M03_max_sim"] < 1e-4  # a perfect set: nothing on the rail
    assert rows["grid-0002"].figures["balanced.M03_max_sim"] == pytest.approx(0.05 * 4934.802 / 2 * 0.1 * 0.1, rel=0.01)
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert images == [f"spring_mismatch-{f}.png" for f in MAIN["constant-speed"]]  # every main figure, M03 among them
    assert "spring_mismatch-balanced.M03_max_sim.png" in images and all((folder / p).is_file() for p in images)
    page = (folder / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(images) and 'src="' not in page.replace('src="data:', "")
    assert "balanced.M03_max_sim" in page and "3 of 3 variants held" in page
    assert sorted(p.name for p in folder.glob("*.png")) == sorted(images)  # no other plot, none left half-written
    assert wall < 60, f"the shipped sweep took {wall:.1f} s"  # (about 6 s here: 3.6 s simulated, batched)


def test_the_one_by_one_table_shows_the_rail_moment_the_batched_table_has(shipped_sweep, tmp_path, capsys):
    """`--one-by-one`: its table has a row for every main figure of the kind, with the batched
    table's values (one figure list for both paths): the 5 % mismatch's rail moment is not the
    perfect set's."""
    from scotch_yoke_sim.metrics.catalogue import MAIN
    from scotch_yoke_sim.reports.comparison import fmt
    from scotch_yoke_sim.reports.sweep_table import read_rows

    out, _, _ = shipped_sweep
    batched = {r.name: r for r in read_rows(out / "spring_mismatch" / "spring_mismatch.parquet")}
    assert main(["run", "spring_mismatch", "--one-by-one", "--no-record", "--out", str(tmp_path / "one")]) == 0
    printed = capsys.readouterr().out
    lines = printed.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("quantity (simulated)"))
    assert lines[start].split()[-3:] == ["grid-0000", "grid-0001", "grid-0002"]
    cells = [line.split()[-3:] for line in lines[start + 2:] if line.strip()]
    for figure in MAIN["constant-speed"]:
        want = [fmt(batched[v].figures[figure]) for v in ("grid-0000", "grid-0001", "grid-0002")]
        assert want in cells, (figure, want)
    [m03] = [line for line in lines if "|M03|" in line and line.startswith("balanced")]
    assert m03.split()[-3:] == ["2.029e-05", "0.4935", "1.2337"], m03
    assert "largest \\|M03\\|" in (tmp_path / "one" / "report.md").read_text()  # one scenario: its files in --out
