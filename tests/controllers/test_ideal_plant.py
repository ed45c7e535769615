"""The paper's closed loop on its ideal double integrator (Figures 8-9)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import scotch_yoke_sim.controllers as c

OMEGA = 10 * math.pi
D_PAPER, T_DIST = -0.48, 4.0  # the paper's test: d = -0.48 from t = 4 s


@pytest.fixture(scope="module")
def paper_run():
    return c.simulate_paper(c.make_design(1.0, 1.0))


def continuous_speed_error(design, d, t):
    """phi' - phi_R' of the continuous closed loop (plant + eq. 33 observer + eq. 29) after a
    step d at t = 0, from the state z = [e_phi, e_phi', e_phi_hat, e_phi_hat', d_hat, d]."""
    g1, g2 = design.G
    k1, k2, k3 = design.K
    M = np.array([[0, 1, 0, 0, 0, 0],
                  [0, 0, -g1, -g2, -1, 1],
                  [k1, 0, -k1, 1, 0, 0],
                  [k2, 0, -k2 - g1, -g2, 0, 0],
                  [k3, 0, -k3, 0, 0, 0],
                  [0, 0, 0, 0, 0, 0]], dtype=float)
    return np.array([(expm(M * s) @ [0, 0, 0, 0, 0, d])[1] for s in t])


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_paper_figures(hold, paper_run):
    r = paper_run if hold == "foh" else c.simulate_paper(c.make_design(1.0, 1.0),
                                                         measurement_hold=hold)
    assert r.t[-1] == pytest.approx(20.0) and r.t[1] - r.t[0] == pytest.approx(1e-3)
    before, last = r.t < T_DIST, r.t >= 19.0
    # at rest before the disturbance: exactly with FOH; ZOH starts with a small transient
    # (its estimate settles to phi_hat = phi - omega h / 2, not to the true initial state):
    # measured 0.036 rad/s and u up to 0.10 rad/s^2 before t = 4 s
    tol_v, tol_u = (1e-9, 1e-9) if hold == "foh" else (2e-3 * OMEGA, 0.2)
    assert np.abs(r.dphi[before] - OMEGA).max() < tol_v and np.abs(r.u[before]).max() < tol_u
    assert np.all(r.d[before] == 0.0) and np.all(r.d[r.t >= T_DIST] == D_PAPER)
    # zero steady-state error, u -> -d = 0.48, d_hat -> d (Figure 9)
    assert np.abs(r.dphi[last] - OMEGA).max() < 1e-3
    assert np.abs(r.u[last] + D_PAPER).max() < 1e-3
    assert np.abs(r.d_hat[last] - D_PAPER).max() < 1e-3
    m = c.speed_loop_metrics(r.t, r.dphi, r.dphi_ref, T_DIST)
    s4 = c.settling_time(r.t, r.dphi, r.dphi_ref, T_DIST, 1e-4)
    print(f"\n[{hold}] dip {m.dip:.4f} rad/s ({100 * m.dip_rel:.3f} %) at +{m.t_dip:.3f} s, "
          f"settle 1 % {m.settle_1pct:.3f} s, 0.1 % {m.settle_01pct:.3f} s, "
          f"0.01 % {s4:.3f} s after t = 4 s; u(20) = {r.u[-1]:.6f}, d_hat(20) = {r.d_hat[-1]:.6f}")
    assert 0.0 < m.dip < 0.05 * OMEGA and abs(m.steady_state_error) < 1e-5
    assert m.settle_1pct <= m.settle_01pct <= s4 < 16.0


def test_matches_continuous_closed_loop(paper_run):
    """The sampled loop (1 kHz) reproduces the continuous design: dip and settling times."""
    r = paper_run
    after = r.t >= T_DIST
    ts = r.t[after] - T_DIST
    cont = continuous_speed_error(c.make_design(1.0, 1.0), D_PAPER, ts[::10])
    sim = (r.dphi - r.dphi_ref)[after][::10]
    dip = -cont.min()
    assert np.abs(sim - cont).max() < 2e-3 * dip
    m = c.speed_loop_metrics(r.t, r.dphi, r.dphi_ref, T_DIST)
    assert m.dip == pytest.approx(dip, rel=2e-3)
    t_c = ts[::10] + T_DIST
    for band, got in ((1e-3, m.settle_01pct),
                      (1e-4, c.settling_time(r.t, r.dphi, r.dphi_ref, T_DIST, 1e-4))):
        want = c.settling_time(t_c, OMEGA + cont, OMEGA, T_DIST, band)
        assert got == pytest.approx(want, abs=0.015)


def test_plant_is_exact_across_the_disturbance_step():
    """Off-grid disturbance start: the closed-form plant equals an ODE of the recorded tau."""
    t_d = 0.2005
    r = c.simulate_paper(c.make_design(0.1, 0.1), t_end=0.3, d=-0.48, t_disturbance=t_d)
    h = r.t[1] - r.t[0]
    i0 = int(np.searchsorted(r.t, 0.15))
    x = np.array([r.phi[i0], r.dphi[i0]])
    for k in range(i0, len(r.t) - 1):
        def f(t, x, tau=r.tau[k]):
            return [x[1], tau + (-0.48 if t >= t_d else 0.0)]
        span = [r.t[k], t_d, r.t[k] + h] if r.t[k] < t_d < r.t[k] + h else [r.t[k], r.t[k] + h]
        for a, b in zip(span[:-1], span[1:]):
            x = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        assert x[0] == pytest.approx(r.phi[k + 1], abs=1e-10)
        assert x[1] == pytest.approx(r.dphi[k + 1], abs=1e-10)


def test_fast_design_recovers_faster(paper_run):
    fast = c.simulate_paper(c.make_design(0.1, 0.1))
    m1 = c.speed_loop_metrics(paper_run.t, paper_run.dphi, paper_run.dphi_ref, T_DIST)
    m01 = c.speed_loop_metrics(fast.t, fast.dphi, fast.dphi_ref, T_DIST)
    # all time constants scale with T: dip ~ d T (here 1/10) and settling ~ T
    assert m01.dip == pytest.approx(0.1 * m1.dip, rel=0.02)
    s_slow = c.settling_time(paper_run.t, paper_run.dphi, paper_run.dphi_ref, T_DIST, 1e-4)
    s_fast = c.settling_time(fast.t, fast.dphi, fast.dphi_ref, T_DIST, 1e-5)
    assert s_fast == pytest.approx(0.1 * s_slow, rel=0.05)
    assert np.abs(fast.d_hat[fast.t > 6.0] - D_PAPER).max() < 1e-6
