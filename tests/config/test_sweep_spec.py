"""[sweep] grids and Monte Carlo samples: real scenario files, every variant validated, bad sweeps
refused naming file, [sweep], field and value (the command exits 2 and writes nothing)."""

import itertools
import math
from dataclasses import fields, replace

import numpy as np
import pytest

from scotch_yoke_sim.cli import main as cli
from scotch_yoke_sim.config import scenario, sweep_spec, tables
from scotch_yoke_sim.config.settings import ControllerSettings
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Numerics
from scotch_yoke_sim.config.scenario import ScenarioError, check_command, load
from support import CL, CS, write_scenario as write





GRID = CL + """
[sweep.product]
"params.yoke_mass" = [4.0, 5.0, 6.0]
"controller.T_P" = [0.1, 0.2]
"""


def test_a_product_gives_every_combination_in_the_stated_order(tmp_path):
    s = load(write(tmp_path, GRID))
    variants = s.variants()
    assert [n for n, _ in variants] == [f"grid-{i:04d}" for i in range(6)]
    # fields alphabetically (controller.T_P before params.yoke_mass), the last varying fastest
    expected = list(itertools.product([0.1, 0.2], [4.0, 5.0, 6.0]))
    assert [(v.controller.T_P, v.params.yoke_mass) for _, v in variants] == expected
    assert s.sweep_table() == [{"controller.T_P": tp, "params.yoke_mass": m} for tp, m in expected]
    assert [v.varied for _, v in variants] == s.sweep_table()
    assert variants[4][1].resolved()["varied"] == {"controller.T_P": 0.2, "params.yoke_mass": 5.0}
    assert s.resolved()["sweep"]["product"] == {"controller.T_P": [0.1, 0.2], "params.yoke_mass": [4.0, 5.0, 6.0]}
    assert s.sweep_field is None and s.sweep.form == "grid"


def test_dotted_keys_read_like_quoted_ones(tmp_path):
    dotted = load(write(tmp_path, CL + "[sweep.product]\nparams.yoke_mass = [4.0, 5.0, 6.0]\ncontroller.T_P = [0.1, 0.2]\n",
                        "dotted.toml"))
    assert dotted.sweep_table() == load(write(tmp_path, GRID)).sweep_table()


def test_zip_fields_vary_together_and_act_as_one_axis_of_the_product(tmp_path):
    zipped = CL + """
[sweep.zip]
"params.design_speed" = [20.0, 25.0, 31.4]
"params.spring_stiffness" = [2000.0, 3100.0, 4900.0]
"""
    alone = load(write(tmp_path, zipped, "zip.toml"))
    assert [(v.params.design_speed, v.params.k) for _, v in alone.variants()] == [(20.0, 2000.0), (25.0, 3100.0), (31.4, 4900.0)]
    both = load(write(tmp_path, zipped + '[sweep.product]\n"controller.T_R" = [0.1, 0.3]\n', "both.toml"))
    got = [(v.controller.T_R, v.params.design_speed, v.params.spring_stiffness) for _, v in both.variants()]
    assert got == [(tr, w, k) for tr in (0.1, 0.3) for w, k in ((20.0, 2000.0), (25.0, 3100.0), (31.4, 4900.0))]


def test_grids_over_flags_names_and_whole_numbers(tmp_path):
    s = load(write(tmp_path, CL + '[sweep.product]\n"controller.mode" = ["torque-observer", "acceleration-observer"]\n'
                                  '"controller.compensate_residual" = [false, true]\n"controller.seed" = [1, 2]\n'
                                  '"run.friction_start" = [2.0, false]\n'))
    assert len(s.variants()) == 16
    assert {v.loop.friction_start for _, v in s.variants()} == {2.0, None}
    cs = load(write(tmp_path, CS + '[sweep.product]\n"run.cycles" = [2, 3]\n"params.springs" = [true, false]\n', "cs.toml"))
    assert [(v.cycles, v.params.springs) for _, v in cs.variants()] == [(2, True), (3, True), (2, False), (3, False)]


MC = CL + """
[params]
yoke_mass = 5.0
[sweep]
samples = 200
seed = {seed}
[sweep.random]
"params.yoke_mass" = {{ distribution = "normal", mean = 5.0, std = 0.1 }}
"params.spring_stiffness" = {{ distribution = "normal", rel_std = 0.03 }}
"controller.T_P" = {{ distribution = "uniform", low = 0.05, high = 0.2 }}
"""


def test_monte_carlo_is_reproducible_bit_for_bit_and_another_seed_differs(tmp_path):
    a = load(write(tmp_path, MC.format(seed=7), "a.toml"))
    again = load(write(tmp_path, MC.format(seed=7), "again.toml"))
    other = load(write(tmp_path, MC.format(seed=8), "other.toml"))
    assert [n for n, _ in a.variants()] == [f"mc-{i:04d}" for i in range(200)]
    assert a.sweep_table() == again.sweep_table()
    assert [v.params for _, v in a.variants()] == [v.params for _, v in again.variants()]
    assert all(x != y for x, y in zip(a.sweep_table(), other.sweep_table()))
    # the stated order: default_rng(seed), fields alphabetically, N draws in one call each
    rng = np.random.default_rng(7)
    k = 5.0 * (10 * math.pi) ** 2  # the scenario's own spring stiffness, eq. 14
    expected = {"controller.T_P": rng.uniform(0.05, 0.2, 200), "params.spring_stiffness": rng.normal(k, 0.03 * k, 200),
                "params.yoke_mass": rng.normal(5.0, 0.1, 200)}
    for i, row in enumerate(a.sweep_table()):
        assert row == {f: float(v[i]) for f, v in expected.items()}
    assert a.resolved()["sweep"]["random"]["params.spring_stiffness"] == {
        "distribution": "normal", "mean": k, "std": 0.03 * k, "rel_std": 0.03}
    assert abs(np.mean([v.params.yoke_mass for _, v in a.variants()]) - 5.0) < 0.03


def test_with_every_spread_zero_each_sample_is_the_nominal_scenario(tmp_path):
    nominal = CL + "[params]\nyoke_mass = 5.5\nfriction_O = 0.15\n[controller]\nT_P = 0.12\n[run]\nduration = 6.0\n"
    zero = nominal + """[sweep]
samples = 5
seed = 3
[sweep.random]
"params.yoke_mass" = { distribution = "normal", rel_std = 0.0 }
"params.friction_O" = { distribution = "normal", std = 0.0 }
"controller.T_P" = { distribution = "uniform", low = 0.12, high = 0.12 }
"run.duration" = { distribution = "normal", mean = 6.0, std = 0.0 }
"""
    base = load(write(tmp_path, nominal, "nominal.toml"))
    s = load(write(tmp_path, zero, "zero.toml"))
    for _, v in s.variants():
        assert replace(v, source=base.source) == base


def test_variants_expand_again_equal_after_a_copy(tmp_path):
    for text in (GRID, MC.format(seed=1)):
        s = load(write(tmp_path, text))
        fresh = replace(s, sweep_variants=None)  # without its built variants it expands them again
        assert fresh.variants() == s.variants()
        assert [v.varied for _, v in fresh.variants()] == s.sweep_table()


def test_the_catalogue_of_sweep_fields_is_every_field_but_cases_and_plant():
    expected = ({f"params.{f.name}" for f in fields(Params)} | {f"numerics.{f.name}" for f in fields(Numerics)}
                | {f"controller.{f.name}" for f in fields(ControllerSettings)}
                | {f"run.{k}" for keys in tables.RUN_KEYS.values() for k in keys} - {"run.cases", "run.plant"})
    assert set(sweep_spec.FIELDS) == expected
    assert "controller.T_P" not in sweep_spec.allowed_fields("constant-speed")
    assert "run.cycles" not in sweep_spec.allowed_fields("closed-loop")


RANDOM = CL + "[sweep]\nsamples = 4\n[sweep.random]\n"


@pytest.mark.parametrize("body, message", [
    (CL + '[sweep.product]\n"params.mass" = [1.0]\n', r"\[sweep\] product: 'params.mass' is not allowed: unknown; allowed: params.crank_length"),
    (CL + '[sweep]\nfield = "params.mass"\nvalues = [1.0]\n', r"\[sweep\] field = 'params.mass' is not allowed: unknown"),
    (CL + '[sweep.product]\n"run.plant" = ["ideal"]\n', r"'run.plant' is not allowed: not varied by a sweep"),
    (CS + '[sweep.product]\n"controller.T_P" = [0.1]\n', r"'controller.T_P' is not allowed: not a field of a constant-speed scenario"),
    (CL + '[sweep.product]\n"params.yoke_mass" = []\n', r'\[sweep\] product."params.yoke_mass" = \[\] is not allowed: must be a non-empty list'),
    (CL + '[sweep.zip]\n"params.yoke_mass" = []\n', r'\[sweep\] zip."params.yoke_mass" = \[\] is not allowed: must be a non-empty list'),
    (CL + '[sweep]\nfield = "params.yoke_mass"\nvalues = []\n', r"\[sweep\] values = \[\] is not allowed: must be a non-empty list"),
    (CL + '[sweep]\nproduct = {}\n', r"\[sweep\] product = \{\} is not allowed: must be a table of fields"),
    (CL + '[sweep.product]\n"controller.T_P" = [0.1, 0.1]\n', r"each value must appear once"),
    (CL + '[sweep.zip]\n"params.yoke_mass" = [4.0, 5.0]\n"controller.T_P" = [0.1, 0.2, 0.3]\n',
     r"\[sweep\] zip lists are not allowed with different lengths: params.yoke_mass has 2, controller.T_P has 3"),
    (CL + '[sweep.zip]\n"controller.T_P" = [0.1]\n[sweep.product]\n"controller.T_P" = [0.2]\n', r"controller.T_P is in both product and zip"),
    (RANDOM + '"params.yoke_mass" = { distribution = "normal", std = -0.1 }\n', r'\[sweep\] random."params.yoke_mass" std = -0.1 is not allowed: must be >= 0'),
    (RANDOM + '"params.yoke_mass" = { distribution = "normal", rel_std = -0.1 }\n', r"rel_std = -0.1 is not allowed: must be >= 0"),
    (RANDOM + '"params.yoke_mass" = { distribution = "lognormal", std = 0.1 }\n',
     r'\[sweep\] random."params.yoke_mass" distribution = \'lognormal\' is not allowed: must be one of normal, uniform'),
    (RANDOM + '"params.yoke_mass" = { mean = 5.0, std = 0.1 }\n', r"distribution = None is not allowed"),
    (RANDOM + '"params.yoke_mass" = { distribution = "normal", sigma = 0.1 }\n', r"unknown key\(s\) sigma"),
    (RANDOM + '"params.yoke_mass" = { distribution = "normal", std = 0.1, rel_std = 0.1 }\n', r"give exactly one of std \[kg\] and rel_std"),
    (RANDOM + '"params.yoke_mass" = { distribution = "uniform", low = 6.0, high = 4.0 }\n', r"low = 6.0, high = 4.0 are not allowed"),
    (RANDOM + '"params.yoke_mass" = { distribution = "normal", std = nan }\n', r"std = nan is not allowed: must be a finite number"),
    (RANDOM + '"controller.torque_limit" = { distribution = "normal", rel_std = 0.1 }\n', r"controller.torque_limit has no value in this scenario"),
    (RANDOM + '"controller.rate_hz" = { distribution = "normal", std = 1.0 }\n', r"controller.rate_hz must divide the physics rate"),
    (RANDOM + '"controller.seed" = { distribution = "uniform", low = 0, high = 9 }\n', r"controller.seed is a whole number, it cannot be drawn"),
    (CL + '[sweep]\nsamples = 0\n[sweep.random]\n"params.yoke_mass" = { distribution = "normal", std = 0.1 }\n', r"\[sweep\] samples = 0 is not allowed: must be a whole number in \[1, 100000\]"),
    (CL + '[sweep]\nsamples = 100001\n[sweep.random]\n"params.yoke_mass" = { distribution = "normal", std = 0.1 }\n', r"samples = 100001 is not allowed"),
    (CL + '[sweep]\nsamples = 2.5\n[sweep.random]\n"params.yoke_mass" = { distribution = "normal", std = 0.1 }\n', r"samples = 2.5 is not allowed"),
    (CL + '[sweep]\nsamples = 3\n', r"\[sweep\] random = None is not allowed: must be a table of fields and their distributions"),
    (CL + '[sweep]\nsamples = 3\nseed = -1\n[sweep.random]\n"params.yoke_mass" = { distribution = "normal", std = 0.1 }\n', r"seed = -1 is not allowed"),
    (CL + '[sweep]\nfield = "controller.T_P"\nvalues = [0.1]\nsamples = 3\n', r"\[sweep\] holds one field and Monte Carlo keys: a sweep is one of"),
    (CL + '[sweep]\nfieldz = "controller.T_P"\n', r"\[sweep\] unknown field\(s\) fieldz"),
    # every variant goes through the field's own validation, and the message names the variant
    (CL + '[sweep.product]\n"params.yoke_mass" = [5.0, -1.0]\n"controller.T_P" = [0.1]\n',
     r"\[params\]: yoke_mass = -1.0 is not allowed: must be a finite number > 0 .*; in sweep variant grid-0001: "
     r"controller.T_P = 0.1, params.yoke_mass = -1.0$"),
    (CL + '[sweep.product]\n"controller.T_P" = [1e-6]\n', r"\[controller\] T_P = 1e-06 is not allowed: must be in \[0.0001, 10000\] s"),
    (CL + '[sweep]\nsamples = 100\nseed = 1\n[sweep.random]\n"params.friction_O" = { distribution = "normal", mean = 0.2, std = 0.2 }\n',
     r"friction_O = -0.\d+ is not allowed: must be a friction coefficient in \[0, 1\); in sweep variant mc-00\d\d: "
     r"params.friction_O = .* \(a drawn value can leave the field's allowed range"),
    (CL + '[sweep]\nsamples = 3\n[sweep.random]\n"controller.T_P" = { distribution = "uniform", low = -1.0, high = -0.5 }\n',
     r"\[controller\] T_P=-0.\d+: must be a finite number > 0; in sweep variant mc-0000"),
])
def test_bad_sweeps_are_refused_naming_file_sweep_field_and_value(tmp_path, body, message):
    path = write(tmp_path, body)
    with pytest.raises(ScenarioError, match=message) as err:
        load(path, batched=True)
    assert str(err.value).startswith(f"{path}: [")


def test_a_bad_sweep_makes_the_command_exit_2_and_write_nothing(tmp_path, capsys):
    path = write(tmp_path, CL + '[sweep.zip]\n"params.yoke_mass" = [4.0, 5.0]\n"controller.T_P" = [0.1]\n')
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-record"]) == 2
    assert "zip lists are not allowed with different lengths" in capsys.readouterr().err
    assert not out.exists()


def test_the_one_by_one_limit_is_checked_before_the_variants_are_built(tmp_path, monkeypatch):
    text = CL + '[sweep.product]\n"controller.T_P" = [' + ", ".join(f"{0.1 + i * 1e-3:.4f}" for i in range(50)) + "]\n" \
        + '"controller.noise_std" = [' + ", ".join(f"{i * 1e-6:.6f}" for i in range(21)) + "]\n"
    path = write(tmp_path, text)
    built = []
    real = scenario._build_variants
    monkeypatch.setattr(scenario, "_build_variants", lambda *a: built.append(1) or real(*a))
    with pytest.raises(ScenarioError, match=r"\[sweep\] this command would run 1050 runs one by one"):
        load(path)
    assert built == []
    s = load(path, batched=True)  # the batched path takes it, every variant validated
    assert built == [1] and len(s.variants()) == 1050
    check_command([s], record=False, batched=True)
    with pytest.raises(ScenarioError, match="would run 1050 runs"):
        check_command([s], record=False)


def test_a_grid_above_the_sweep_limit_is_refused_before_it_is_expanded(tmp_path):
    values = "[" + ", ".join(str(0.1 + i * 1e-3) for i in range(400)) + "]"
    path = write(tmp_path, CL + f'[sweep.product]\n"controller.T_P" = {values}\n"controller.T_R" = {values}\n')
    with pytest.raises(ScenarioError, match=r"\[sweep\] product: 160000 variants are not allowed: at most 100000"):
        load(path, batched=True)



from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FIELD_NAMES = st.sampled_from(sorted(sweep_spec.FIELDS) + ["params.mass", "x", "run.cases", "run.plant", "params"])
SCALARS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 10**6), st.booleans(),
                    st.sampled_from(["normal", "uniform", "torque-observer", "", "a/b"]), st.none())
DISTRIBUTIONS = st.dictionaries(st.sampled_from(["distribution", "mean", "std", "rel_std", "low", "high", "sigma"]),
                                SCALARS, max_size=4)
TABLES = st.fixed_dictionaries({}, optional={
    "product": st.one_of(SCALARS, st.dictionaries(FIELD_NAMES, st.one_of(SCALARS, st.lists(SCALARS, max_size=3)), max_size=3)),
    "zip": st.one_of(SCALARS, st.dictionaries(FIELD_NAMES, st.lists(SCALARS, max_size=3), max_size=2)),
    "samples": st.one_of(SCALARS, st.integers(-2, 5)), "seed": SCALARS,
    "random": st.one_of(SCALARS, st.dictionaries(FIELD_NAMES, st.one_of(SCALARS, DISTRIBUTIONS), max_size=3)),
    "field": st.one_of(FIELD_NAMES, SCALARS), "values": st.one_of(SCALARS, st.lists(SCALARS, max_size=3)),
})


@seed(20261214)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["closed-loop", "constant-speed"]), sweep=TABLES)
def test_any_sweep_table_gives_variants_or_a_scenario_error(kind, sweep):
    raw = {"scenario": {"name": "x", "kind": kind}, "run": {"duration": 1.0, "friction_start": 0.5} if kind == "closed-loop" else {}}
    try:
        s = scenario.from_dict(raw | {"sweep": sweep}, source="f.toml", batched=True)
    except ScenarioError as exc:
        assert str(exc).startswith("f.toml: ")
    else:
        assert len(s.variants()) == len(s.sweep_table()) >= 1
