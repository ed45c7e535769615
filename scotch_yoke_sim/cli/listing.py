"""`scotch-yoke list`: the shipped scenarios and studies, with their descriptions (-v: their
files; --json: the list as JSON)."""

from __future__ import annotations

import argparse
import tomllib

from ..model import resources
from .console import Console


def shipped() -> list[dict]:
    """Name, kind, description (a study: its scenarios) of every shipped file, by name; the
    optimisation studies (kind "optimisation") last."""
    out = []
    for name, path in resources.shipped_scenarios().items():
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
        if "study" in raw:
            files = raw["study"].get("scenarios", [])
            out.append({"name": name, "kind": "study", "path": str(path), "scenarios": [f.removesuffix(".toml") for f in files],
                        "description": f"study of {len(files)} scenarios: " + ", ".join(f.removesuffix('.toml') for f in files)})
        else:
            head = raw.get("scenario", {})
            out.append({"name": name, "kind": head.get("kind", "?"), "path": str(path),
                        "description": head.get("description", "")})
    for name, path in resources.shipped_optimizations().items():
        head = tomllib.loads(path.read_text(encoding="utf-8")).get("optimize", {})
        out.append({"name": name, "kind": "optimisation", "path": str(path), "base": head.get("base"),
                    "description": head.get("description", "")})
    return out


def command(console: Console) -> int:
    items = shipped()
    console.document(items)
    width = max(len(i["name"]) for i in items)
    kind_w = max(len(i["kind"]) for i in items)
    console.result("shipped scenarios and studies (run one by name: scotch-yoke run NAME, scotch-yoke study NAME, "
                   "scotch-yoke optimize NAME):")
    for i in items:
        console.result(f"  {i['name']:<{width}}  {i['kind']:<{kind_w}}  {i['description']}")
        console.detail(f"  {'':<{width}}  {'':<{kind_w}}  {i['path']}")
    studies = sum(i["kind"] == "study" for i in items)
    optimizations = sum(i["kind"] == "optimisation" for i in items)
    console.final(f"{len(items) - studies - optimizations} scenarios, {studies} stud{'y' if studies == 1 else 'ies'} "
                  f"and {optimizations} optimisation stud{'y' if optimizations == 1 else 'ies'} shipped")
    return 0


def run(args: argparse.Namespace, console: Console) -> int:
    return command(console)
