"""`scotch-yoke report`: a finished folder's reports back byte for byte, figures from run.mcap."""

import shutil

from scotch_yoke_sim.cli.main import main


def test_report_on_a_finished_study_reproduces_its_report_md_byte_for_byte(tiny_study, tmp_path):
    out, _ = tiny_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    reports = sorted(copy.rglob("report.md"))
    assert [p.relative_to(copy).as_posix() for p in reports] == ["loop/report.md", "report.md", "subset/report.md"]
    before = {p: p.read_bytes() for p in reports}
    pngs = sorted(copy.rglob("*.png"))
    for p in pngs:
        p.unlink()
    assert main(["report", str(copy)]) == 0
    for p, data in before.items():
        assert p.read_bytes() == data, p
    assert sorted(copy.rglob("*.png")) == pngs  # every figure redrawn from the runs' run.mcap


def test_report_on_a_run_folder_renders_its_scenario(tiny_study, tmp_path, capsys):
    out, _ = tiny_study
    copy = tmp_path / "copy"
    shutil.copytree(out / "loop", copy)
    before = (copy / "report.md").read_bytes()
    (copy / "report.md").unlink()
    assert main(["report", str(copy / "loop"), "--no-figures"]) == 0
    assert (copy / "report.md").read_bytes() == before
    assert main(["report", str(tmp_path), "--no-figures"]) == 0  # a folder above scenario folders: each of them
    assert (copy / "report.md").read_bytes() == before
    capsys.readouterr()
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty")]) == 2
    assert "not a finished run" in capsys.readouterr().err


def test_a_subset_of_constant_speed_cases_gets_its_report_and_figures(tiny_study):
    out, _ = tiny_study
    sub = out / "subset"
    names = {p.name for p in sub.iterdir()}
    assert {"report.md", "report.html", "fig2_7_input_torque.png", "fig3_spring_displacement.png",
            "fig6_reactions.png", "prismatic_reactions.png"} <= names
    md = (sub / "report.md").read_text()
    assert "unbalanced: input torque amplitude (Fig. 2)" in md and "balanced: \\|F01\\| joint O, max" in md
    assert "reduction" not in md  # needs the balanced + friction case, which did not run
    assert "![fig6 reactions](fig6_reactions.png)" in md
    assert "The mechanism is the paper's example (eq. 23)." in md  # no parameter table repeating the paper's
    assert "| run | cases | unbalanced, balanced |" in md  # the settings, in full
    assert "| unbalanced | held | held | yes | yes |" in md


def test_report_html_is_self_contained(tiny_study):
    out, _ = tiny_study
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(list(out.rglob("*.png")))
    assert 'src="' not in page.replace('src="data:', "")


def test_report_on_a_sweep_folder_redraws_its_plots_and_rewrites_its_report_byte_for_byte(shipped_sweep, tmp_path):
    """A finished sweep's folder, the folder its command printed, or --no-figures: the same
    report.md and report.html again, from its table and sweep.json alone."""
    out, _, _ = shipped_sweep
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    sweep = copy / "spring_mismatch"
    before = {name: (sweep / name).read_bytes() for name in ("report.md", "report.html")}
    pngs = sorted(sweep.glob("*.png"))
    for p in pngs + [sweep / "report.md", sweep / "report.html"]:
        p.unlink()
    assert main(["report", str(sweep)]) == 0
    assert sorted(sweep.glob("*.png")) == pngs  # every plot drawn again from the table
    assert {name: (sweep / name).read_bytes() for name in before} == before
    assert main(["report", str(copy), "--no-figures"]) == 0  # the folder the run printed: its sweeps
    assert (sweep / "report.md").read_bytes() == before["report.md"]


def test_report_on_a_sweep_folder_with_a_broken_index_exits_2_writing_nothing(shipped_sweep, tmp_path, capsys):
    out, _, _ = shipped_sweep
    copy = tmp_path / "copy"
    shutil.copytree(out / "spring_mismatch", copy)
    for broken in ("{", '{"table": "spring_mismatch.parquet", "extra": []}'):
        (copy / "sweep.json").write_text(broken)
        (copy / "report.md").unlink(missing_ok=True)
        listing = {p.name: p.stat().st_mtime_ns for p in copy.iterdir()}
        assert main(["report", str(copy)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "sweep" in err[0], err
        assert {p.name: p.stat().st_mtime_ns for p in copy.iterdir()} == listing  # nothing written
