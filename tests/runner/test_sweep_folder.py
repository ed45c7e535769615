"""runner.sweep_folder: the rows of a sweep kept as they finish, read back exactly, resumed.

The batched runner hands each variant's row to `on_rows` once its last simulation ends (a
constant-speed variant after all its cases); kept rows read back equal, float for float (NaN,
infinities and -0.0 included), and a resumed checkpoint runs only what is missing.
"""

from __future__ import annotations

import json
import math

import pytest

from scotch_yoke_sim.config.scenario import from_dict
from scotch_yoke_sim.reports.sweep_table import Row
from scotch_yoke_sim.runner.sweep import run_batch
from scotch_yoke_sim.runner.sweep_folder import CheckpointedSweep, ResumeError, fingerprint


def sweep(values=(4.0, 4.5, 5.0), kind="closed-loop"):
    raw = {"scenario": {"name": "kept", "kind": kind}, "sweep": {"field": "params.yoke_mass", "values": list(values)}}
    raw["run"] = {"duration": 0.2, "friction_start": 0.1} if kind == "closed-loop" else {"cycles": 2}
    return from_dict(raw, batched=True)


def test_every_variant_is_handed_over_once_as_it_finishes_and_equals_the_returned_row() -> None:
    s = sweep(kind="constant-speed")  # a variant's four cases may end in different batches
    handed: list[list[Row]] = []
    rows = run_batch(s.variants(), nthread=2, max_batch=2, on_rows=handed.append)
    flat = [r for call in handed for r in call]
    assert sorted(r.name for r in flat) == sorted(r.name for r in rows) and len(flat) == len(rows)
    assert {r.name: r for r in flat} == {r.name: r for r in rows}


def test_kept_rows_read_back_exactly_and_a_resume_runs_only_the_rest(tmp_path) -> None:
    s = sweep()
    first = CheckpointedSweep(s, tmp_path)
    odd = Row("yoke_mass=4.0", {"params.yoke_mass": 4.0}, "held", False, "diverged: |dphi| > 1e3",
              {"a": math.nan, "b": math.inf, "c": -0.0, "d": 5e-324, "e": 0.1 + 0.2}, {"chunk": 3, "worker": "h:1"})
    first.add([odd])
    first.add([odd])  # a row kept once, however often it comes
    assert len(list(first.rows_dir.glob("rows-*.json"))) == 1
    again = CheckpointedSweep(s, tmp_path, resume=True)
    (back,) = again.rows()
    assert back.name == odd.name and back.extra == odd.extra and back.reason == odd.reason
    assert [json.dumps(v) for v in back.figures.values()] == [json.dumps(v) for v in odd.figures.values()]
    assert math.copysign(1.0, back.figures["c"]) == -1.0
    assert [n for n, _ in again.todo] == ["yoke_mass=4.5", "yoke_mass=5.0"]
    again.add(run_batch(again.todo, nthread=1))
    parquet, csv = again.finish()
    assert parquet.is_file() and csv.is_file() and not again.rows_dir.exists()
    with pytest.raises(ResumeError, match="finished"):
        CheckpointedSweep(s, tmp_path, resume=True)


def test_the_fingerprint_follows_what_the_rows_depend_on() -> None:
    assert fingerprint(sweep()) == fingerprint(sweep())
    assert fingerprint(sweep()) != fingerprint(sweep(values=(4.0, 4.5, 5.5)))
    assert fingerprint(sweep()) != fingerprint(sweep(values=(4.0, 4.5)))


def test_a_checkpoint_of_another_sweep_or_a_broken_one_is_refused(tmp_path) -> None:
    CheckpointedSweep(sweep(), tmp_path).add([Row("yoke_mass=4.0", {}, "held", True, None, {})])
    with pytest.raises(ResumeError, match="different scenario"):
        CheckpointedSweep(sweep(values=(1.0, 2.0, 3.0)), tmp_path, resume=True)
    (tmp_path / "kept" / "kept.rows" / "rows-000001.json").write_text("[{\"name\": ")
    with pytest.raises(ResumeError, match="rows-000001.json cannot be read"):
        CheckpointedSweep(sweep(), tmp_path, resume=True)
    with pytest.raises(ResumeError, match="not an unfinished sweep"):
        CheckpointedSweep(sweep(), tmp_path / "elsewhere", resume=True)


@pytest.mark.parametrize("kind", ["dangling link", "link to a file", "file"])
def test_a_hostile_path_where_the_sweep_folder_goes_is_a_recording_error_naming_it(tmp_path, kind) -> None:
    """The Python path (the command refuses it earlier, in rundir.preflight): a RecordingError
    naming the sweep's folder and what is there, no FileExistsError from mkdir, nothing made."""
    from scotch_yoke_sim.errors import RecordingError

    where = tmp_path / "kept"
    if kind == "dangling link":
        where.symlink_to(tmp_path / "gone")
    elif kind == "link to a file":
        (tmp_path / "plain.txt").write_text("x")
        where.symlink_to(tmp_path / "plain.txt")
    else:
        where.write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    words = {"dangling link": "is a symbolic link to", "link to a file": "is a symbolic link to the file",
             "file": "is a file, not a folder"}[kind]
    with pytest.raises(RecordingError, match=f"cannot create the sweep folder {where}: {where} {words}"):
        CheckpointedSweep(sweep(), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == before
