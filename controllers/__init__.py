"""MuJoCo-free speed control of the crank (paper eq. 27-35): design, reference, controller,
ideal closed loop and metrics.  Imports numpy and scipy only (python-control checks the design
in the tests).
Every part runs N variants at once too (VelocityControllerBank, SpeedReferences, YokeModel,
make_designs, simulate_paper with per-variant settings)."""

from .design import (A, A_E, B, B_E, C, C_E, ControllerConfigError, Design,
                     controllability_gramian, finite_horizon_gramian, make_design, make_designs,
                     natural_frequencies, observability_gramian, observer_poles,
                     observer_polynomial, regulator_poles, regulator_polynomial)
from .ideal_plant import IdealRun, simulate_paper
from .mechanism import YokeModel
from .metrics import (SpeedLoopMetrics, rms_ripple, settling_time, speed_dip,
                      speed_loop_metrics, steady_state_error)
from .reference import ConstantSpeed, Reference, SmoothStart, SpeedProfile, SpeedReferences
from .velocity import (ESTIMATES, HOLDS, MODES, VelocityController, VelocityControllerBank,
                       check_rate, discretise_observer, discretise_observers)

__all__ = [
    "A", "A_E", "B", "B_E", "C", "C_E", "ControllerConfigError", "Design",
    "controllability_gramian", "finite_horizon_gramian", "make_design", "make_designs",
    "natural_frequencies", "observability_gramian", "observer_poles", "observer_polynomial",
    "regulator_poles", "regulator_polynomial", "IdealRun", "simulate_paper", "YokeModel",
    "SpeedLoopMetrics", "rms_ripple", "settling_time", "speed_dip", "speed_loop_metrics",
    "steady_state_error", "ConstantSpeed", "Reference", "SmoothStart", "SpeedProfile", "SpeedReferences",
    "ESTIMATES", "HOLDS", "MODES", "VelocityController", "VelocityControllerBank", "check_rate",
    "discretise_observer", "discretise_observers",
]
