"""Recovering a run folder left by a killed run: `recover(run_dir)`, `scotch-yoke recover RUN_DIR`.

A run killed outright (SIGKILL, power loss of the process) leaves `run.mcap.part`
(every chunk written up to the last `write()`, no summary or footer), perhaps
`run.rrd.part/` (the RRD's whole segments, `recording.rrd_segments`), and no `summary.json`. `recover`:

1. repairs the MCAP: the `mcap` package (1.6) has no recovery of its own, so its
   StreamReader reads the records until the truncation (chunk CRCs checked; a
   short or corrupt record ends the reading), and every complete schema,
   channel, message, attachment and metadata record is rewritten into a new,
   valid file, plus `run_status` metadata saying it was recovered; written as
   `run.recovered.mcap.part`, then renamed to `run.mcap`;
2. decodes it back into trace columns (`read_columns`);
3. rebuilds `run.rrd` from those columns through RerunRecorder (so the same
   entities and blueprint as a recorded run), under a temporary name, renamed;
4. writes `summary.json` (atomically) with `"complete": false`, the reason,
   the recorded time span and message counts, and `figures` from the optional
   `figures_from_columns(columns)`;
5. removes `run.mcap.part`, the RRD's segments folder and any `run.rrd.finished.part` (a kill
   while the segments were joined); their complete content is in the new files.

Errors: `NothingToRecover` (a RecordingError) when the folder holds no killed
run; RecordingError when a file cannot be read or written.
"""

from __future__ import annotations

import json
import os
from collections import defaultdict
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterator, Mapping

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.records import Attachment, Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from .mcap_reader import read_columns, read_file_records
from ..rundir.summary import SUMMARY_NAME, index_recovered_run, recovered_run_name, run_summary, write_run_summary
from ..rundir.run_folder import PART_SUFFIX, RecordingError, RunFolder, commit_part, part_path, recording_error
from .rerun_recorder import RerunRecorder
from .rrd_segments import finished_part, remove_segments, segments_folder

FiguresFromColumns = Callable[[dict[str, np.ndarray]], Mapping[str, float]]


class NothingToRecover(RecordingError):
    """The folder holds no killed run (no `run.mcap.part`, or the run has its summary)."""


# --- reading an MCAP up to its truncation -----------------------------------------------------


class _ExactReader:
    """A file whose read(n) returns n bytes or raises EndOfFile: a record cut short by the
    truncation then ends the reading instead of being parsed from the bytes that are there."""

    def __init__(self, f: Any) -> None:
        self._f = f

    def read(self, n: int = -1) -> bytes:
        data = self._f.read(n)
        if n is not None and n >= 0 and len(data) != n:
            raise EndOfFile()
        return data


def complete_records(path: Path) -> Iterator[Any]:
    """The records of an MCAP file, possibly truncated, in file order, up to the first record
    that is incomplete or corrupt (chunks are decompressed and CRC-checked; their schema,
    channel and message records come out one by one). Stops at the footer of a whole file."""
    try:
        f = open(path, "rb")
    except OSError as exc:
        raise recording_error("cannot read", path, exc) from exc
    with f:
        records = StreamReader(_ExactReader(f), validate_crcs=True,  # type: ignore[arg-type]  # reads like a file
                               record_size_limit=1 << 32).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except OSError as exc:
                raise recording_error("cannot read", path, exc) from exc
            except Exception:  # EndOfFile, bad CRC, undecodable chunk: the truncation
                return
            yield record
            if isinstance(record, Footer):
                return


def repair_mcap(source: Path, target: Path, status: Callable[[dict], dict[str, str]]) -> dict[str, Any]:
    """Rewrite every complete record of `source` into a valid MCAP at `target` (via its `.part`
    name, renamed at the end). `status(stats)` gives the `run_status` metadata to add.

    Returns stats: messages per topic, first and last log time [ns] of the messages other
    than /scene, and whether the source had a header at all."""
    stats: dict[str, Any] = {"messages": defaultdict(int), "t_first_ns": None, "t_last_ns": None, "header": False}
    tmp = target.with_name(f"{target.stem}.recovered{target.suffix}{PART_SUFFIX}")  # not `source`'s name
    if tmp.resolve() == Path(source).resolve():
        raise ValueError(f"repair_mcap would overwrite its source {source}")
    try:
        out = open(tmp, "wb")
    except OSError as exc:
        raise recording_error("cannot create", tmp, exc) from exc
    try:
        writer = _copy_records(source, out, stats)
        if writer is None:
            raise NothingToRecover(f"{source} is not an MCAP file (no MCAP header in it)", source)
        stats["messages"] = dict(stats["messages"])
        writer.add_metadata("run_status", status(stats))
        writer.finish()
        out.flush()
        os.fsync(out.fileno())
        out.close()
    except OSError as exc:
        out.close()
        _unlink(tmp)
        raise recording_error("could not write", tmp, exc) from exc
    except BaseException:
        out.close()
        _unlink(tmp)
        raise
    commit_part(tmp, target)
    return stats


def _copy_records(source: Path, out: BinaryIO, stats: dict[str, Any]) -> Writer | None:
    """Every complete record of `source` (but its run_status) added to a new MCAP writer on
    `out`, counting the messages into `stats`; the writer, or None when `source` has no header."""
    writer: Writer | None = None
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    topics: dict[int, str] = {}
    for rec in complete_records(source):
        if isinstance(rec, Header):
            writer = Writer(out, compression=CompressionType.ZSTD)
            writer.start(profile=rec.profile, library=rec.library)
            stats["header"] = True
            continue
        if writer is None:
            break  # not an MCAP (no header first)
        if isinstance(rec, Schema) and rec.id not in schema_ids:
            schema_ids[rec.id] = writer.register_schema(rec.name, rec.encoding, rec.data)
        elif isinstance(rec, Channel) and rec.id not in channel_ids:
            channel_ids[rec.id] = writer.register_channel(
                rec.topic, rec.message_encoding, schema_ids.get(rec.schema_id, 0), dict(rec.metadata))
            topics[rec.id] = rec.topic
        elif isinstance(rec, Message) and rec.channel_id in channel_ids:
            writer.add_message(channel_ids[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
            _count(stats, topics[rec.channel_id], rec.log_time)
        elif isinstance(rec, Attachment):
            writer.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
        elif isinstance(rec, Metadata) and rec.name != "run_status":
            writer.add_metadata(rec.name, dict(rec.metadata))
    return writer


def _count(stats: dict[str, Any], topic: str, log_time: int) -> None:
    """One message more on `topic`; the first and last log times [ns] but those of /scene."""
    stats["messages"][topic] += 1
    if topic != "/scene":
        t0, t1 = stats["t_first_ns"], stats["t_last_ns"]
        stats["t_first_ns"] = log_time if t0 is None else min(t0, log_time)
        stats["t_last_ns"] = log_time if t1 is None else max(t1, log_time)


def _file_info(mcap_path: Path) -> tuple[str, dict, dict, bool]:
    """(MJCF, scenario, geometry, has_controller) as recorded in the MCAP's attachments and metadata."""
    attachments, metadata = read_file_records(mcap_path)
    run = metadata.get("run", {})
    if "geometry" not in run:
        raise NothingToRecover(f"{mcap_path} has no 'run' metadata with the geometry: not a scotch_yoke_sim recording",
                               mcap_path)
    scenario = json.loads(attachments["scenario.json"]) if "scenario.json" in attachments else {}
    mjcf = attachments.get("model.xml", b"").decode("utf-8")
    return mjcf, scenario, json.loads(run["geometry"]), run.get("has_controller") == "true"


# --- the whole recovery --------------------------------------------------------------------------


def recover(run_dir: Path | str, figures_from_columns: FiguresFromColumns | None = None) -> Path:
    """Repair the run folder of a killed run; returns the path of the repaired `run.mcap`.

    `figures_from_columns(columns)` (optional) computes the summary's figures from the
    recovered columns (read_columns); None gives an empty `figures`. If it raises, the
    summary says so under `figures_error` and the recovery goes on."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise NothingToRecover(f"{run_dir} is not a run folder (no such directory)", run_dir)
    folder = RunFolder(run_dir)
    mcap_part = part_path(folder.mcap_path)
    if (run_dir / SUMMARY_NAME).exists():
        if _was_recovered(run_dir):
            raise NothingToRecover(f"{run_dir} was already recovered (its {SUMMARY_NAME} says so): nothing more to "
                                   f"recover; `scotch-yoke report {run_dir}` renders it", run_dir)
        raise NothingToRecover(f"{run_dir} has its {SUMMARY_NAME}: the run ended normally, nothing to recover", run_dir)
    if not mcap_part.is_file():
        what = "run.mcap exists, the recording was closed" if folder.mcap_path.exists() else "no recording at all"
        raise NothingToRecover(f"{run_dir} has no {mcap_part.name} to recover ({what})", run_dir)

    def status(stats: dict) -> dict[str, str]:
        t_end = None if stats["t_last_ns"] is None else stats["t_last_ns"] / 1e9
        stats["reason"] = (f"recovered: the run was killed at about t = {t_end:.3f} s (the recording ends there; "
                           "what it held after its last complete chunk is lost)" if t_end is not None else
                           "recovered: the run was killed before any sample was recorded")
        return {"complete": "false", "reason": stats["reason"], "recovered": "true",
                "rows": str(stats["messages"].get("/joint_states", 0)),
                "t_end_s": "" if t_end is None else repr(t_end)}

    stats = repair_mcap(mcap_part, folder.mcap_path, status)
    columns = read_columns(folder.mcap_path)
    mjcf, scenario, geometry, has_controller = _file_info(folder.mcap_path)
    name = recovered_run_name(run_dir, scenario.get("name"))
    _rebuild_rrd(RunFolder(run_dir, name), columns, mjcf, scenario, geometry, has_controller, stats["reason"])

    figures: dict[str, Any] = {}
    figures_error = None
    if figures_from_columns is not None:
        try:
            figures = dict(figures_from_columns(columns))
        except Exception as exc:  # figure code on a partial run: say so, keep what was recovered
            figures_error = f"{type(exc).__name__}: {exc}"
    t = columns["t"]
    recorded = {"t_start_s": float(t[0]) if len(t) else None, "t_end_s": float(t[-1]) if len(t) else None,
                "rows": int(len(t)), "messages": stats["messages"]}
    summary = run_summary(
        scenario=scenario.get("name"), run=name, complete=False, reason=stats["reason"], verdict="incomplete",
        expected=scenario.get("expected"), as_expected=False,  # a killed run is never what was expected
        figures=figures, recorded=recorded, figures_error=figures_error)
    write_run_summary(folder, summary)
    index_recovered_run(run_dir, summary)  # its scenario folder lists it: `report` reads the folder
    _unlink(mcap_part)
    _unlink(finished_part(folder.rrd_path))  # the run was killed while its segments were being joined
    remove_segments(segments_folder(folder.rrd_path))
    return folder.mcap_path


def _was_recovered(run_dir: Path) -> bool:
    try:
        return json.loads((run_dir / SUMMARY_NAME).read_text(encoding="utf-8")).get("recovered") is True
    except (OSError, ValueError, AttributeError):
        return False


def _rebuild_rrd(folder: RunFolder, columns: dict[str, np.ndarray], mjcf: str, scenario: dict, geometry: dict,
                 has_controller: bool, reason: str, rows_per_write: int = 1000) -> Path:
    """run.rrd from the recovered columns, written as run.recovered.rrd (its segments in
    run.recovered.rrd.part/) and renamed."""

    tmp = folder.dir / "run.recovered.rrd"
    remove_segments(segments_folder(tmp))  # left by a recovery that was itself killed
    rec = RerunRecorder(tmp, recording_name=folder.run_name)
    try:
        rec.open(mjcf_xml=mjcf, scenario=scenario, geometry=geometry, has_controller=has_controller)
        n = len(columns["t"])
        for start in range(0, n, rows_per_write):
            rec.write({k: v[start:start + rows_per_write] for k, v in columns.items()})
        rec.close(complete=False, reason=reason)
    except BaseException:
        rec.close(complete=False, reason=reason)
        remove_segments(segments_folder(tmp))
        raise
    commit_part(tmp, folder.rrd_path)
    return folder.rrd_path


def _unlink(p: Path) -> None:
    try:
        p.unlink()
    except FileNotFoundError:
        pass


__all__ = ["NothingToRecover", "complete_records", "read_columns", "recover", "repair_mcap"]
