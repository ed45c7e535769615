"""config.optimize_motor: a motor constraint of an optimisation study refused, naming the study
file, its [[constraint]] and the field, when its motor, case, catalogue or fields are not allowed
(tests/studies/test_optimize.py runs one)."""

import pytest
from support import MOTOR_TOML as MOTOR

from scotch_yoke_sim.config.optimize_spec import from_dict
from scotch_yoke_sim.config.tables import ScenarioError


def small(constraint):
    return {"optimize": {"name": "small", "base": "band_springs"},
            "decision": {"params.spring_stiffness": [2000.0, 12000.0]},
            "objective": {"figure": "balanced.torque_peak_sim"}, "constraint": constraint,
            "optimizer": {"seed": 4, "popsize": 5, "maxiter": 3, "xtol": 0.0}}


def test_a_motor_constraint_reads_its_motor(tmp_path):
    (tmp_path / "cat.toml").write_text(MOTOR)
    spec = from_dict(small([{"motor": "M", "catalogue": str(tmp_path / "cat.toml"), "case": "balanced"}]), "ok.toml",
                     tmp_path)
    (rule,) = spec.verdicts
    assert rule.motor.rated_torque == 5.0 and rule.prefix == "balanced." and rule.weights


@pytest.mark.parametrize("constraint, message", [
    ({"motor": "X"}, "motor = 'X' is not allowed: not in"),
    ({"motor": "M", "case": "unbalanced"}, "case = 'unbalanced' is not allowed"),
    ({"motor": "M", "high": 1.0}, "high not allowed with motor"),
    ({"motor": "M", "catalogue": "none.toml"}, "no such catalogue file"),
])
def test_a_bad_motor_constraint_names_its_table_and_field(tmp_path, constraint, message):
    (tmp_path / "cat.toml").write_text(MOTOR)
    c = {"catalogue": str(tmp_path / "cat.toml")} | constraint
    with pytest.raises(ScenarioError) as err:
        from_dict(small([c]), "bad.toml", tmp_path)
    assert "bad.toml: [constraint 1]" in str(err.value) and message in str(err.value), str(err.value)
