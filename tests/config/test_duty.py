"""The duty cycle: its motion, its time-weighted means and its quasi-static operating points,
against direct integration; its file and table refused with the field named."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from scotch_yoke_sim.config import duty
from scotch_yoke_sim.config.tables import ScenarioError

W1, W2 = 8 * math.pi, 12 * math.pi
PROFILE = [[0, W1], [3, W1], [3.5, W2], [6, W2], [6, 10 * math.pi], [7, 10 * math.pi]]  # a ramp and a step


def dense(d: duty.Duty, n: int = 700_001) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, d.duration, n)
    return t, d.speed(t)


def integral(f, pts=PROFILE, n: int = 100_001) -> float:
    """int f(w(t)) dt, segment by segment from the points themselves (a step: no time)."""
    total = 0.0
    for (t0, a), (t1, b) in zip(pts, pts[1:]):
        if t1 > t0:
            t = np.linspace(t0, t1, n)
            total += np.trapezoid(f(a + (b - a) * (t - t0) / (t1 - t0)), t)
    return total


def test_the_angle_is_the_integral_of_the_speed_and_the_acceleration_its_slope():
    d = duty.points(PROFILE)
    t, w = dense(d)
    phi = d.angle(t)
    assert phi[0] == 0.0
    assert phi[-1] == pytest.approx(integral(lambda w: w), rel=1e-12)
    mid = (t[1:] + t[:-1]) / 2
    assert np.allclose(np.diff(phi) / np.diff(t), d.speed(mid), rtol=1e-6)
    assert d.acceleration(3.25) == pytest.approx((W2 - W1) / 0.5)
    assert d.acceleration(1.0) == 0.0 and d.acceleration(8.0) == 0.0
    assert d.speed(8.0) == 10 * math.pi and d.speed(-1.0) == W1  # after the end, before the start
    assert d.angle(8.0) == pytest.approx(d.angle(7.0) + 10 * math.pi)
    assert d.revolutions() == pytest.approx(phi[-1] / (2 * math.pi))


def test_the_mean_square_speed_and_the_operating_points_agree_with_the_integral():
    d = duty.points(PROFILE)
    assert d.mean_square_speed() == pytest.approx(integral(lambda w: w * w) / d.duration, rel=1e-9)
    pts = d.operating_points()
    assert len(pts) == 1 + 3 + 1 + 1  # hold, ramp at three nodes, hold, hold; the step adds none
    assert sum(p.seconds for p in pts) == pytest.approx(d.duration, rel=1e-15)
    # Gauss-Legendre is exact for (k - m3 w^2)^2 over a linear ramp: degree 4 in time
    k, m3 = 5000.0, 5.0
    quasi = sum(p.seconds * (k - m3 * p.speed**2) ** 2 for p in pts) / d.duration
    assert quasi == pytest.approx(integral(lambda w: (k - m3 * w * w) ** 2) / d.duration, rel=1e-9)
    assert sum(p.revolutions for p in pts) == pytest.approx(d.revolutions(), rel=1e-12)


def test_a_file_of_points_reads_like_the_table(tmp_path: Path):
    f = tmp_path / "duty.csv"
    f.write_text("# a duty\nt_s, w_rad_s\n" + "\n".join(f"{t}, {w!r}" for t, w in PROFILE) + "\n", encoding="utf-8")
    assert duty.from_table({"file": "duty.csv"}, "study.toml", tmp_path) == duty.from_table({"points": PROFILE}, "x")


@pytest.mark.parametrize("table, words", [
    ({}, "either points"),
    ({"points": PROFILE, "file": "x.csv"}, "not both"),
    ({"points": [[0, 10.0]]}, "1 point(s)"),
    ({"points": [[1, 10.0], [2, 10.0]]}, "first point's time must be 0"),
    ({"points": [[0, 10.0], [2, 10.0], [1, 10.0]]}, "points[2]"),
    ({"points": [[0, 10.0], [0, 20.0], [1, 20.0]]}, "points[1]"),
    ({"points": [[0, 10.0], [1, 10.0], [1, 20.0], [1, 30.0]]}, "three are not allowed"),
    ({"points": [[0, 10.0], [1, -10.0]]}, "turns one way"),
    ({"points": [[0, 10.0], [1, float("nan")]]}, "finite numbers"),
    ({"points": [[0, 10.0], [1, True]]}, "finite numbers"),
    ({"points": [[0, 10.0], [1, 2, 3]]}, "pair"),
    ({"points": "0,10"}, "list of [t, w] pairs"),
    ({"file": 3}, "path of a CSV"),
    ({"file": "missing.csv"}, "no such duty file"),
    ({"points": PROFILE, "speed": 3}, "speed"),
])
def test_bad_tables_are_refused_naming_the_file_table_and_field(tmp_path: Path, table, words):
    with pytest.raises(ScenarioError) as err:
        duty.from_table(table, "study.toml", tmp_path)
    assert "study.toml" in str(err.value) and words in str(err.value)


def test_a_bad_line_of_a_file_is_named(tmp_path: Path):
    f = tmp_path / "duty.csv"
    f.write_text("t, w\n0, 10\n1, ten\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="line 3"):
        duty.read_file(f)
    f.write_text("0, 10, 3\n1, 10, 3\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="line 1.*two"):
        duty.read_file(f)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.01, 10.0), st.floats(1.0, 400.0)), min_size=1, max_size=8))
def test_any_valid_profile_keeps_its_means_consistent(segments):
    pts, t = [[0.0, segments[0][1]]], 0.0
    for dt, w in segments:
        t += dt
        pts.append([t, w])
    d = duty.points(pts)
    lo, hi = d.speed_range
    assert lo**2 * (1 - 1e-12) <= d.mean_square_speed() <= hi**2 * (1 + 1e-12)
    assert sum(p.seconds for p in d.operating_points()) == pytest.approx(d.duration, rel=1e-12)
    assert sum(p.seconds * p.speed**2 for p in d.operating_points()) / d.duration == pytest.approx(
        d.mean_square_speed(), rel=1e-9)


RAMP_ONLY = [[0, 8 * math.pi], [1, 12.5 * math.pi], [2, 8 * math.pi]]  # up and down, no hold at the top


def test_a_duty_without_a_hold_at_its_top_runs_its_extremes_at_zero_time():
    d = duty.points(RAMP_ONLY)
    pts = d.operating_points()
    assert sorted((p.speed, p.seconds) for p in pts if p.seconds == 0.0) == [(8 * math.pi, 0.0), (12.5 * math.pi, 0.0)]
    assert max(p.speed for p in pts) == 12.5 * math.pi  # exactly: the top speed, not the highest Gauss node
    assert max(p.speed for p in pts if p.seconds > 0) < 12.0 * math.pi
    assert sum(p.seconds for p in pts) == pytest.approx(d.duration, rel=1e-15)  # the extremes weigh nothing
    assert sum(p.revolutions for p in pts) == pytest.approx(d.revolutions(), rel=1e-12)
    assert [p for p in duty.points(PROFILE).operating_points() if p.seconds == 0.0] == []  # every extreme held
    assert duty.points(PROFILE).steps() == (3,) and d.steps() == ()


def test_a_ramp_cut_at_a_kink_integrates_it_exactly():
    """|k - m3 w^2| (the slot's sliding work per revolution, over pi l^2) has a kink at sqrt(k / m3)
    inside the ramp 8 pi -> 12 pi: three Gauss points over the whole ramp miss its time integral by
    more than 1e-3; cut there, each piece is a polynomial of degree 2 and the rule is exact."""
    k, m3 = 4934.8, 5.0
    wk = math.sqrt(k / m3)
    d = duty.points([[0, W1], [0.5, W2]])
    G = lambda w: k * w - m3 * w**3 / 3  # noqa: E731  (an antiderivative of k - m3 w^2)
    exact = 0.5 / (W2 - W1) * ((G(wk) - G(W1)) - (G(W2) - G(wk)))
    f = lambda ops: math.fsum(p.seconds * abs(k - m3 * p.speed**2) for p in ops)  # noqa: E731
    assert abs(f(d.operating_points()) / exact - 1) > 1e-3
    assert f(d.operating_points(lambda lo, hi: [lo, wk, hi])) == pytest.approx(exact, rel=1e-12)


def test_a_ramp_is_halved_near_an_onset_until_its_integral_converges():
    """An onset, max(w - c, 0)^1.5 (the regenerated energy's shape where it starts): cut at c and
    halved by `pieces`, the 3-point rule meets the exact (W2 - c)^2.5 / 2.5 within 1e-4 (the bound
    size-motor's duty figures are held to; 1.5e-5 measured) and ten times better than cut at c alone; a smooth figure beside it
    stays exact."""
    c = 30.0
    f = lambda w: np.array([max(w - c, 0.0) ** 1.5, w**2])  # noqa: E731
    edges = duty.pieces(W1, W2, [c], f)
    assert edges[0] == W1 and edges[-1] == W2 and c in edges and len(edges) > 3 and edges == sorted(edges)
    exact = (W2 - c) ** 2.5 / 2.5
    total = sum(duty.gauss(f, u, v) for u, v in zip(edges, edges[1:]))
    once = duty.gauss(f, W1, c) + duty.gauss(f, c, W2)
    assert total[0] == pytest.approx(exact, rel=1e-4) and abs(total[0] - exact) < abs(once[0] - exact) / 10
    assert total[1] == pytest.approx((W2**3 - W1**3) / 3, rel=1e-13)
