"""`scotch-yoke tolerance-study` as a process: its tables, plots and report.md in --out and nowhere
else, exit 2 on bad input with nothing written."""

import math

import pytest
from tiny_study import scotch_yoke

from scotch_yoke_sim.reports import sweep_table as tables

ONLY_TWO = [f"--tolerance={f}=off" for f in ("block_mass", "crank_length", "seat_gap_upper", "seat_gap_lower",
                                              "spring_factor_upper_right", "spring_factor_lower_left",
                                              "spring_factor_lower_right")]  # left: yoke_mass, spring_factor_upper_left


def study(*args, cwd, timeout=300):
    return scotch_yoke("tolerance-study", *args, cwd=cwd, timeout=timeout)


def test_a_small_study_writes_tables_plots_and_report_into_out_only(tmp_path):
    here, out = tmp_path / "here", tmp_path / "out"
    here.mkdir()
    proc = study("--samples", "4", "--seed", "3", *ONLY_TWO, "--tolerance", 'yoke_mass={distribution="normal", rel_std=0.02}',
                 "--out", str(out), cwd=here)
    assert proc.returncode == 0, proc.stderr
    assert list(here.iterdir()) == []
    names = {p.name for p in out.iterdir()}
    assert {"tolerance.parquet", "tolerance.csv", "tolerance_sensitivity.parquet", "tolerance_sensitivity.csv",
            "tolerance-histograms.png", "tolerance-sensitivity.png", "tolerance-params.yoke_mass.png",
            "report.md"} <= names and all(n.endswith((".png", ".csv", ".parquet", ".md")) for n in names)
    samples = tables.read_table(out / "tolerance.parquet")
    assert samples.num_rows == 4 and tables.units(samples)["params.yoke_mass"] == "kg"
    assert tables.units(samples)["M03_max_sim"] == "N m" and set(samples["verdict"].to_pylist()) == {"ok"}
    sens = tables.read_table(out / "tolerance_sensitivity.csv").to_pylist()
    assert [r["variant"] for r in sens] == ["params.yoke_mass", "params.spring_factor_upper_left"]  # costliest first
    assert sens[0]["sigma"] == pytest.approx(0.1)  # rel_std 0.02 of 5 kg
    closed = 0.5 * 0.1**2 * 0.1 * (10 * math.pi) ** 2  # 0.5 l^2 sigma w^2 with the springs fixed
    assert abs(sens[0]["torque_amplitude_cost"] - closed) <= 1e-3 * closed
    report = (out / "report.md").read_text()
    assert report.startswith("# Tolerance study") and "| P50 | P95 | P99 |" in report
    assert "normal, std 0.1 kg" in report and "45 of 45 figures" in report  # (1 + 4 + 2 x 2) runs x 5 outputs
    assert "P95" in proc.stdout and "costliest tolerance" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--samples", "0"], "--samples: tolerance-study: [sweep] samples = 0 is not allowed"),
    (["--set", "params.crank_mass=0"], "with --set params.crank_mass=0: [params]: crank_mass = 0 is not allowed"),
    (["--param", "yoke_mass=6"], "--param is not an option any more: change a value with --set TABLE.KEY=VALUE"),
    (["--seed", "-1"], "--seed: tolerance-study: [sweep] seed = -1 is not allowed"),
    (["--tolerance", "yoke_mass"], "--tolerance 'yoke_mass' is not allowed: must be FIELD=DIST"),
    (["--tolerance", 'yoke_mass={distribution="weird"}'], "distribution = 'weird' is not allowed: must be one of normal"),
    (["--tolerance", "yoke_mass=0.02"], "--tolerance: tolerance-study: [sweep] random.\"params.yoke_mass\" distribution = 0.02"),
    (["--tolerance", "friction=off"], "params.friction is not drawn"),
    (["--tolerance", 'yoke_mass={distribution="normal", mean=-5.0, std=0.1}'], "yoke_mass = "),
    (["--tolerance", 'mode={distribution="normal", std=1.0}'], "'params.mode' is not allowed"),
    (["--scale", "-1"], "--scale: scale = -1.0 is not allowed: must be a finite number >= 0"),
    (["--cycles", "1"], "--cycles 1 is not allowed"),
    (["paper_closed_loop"], "must be a constant-speed scenario"),
])
def test_bad_input_exits_2_naming_the_option_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    proc = study(*args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert message in proc.stderr
    assert sorted(tmp_path.iterdir()) == []
