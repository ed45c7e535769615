"""`scotch-yoke show SCENARIO`: the scenario resolved, as TOML (loads back to the same
scenario) or as JSON (--json), every parameter included, with the derived values (k, r_S1, I_S1,
x_max) and, for closed loop, the controller design (gains, observer coefficients, poles).

In the TOML the derived values and the design are comments: they follow from the fields, and
a file that set them too could contradict itself.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from ..config.changes import apply_settings
from ..config.files import resolve
from ..config.scenario import Scenario, ScenarioError, as_tables, load
from ..config.settings import ControllerSettings
from ..controllers import make_design, natural_frequencies, observer_poles, observer_polynomial, regulator_poles
from .console import Console


def design(T_P: float, T_R: float) -> dict[str, Any]:
    """The controller design of horizons T_P, T_R as plain data."""

    d = make_design(T_P, T_R)
    return {"T_P": T_P, "T_R": T_R, "g1": float(d.g1), "g2": float(d.g2), "L": float(d.L),
            "k1": float(d.K[0]), "k2": float(d.K[1]), "k3": float(d.K[2]),
            "observer_polynomial": [float(c) for c in observer_polynomial(d)],
            "regulator_poles": [[float(p.real), float(p.imag)] for p in regulator_poles(d)],
            "observer_poles": [[float(p.real), float(p.imag)] for p in observer_poles(d)],
            "regulator_natural_frequencies": [{"w_n": w, "zeta": z} for w, z in natural_frequencies(regulator_poles(d))],
            "observer_natural_frequencies": [{"w_n": w, "zeta": z} for w, z in natural_frequencies(observer_poles(d))]}


def as_data(s: Scenario) -> dict[str, Any]:
    """The scenario resolved (scenario.json's content) plus, for closed loop, its design."""
    out = s.resolved()
    if s.kind == "closed-loop":
        designs = sorted({(v.controller.T_P, v.controller.T_R) for _, v in s.variants()
                          if isinstance(v.controller, ControllerSettings)})  # the paper's controller's design
        out["design"] = [design(*d) for d in designs]
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table (a Monte Carlo field's distribution)
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def _sweep_tables(s: Scenario) -> dict[str, dict[str, Any]]:
    """The sweep as a scenario file writes it, in each of its forms: [sweep] field and values;
    [sweep.product] and [sweep.zip]; [sweep] samples and seed with [sweep.random]."""
    if s.sweep is None:
        return {}
    if s.sweep_field:
        return {"sweep": {"field": s.sweep_field, "values": list(s.sweep_values)}}
    spec = s.sweep.spec
    if s.sweep.form == "monte-carlo":  # a relative spread is written as given, not as the std it resolves to
        random = {f: {k: v for k, v in d.items() if not (k == "std" and "rel_std" in d)} for f, d in spec["random"].items()}
        return {"sweep": {"samples": spec["samples"], "seed": spec["seed"]}, "sweep.random": random}
    return {f"sweep.{form}": spec[form] for form in ("product", "zip") if spec.get(form)}


def as_toml(s: Scenario) -> str:
    """The scenario as a TOML file that `scenario.load` reads back to the same scenario."""
    raw = as_tables(s) | _sweep_tables(s)
    lines = [f"# {s.name}, resolved from {s.source} by `scotch-yoke show`: every field, defaults included"]
    lines += [f"# note: {note}" for note in s.notes]
    derived = s.params.resolved()["derived"]
    for table, values in raw.items():
        lines.append(f"\n[{table}]")
        for k, v in values.items():
            lines.append(f"{json.dumps(k) if '.' in k else k} = {_toml_value(v)}")  # "table.key" fields quoted
        if table == "params":
            lines.append("# derived: " + ", ".join(f"{k} = {v:.10g}" for k, v in derived.items())
                         + "  (k [N/m] by eq. 14 unless spring_stiffness is given; r_S1 [m], I_S1 [kg m^2], x_max [m])")
    if s.kind == "closed-loop":
        for d in as_data(s)["design"]:
            lines.append(f"\n# design T_P = {d['T_P']:g} s, T_R = {d['T_R']:g} s: g1 = {d['g1']:.6g}, g2 = {d['g2']:.6g}, "
                         f"k1 = {d['k1']:.6g}, k2 = {d['k2']:.6g}, k3 = {d['k3']:.6g}")
            for label in ("regulator", "observer"):
                poles = ", ".join(f"{re:.5g}{im:+.5g}j" for re, im in d[f"{label}_poles"])
                nf = "; ".join(f"w_n = {x['w_n']:.5g} rad/s, zeta = {x['zeta']:.4f}" for x in d[f"{label}_natural_frequencies"])
                lines.append(f"# {label} poles {poles} ({nf})")
    return "\n".join(lines) + "\n"


def command(s: Scenario, console: Console) -> int:
    """Print the scenario: TOML (-v: each sweep variant's values too, as comments), or its data
    under --json; the final line, a TOML comment, says it is valid and what it runs."""
    console.document(as_data(s))
    console.result(as_toml(s).rstrip("\n"))
    if s.sweep:
        for name, varied in zip((n for n, _ in s.variants()), s.sweep_table()):
            console.detail(f"# variant {name}: " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in varied.items()))
    console.final(f"# {s.name}: a valid {s.kind} scenario, {_runs(s)}")
    return 0


def _runs(s: Scenario) -> str:
    """What the scenario runs, in words: its runs and their simulated time [s]."""
    variants = len(s.variants()) if s.sweep else 1
    if s.kind == "constant-speed":
        n = variants * len(s.cases)
        return f"{n} run{'s' * (n != 1)} of {s.cycles} revolutions at {s.params.design_speed:g} rad/s"
    return f"{variants} run{'s' * (variants != 1)} of {s.loop.duration:g} s"


def run(args: argparse.Namespace, console: Console) -> int:
    try:
        scenario = apply_settings(load(resolve(args.scenario, "scenario")), args.settings,
                                  args.duration)  # printed, not run: no MuJoCo
    except ScenarioError as exc:
        console.error(str(exc))
        return 2
    return command(scenario, console)
