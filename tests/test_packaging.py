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
