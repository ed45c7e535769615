"""Speed-loop figures on synthetic signals with known answers."""

import math

import numpy as np
import pytest

import scotch_yoke_sim.controllers as c

REF, T0, A, TAU = 10.0, 2.0, 0.5, 0.3  # reference, disturbance time, dip, time constant
t = np.arange(0.0, 8.0 + 1e-12, 1e-3)
s = np.clip(t - T0, 0.0, None)
dphi = np.where(t >= T0, REF - A * (s / TAU) * np.exp(1.0 - s / TAU), REF)  # peak A at s = TAU


def test_dip():
    dip, rel, t_dip = c.speed_dip(t, dphi, REF, T0)
    assert dip == pytest.approx(A, rel=1e-6) and rel == pytest.approx(A / REF, rel=1e-6)
    assert t_dip == pytest.approx(TAU, abs=1e-3)
    assert all(math.isnan(x) for x in c.speed_dip(t, dphi, REF, 100.0))


def _exact_settle(band):
    """Last s where A (s/TAU) e^{1 - s/TAU} = band REF, by bisection on the decaying side."""
    lo, hi = TAU, 100 * TAU
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if A * mid / TAU * math.exp(1 - mid / TAU) > band * REF else (lo, mid)
    return lo


@pytest.mark.parametrize("band", [0.01, 0.001])
def test_settling_time(band):
    got, exact = c.settling_time(t, dphi, REF, T0, band), _exact_settle(band)
    assert exact <= got < exact + 1e-3  # first sample inside the band for good


def test_settling_edge_cases():
    assert c.settling_time(t, dphi, REF, T0, band=0.1) == 0.0  # never leaves a 10 % band
    stuck = np.where(t >= T0, 0.9 * REF, REF)
    assert c.settling_time(t, stuck, REF, T0) == math.inf
    assert math.isnan(c.settling_time(t, dphi, REF, 9.0))
    # the band follows dphi_ref sample by sample
    ref2 = np.full_like(t, 2 * REF)
    assert c.settling_time(t, dphi + REF, ref2, T0, 0.01) < c.settling_time(t, dphi, REF, T0, 0.01)


def test_steady_state_and_ripple():
    w = 2 * math.pi * 5.0
    sig = REF + 0.15 + 0.2 * np.sin(w * t)
    assert c.steady_state_error(t, sig, REF) == pytest.approx(0.15, abs=2e-4)
    assert c.rms_ripple(t, sig, REF, 7.0, 8.0) == pytest.approx(0.2 / math.sqrt(2), rel=1e-3)
    assert c.rms_ripple(t, np.full_like(t, REF + 0.3), REF) == pytest.approx(0.0, abs=1e-12)
    m = c.speed_loop_metrics(t, sig, REF, T0)
    assert m.ripple_rms == pytest.approx(0.2 / math.sqrt(2), rel=1e-3)
    assert m.steady_state_error == pytest.approx(0.15, abs=2e-4)
    assert m.settle_1pct == math.inf  # ends 0.15 above: outside the 1 % band


def test_metrics_bundle_consistent():
    m = c.speed_loop_metrics(t, dphi, REF, T0)
    assert m.dip == pytest.approx(A, rel=1e-6)
    assert m.settle_1pct == c.settling_time(t, dphi, REF, T0, 0.01)
    assert m.settle_01pct == c.settling_time(t, dphi, REF, T0, 0.001)
    assert abs(m.steady_state_error) < 1e-6


def test_bad_inputs():
    with pytest.raises(ValueError, match="1-D"):
        c.speed_dip(t, dphi[:-1], REF, T0)
    with pytest.raises(ValueError, match="increasing"):
        c.settling_time(t[::-1], dphi, REF, T0)
    with pytest.raises(ValueError, match="window"):
        c.rms_ripple(t, dphi, REF, 20.0, 30.0)
