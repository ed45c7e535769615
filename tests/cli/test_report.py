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
