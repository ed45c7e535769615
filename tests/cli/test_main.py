"""The scotch-yoke command as a user runs it: exit codes, messages, and nothing half-written."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scotch_yoke_sim.cli.main import main

ROOT = Path(__file__).resolve().parents[2]


def scenario(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


SHORT = '[scenario]\nname = "short"\nkind = "constant-speed"\n[run]\ncases = ["balanced"]\n'


def test_run_writes_a_run_folder_and_prints_the_result(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(scenario(tmp_path, SHORT)), "--out", str(out)]) == 0
    run = out / "balanced"  # one scenario: a folder per case in --out itself
    summary = json.loads((run / "summary.json").read_text())
    assert summary["complete"] is True
    assert summary["figures"]["F21_max_sim"] == pytest.approx(49.348, rel=1e-4)
    assert (run / "run.mcap").stat().st_size > 0 and (run / "run.rrd").stat().st_size > 0
    assert "balanced: finished; held, as expected" in capsys.readouterr().out


def test_bad_scenario_exits_2_naming_file_and_field_and_writes_nothing(tmp_path, capsys):
    bad = scenario(tmp_path, SHORT + "[params]\nyoke_mass = -5\n", "bad.toml")
    out = tmp_path / "out"
    assert main(["run", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "[params]" in err and "yoke_mass = -5" in err and "> 0" in err
    assert not out.exists()


def test_every_file_is_checked_before_anything_runs(tmp_path):
    good, bad = scenario(tmp_path, SHORT, "good.toml"), scenario(tmp_path, "[scenario]\nname = 1\n", "bad.toml")
    out = tmp_path / "out"
    assert main(["run", str(good), str(bad), "--out", str(out)]) == 2
    assert not out.exists()


def test_unwritable_output_exits_2_and_leaves_no_run_folder(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    out = blocker / "out"
    assert main(["run", str(scenario(tmp_path, SHORT)), "--out", str(out)]) == 2
    assert str(blocker) in capsys.readouterr().err
    assert blocker.read_text() == "not a folder" and not out.exists()


def test_view_on_a_headless_machine_says_what_to_do(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert main(["run", str(scenario(tmp_path, SHORT)), "--out", str(out)]) == 0
    capsys.readouterr()
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(out / "balanced")]) == 1
    captured = capsys.readouterr()
    assert "No display" in captured.err and "run.rrd" in captured.err
    assert main(["view", str(tmp_path / "nowhere")]) == 2
    assert main(["view", str(out)]) == 1  # the folder the command printed, holding the one run
    captured = capsys.readouterr()
    assert f"the run in {out / 'balanced'}" in captured.out and "No display" in captured.err


def test_view_of_a_folder_of_several_runs_lists_them(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    two = SHORT.replace('cases = ["balanced"]', 'cases = ["balanced", "unbalanced"]')
    assert two != SHORT
    assert main(["run", str(scenario(tmp_path, two)), "--out", str(out)]) == 0
    capsys.readouterr()
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["view", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{out} holds 2 recorded runs: give one of them:" in err
    assert str(out / "balanced") in err and str(out / "unbalanced") in err


def test_gains_prints_the_papers_numbers(capsys):
    assert main(["gains", "--tp", "1", "--tr", "1"]) == 0
    text = capsys.readouterr().out
    assert "1.7321, 1.8612" in text and "7.1983, 21.4080, 26.8328" in text
    assert main(["gains", "--tp", "0"]) == 2


def test_the_installed_command_runs_as_a_process(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(scenario(tmp_path, SHORT)),
                           "--out", str(tmp_path / "o"), "--no-record"], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "balanced: |F21| joint A, min" in proc.stdout  # one case: its own rows of the table
    assert "unbalanced:" not in proc.stdout and "reduction" not in proc.stdout
    assert not list((tmp_path / "o" / "balanced").glob("run.*"))


def test_top_level_out_option_reaches_the_study(tmp_path):
    (tmp_path / "short.toml").write_text(SHORT)
    study = tmp_path / "study.toml"
    study.write_text('[study]\nname = "tiny"\nscenarios = ["short.toml"]\n')
    out = tmp_path / "chosen"
    assert main(["--out", str(out), "--no-record", "study", str(study)]) == 0
    assert (out / "short" / "balanced" / "summary.json").is_file()
    assert not list((out / "short" / "balanced").glob("run.*"))


def test_ctrl_c_stops_the_command_with_130_and_keeps_readable_recordings(tmp_path):
    from support import read_mcap

    long = tmp_path / "long.toml"
    long.write_text('[scenario]\nname = "long"\nkind = "closed-loop"\n[run]\nduration = 60.0\n')
    second = tmp_path / "second.toml"
    second.write_text(SHORT.replace('"short"', '"second"'))
    out = tmp_path / "o"
    # a shell that starts jobs in the background (as CI may) ignores SIGINT in them, and Python
    # keeps an ignored SIGINT ignored: give the child the default disposition, as a terminal does
    proc = subprocess.Popen([sys.executable, "-m", "scotch_yoke_sim", "run", str(long), str(second), "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    run_dir = out / "long" / "long"
    part = run_dir / "run.mcap.part"

    def size():
        try:
            return part.stat().st_size
        except FileNotFoundError:
            return -1

    deadline = time.time() + 180
    while size() <= 0 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    opened = size()
    while size() <= opened and time.time() < deadline and proc.poll() is None:  # samples recorded: the loop runs
        time.sleep(0.02)
    assert proc.poll() is None and size() > opened, "the run did not get under way"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reason"].startswith("interrupted (Ctrl-C)")
    mcap = read_mcap(run_dir / "run.mcap")
    assert mcap["metadata"]["run_status"]["complete"] == "false"
    assert 0 < len(mcap["messages"]["/joint_states"]) < 60 * 200
    assert (run_dir / "run.rrd").is_file() and not list(run_dir.glob("*.part"))
    assert not (out / "second").exists()  # the command stopped: nothing after the interrupted run


def test_the_same_file_twice_is_refused_before_anything_is_written_or_printed(tmp_path, capsys):
    s = scenario(tmp_path, SHORT)
    out = tmp_path / "out"
    assert main(["run", str(s), str(s), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert f"{s}: [scenario] name = 'short': the file is given twice" in captured.err
    assert "writing to" not in captured.out and not out.exists()


def test_two_files_with_the_same_scenario_name_are_refused(tmp_path, capsys):
    a, b = scenario(tmp_path, SHORT, "a.toml"), scenario(tmp_path, SHORT, "b.toml")
    out = tmp_path / "out"
    assert main(["run", str(a), str(b), "--out", str(out)]) == 2
    assert f"{b}: [scenario] name = 'short': the file has the name of {a}" in capsys.readouterr().err
    assert not out.exists()


def test_a_sweep_beyond_the_command_limit_points_to_the_batched_path(tmp_path, capsys):
    values = ", ".join(str(0.1 + i * 1e-4) for i in range(1001))
    big = scenario(tmp_path, '[scenario]\nname = "big"\nkind = "closed-loop"\n'
                             f'[sweep]\nfield = "controller.T_P"\nvalues = [{values}]\n', "big.toml")
    out = tmp_path / "out"
    assert main(["run", str(big), "--one-by-one", "--out", str(out), "--no-record"]) == 2
    captured = capsys.readouterr()
    assert "1001 runs one by one" in captured.err and "batched sweep path" in captured.err
    assert "writing to" not in captured.out and not out.exists()


def test_a_study_is_checked_as_a_whole_before_anything_runs(tmp_path, capsys):
    (tmp_path / "short.toml").write_text(SHORT)
    study = tmp_path / "study.toml"
    study.write_text('[study]\nname = "twice"\nscenarios = ["short.toml", "short.toml"]\n')
    out = tmp_path / "o"
    assert main(["study", str(study), "--out", str(out)]) == 2
    assert "given twice" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("body, message", [
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nduration = 1e9\n', "[run] duration = 1000000000.0 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[numerics]\ntimestep = 1e-9\n', "[numerics] timestep = 1e-09 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[params]\ncrank_mass = 1e-30\n', "crank_mass = 1e-30 is not allowed"),
    ('[scenario]\nname = "x"\nkind = "constant-speed"\n[params]\ncrank_length = 1e-6\n', "the MuJoCo model does not compile with crank_length = 1e-06"),
    ('[scenario]\nname = "\\u200f"\nkind = "closed-loop"\n', "[scenario] name = '\\u200f' is not allowed"),
    ('[scenario]\nname = "x"\nkind = "closed-loop"\n[run]\nduration = 1e5\n', "records about 22 GB"),
])
def test_the_process_exits_2_with_the_message_and_no_traceback_and_creates_nothing(tmp_path, body, message):
    bad = scenario(tmp_path, body, "BAD.toml")
    out = tmp_path / "DIR"
    proc = subprocess.run([sys.executable, "-m", "scotch_yoke_sim", "run", str(bad), "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and str(bad) in proc.stderr
    assert "Traceback" not in proc.stderr and "writing to" not in proc.stdout
    assert not out.exists() and not (tmp_path / "MUJOCO_LOG.TXT").exists()


HEAVY = ("mujoco", "rerun", "matplotlib", "pyarrow", "dask", "distributed")


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["list"], ["list", "--json"], ["show", "paper_closed_loop"],
                                  ["show", "paper_constant_speed", "--json"], ["gains"]])
def test_light_commands_import_nothing_heavy(argv):
    """The command registry imports only the command given; these need no MuJoCo, Rerun,
    matplotlib, pyarrow or Dask (a fresh process, as a user starts it)."""
    code = ("import sys, contextlib, io\nfrom scotch_yoke_sim.cli.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        code = main(sys.argv[1:])\n    except SystemExit as e:\n        code = e.code\n"
            f"print(code, sorted(m for m in {HEAVY!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[-1] == "[]" and proc.stdout.split()[0] in ("0", "None"), proc.stdout


def test_a_command_runs_only_after_the_registry_imports_its_module():
    import importlib

    from scotch_yoke_sim.cli.main import _commands, _module

    commands = _commands()
    assert len({c.name for c in commands}) == len(commands)
    for c in commands:  # every registered module has the run the registry calls, and options
        m = _module(c)
        assert callable(m.run), c.name
        if c.study is None:
            assert callable(c.options or m.add_arguments), c.name
        else:  # and a study's module the plan the study command calls, and its options
            study = importlib.import_module(c.study.module)
            module, _, function = (c.study.options or c.study.module).partition(":")
            assert callable(getattr(importlib.import_module(module), function or "add_arguments")), c.name
            assert callable(study.plan), c.name
