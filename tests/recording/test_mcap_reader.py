"""read_trace (read_columns in a Trace): a run's MCAP back into trace columns, equal to what was recorded."""

import numpy as np
import pytest
from support import constant_speed_trace, record

from scotch_yoke_sim.recording import McapRecorder
from scotch_yoke_sim.recording.mcap_reader import read_trace
from scotch_yoke_sim.model.trace import COLUMNS


@pytest.mark.parametrize("controller", [False, True])
def test_every_column_reads_back_as_recorded(tmp_path, controller):
    tr = constant_speed_trace(1.0, 200.0, controller=controller)
    path = tmp_path / "run.mcap"
    record(McapRecorder(path), tr, chunk=37, controller=controller)
    back = read_trace(path)
    assert back.n == tr.n
    for c in COLUMNS:
        if c.name in ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u") and not controller:
            assert np.isnan(back[c.name]).all()
            continue
        expected = np.round(tr["t"] * 1e9) / 1e9 if c.name == "t" else tr[c.name]  # log_time [ns] / 1e9
        assert np.array_equal(back[c.name], expected), c.name
