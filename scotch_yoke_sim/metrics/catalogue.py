"""Every figure of merit, declared once: its name, unit (SI), what it measures, and its time base.

The run loops' figures (metrics.closed_loop, metrics.constant_speed, their reductions, the ideal
plant's) are declared here; a study declares the figures it adds where it makes them
(`declare`). Sweep tables take each column's unit and description from here (Parquet field
metadata, reports.sweep_table), and `tests/metrics/test_catalogue.py` checks that every figure a
run produces is declared. Names in tables may carry a prefix: "<case>.<figure>" (a
constant-speed case) or "reduction.<figure>"; `lookup` strips it.

Time base of a time [s]: "run" (seconds since the run's start) or "event" (seconds after the
run's t_event: the friction's start, or the end of a smooth start's ramp); "" for the others.
"""

from __future__ import annotations

from dataclasses import dataclass

TIME_BASES = ("", "run", "event")


@dataclass(frozen=True)
class Figure:
    """One figure of merit: `name` as in summary.json, `unit` ("1" for a ratio, "%" a
    percentage), `description`, and for a time its `time_base` (see the module docstring)."""

    name: str
    unit: str
    description: str
    time_base: str = ""

    def __post_init__(self) -> None:
        if self.time_base not in TIME_BASES:
            raise ValueError(f"{self.name}: time_base = {self.time_base!r} is not allowed: must be one of {TIME_BASES}")
        if self.time_base and self.unit != "s":
            raise ValueError(f"{self.name}: a figure with a time base is a time [s], not [{self.unit}]")


_FIGURES: dict[str, Figure] = {}


def declare(*figures: Figure) -> None:
    """Declare figures; a name declared again must be declared the same (ValueError otherwise)."""
    for f in figures:
        known = _FIGURES.get(f.name)
        if known is not None and known != f:
            raise ValueError(f"figure {f.name!r} is declared already as {known}, not {f}")
        _FIGURES[f.name] = f


def lookup(name: str) -> Figure | None:
    """The figure a table column or summary.json key names ("<case>.<figure>" and
    "reduction.<figure>" too), or None when it is not declared."""
    while name not in _FIGURES and "." in name:
        name = name.split(".", 1)[1]
    return _FIGURES.get(name)


def split(name: str) -> tuple[str, str]:
    """(prefix, figure) of a table column: "balanced.M03_max_sim" -> ("balanced", "M03_max_sim"),
    "speed_dip" -> ("", "speed_dip"); the prefix is what `lookup` strips."""
    prefix, rest = "", name
    while rest not in _FIGURES and "." in rest:
        head, rest = rest.split(".", 1)
        prefix = f"{prefix}.{head}" if prefix else head
    return (prefix, rest) if rest in _FIGURES else ("", name)


def declared() -> dict[str, Figure]:
    """Every declared figure by name."""
    return dict(_FIGURES)


def _speed(name: str, description: str, unit: str = "rad/s", time_base: str = "") -> Figure:
    return Figure(name, unit, description, time_base)


HELD = " (and held for the verdict's hold at least; else inf: not settled)"
"""Appended to the settling times' descriptions: metrics.closed_loop.ClosedLoopFigures.settled."""

CLOSED_LOOP = (
    _speed("speed_dip", "largest drop of the crank speed below its reference after t_event"),
    _speed("speed_dip_rel", "speed_dip over the reference speed at that instant", "1"),
    _speed("speed_t_dip", "when the speed dip is deepest", "s", "event"),
    _speed("speed_settle_1pct", "when the speed is back within 1 % of its reference for good" + HELD, "s", "event"),
    _speed("speed_settle_0.1pct", "when the speed is back within 0.1 % of its reference for good" + HELD, "s", "event"),
    _speed("speed_settle_0.01pct", "when the speed is back within 0.01 % of its reference for good" + HELD, "s", "event"),
    _speed("speed_settle_verdict_band", "when the speed is back within the verdict's band for good" + HELD, "s", "event"),
    _speed("speed_steady_state_error", "mean speed error (speed - reference), last second"),
    _speed("speed_ripple_rms", "standard deviation of the speed error, last second"),
    _speed("speed_mean_last_s", "mean crank speed, last second"),
    _speed("speed_error_mean_last_s", "mean speed error, last second"),
    _speed("speed_ripple_peak_last_s", "largest |speed error|, last second"),
    _speed("speed_error_min_last_s", "smallest speed error, last second"),
    _speed("speed_error_max_last_s", "largest speed error, last second"),
    _speed("speed_error_crossings_last_s", "sign changes of the speed error, last second", "1"),
    _speed("speed_ripple_rms_before_event", "RMS speed error before t_event"),
    Figure("torque_mean_last_s", "N m", "mean input (motor) torque, last second"),
    Figure("torque_rms_last_s", "N m", "RMS input torque, last second"),
    Figure("torque_peak_abs", "N m", "largest |input torque| of the run"),
    Figure("torque_peak_abs_last_s", "N m", "largest |input torque|, last second"),
    Figure("friction_mean_last_s", "N m", "mean bearing friction torque on the crank (signed), last second"),
    Figure("D_hat_mean_last_s", "N m", "mean observer estimate of the disturbance torque, last second"),
    Figure("d_hat_mean_last_s", "rad/s^2", "mean observer estimate of the disturbance acceleration, last second"),
    Figure("u_mean_last_s", "rad/s^2", "mean control acceleration command u, last second"),
    Figure("F01_min_last_s", "N", "smallest in-plane |F01| (joint O), last second"),
    Figure("F01_max_last_s", "N", "largest in-plane |F01| (joint O), last second"),
    Figure("F21_min_last_s", "N", "smallest in-plane |F21| (joint A), last second"),
    Figure("F21_max_last_s", "N", "largest in-plane |F21| (joint A), last second"),
    Figure("t_event", "s", "the disturbance instant: friction start, or the end of the ramp", "run"),
    Figure("t_end", "s", "simulated time reached", "run"),
    Figure("t_last_window", "s", "start of the last second, the steady-state window", "run"),
    Figure("D_hat_vs_friction", "1", "D_hat_mean_last_s over friction_mean_last_s, minus 1"),
    Figure("torque_vs_friction", "1", "-torque_mean_last_s over friction_mean_last_s, minus 1"),
    Figure("u_final", "rad/s^2", "ideal plant: the control u at the end of the run"),
    Figure("d_hat_final", "rad/s^2", "ideal plant: the observer's d_hat at the end of the run"),
    Figure("disturbance", "rad/s^2", "ideal plant: the disturbance d acting from friction_start (eq. 21's friction "
                                     "torque on its unit inertia)"),
)

CONSTANT_SPEED = (
    Figure("torque_amplitude_sim", "N m", "input torque amplitude over the last revolution (Fig. 2, 6)"),
    Figure("torque_amplitude_analytic", "N m", "closed form of torque_amplitude_sim (eq. 6)"),
    Figure("torque_mean_sim", "N m", "mean input torque over the last revolution (Fig. 7)"),
    Figure("torque_mean_analytic", "N m", "closed form of torque_mean_sim"),
    Figure("torque_peak_sim", "N m", "largest |input torque| over the last revolution"),
    Figure("torque_peak_analytic", "N m", "closed form of torque_peak_sim"),
    *(Figure(f"{f}_{m}_{k}", "N", f"{m}imum in-plane |{f}| (joint {j}) over the last revolution"
             + ("" if k == "sim" else ", closed form"))
      for f, j in (("F01", "O"), ("F21", "A")) for m in ("min", "max") for k in ("sim", "analytic")),
    Figure("F01_max_rel_error", "1", "largest |F01| error against the closed form, over its peak"),
    Figure("F21_max_rel_error", "1", "largest |F21| error against the closed form, over its peak"),
    Figure("F23_max_sim", "N", "largest in-plane |F23| (block on yoke, the slot) over the last revolution"),
    Figure("F23_max_analytic", "N", "closed form of F23_max_sim"),
    Figure("F03_max_sim", "N", "largest in-plane |F03| (frame on yoke, the rail) over the last revolution"),
    Figure("M03_max_sim", "N m", "largest |M03| (the rail's moment) over the last revolution"),
    Figure("M03_max_analytic", "N m", "closed form of M03_max_sim"),
    Figure("spring_x_max_error", "m", "largest error of the spring displacement against eq. 15"),
    Figure("spring_upper_force_when_s_negative", "N", "largest upper-pair force while s < 0 (must be 0)"),
    Figure("spring_lower_force_when_s_positive", "N", "largest lower-pair force while s > 0 (must be 0)"),
    Figure("spring_pair_force_max", "N", "largest spring-pair force"),
    Figure("spring_pair_force_max_analytic", "N", "closed form of spring_pair_force_max, k x_max"),
    Figure("speed_max_deviation", "rad/s", "largest |crank speed - design speed| of the prescribed drive"),
    Figure("friction_mean_sim", "N m", "mean bearing friction torque O + A over the last revolution"),
    Figure("friction_mean_analytic", "N m", "closed form of friction_mean_sim (eq. 20-21)"),
    Figure("friction_min_sim", "N m", "smallest bearing friction torque O + A"),
    Figure("friction_max_sim", "N m", "largest bearing friction torque O + A"),
    Figure("friction_vs_eq20_max_rel_error", "1", "largest error of the friction torque against eq. 20 on the "
                                                  "simulated reactions, relative"),
    Figure("friction_O_mean_sim", "N m", "mean bearing friction torque at O"),
    Figure("friction_A_mean_sim", "N m", "mean bearing friction torque at A"),
)

_DRIVE_SIM = (
    Figure("input_torque_rms", "N m", "RMS input (motor) torque over the analysed window: a constant-speed run's last "
                                      "revolution, a closed loop's whole run (metrics.drive)"),
    Figure("input_torque_peak", "N m", "largest |input torque| over the analysed window"),
    Figure("crank_speed_peak", "rad/s", "largest |crank speed| over the analysed window"),
    Figure("power_mean", "W", "mean mechanical input power tau phi' over the analysed window"),
    Figure("power_peak", "W", "largest input power (motoring) over the analysed window"),
    Figure("power_min", "W", "smallest input power over the analysed window (< 0: the drive regenerates)"),
    Figure("energy_per_rev", "J", "input energy per crank revolution, int tau phi' dt over the revolutions"),
    Figure("regenerated_energy_per_rev", "J", "the negative part of the input energy per revolution, "
                                              "int min(tau phi', 0) dt over the revolutions"),
    Figure("shaking_force_max", "N", "largest in-plane force of the moving parts on the frame (bearing O, rail, "
                                     "spring seats)"),
    Figure("shaking_force_min", "N", "smallest in-plane force of the moving parts on the frame"),
    Figure("shaking_moment_max", "N m", "largest |moment about O| of the moving parts on the frame (bearing O with "
                                        "its friction, rail, spring seats; the motor's stator not included)"),
    *(Figure(f"bearing_{j}_load_{kind}", "N", f"ISO 281 equivalent load of the {what} bearing {j} as a {kind} "
                                              f"bearing (p = {p}), revolution-weighted")
      for j, what in (("O", "crank"), ("A", "pin")) for kind, p in (("ball", "3"), ("roller", "10/3"))),
    Figure("slot_sliding_work_per_rev", "J", "int |N| |v| dt per revolution in the slot (Archard's wear measure)"),
    Figure("rail_sliding_work_per_rev", "J", "int |N| |v| dt per revolution at the rail's bushings (Archard's "
                                             "wear measure)"),
)
"""The drive's figures with a closed form at constant speed (model.drive_loads): "<name>_analytic"."""
DRIVE = (
    *_DRIVE_SIM,
    Figure("revolutions", "1", "crank revolutions over the analysed window"),
)
DRIVE_ANALYTIC = tuple(Figure(f"{f.name}_analytic", f.unit, f"closed form of {f.name} at constant speed "
                                                             "(model.drive_loads)") for f in _DRIVE_SIM)

REDUCTIONS = tuple(
    Figure(f"{what}_{kind}", "%", f"reduction of {label} from unbalanced to balanced"
           + (" (closed forms)" if kind == "analytic" else ""))
    for what, label in (("joint_A", "the peak |F21|, joint A"), ("joint_O", "the peak |F01|, joint O"),
                        ("input_torque", "the peak input torque (balanced with friction)"))
    for kind in ("sim", "analytic"))

declare(*CLOSED_LOOP, *CONSTANT_SPEED, *DRIVE, *DRIVE_ANALYTIC, *REDUCTIONS)

BY_KIND: dict[str, tuple[Figure, ...]] = {"closed-loop": CLOSED_LOOP + DRIVE,
                                          "constant-speed": CONSTANT_SPEED + DRIVE + DRIVE_ANALYTIC + REDUCTIONS}
"""The figures a run of each scenario kind makes (a constant-speed one per case, as "<case>.<figure>",
and its reductions as "reduction.<figure>")."""

MAIN: dict[str, tuple[str, ...]] = {
    "closed-loop": ("speed_dip", "speed_settle_1pct", "speed_error_mean_last_s", "speed_ripple_rms",
                    "torque_mean_last_s", "torque_rms_last_s", "D_hat_mean_last_s"),
    "constant-speed": ("unbalanced.torque_amplitude_sim", "balanced.torque_peak_sim", "balanced.F01_max_sim",
                       "balanced.F21_max_sim", "balanced.M03_max_sim", "balanced_friction.torque_mean_sim",
                       "reduction.input_torque_sim"),
}
"""A kind's main figures, as table columns name them: what a sweep's summary and report show for
each variant and plot, and what every one-by-one results table has a row for
(reports.comparison), so the batched and the one-by-one paths show the same figures. The rail
moment M03 is a constant-speed figure: a closed-loop run does not measure it."""


def main_figures(kind: str) -> tuple[str, ...]:
    """The main figures of a scenario kind (MAIN), as table columns; KeyError naming the kinds."""
    try:
        return MAIN[kind]
    except KeyError:
        raise KeyError(f"kind {kind!r} is not allowed: must be one of {', '.join(MAIN)}") from None


_undeclared = [n for names in MAIN.values() for n in names if lookup(n) is None]
if _undeclared:  # a main figure must be a declared one (its unit, its description)
    raise ValueError(f"main figures not declared in the catalogue: {_undeclared}")

__all__ = ["BY_KIND", "CLOSED_LOOP", "CONSTANT_SPEED", "DRIVE", "DRIVE_ANALYTIC", "MAIN", "REDUCTIONS", "TIME_BASES", "Figure", "declare",
           "declared", "lookup", "main_figures", "split"]
