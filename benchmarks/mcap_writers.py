"""The two maintained MCAP writers on the same run, measured side by side in one process.

    .venv/bin/python benchmarks/mcap_writers.py [--duration 20] [--repeat 7]

A run of the paper's closed loop (`duration` simulated seconds, recorded at the default
200 Hz) is recorded once; its columns are then written again, `repeat` times in turn, in
writes of 0.5 s of rows (as a run writes them), each write ending with the chunk flushed:

- foxglove-sdk's writer (`foxglove.open_mcap`): the package's McapRecorder, as a run uses it;
- mcap's pure-Python `mcap.writer.Writer`, fed the same message bytes (the same
  `RowMessages`), the same schemas, channels, attachments and metadata.

Prints the median seconds per file (encoding included) and their ratio. Compare ratios of
one invocation: the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from scotch_yoke_sim.config.settings import DEFAULT_RECORD_RATE_HZ, ControllerSettings, LoopSettings
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.recording import McapRecorder, RunFolder, read_columns
from scotch_yoke_sim.recording.mcap_schema import channels, file_descriptor_set, row_messages, row_topics, row_values, scene_update
from scotch_yoke_sim.runner.closed_loop import run_closed_loop

ROWS_PER_WRITE = int(0.5 * DEFAULT_RECORD_RATE_HZ)


def recorded_run(duration: float, out: Path) -> tuple[dict[str, np.ndarray], dict]:
    """The columns and the geometry of a run recorded to MCAP."""
    folder = RunFolder.create(out, "source")
    run_closed_loop(Params(), ControllerSettings(T_P=0.1, T_R=0.1),
                    LoopSettings(duration=duration, record_rate_hz=DEFAULT_RECORD_RATE_HZ),
                    recorders=(McapRecorder(folder.mcap_path),))
    with open(folder.mcap_path, "rb") as f:
        run = next(m for m in make_reader(f).iter_metadata() if m.name == "run")
    return read_columns(folder.mcap_path), json.loads(run.metadata["geometry"])


def writes(cols: dict[str, np.ndarray]) -> list[dict[str, np.ndarray]]:
    n = len(cols["t"])
    return [{k: v[s:s + ROWS_PER_WRITE] for k, v in cols.items()} for s in range(0, n, ROWS_PER_WRITE)]


def with_foxglove(path: Path, chunks: list[dict[str, np.ndarray]], geometry: dict) -> None:
    rec = McapRecorder(path)
    rec.open(mjcf_xml="<mujoco/>", scenario={"name": "bench"}, geometry=geometry, has_controller=True)
    for chunk in chunks:
        rec.write(chunk)
    rec.close(complete=True)


def with_mcap_writer(path: Path, chunks: list[dict[str, np.ndarray]], geometry: dict) -> None:
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=512 * 1024, compression=CompressionType.ZSTD)
        w.start(profile="", library="bench")
        ids: dict[str, int] = {}
        for topic, cls, metadata in channels(True):
            schema = w.register_schema(cls.DESCRIPTOR.full_name, "protobuf", file_descriptor_set(cls))  # type: ignore[attr-defined]
            ids[topic] = w.register_channel(topic, "protobuf", schema, metadata)
        w.add_attachment(0, 0, "model.xml", "application/xml", b"<mujoco/>")
        w.add_metadata("run", {"application": "bench"})
        w.add_message(ids["/scene"], 0, scene_update(geometry).SerializeToString(), 0)
        topics = row_topics(ids)
        row_ids = [ids[t] for t in topics]
        messages = row_messages(topics)
        for chunk in chunks:
            ns = np.rint(chunk["t"] * 1e9).astype(np.int64)
            for t, payloads in messages.rows(row_values(chunk), ns):
                for channel_id, data in zip(row_ids, payloads):
                    w.add_message(channel_id, t, data, t)
            w.flush()
        w.finish()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=7, help="files per writer, written in turn")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cols, geometry = recorded_run(args.duration, Path(tmp))
        chunks = writes(cols)
        times: dict[str, list[float]] = {"foxglove-sdk": [], "mcap.writer.Writer": []}
        for k in range(args.repeat):
            for name, write in (("foxglove-sdk", with_foxglove), ("mcap.writer.Writer", with_mcap_writer)):
                path = Path(tmp) / f"{name}-{k}.mcap"
                t0 = time.perf_counter()
                write(path, chunks, geometry)
                times[name].append(time.perf_counter() - t0)
        n_messages = 7 * sum(len(c["t"]) for c in chunks)
        print(f"MCAP of a {args.duration:g} s closed-loop run at {DEFAULT_RECORD_RATE_HZ:g} Hz: {n_messages} messages "
              f"in {len(chunks)} writes, median of {args.repeat}")
        fox, pure = (statistics.median(times[n]) for n in times)
        print(f"  foxglove-sdk (the recorder)   {fox:6.3f} s  ({fox / n_messages * 1e6:.1f} us a message)")
        print(f"  mcap.writer.Writer            {pure:6.3f} s  ({pure / n_messages * 1e6:.1f} us a message)")
        print(f"  ratio mcap.writer.Writer / foxglove-sdk {pure / fox:5.2f}")


if __name__ == "__main__":
    main()
