"""MuJoCo's warnings land in the file log_to names, never in MUJOCO_LOG.TXT of the current folder."""

import re

import mujoco
import numpy as np
import pytest

from scotch_yoke_sim.sim.mujoco_log import log_to

SLIDER = "<mujoco><worldbody><body><joint type='slide'/><geom size='.1'/></body></worldbody></mujoco>"


def unstable_step() -> None:
    """One mj_step from a NaN velocity: MuJoCo warns 'Nan, Inf or huge value in QVEL'."""
    m = mujoco.MjModel.from_xml_string(SLIDER)
    d = mujoco.MjData(m)
    d.qvel[0] = np.nan
    mujoco.mj_step(m, d)


def test_a_real_warning_lands_in_the_file_with_a_timestamp_and_not_in_cwd(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    run = tmp_path / "run"
    run.mkdir()
    log = run / "mujoco.log"
    log.write_text("earlier line\n")
    before = mujoco.MjLogConfig.get()
    with log_to(log):
        unstable_step()
        unstable_step()
    text = log.read_text()
    assert text.startswith("earlier line\n")  # appended
    assert len(re.findall(r"WARNING \w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4}: Nan, Inf or huge value in QVEL", text)) == 2
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "Nan, Inf" not in capfd.readouterr().out  # not on the console either
    after = mujoco.MjLogConfig.get()
    assert (after.logfile, after.logto_file, after.logto_console) == (before.logfile, before.logto_file, before.logto_console)


def test_without_it_mujoco_writes_its_log_into_the_current_folder(tmp_path, monkeypatch):
    """The control experiment: this is what log_to prevents (MuJoCo 4's default handler, which
    the test session otherwise turns off: conftest.py)."""
    monkeypatch.chdir(tmp_path)
    previous, default = mujoco.MjLogConfig.get(), mujoco.MjLogConfig.get()
    default.logfile, default.logto_file = "MUJOCO_LOG.TXT", True
    default.set()
    try:
        unstable_step()
    finally:
        previous.set()
    assert "Nan, Inf or huge value in QVEL" in (tmp_path / "MUJOCO_LOG.TXT").read_text()


def test_the_previous_configuration_comes_back_after_an_exception(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = mujoco.MjLogConfig.get().logfile
    with pytest.raises(RuntimeError):
        with log_to(tmp_path / "a.log"):
            raise RuntimeError("run failed")
    assert mujoco.MjLogConfig.get().logfile == before


def test_a_path_mujoco_would_truncate_is_refused(tmp_path):
    with pytest.raises(ValueError, match="longer than it keeps"):
        with log_to(tmp_path / ("x" * 1100)):
            pass


def test_outside_runs_the_command_writes_no_log_file_at_all(tmp_path, monkeypatch, capfd):
    from scotch_yoke_sim.sim.mujoco_log import nowhere_but_console

    monkeypatch.chdir(tmp_path)
    with nowhere_but_console():
        unstable_step()
        inner = tmp_path / "run.log"
        with log_to(inner):  # a run inside the command still gets its own file
            unstable_step()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    printed = capfd.readouterr()
    assert "QVEL" in printed.out + printed.err and "QVEL" in inner.read_text()
