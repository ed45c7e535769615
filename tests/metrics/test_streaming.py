"""The streaming accumulators against numpy over the whole array, for any way of cutting it
into chunks (property-based)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from scotch_yoke_sim.controllers.metrics import settling_time
from scotch_yoke_sim.metrics.streaming import BandExit, Crossings, Extrema, Moments

signals = st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=200)


def chunks(n, cuts):
    bounds = sorted({0, n, *(c % (n + 1) for c in cuts)})
    return list(zip(bounds[:-1], bounds[1:]))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(signals, st.lists(st.integers(0, 400), max_size=6), st.floats(-1e6, 1e6))
def test_moments_and_extrema(x, cuts, offset):
    x = np.asarray(x) + offset
    t = np.arange(len(x)) * 0.1
    m, e = Moments(), Extrema()
    for a, b in chunks(len(x), cuts):
        m.add(x[a:b])
        e.add(t[a:b], x[a:b], also=-x[a:b])
    assert m.count == len(x)
    assert m.average() == np.float64(np.mean(x)) or abs(m.average() - np.mean(x)) <= 1e-12 * max(1.0, abs(offset))
    assert abs(m.std() - np.std(x)) <= 1e-9 * max(1.0, np.std(x))
    assert abs(m.rms() - np.sqrt(np.mean(x**2))) <= 1e-12 * np.sqrt(np.mean(x**2)) + 1e-300
    assert e.max == x.max() and e.min == x.min() and e.t_max == t[np.argmax(x)] and e.at_max == -x.max()


@settings(max_examples=300, deadline=None, derandomize=True)
@given(signals, st.lists(st.integers(0, 400), max_size=6), st.integers(0, 250), st.floats(1e-3, 0.5))
def test_band_exit_is_the_settling_time(e, cuts, i_event, band):
    e = np.asarray(e) / 1e3  # errors around a reference of 1
    t = np.arange(len(e)) * 0.01
    t_event = i_event * 0.01
    ref = np.ones_like(e)
    exit_ = BandExit(band)
    for a, b in chunks(len(e), cuts):
        after = t[a:b] >= t_event
        exit_.add(t[a:b][after], e[a:b][after], ref[a:b][after])
    want = settling_time(t, e + ref, ref, t_event, band)
    got = float(exit_.settle(t_event))
    assert (math.isnan(want) and math.isnan(got)) or got == want


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(st.sampled_from([-2.0, -1.0, 0.0, 0.0, 1.0, 3.0]), max_size=100), st.lists(st.integers(0, 200), max_size=6))
def test_crossings_count_sign_changes_across_zeros(x, cuts):
    x = np.asarray(x, dtype=float)
    c = Crossings()
    for a, b in chunks(len(x), cuts):
        c.add(x[a:b])
    s = np.sign(x[x != 0])
    assert c.count == int(np.sum(s[1:] * s[:-1] < 0))


def test_accumulators_run_over_a_leading_variant_axis():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 300))
    t = np.arange(300) * 0.1
    m, e = Moments((5,)), Extrema((5,))
    for a in range(0, 300, 70):
        m.add(x[:, a:a + 70])
        e.add(t[a:a + 70], x[:, a:a + 70])
    np.testing.assert_allclose(m.average(), x.mean(axis=1), rtol=1e-12)
    np.testing.assert_array_equal(e.max, x.max(axis=1))
    np.testing.assert_array_equal(e.t_max, t[np.argmax(x, axis=1)])
