"""The files a user of PyPI expects beside the code: the license, the changelog and the
citation, each telling the same version and license as the package's metadata."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from scotch_yoke_sim import __version__

ROOT = Path(__file__).resolve().parents[1]


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_the_license_file_is_the_apache_text_the_metadata_names() -> None:
    project = _pyproject()["project"]
    assert project["license"] == "Apache-2.0" and project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "Apache License\n                           Version 2.0, January 2004" in text
    assert "APPENDIX: How to apply the Apache License to your work." in text


def test_the_citation_and_the_changelog_name_the_package_version() -> None:
    cff = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M)
    assert re.search(r"^version: (\S+)$", cff, re.M).group(1) == __version__
    assert re.search(r"^license: (\S+)$", cff, re.M).group(1) == _pyproject()["project"]["license"]
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "## [Unreleased]" in changelog and f"## [{__version__}]" in changelog


def test_every_folder_of_the_package_is_listed_in_packages() -> None:
    """setuptools installs only the packages listed: a folder of modules or data left out of
    `packages` (as scenarios/studies/ once was) is missing from a wheel, or installed only by luck."""
    setuptools = _pyproject()["tool"]["setuptools"]
    found = set()
    for package, folder in setuptools["package-dir"].items():
        root = ROOT / folder
        for d in [root, *sorted(p for p in root.rglob("*") if p.is_dir())]:
            parts = d.relative_to(root).parts
            if any(p.startswith((".", "__pycache__")) or p.endswith(".egg-info") for p in parts):
                continue
            if any(f.is_file() and not f.name.endswith((".so", ".pyc")) for f in d.iterdir()):
                found.add(".".join([package, *parts]))
    assert found == set(setuptools["packages"])
