import math

import pytest

from scotch_yoke_sim.model.params import ParameterError, Params, from_mapping


def test_paper_defaults_and_eq14_stiffness():
    p = Params()
    assert p.crank_length == 0.1 and p.yoke_mass == 5.0 and p.design_speed == pytest.approx(10 * math.pi)
    # eq. 14 with x_max = l: k = m3 w^2
    assert p.k == pytest.approx(5.0 * (10 * math.pi) ** 2) == pytest.approx(4934.802, rel=1e-6)
    assert p.r_S1 == pytest.approx(0.05) and p.I_S1 == pytest.approx(3 * 0.01 / 12)
    assert Params(springs=False).k_active == 0.0 and Params().k_active == p.k


def test_derived_values_follow_changes():
    p = Params(yoke_mass=7.0, design_speed=8 * math.pi, crank_length=0.15)
    assert p.k == pytest.approx(7.0 * (8 * math.pi) ** 2)
    assert p.r_S1 == pytest.approx(0.075) and p.x_max == 0.15
    assert Params(spring_stiffness=1000.0).k == 1000.0


@pytest.mark.parametrize(
    "field, value, allowed",
    [
        ("crank_mass", 0.0, "> 0"),
        ("block_mass", -1.0, "> 0"),
        ("yoke_mass", -5.0, "> 0"),
        ("crank_length", 0.0, "> 0"),
        ("design_speed", float("nan"), "finite"),
        ("crank_mass", float("inf"), "finite"),
        ("friction_O", 1.0, "[0, 1)"),
        ("friction_A", -0.1, "[0, 1)"),
        ("friction_slot", 1.5, "[0, 1)"),
        ("bearing_radius_O", -0.01, ">= 0"),
        ("spring_stiffness", -1.0, ">= 0"),
        ("crank_com", 0.2, "crank_length"),
        ("springs", "yes", "true or false"),
        ("yoke_mass", "5", "finite number"),
    ],
)
def test_bad_parameters_are_refused_with_field_and_allowed_range(field, value, allowed):
    with pytest.raises(ParameterError) as err:
        Params(**{field: value})
    assert field in str(err.value) and allowed in str(err.value)


def test_from_mapping_names_the_source_and_refuses_unknown_keys():
    with pytest.raises(ParameterError, match=r"study.toml \[params\]: unknown parameter\(s\) yoke_mas"):
        from_mapping({"yoke_mas": 5.0}, source="study.toml [params]")
    with pytest.raises(ParameterError, match=r"study.toml \[params\]: yoke_mass = -1"):
        from_mapping({"yoke_mass": -1}, source="study.toml [params]")
    assert from_mapping({"yoke_mass": 7}).yoke_mass == 7


def test_replace_validates_again():
    with pytest.raises(ParameterError):
        Params().replace(crank_mass=-3.0)
    assert Params().replace(springs=False).springs is False


@pytest.mark.parametrize("field, value, allowed", [
    ("crank_mass", 1e-30, "within [1e-06, 1e+06] kg"),
    ("yoke_mass", 1e7, "within [1e-06, 1e+06] kg"),
    ("crank_length", 1e-9, "within [1e-06, 1e+06] m"),
    ("rail_guide_spacing", 2e6, "within [1e-06, 1e+06] m"),
    ("design_speed", 600.0, "within [0.001, 500] rad/s"),
    ("design_speed", 1e-4, "within [0.001, 500] rad/s"),
    ("crank_inertia", 1e-13, "within [1e-12, 1e+12] kg m^2"),
    ("spring_stiffness", 1e10, "at most 1e+09 N/m"),
    ("bearing_radius_A", 1e7, "at most 1e+06 m"),
    ("yoke_mass", 10**400, "a finite number"),  # an int beyond float: refused, not OverflowError
])
def test_absurd_values_are_refused_by_their_physical_bounds(field, value, allowed):
    with pytest.raises(ParameterError) as err:
        Params(**{field: value})
    assert str(err.value).startswith(f"{field} = ") and allowed in str(err.value)


def test_the_bounds_themselves_are_allowed():
    Params(crank_mass=1e-6, yoke_mass=1e6, crank_length=1e6, design_speed=500.0, crank_inertia=1e-12,
           spring_stiffness=1e9, bearing_radius_O=0.0)


def test_a_mistyped_parameter_gets_a_suggestion():
    from scotch_yoke_sim.model.params import ParameterError, from_mapping

    with pytest.raises(ParameterError, match='unknown parameter\\(s\\) yoke_mas \\(did you mean "yoke_mass"'):
        from_mapping({"yoke_mas": 3.0})


def test_spring_imperfections_default_to_a_perfect_set():
    p = Params()
    assert p.perfect_springs and p.spring_factors == (1.0, 1.0, 1.0, 1.0) and p.spring_gaps == (0.0,) * 4
    assert p.spring_stiffnesses == pytest.approx((p.k / 2,) * 4)
    q = Params(spring_factor_upper_left=1.05, seat_gap_lower=-0.002)
    assert not q.perfect_springs
    assert q.spring_stiffnesses == pytest.approx((1.05 * p.k / 2, p.k / 2, p.k / 2, p.k / 2))
    assert q.spring_gaps == (0.0, 0.0, -0.002, -0.002)  # SPRING_NAMES order: upper_left, upper_right, lower_...
    assert Params(springs=False, spring_factor_lower_right=2.0).spring_stiffnesses == (0.0,) * 4  # unbalanced


@pytest.mark.parametrize("field, value, allowed", [
    ("spring_factor_upper_left", -0.1, "within [0, 10]"),
    ("spring_factor_lower_right", 11.0, "within [0, 10]"),
    ("spring_factor_upper_right", "1", "a finite number"),
    ("seat_gap_upper", 0.11, "within [-crank_length, crank_length] = [-0.1, 0.1] m"),
    ("seat_gap_lower", -0.2, "within [-crank_length, crank_length] = [-0.1, 0.1] m"),
    ("seat_gap_lower", float("nan"), "a finite number"),
])
def test_bad_spring_imperfections_are_refused_with_field_and_range(field, value, allowed):
    with pytest.raises(ParameterError) as err:
        Params(**{field: value})
    assert str(err.value).startswith(f"{field} = ") and allowed in str(err.value)
