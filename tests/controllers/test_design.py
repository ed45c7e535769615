"""Design of the regulator and observer (paper eq. 30-35) against the paper's numbers."""

import math

import control
import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

import scotch_yoke_sim.controllers as c

# paper's published values (after eq. 31 and 35), used only as references here
G1_PAPER, G2_PAPER = 1.732, 1.861
C_PAPER = (7.198, 21.408, 26.83)
POLY_PAPER = (3.0735, 4.1248, 8.7303)  # (s + a/T)(s^2 + b/T s + c/T^2)


def test_regulator_gains_paper():
    d = c.make_design(1.0, 1.0)
    assert d.g1 == pytest.approx(G1_PAPER, abs=1e-3)
    assert d.g2 == pytest.approx(G2_PAPER, abs=1e-3)
    # eq. 31 in closed form, and L = 3 / T_P^4
    assert d.g1 == pytest.approx(math.sqrt(3.0), rel=1e-10)
    assert d.g2 == pytest.approx(math.sqrt(2.0 * math.sqrt(3.0)), rel=1e-10)
    assert d.L == pytest.approx(3.0, rel=1e-10)


def test_observer_gains_paper():
    d = c.make_design(1.0, 1.0)
    # within 1e-3 relative, and within half a unit of the last digit the paper prints
    # (k3 = 12 sqrt 5 = 26.8328 is printed as 26.83, so 1e-3 absolute is impossible for it)
    for k, ref, half_digit in zip(d.K, C_PAPER, (5e-4, 5e-4, 5e-3)):
        assert k == pytest.approx(ref, rel=1e-3)
        assert abs(k - ref) <= half_digit
    c1, c2, c3 = d.K
    assert c3 == pytest.approx(12.0 * math.sqrt(5.0), rel=1e-9)  # paper: c3 = 12 sqrt 5
    assert c1 ** 2 - 2.0 * c2 == pytest.approx(9.0, rel=1e-9)  # paper: c1^2 - 2 c2 = 9


@pytest.mark.parametrize("T", [0.1, 0.5, 2.0])
def test_gain_scaling(T):
    ref = c.make_design(1.0, 1.0)
    d = c.make_design(T, T)
    assert d.g1 * T ** 2 == pytest.approx(ref.g1, rel=1e-8)
    assert d.g2 * T == pytest.approx(ref.g2, rel=1e-8)
    for i in range(3):
        assert d.K[i] * T ** (i + 1) == pytest.approx(ref.K[i], rel=1e-7)
    # T_P and T_R are independent
    mixed = c.make_design(T, 1.0 / T)
    assert mixed.g1 == pytest.approx(d.g1, rel=1e-10)
    assert mixed.K[2] * T ** -3 == pytest.approx(ref.K[2], rel=1e-7)


@pytest.mark.parametrize("T", [0.1, 0.5, 1.0, 2.0])
def test_observer_polynomial(T):
    a, b, cc = POLY_PAPER
    expected = np.polymul([1.0, a / T], [1.0, b / T, cc / T ** 2])
    got = c.observer_polynomial(c.make_design(1.0, T))
    assert got.shape == (4,)
    np.testing.assert_allclose(got, expected, rtol=1e-3)


def test_natural_frequencies_and_damping():
    d = c.make_design(0.5, 0.5)
    (wn, zeta), = c.natural_frequencies(c.regulator_poles(d))
    assert wn == pytest.approx(3.0 ** 0.25 / 0.5, rel=1e-9)  # paper: sqrt(sqrt 3) / T_P
    assert zeta == pytest.approx(math.sqrt(2.0) / 2.0, rel=1e-9)
    (w0, z0), (w1, z1) = c.natural_frequencies(c.observer_poles(d))
    assert w0 == pytest.approx(2.9547 / 0.5, rel=1e-4)  # paper: omega_0, zeta = 0.698
    assert z0 == pytest.approx(0.698, abs=1e-3)
    assert w1 == pytest.approx(3.0735 / 0.5, rel=1e-4) and z1 == pytest.approx(1.0)
    assert np.all(c.regulator_poles(d).real < 0) and np.all(c.observer_poles(d).real < 0)


@pytest.mark.parametrize("T", [0.3, 1.7])
def test_gramians_against_quadrature(T):
    def integrand(a, b):
        return lambda t: expm(a * t) @ b @ b.T @ expm(a.T * t)
    gc = quad_vec(integrand(c.A, c.B), 0.0, T, epsabs=1e-13)[0]
    go = quad_vec(integrand(c.A_E.T, c.C_E.T), 0.0, T, epsabs=1e-13)[0]
    np.testing.assert_allclose(c.controllability_gramian(T), gc, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(c.observability_gramian(T), go, rtol=1e-9, atol=1e-14)
    assert (c.C @ gc @ c.C.T).item() == pytest.approx(T ** 3 / 3.0, rel=1e-9)


def test_against_python_control():
    d = c.make_design(0.7, 0.3)
    G, _, _ = control.lqr(c.A, c.B, c.C.T @ c.C * d.L, np.eye(1))
    np.testing.assert_allclose(np.ravel(G), d.G, rtol=1e-8)
    K, _, _ = control.lqe(c.A_E, np.eye(3), c.C_E, d.Q_O, np.eye(1))
    np.testing.assert_allclose(np.ravel(K), d.K, rtol=1e-7)


@pytest.mark.parametrize("T_P,T_R,field", [
    (0.0, 1.0, "T_P"), (-1.0, 1.0, "T_P"), (math.nan, 1.0, "T_P"), (math.inf, 1.0, "T_P"),
    ("x", 1.0, "T_P"), (1.0, 0.0, "T_R"), (1.0, -2.0, "T_R"), (1.0, math.inf, "T_R")])
def test_bad_times(T_P, T_R, field):
    with pytest.raises(c.ControllerConfigError, match=field) as info:
        c.make_design(T_P, T_R)
    assert "> 0" in str(info.value) and isinstance(info.value, ValueError)
