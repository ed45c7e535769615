"""runner.preflight: the checks that need the model (it compiles, a run's memory fits), run
before anything is simulated; the loader (config.scenario) leaves them to it."""

from __future__ import annotations

import pytest

from scotch_yoke_sim.cli import main as cli
from scotch_yoke_sim.config.scenario import ScenarioError, from_dict, load
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Numerics
from scotch_yoke_sim.model.spec import build_spec, model_key
from scotch_yoke_sim.runner import preflight
from scotch_yoke_sim.runner.preflight import check_runnable
from support import CL, CS, write_scenario as write





def test_a_model_that_does_not_compile_is_refused_naming_the_fields_set(tmp_path):
    # within the bounds, but the crank's inertia m l^2 / 12 falls below MuJoCo's mjMINVAL
    path = write(tmp_path, CL + "[params]\ncrank_length = 1e-6\nyoke_mass = 2.0\n")
    s = load(path)  # the loader does not compile: the preflight does
    with pytest.raises(ScenarioError) as err:
        check_runnable([s])
    msg = str(err.value)
    assert msg.startswith(f"{path}: [params] the MuJoCo model does not compile with crank_length = 1e-06, yoke_mass = 2.0")
    assert "mass and inertia of moving bodies must be larger than mjMINVAL" in msg


def test_every_sweep_variant_is_compile_checked_and_named(tmp_path):
    path = write(tmp_path, CS + '[sweep]\nfield = "params.crank_length"\nvalues = [0.1, 1e-6]\n')
    with pytest.raises(ScenarioError, match=r"does not compile with crank_length = 1e-06: .*; "
                                            r"in sweep variant crank_length=1e-06: params.crank_length = 1e-06$"):
        check_runnable([load(path)])


def test_the_commands_refuse_a_model_that_does_not_compile_with_exit_2_writing_nothing(tmp_path, capsys):
    path = write(tmp_path, CL + "[params]\ncrank_length = 1e-6\n")
    out = tmp_path / "out"
    for command in (["run", str(path)], ["run", str(path), "--one-by-one"]):
        assert cli.main(command + ["--out", str(out), "--no-record"]) == 2
        assert "does not compile with crank_length = 1e-06" in capsys.readouterr().err
        assert not out.exists()


def test_a_run_whose_memory_cannot_fit_is_refused_naming_the_fields(tmp_path):
    path = write(tmp_path, CS + "[params]\ndesign_speed = 1e-3\n")  # one revolution lasts 6283 s
    with pytest.raises(ScenarioError) as err:
        check_runnable([load(path)])
    msg = str(err.value)
    assert msg.startswith(f"{path}: [run] a run needs about") and "more than 2 GiB" in msg
    assert "design_speed = 0.001 rad/s" in msg and "timestep = 0.0001 s" in msg


@pytest.mark.parametrize("field, values", [
    ("controller.T_P", [0.1 + i * 1e-3 for i in range(50)]),
    ("params.friction_O", [i * 1e-2 for i in range(50)]),  # acts in the run loop, not in the model
    ("params.rail_guide_spacing", [0.1 + i * 1e-2 for i in range(50)]),
])
def test_a_sweep_over_what_the_model_does_not_hold_compiles_once(monkeypatch, field, values):
    compiled = []
    monkeypatch.setattr(preflight, "_COMPILED", {})
    monkeypatch.setattr(preflight, "_compile", lambda p, n: compiled.append(p) or None)
    raw = {"scenario": {"name": "x", "kind": "closed-loop"}, "params": {"yoke_mass": 4.321},
           "sweep": {"field": field, "values": values}}
    s = from_dict(raw)
    assert len(s.variants()) == 50 and compiled == []  # loading compiles nothing
    check_runnable([s])
    assert len(compiled) == 1


def test_identical_models_are_compiled_once(monkeypatch):
    compiled = []
    monkeypatch.setattr(preflight, "_COMPILED", {})
    monkeypatch.setattr(preflight, "_compile", lambda p, n: compiled.append(model_key(p)) or None)
    raw = {"scenario": {"name": "x", "kind": "closed-loop"},
           "sweep": {"product": {"params.yoke_mass": [4.0, 5.0, 6.0], "controller.T_P": [0.1, 0.2, 0.3],
                                 "params.friction_O": [0.1, 0.2]}}}
    check_runnable([from_dict(raw)])
    assert len(compiled) == 3 == len(set(compiled))  # one per yoke mass: T_P and friction_O are not in the model
    compiled.clear()
    mc = {"scenario": {"name": "y", "kind": "closed-loop"}, "params": {"yoke_mass": 4.321},
          "sweep": {"samples": 500, "random": {"params.friction_O": {"distribution": "uniform", "low": 0.1, "high": 0.3},
                                               "controller.T_R": {"distribution": "normal", "rel_std": 0.1}}}}
    check_runnable([from_dict(mc)])
    assert len(compiled) == 1


def test_the_compile_cache_key_holds_everything_the_model_is_built_from():
    base = build_spec(Params(), Numerics()).to_xml()
    same_key = Params(friction_O=0.5, friction_A=0.1, friction_slot=0.3, friction_rail=0.2, bearing_radius_O=0.02,
                      bearing_radius_A=0.03, rail_guide_spacing=0.5)
    assert model_key(same_key) == model_key(Params())
    assert build_spec(same_key, Numerics()).to_xml() == base
    for changed in (Params(crank_length=0.2), Params(crank_mass=2.0), Params(crank_com=0.02), Params(crank_inertia=1e-3),
                    Params(block_mass=1.0), Params(yoke_mass=6.0), Params(design_speed=20.0), Params(springs=False),
                    Params(spring_factor_lower_right=0.9), Params(seat_gap_upper=0.001), Params(seat_gap_lower=-0.001)):
        assert model_key(changed) != model_key(Params())
        assert build_spec(changed, Numerics()).to_xml() != base


def test_mujoco_compiles_any_spring_stiffness_so_the_compile_key_leaves_it_out():
    """The premise of compile_key: the compiler takes every tendon stiffness (not so the seat
    gaps: a free length past the spring's range does not compile)."""
    for k in (-1.0, 0.0, 1e-300, 1e300, float("inf"), float("nan")):
        spec = build_spec(Params(), Numerics())
        for tendon in spec.tendons:
            tendon.stiffness = [k, 0.0, 0.0]
        spec.compile()
    stiffness_only = (Params(design_speed=20.0), Params(springs=False), Params(spring_stiffness=1e5),
                      Params(spring_factor_lower_right=0.5))
    assert {preflight.compile_key(p) for p in stiffness_only} == {preflight.compile_key(Params())}
    for changed in (Params(crank_length=0.2), Params(crank_mass=2.0), Params(crank_com=0.02), Params(crank_inertia=1e-3),
                    Params(block_mass=1.0), Params(yoke_mass=6.0), Params(seat_gap_upper=0.001),
                    Params(seat_gap_lower=-0.001)):
        assert preflight.compile_key(changed) != preflight.compile_key(Params()), changed


def test_a_design_speed_sweep_compiles_once(monkeypatch):
    compiled = []
    monkeypatch.setattr(preflight, "_COMPILED", {})
    monkeypatch.setattr(preflight, "_compile", lambda p, n: compiled.append(p) or None)
    s = from_dict({"scenario": {"name": "x", "kind": "constant-speed"},
                   "sweep": {"field": "params.design_speed", "values": [20.0 + i for i in range(50)]}})
    check_runnable([s])
    assert len(compiled) == 1
