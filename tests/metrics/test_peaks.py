"""A sampled signal's true peak (metrics.peaks): smooth crests by the parabola, kinks by the
lines' meeting point or at known kink positions, flat tops and edges keep their sample, noise is
not made into a peak; and the streamed neighbourhood equals the whole array's for any chunking."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scotch_yoke_sim.metrics.peaks import Neighbourhood, refine_max, refine_min
from scotch_yoke_sim.metrics.streaming import Extrema

NAN = math.nan


def around(x, which="max", periodic=False):
    """x[i-2] .. x[i+2] around the first largest (smallest) sample, NaN past the ends unless periodic."""
    x = np.asarray(x, dtype=float)
    i = int(np.argmax(x) if which == "max" else np.argmin(x))
    k = i + np.arange(-2, 3)
    if periodic:
        return x[k % len(x)]
    return np.where((k >= 0) & (k < len(x)), x[np.clip(k, 0, len(x) - 1)], NAN)


def broken_line(u, kinks, slopes, top=5.0):
    """A piecewise-linear signal of u [sample steps] with its value `top` at the first kink and
    slopes[j] on the j-th piece (len(kinks) + 1 pieces)."""
    u = np.asarray(u, dtype=float)
    values = [top]
    for j in range(1, len(kinks)):
        values.append(values[-1] + slopes[j] * (kinks[j] - kinks[j - 1]))
    y = top + slopes[0] * (u - kinks[0])
    for j, (k, v) in enumerate(zip(kinks, values)):
        y = np.where(u >= k, v + slopes[j + 1] * (u - k), y)
    return y


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(12, 200), st.floats(-0.45, 0.45))
def test_a_coarsely_sampled_sine_peaks_within_h4_of_its_crest(per_period, offset):
    h = 2 * math.pi / per_period  # step [rad]
    x = np.cos(h * (np.arange(per_period) - per_period // 2 - offset))  # crest `offset` steps off a sample
    stepped = x.max()
    got = float(refine_max(around(x)))
    assert abs(got - 1.0) <= h**4 / 32  # the parabola's error
    assert abs(got - 1.0) <= abs(stepped - 1.0) or abs(offset) < 1e-3  # never worse than the sample
    assert float(refine_min(around(-x, "min"))) == -got  # a trough is the mirror of a peak


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.floats(-0.49, 0.49), st.floats(0.05, 20.0), st.floats(0.05, 20.0))
def test_a_kink_between_samples_is_found_exactly(where, rise, fall):
    u = np.arange(-6, 7, dtype=float)
    x = broken_line(u, [where], [rise, -fall])
    assert x.max() <= 5.0
    assert float(refine_max(around(x))) == pytest.approx(5.0, rel=1e-12)
    y = np.abs(0.7 * (u - where))  # |x| through zero between samples: its minimum is 0
    assert abs(float(refine_min(around(y, "min")))) <= 1e-12


def test_two_kinks_between_two_samples_need_their_positions():
    """Two spring pairs engaging within one step: the lines of the samples either side do not
    meet at the peak; with the kinks' positions given the peak is exact and never overshoots."""
    kinks = [0.3, 0.7]
    x = broken_line(np.arange(-2, 3, dtype=float), kinks, [1.0, -0.5, -3.0], top=0.3)
    assert float(refine_max(x)) > 0.3 + 0.1  # the lines through (-1, 0) and (1, 2) meet above the peak
    assert float(refine_max(x, np.array(kinks))) == pytest.approx(0.3, rel=1e-12)
    a1, c, b1 = x[1:4]
    vertex = c + (a1 - b1) ** 2 / (8 * (2 * c - a1 - b1))
    assert float(refine_max(x, np.array([NAN, 1.5]))) == pytest.approx(vertex, rel=1e-15)  # none within a step: the parabola


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(st.floats(-0.95, 0.95), min_size=1, max_size=3, unique=True), st.floats(-3, 3),
       st.lists(st.floats(-5, 5), min_size=4, max_size=4))
def test_at_known_kinks_the_peak_is_the_signals_value_there_never_above(kinks, shift, slopes):
    kinks = sorted(kinks)
    u = np.arange(-8, 9, dtype=float) + shift
    x = broken_line(u, kinks, [3.0, *slopes[:len(kinks) - 1], -3.0])  # rises into the kinks, falls after
    fine = broken_line(np.linspace(u[0], u[-1], 200001), kinks, [3.0, *slopes[:len(kinks) - 1], -3.0])
    i = int(np.argmax(x))
    window = around(x)
    got = float(refine_max(window, np.array(kinks) - u[i]))
    true = max(fine.max(), *broken_line(np.array(kinks), kinks, [3.0, *slopes[:len(kinks) - 1], -3.0]))
    assert x.max() <= got <= true + 1e-9 * max(1.0, abs(true))


def test_a_flat_top_keeps_its_sample():
    assert float(refine_max(np.array([1.0, 2.0, 2.0, 2.0, 1.0]))) == 2.0
    held = np.repeat(np.sin(np.linspace(0, math.pi, 12)), 10)  # a torque held between controller ticks
    assert float(refine_max(around(held))) == held.max()


def test_edges_and_nan():
    assert float(refine_max(np.array([NAN, NAN, 1.0, 0.5, 0.2]))) == 1.0  # first sample: no left neighbour
    assert float(refine_max(np.array([0.2, 0.5, 1.0, NAN, NAN]))) == 1.0  # last sample
    a1, c, b1 = 0.5, 1.0, 0.7  # one sample from an end: too few for the kink test, the parabola
    vertex = c + (a1 - b1) ** 2 / (8 * (2 * c - a1 - b1))
    assert float(refine_max(np.array([NAN, a1, c, b1, 0.2]))) == pytest.approx(vertex, rel=1e-15)
    assert math.isnan(float(refine_max(np.array([0.5, 0.8, NAN, 0.8, 0.5]))))
    assert float(refine_max(np.array([NAN, NAN, 3.0, NAN, NAN]))) == 3.0  # a single sample


@settings(max_examples=500, deadline=None, derandomize=True)
@given(st.floats(-1e3, 1e3), st.floats(1e-9, 1.0), st.integers(0, 2**32 - 1))
def test_noise_on_a_constant_is_not_made_into_a_peak(level, noise, seed):
    x = level + noise * np.random.default_rng(seed).uniform(-1, 1, 50)
    w = around(x)
    got = float(refine_max(w))
    assert x.max() <= got <= x.max() + (np.nanmax(w) - np.nanmin(w)) + 1e-12 * abs(level)
    low = float(refine_min(around(x, "min")))
    assert x.min() - 2 * noise - 1e-12 * abs(level) <= low <= x.min()


def chunks(n, cuts):
    bounds = sorted({0, n, *(c % (n + 1) for c in cuts)})
    return list(zip(bounds[:-1], bounds[1:]))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=1, max_size=60),
       st.lists(st.integers(0, 100), max_size=8), st.booleans())
def test_streamed_neighbourhood_equals_the_whole_array_for_any_chunks(x, cuts, periodic):
    """The figure a sweep row streams equals a single run's however their chunks fall."""
    x = np.asarray(x)
    e = Extrema()
    t = np.arange(len(x)) * 0.1
    for a, b in chunks(len(x), cuts):
        e.add(t[a:b], x[a:b])
    wrap = periodic and len(x) >= 5
    for which, refine in (("max", refine_max), ("min", refine_min)):
        want = refine(around(x, which, wrap))
        got = e.peak(which, periodic)
        assert got == want or (math.isnan(got) and math.isnan(want)), which
        np.testing.assert_array_equal(e.around_max.around(periodic) if which == "max" else e.around_min.around(periodic),
                                      around(x, which, wrap))


def test_a_periodic_signal_peaking_at_its_ends_is_refined_across_them():
    n = 40
    h = 2 * math.pi / n
    x = np.cos(h * (np.arange(n) - 0.3))  # crest 0.3 steps after the first sample, trough mid-way
    e = Extrema()
    e.add(np.arange(n) * 1.0, x)
    assert float(e.peak("max")) == x.max() < 1 - 1e-3  # no left neighbour: the sample
    assert abs(float(e.peak("max", periodic=True)) - 1.0) <= h**4 / 32


def test_neighbourhood_over_a_leading_variant_axis():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(4, 90))
    hood = Neighbourhood((4,))
    best = np.full(4, -np.inf)
    for a in range(0, 90, 17):
        chunk = x[:, a:a + 17]
        i = np.argmax(chunk, axis=-1)
        top = chunk[np.arange(4), i]
        hood.add(chunk, i, top > best)
        best = np.maximum(best, top)
    for k in range(4):
        np.testing.assert_array_equal(hood.around()[k], around(x[k]))
        np.testing.assert_array_equal(hood.around(periodic=True)[k], around(x[k], periodic=True))


def test_a_jump_beside_the_extreme_is_not_made_into_a_peak():
    """A reaction when the controller's held torque steps: it rises, drops by 0.54 N between two
    samples and rises again; its minimum is the sample after the drop, not a parabola below."""
    u = np.arange(-6, 7, dtype=float)
    x = 97.0 + 0.052 * u - 0.544 * (u >= 0)
    assert float(refine_min(around(x, "min"))) == x.min()
    assert float(refine_max(around(-x))) == -x.min()
