"""A recorder added from outside the package through the registry (no edit of the package): every
recorded run writes it beside run.mcap and run.rrd, with the same samples."""

from __future__ import annotations

import json

import numpy as np
import pytest

import scotch_yoke_sim as sy
from scotch_yoke_sim.recording import read_columns, recorder_names, register_recorder, unregister_recorder


class NpzRecorder:
    """A toy recorder: the run's samples at the recording rate into one .npz file at close."""

    def __init__(self, path) -> None:
        self.path, self.parts, self.closed = path, [], []

    def open(self, *, mjcf_xml: str, scenario: dict, geometry: dict, has_controller: bool) -> None:
        self.scenario, self.has_controller = scenario, has_controller

    def write(self, chunk: dict[str, np.ndarray]) -> None:
        self.parts.append({k: np.array(v) for k, v in chunk.items()})

    def close(self, *, complete: bool, reason: str | None = None, verdict: str | None = None) -> None:
        if self.closed:
            return
        self.closed.append((complete, verdict))
        cols = {k: np.concatenate([p[k] for p in self.parts]) for k in self.parts[0]}
        np.savez(self.path, verdict=np.array(verdict), **cols)


@pytest.fixture
def npz_recorder():
    made = []

    def factory(folder, live_url):
        made.append(NpzRecorder(folder.path("run.npz")))
        return made[-1]

    register_recorder("npz", factory)
    try:
        yield made
    finally:
        unregister_recorder("npz")


def test_a_registered_recorder_gets_what_mcap_gets(tmp_path, npz_recorder) -> None:
    sc = sy.with_values("paper_closed_loop", {"run.duration": 0.3, "run.friction_start": 0.1})
    result = sy.run_scenario(sc, out=tmp_path / "out")
    assert recorder_names() == ("mcap", "rerun", "npz")
    (rec,) = npz_recorder
    assert rec.closed == [(True, result.run.verdict)] and rec.has_controller
    assert rec.scenario == json.loads((result.run.folder / "scenario.json").read_text())
    saved = np.load(result.run.folder / "run.npz")
    mcap = read_columns(result.run.folder / "run.mcap")
    assert set(result.run.paths) >= {"run.npz", "run.mcap", "run.rrd"}
    np.testing.assert_allclose(saved["t"], mcap["t"], rtol=0, atol=1e-9)  # MCAP holds times in ns
    np.testing.assert_allclose(saved["dphi"], mcap["dphi"], rtol=1e-6)  # MCAP stores float32 or float64
    assert str(saved["verdict"]) == result.run.verdict


def test_a_recorder_name_is_registered_once() -> None:
    with pytest.raises(ValueError, match="registered already"):
        register_recorder("mcap", lambda folder, live_url: None)
    with pytest.raises(KeyError, match="no recorder 'nope' to take out"):
        unregister_recorder("nope")
