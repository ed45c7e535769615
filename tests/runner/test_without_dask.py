"""Dask is optional (the `dask` extra): without it, a run on Dask is refused with a message naming
the extra (the command exits 2, the API raises an ImportError), and a batched sweep still runs.

"Without it" is made by blocking the import: the command runs in a process whose first import
hook refuses dask and distributed as a missing module would (the blocker is tested too), and the
API's test puts None for them in sys.modules, which makes their import fail the same way."""

from __future__ import annotations

import subprocess
import sys

import pytest

from scotch_yoke_sim.api import run_sweep
from scotch_yoke_sim.runner.distributed import DASK_EXTRA, DaskMissing, run_distributed

BLOCK = """
import sys

class NoDask:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in ("dask", "distributed"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, NoDask())
"""
COMMAND = BLOCK + "from scotch_yoke_sim.cli.main import main\nsys.exit(main())\n"

SWEEP = {"scenario": {"name": "nodask", "kind": "closed-loop"},
         "run": {"duration": 0.4, "friction_start": 0.1, "record_rate_hz": False},
         "controller": {"T_P": 0.1, "T_R": 0.1},
         "sweep": {"field": "params.yoke_mass", "values": [4.5, 5.0]}}
SWEEP_TOML = """
[scenario]
name = "nodask"
kind = "closed-loop"
[run]
duration = 0.4
friction_start = 0.1
[controller]
T_P = 0.1
T_R = 0.1
[sweep]
field = "params.yoke_mass"
values = [4.5, 5.0]
"""


def without_dask(code: str, *args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_the_blocker_makes_dask_missing(tmp_path):
    for module in ("dask", "distributed", "dask.distributed"):
        proc = without_dask(BLOCK + f"import {module}", cwd=tmp_path)
        assert proc.returncode == 1 and "ModuleNotFoundError: No module named" in proc.stderr


@pytest.mark.parametrize("option", [["--workers", "2"], ["--scheduler", "tcp://127.0.0.1:8786"]])
def test_a_run_on_dask_without_dask_exits_2_naming_the_extra(tmp_path, option):
    f = tmp_path / "nodask.toml"
    f.write_text(SWEEP_TOML)
    out = tmp_path / "out"
    proc = without_dask(COMMAND, "run", str(f), *option, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert DASK_EXTRA in proc.stderr and option[0] in proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_the_controller_study_on_dask_without_dask_exits_2_naming_the_extra(tmp_path):
    out = tmp_path / "out"
    proc = without_dask(COMMAND, "controller-study", "--quick", "--workers", "2", "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert DASK_EXTRA in proc.stderr and "Traceback" not in proc.stderr and not out.exists()


def test_a_batched_sweep_runs_without_dask(tmp_path):
    f = tmp_path / "nodask.toml"
    f.write_text(SWEEP_TOML)
    out = tmp_path / "out"
    proc = without_dask(COMMAND, "run", str(f), "--batched", "--threads", "1", "--out", str(out), cwd=tmp_path)
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr  # 1: a variant's verdict (not Dask's doing)
    assert "Traceback" not in proc.stderr
    assert (out / "nodask" / "nodask.parquet").is_file() and (out / "nodask" / "nodask.csv").is_file()


@pytest.fixture
def no_dask(monkeypatch):
    for module in ("dask", "distributed", "dask.distributed"):
        monkeypatch.setitem(sys.modules, module, None)


def test_the_api_raises_an_import_error_naming_the_extra(no_dask, tmp_path):
    with pytest.raises(ImportError, match=r"pip install 'scotch-yoke-sim\[dask\]'") as info:
        run_sweep(SWEEP, workers=2, out=tmp_path / "out")
    assert isinstance(info.value, DaskMissing) and not (tmp_path / "out").exists()
    with pytest.raises(DaskMissing):
        run_sweep(SWEEP, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(DaskMissing):
        run_distributed([], workers=1)


def test_the_api_runs_a_batched_sweep_without_dask(no_dask):
    result = run_sweep(SWEEP, threads=1)
    assert result.table.column("variant").to_pylist() == ["yoke_mass=4.5", "yoke_mass=5.0"]
