"""`scotch-yoke list`: the shipped scenarios and studies, with their descriptions."""

from __future__ import annotations

import argparse
import json
import tomllib

from ..model import resources
from .console import Console


def shipped() -> list[dict]:
    """Name, kind, description (a study: its scenarios) of every shipped file, by name."""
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
    return out


def command(console: Console, as_json: bool = False) -> int:
    items = shipped()
    if as_json:
        console.document(json.dumps(items, indent=2))
        return 0
    width = max(len(i["name"]) for i in items)
    kind_w = max(len(i["kind"]) for i in items)
    console.document("shipped scenarios and studies (run one by name: scotch-yoke run NAME, scotch-yoke study NAME):")
    for i in items:
        console.document(f"  {i['name']:<{width}}  {i['kind']:<{kind_w}}  {i['description']}")
    return 0


def run(args: argparse.Namespace, console: Console) -> int:
    return command(console, args.json)
