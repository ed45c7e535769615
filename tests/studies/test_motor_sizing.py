"""studies.motor_sizing: a duty's figures from its operating points, against closed forms and
first principles: the RMS-optimal k = m3 E_t[w^2] of a two-speed duty found by simulation, the
balanced crank bearing's constant 197.39 N, L10 ratios, the rotor's inertia in the peak; a ramp
without a hold sized at its top speed, a step refused, and the shipped duty's figures against
their exact duty integrals computed here."""

import functools
import math

import numpy as np
import pytest
from scipy import integrate, optimize

from scotch_yoke_sim.config import duty as duties
from scotch_yoke_sim.config.duty import OperatingPoint
from scotch_yoke_sim.model import drive_loads
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.resources import CATALOGUES_DIR, DRIVES_DIR, shipped_file
from scotch_yoke_sim.runner.sweep import run_batch
from scotch_yoke_sim.config import catalogue
from scotch_yoke_sim.sizing.bearings import life_ratio
from scotch_yoke_sim.sizing.motor import Motor
from scotch_yoke_sim.studies import motor_sizing as sizing, spring_design as design

P = Params()
W0 = P.design_speed
CATALOGUE = catalogue.read(shipped_file(CATALOGUES_DIR, "example_catalogue.toml"))


def test_the_rms_optimal_k_of_a_two_speed_duty_minimises_the_simulated_rms_torque():
    """Without friction the residual torque's mean square over the duty is a parabola in k with its
    vertex at m3 E_t[w^2]; three simulated stiffnesses around it find the vertex within 1e-3."""
    duty = duties.two_speed(0.8 * W0, 2.0, 1.2 * W0, 3.0)
    k_rms = sizing.rms_optimal_stiffness(P, duty)
    assert k_rms == pytest.approx(P.yoke_mass * (2 * (0.8 * W0) ** 2 + 3 * (1.2 * W0) ** 2) / 5, rel=1e-14)
    ks = {f"k{i}": k_rms * f for i, f in enumerate((0.9, 1.0, 1.1))}
    points = duty.operating_points()
    assert [(op.speed, op.seconds) for op in points] == [(0.8 * W0, 2.0), (1.2 * W0, 3.0)]
    cases = {name: ("balanced", None) for name in ks}
    variants = design.speed_variants(P, ks, [op.speed for op in points], cases, cycles=2)
    rows = run_batch([(name, s) for name, _, s in variants])
    rms = {}
    for name in ks:
        figs = [(op, {k.split(".", 1)[1]: v for k, v in row.figures.items() if k.startswith("balanced.")})
                for (_, (mech, w), _), row in zip(variants, rows) if mech == name
                for op in points if op.speed == w]
        rms[name] = sizing.combine(figs)["input_torque_rms"]
    k = np.array(list(ks.values()))
    a, b, _ = np.polyfit(k, np.array(list(rms.values())) ** 2, 2)
    assert -b / (2 * a) == pytest.approx(k_rms, rel=1e-3)
    assert rms["k1"] < min(rms["k0"], rms["k2"])


def test_one_hold_gives_the_points_figures_and_weights_follow_time_and_revolutions():
    a = {"input_torque_rms": 3.0, "input_torque_peak": 5.0, "power_mean": 10.0, "power_peak": 20.0, "power_min": -4.0,
         "energy_per_rev": 2.0, "regenerated_energy_per_rev": -1.0, "shaking_force_max": 100.0,
         "shaking_moment_max": 5.0, "slot_sliding_work_per_rev": 1.0, "rail_sliding_work_per_rev": 0.5,
         "bearing_O_load_ball": 200.0, "bearing_O_load_roller": 200.0, "bearing_A_load_ball": 50.0,
         "bearing_A_load_roller": 50.0}
    one = sizing.combine([(OperatingPoint(10.0, 2.0), a)])
    assert one["input_torque_rms"] == 3.0 and one["energy_per_cycle"] == pytest.approx(2.0 * 20.0 / (2 * math.pi))
    b = a | {"input_torque_rms": 4.0, "bearing_O_load_ball": 400.0}
    two = sizing.combine([(OperatingPoint(10.0, 1.0), a), (OperatingPoint(30.0, 1.0), b)])
    assert two["input_torque_rms"] == pytest.approx(math.sqrt((9 + 16) / 2))  # by time
    assert two["bearing_O_load_ball"] == pytest.approx(((1 * 200.0**3 + 3 * 400.0**3) / 4) ** (1 / 3))  # by revolutions


@pytest.fixture(scope="module")
def at_w0():
    """size-motor at the paper's constant 10 pi rad/s (one hold), the shipped catalogue."""
    study = sizing.plan(P, duties.points([[0.0, W0], [1.0, W0]]), CATALOGUE)
    return study, {r.name: r for r in sizing.results(study, sizing.simulate(study))}


def test_at_the_design_speed_the_balanced_crank_bearing_carries_a_constant_197_39_n(at_w0):
    study, res = at_w0
    assert res["eq14"].stiffness == res["k*"].stiffness == pytest.approx(res["k_rms"].stiffness, rel=1e-14)
    for kind in ("ball", "roller"):
        assert res["eq14"].simulated[f"bearing_O_load_{kind}"] == pytest.approx(197.39, rel=1e-3)  # the paper's |F01|
        assert res["eq14"].simulated[f"bearing_A_load_{kind}"] == pytest.approx(49.35, rel=1e-3)  # the paper's |F21|
    for r in res.values():
        assert r.off() == [], (r.name, {k: (r.simulated[k], r.closed_form[k]) for k in r.off()})
    for j in ("O", "A"):  # L10 of balanced over unbalanced, from the closed-form reaction curves
        for (joint, name), (rev, _) in res["eq14"].lives.items():
            if joint != j:
                continue
            kind = next(b.type for b in CATALOGUE.bearings if b.name == name)
            closed = life_ratio(res["eq14"].closed_form[f"bearing_{j}_load_{kind}"],
                                res["unbalanced"].closed_form[f"bearing_{j}_load_{kind}"], kind)
            assert rev / res["unbalanced"].lives[(j, name)][0] == pytest.approx(closed, rel=3e-3)
            assert closed > 1.0
    # unbalanced: its inertial torque's RMS 0.5 l^2 m3 w^2 / sqrt 2 plus the friction's share
    assert res["unbalanced"].simulated["input_torque_rms"] > 0.5 * 0.1**2 * 5.0 * W0**2 / math.sqrt(2)
    assert study.acceleration_peak == 0.0


def test_the_shaking_force_is_the_same_with_and_without_springs(at_w0):
    _, res = at_w0
    top = res["unbalanced"].simulated["shaking_force_max"]
    m1r, l = P.crank_mass * P.r_S1, P.crank_length
    assert top == pytest.approx((m1r + (P.block_mass + P.yoke_mass) * l) * W0**2, rel=1e-3)
    assert all(r.simulated["shaking_force_max"] == pytest.approx(top, rel=1e-3) for r in res.values())


def test_a_heavier_rotor_raises_the_peak_by_the_ramps_acceleration_times_its_inertia():
    duty = duties.points([[0.0, 0.8 * W0], [1.0, 0.8 * W0], [1.5, 1.2 * W0], [3.0, 1.2 * W0]])
    study = sizing.plan(P, duty, CATALOGUE)
    assert study.acceleration_peak == pytest.approx(0.4 * W0 / 0.5)
    light = Motor("light", 10.0, 30.0, 50.0, 60.0, 0.0, 1.0, 1.0)
    heavy = Motor("heavy", 10.0, 30.0, 50.0, 60.0, 1e-3, 1.0, 1.0, gear_ratio=3.0)
    figs = {"input_torque_rms": 5.0, "input_torque_peak": 8.0, "power_mean": 1.0, "crank_speed_peak": 38.0}
    d = sizing.motor_load(study, figs, heavy).torque_peak - sizing.motor_load(study, figs, light).torque_peak
    assert d == pytest.approx(study.acceleration_peak * 9e-3)  # a J_r N^2
    assert sizing.motor_load(study, figs, light).torque_peak == pytest.approx(8.0 + study.acceleration_peak * 0.065)


def test_imperfect_springs_are_refused():
    with pytest.raises(design.DesignError, match="spring_factor_"):
        sizing.plan(P.replace(spring_factor_upper_left=1.1), duties.points([[0, W0], [1, W0]]), CATALOGUE)


TOP = 12.5 * math.pi
RAMP_ONLY = [[0, 8 * math.pi], [1, TOP], [2, 8 * math.pi]]  # up and down, no hold at its top
SPEED_LIMITED = """[[motor]]
name = "SV-385"
rated_torque = 50.0
peak_torque = 150.0
rated_speed = 385.0
max_speed = 385.0
rotor_inertia = 0.0
torque_constant = 1.0
winding_resistance = 1.0
gear_ratio = 10.0
"""
"""One motor, 10:1, ample torque; its max_speed 385 rad/s lies between 10 x the ramp's highest
Gauss node (376.8 rad/s) and 10 x its top speed (392.7 rad/s)."""


@pytest.fixture(scope="module")
def ramp_only(tmp_path_factory):
    path = tmp_path_factory.mktemp("catalogue") / "speed_limited.toml"
    path.write_text(SPEED_LIMITED, encoding="utf-8")
    study = sizing.plan(P, duties.points(RAMP_ONLY), catalogue.read(path))
    return study, {r.name: r for r in sizing.results(study, sizing.simulate(study))}


def test_a_ramp_without_a_hold_at_its_top_is_sized_at_its_top_speed(ramp_only):
    """8 pi -> 12.5 pi -> 8 pi rad/s: the motor's speed is 10 x 12.5 pi exactly, so the 385 rad/s
    motor is 'speed exceeded' with every spring set; the peaks are the closed forms' at the top
    speed within the simulation's tolerance (per point 2.2e-4 measured; 1e-3 = REL_TOL)."""
    study, res = ramp_only
    for r in res.values():
        (v,) = r.verdicts
        assert v.speed_peak == 10 * TOP, r.name
        assert v.text.startswith("speed exceeded: 392.7 rad/s at the motor > max_speed 385 rad/s"), (r.name, v.text)
        assert r.simulated["crank_speed_peak"] == pytest.approx(TOP, rel=1e-6)  # a run at the top speed
        top = drive_loads.revolution(design.mechanism(P, r.stiffness), TOP, friction=True)
        for key in ("input_torque_peak", "power_peak", "power_min", "shaking_force_max"):
            assert r.simulated[key] == pytest.approx(top[key], rel=sizing.REL_TOL), (r.name, key)
            assert r.closed_form[key] == top[key], (r.name, key)
        assert r.off() == [], (r.name, {k: (r.simulated[k], r.closed_form[k]) for k in r.off()})
    assert study.speed_peak == TOP


def test_a_step_is_refused_for_the_peak_torque_check_naming_the_point():
    """A step has no finite acceleration for the peak torque's acceleration bound: size-motor
    refuses it (exit 2 from the command: test_motor_sizing_command) and says what to do."""
    stepped = duties.points([[0, W0], [1, W0], [1, 1.2 * W0], [2, 1.2 * W0]])
    with pytest.raises(design.DesignError) as err:
        sizing.plan(P, stepped, CATALOGUE, duty_source="d.csv")
    said = str(err.value)
    assert said.startswith("d.csv: points[1] = [1, 31.4159] and points[2] = [1, 37.6991] are a step of the speed")
    assert "Give the step a ramp" in said and "[1.1, 37.6991]" in said


@pytest.fixture(scope="module")
def band():
    """The shipped band_duty (8 pi to 12 pi rad/s, holds and ramps) with the shipped catalogue."""
    study = sizing.plan(P, duties.read_file(shipped_file(DRIVES_DIR, "band_duty.csv")), CATALOGUE)
    points = sizing.simulate(study)
    return study, points, {r.name: r for r in sizing.results(study, points)}


def exact_duty(duty, f, by, points=()):
    """int f(w) dt (by "time") or int f(w) dn, dn = w dt / 2 pi (by "revolutions"), over the duty:
    a hold exactly, a ramp a -> b over T (dt = T / (b - a) dw) by scipy's quad with `points` inside
    the ramp as breakpoints, epsrel 1e-7 (100 times below the tightest bound it is held to, 1e-5)."""
    g = (lambda w: f(w)) if by == "time" else (lambda w: f(w) * w / (2 * math.pi))
    total = 0.0
    for (t0, a), (t1, b) in zip(zip(duty.times, duty.speeds), zip(duty.times[1:], duty.speeds[1:])):
        if a == b:
            total += (t1 - t0) * g(a)
        elif t1 > t0:
            lo, hi = min(a, b), max(a, b)
            inside = [w for w in points if lo < w < hi]
            value, _ = integrate.quad(g, lo, hi, points=inside or None, epsrel=1e-7, epsabs=0.0, limit=200)
            total += (t1 - t0) / (hi - lo) * value
    return total


def sliding_by_hand(duty, k):
    """The duty's slot and rail sliding work per revolution [J] of a perfect set k, by hand: per
    revolution pi l^2 |k - m3 w^2| and 8 l^3 |k - m3 w^2| / (3 b); over a ramp the integral of
    |k - m3 w^2| w dw, piecewise polynomial with the antiderivative H = k w^2 / 2 - m3 w^4 / 4
    split at sqrt(k / m3)."""
    l, m3, b = P.crank_length, P.yoke_mass, P.rail_guide_spacing
    H = lambda w: k * w**2 / 2 - m3 * w**4 / 4  # noqa: E731
    wk = math.sqrt(k / m3)
    total = 0.0  # int |k - m3 w^2| dn
    for (t0, a), (t1, c) in zip(zip(duty.times, duty.speeds), zip(duty.times[1:], duty.speeds[1:])):
        if a == c:
            total += (t1 - t0) * a / (2 * math.pi) * abs(k - m3 * a * a)
        elif t1 > t0:
            lo, hi = min(a, c), max(a, c)
            cuts = [lo, wk, hi] if lo < wk < hi else [lo, hi]
            total += (t1 - t0) / (hi - lo) / (2 * math.pi) * sum(abs(H(v) - H(u)) for u, v in zip(cuts, cuts[1:]))
    n = duty.revolutions()
    return math.pi * l**2 * total / n, 8 * l**3 * total / (3 * b) / n


def test_the_band_dutys_figures_are_their_exact_duty_integrals(band):
    """Every duty figure of the shipped band_duty against its exact duty integral computed here:
    the sliding works by hand, the rest by scipy's quad over model.drive_loads.revolution with the
    kinks and the regenerated energy's onsets (found here by root finding) as breakpoints. The
    package's combination of its points' closed forms must be within 1e-4 of them (three Gauss
    points per ramp, uncut, were 1.2 % off in the sliding works); the simulated duty
    figures within REL_TOL = 1e-3, the simulation's own error, checked first point by point: within
    1e-3 or 0.01 (N m, W, J, N) of the point's closed form (measured: up to 6e-4 in the sliding
    works, 2e-3 = 4.4e-3 W in power_min where it nearly vanishes; 3e-4 over the duty); the
    package's own check (closed_form) within 1e-5 of the integrals here."""
    study, points, res = band
    per_point = ("input_torque_rms", "input_torque_peak", "power_mean", "power_peak", "power_min", "energy_per_rev",
                 "regenerated_energy_per_rev", "shaking_force_max", "slot_sliding_work_per_rev",
                 "rail_sliding_work_per_rev", *(f"bearing_{j}_load_{kind}" for j in "OA" for kind in ("ball", "roller")))
    for pf in points:  # first the simulation's own error, point by point (measured: <= 5.8e-4, power_min 4.4e-3 W)
        for key in per_point:
            sim, closed = pf.simulated[key], pf.closed_form[key]
            assert abs(sim - closed) <= max(1e-3 * abs(closed), 1e-2), (pf.spring_set, pf.point, key, sim, closed)
    d = study.duty
    phi = drive_loads.angles()
    for name, r in res.items():
        k = r.stiffness
        mech = design.mechanism(P, k)
        at = functools.lru_cache(maxsize=None)(lambda w, mech=mech: drive_loads.revolution(mech, w, friction=True))
        least = lambda w, mech=mech: float(drive_loads.input_torque(mech, phi, w, True).min())  # noqa: E731
        wk = math.sqrt(k / P.yoke_mass)
        lo, hi = d.speed_range
        onsets = [optimize.brentq(least, u, v, xtol=1e-12) for u, v in ((lo, wk), (wk, hi))
                  if lo < wk < hi and least(u) * least(v) < 0]
        m1r, m2, m3, l = P.crank_mass * P.r_S1, P.block_mass, P.yoke_mass, P.crank_length
        kinks = [wk, math.sqrt(k / (m2 + m3)), math.sqrt(k * l / (m1r + (m2 + m3) * l)), *onsets]
        n = d.revolutions()
        per_rev = lambda key: exact_duty(d, lambda w: at(w)[key], "revolutions", kinks)  # noqa: E731
        exact = {"input_torque_rms": math.sqrt(exact_duty(d, lambda w: at(w)["input_torque_rms"] ** 2, "time", kinks)
                                               / d.duration),
                 "power_mean": exact_duty(d, lambda w: at(w)["power_mean"], "time", kinks) / d.duration,
                 "energy_per_cycle": per_rev("energy_per_rev"),
                 "regenerated_energy_per_cycle": per_rev("regenerated_energy_per_rev")}
        exact["slot_sliding_work_per_rev"], exact["rail_sliding_work_per_rev"] = sliding_by_hand(d, k)
        for j in ("O", "A"):
            for kind, p in (("ball", 3.0), ("roller", 10 / 3)):
                key = f"bearing_{j}_load_{kind}"
                exact[key] = (exact_duty(d, lambda w: at(w)[key] ** p, "revolutions", kinks) / n) ** (1 / p)
        mine = [(pf.point, pf.closed_form) for pf in points if pf.spring_set == name]
        ends = [at(w) for w in set(d.speeds)]  # the peaks: at the ramps' ends, over every point's closed form
        for key, how in (("input_torque_peak", max), ("power_peak", max), ("power_min", min), ("shaking_force_max", max)):
            exact[key] = how(e[key] for e in ends)
            assert how(exact[key], how(f[key] for _, f in mine)) == exact[key], (name, key)
        combined = sizing.combine(mine)
        for key, value in exact.items():
            assert combined[key] == pytest.approx(value, rel=1e-4), (name, key)
            assert r.closed_form[key] == pytest.approx(value, rel=1e-5), (name, key)
            assert r.simulated[key] == pytest.approx(value, rel=sizing.REL_TOL), (name, key)
        assert r.off() == []
    assert res["eq14"].closed_form["slot_sliding_work_per_rev"] == pytest.approx(59.06, abs=0.005)  # 58.36 J uncut
