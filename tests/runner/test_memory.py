"""runner.memory and the sweep's batches under a memory limit, in real processes.

`ulimit -v` (RLIMIT_AS) bounds the address space: a 256-variant sweep on 2 threads under 1.5 GB
used to fail in MuJoCo's allocator with a traceback (each MjData reserved a 13.6 MB arena);
now it sizes its batches to what is left and writes its whole table.
"""

from __future__ import annotations

import math
import resource
import subprocess
import sys

import pytest

from scotch_yoke_sim.reports import sweep_table as tables
from scotch_yoke_sim.runner import memory

LIMIT = int(1.5e9)


def _limited(limit: int):
    return lambda: resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def test_the_free_memory_figures_are_read_and_follow_rlimit_as() -> None:
    assert 0 < memory.free_resident_bytes() < math.inf  # MemAvailable is there on Linux
    code = ("from scotch_yoke_sim.runner import memory; b = memory.free_address_space_bytes(); "
            f"print(0 < b < {LIMIT})")
    limited = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                             preexec_fn=_limited(LIMIT))
    assert limited.stdout.strip() == "True", limited.stderr
    if resource.getrlimit(resource.RLIMIT_AS)[0] == resource.RLIM_INFINITY:
        assert memory.free_address_space_bytes() == math.inf


@pytest.mark.slow
def test_a_sweep_under_ulimit_v_sizes_its_batches_and_writes_its_table(tmp_path) -> None:
    values = ", ".join(f"{4 + 0.001 * k:.3f}" for k in range(256))
    f = tmp_path / "big.toml"
    f.write_text(f'[scenario]\nname = "big"\nkind = "closed-loop"\nexpected = "not settled"\n'
                 f'[run]\nduration = 0.2\nfriction_start = 0.1\nrecord_rate_hz = false\n'
                 f'[sweep]\nfield = "params.yoke_mass"\nvalues = [{values}]\n')
    out = tmp_path / "out"
    res = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(f), "--threads", "2", "--out", str(out)],
                         capture_output=True, text=True, timeout=900, preexec_fn=_limited(LIMIT))
    assert "Traceback" not in res.stderr and res.returncode == 0, res.stderr[-2000:]
    assert tables.read_table(out / "big" / "big.parquet").num_rows == 256
