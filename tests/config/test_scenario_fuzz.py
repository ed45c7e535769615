"""Property: the scenario loader, given any mutation of a shipped scenario, returns a Scenario or
raises ScenarioError naming the file; never another exception (hypothesis, fixed seed)."""

from __future__ import annotations

import math
import tempfile
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from scotch_yoke_sim.config.scenario import Scenario, ScenarioError, load

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
SHIPPED = {p.name: tomllib.loads(p.read_text()) for p in sorted(SCENARIOS.glob("*.toml")) if p.stem != "paper_study"}
KEYS = sorted({(t, k) for raw in SHIPPED.values() for t, table in raw.items() for k in table}
              | {("params", "crank_mass"), ("params", "crank_length"), ("params", "design_speed"),
                 ("numerics", "timestep"), ("run", "record_rate_hz"), ("controller", "rate_hz"),
                 ("sweep", "field"), ("sweep", "values"), ("scenario", "name")})

HOSTILE_TEXT = st.sampled_from(["", ".", "..", "/", "a/b", "a\\b", " ", " x", "\u200f", "\u202e", "\x00", "\n",
                                "x" * 101, "é", "nan", "1e309", "[x]", '"'])
NUMBERS = st.one_of(
    st.sampled_from([0, -1, 1, 2, 10**19, -(10**30), 0.0, -0.0, 1e-300, 5e-324, 1e300, 1e-9, 1e9, 1e5, 1e-30,
                     math.inf, -math.inf, math.nan]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
)
SCALARS = st.one_of(NUMBERS, st.booleans(), HOSTILE_TEXT, st.text(max_size=12))
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), st.dictionaries(st.sampled_from(["a", "x"]), SCALARS, max_size=2))


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        out = "".join("\\" + c if c in '"\\' else f"\\u{ord(c):04X}" if ord(c) < 0x20 or ord(c) == 0x7F else c for c in v)
        return f'"{out}"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_text(raw: dict) -> str:
    return "".join(f"[{t}]\n" + "".join(f"{k} = {toml_value(v)}\n" for k, v in table.items())
                   for t, table in raw.items() if isinstance(table, dict))


MUTATION = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(KEYS), VALUES),
    st.tuples(st.just("set"), st.sampled_from(KEYS), NUMBERS),  # most fields are numbers: more of them
    st.tuples(st.just("delete"), st.sampled_from(KEYS), st.none()),
    st.tuples(st.just("rename"), st.sampled_from(KEYS), st.sampled_from(["x", "Name", "timestep_s", "T_p"])),
    st.tuples(st.just("table"), st.sampled_from(["extra", "params", "sweep", "controller", "run", "study"]),
              st.dictionaries(st.sampled_from(["a", "duration", "yoke_mass", "field"]), SCALARS, max_size=2)),
    st.tuples(st.just("drop"), st.sampled_from(["scenario", "params", "run", "controller", "sweep", "numerics"]), st.none()),
    st.tuples(st.just("truncate"), st.integers(min_value=0, max_value=400), st.none()),
)


def mutate(raw: dict, mutations: list) -> tuple[dict, int | None]:
    raw = {t: dict(table) for t, table in raw.items()}
    cut = None
    for kind, where, what in mutations:
        if kind == "set":
            raw.setdefault(where[0], {})[where[1]] = what
        elif kind == "delete":
            raw.get(where[0], {}).pop(where[1], None)
        elif kind == "rename" and where[1] in raw.get(where[0], {}):
            raw[where[0]][what] = raw[where[0]].pop(where[1])
        elif kind == "table":
            raw[where] = {**raw.get(where, {}), **what}
        elif kind == "drop":
            raw.pop(where, None)
        elif kind == "truncate":
            cut = where
    return raw, cut


@seed(20261214)
@settings(max_examples=250, deadline=None, derandomize=False, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(SHIPPED)), mutations=st.lists(MUTATION, min_size=1, max_size=4))
def test_the_loader_returns_a_scenario_or_a_scenario_error_naming_the_file(name, mutations):
    raw, cut = mutate(SHIPPED[name], mutations)
    text = toml_text(raw)
    if cut is not None:
        text = text[:cut]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"mutated_{name}"
        path.write_text(text, encoding="utf-8")
        try:
            result = load(path)
        except ScenarioError as exc:
            assert str(exc).startswith(f"{path}: "), str(exc)
        else:
            assert isinstance(result, Scenario)
            assert result.variants()  # a valid scenario also expands


def test_the_serialiser_round_trips_the_shipped_scenarios():
    """The fuzz test writes TOML with toml_text: unmutated, every shipped scenario must read back equal."""
    for raw in SHIPPED.values():
        assert tomllib.loads(toml_text(raw)) == raw


EDGE_VALUES = [0, -1, 1, 10**19, 0.0, -0.0, 1e-300, 5e-324, 1e300, 1e-9, 1e9, 1e-30, math.inf, -math.inf, math.nan,
               True, "1", [1.0], {"a": 1}]


def test_every_edge_value_in_every_field_of_every_shipped_scenario(tmp_path):
    """Exhaustive where the random search is thin: each field x each edge value, one at a time."""
    unexpected = []
    path = tmp_path / "edge.toml"
    for name, base in SHIPPED.items():
        fields = [(t, k) for t, table in base.items() for k in table] + [
            ("params", "crank_length"), ("params", "yoke_mass"), ("params", "design_speed"),
            ("numerics", "timestep"), ("numerics", "impedance"), ("run", "record_rate_hz")]
        for (table, key) in fields:
            for value in EDGE_VALUES:
                raw = {t: dict(v) for t, v in base.items()}
                raw.setdefault(table, {})[key] = value
                path.write_text(toml_text(raw), encoding="utf-8")
                try:
                    load(path)
                except ScenarioError as exc:
                    if not str(exc).startswith(f"{path}: "):
                        unexpected.append((name, table, key, value, str(exc)))
                except Exception as exc:  # noqa: BLE001 - what the test looks for
                    unexpected.append((name, table, key, value, repr(exc)))
    assert not unexpected, unexpected[:5]
