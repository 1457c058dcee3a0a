"""LICENSE and CITATION.cff agree with pyproject.toml and the package."""

import re
import tomllib
from pathlib import Path

import rattle6d

ROOT = Path(__file__).resolve().parents[1]


def _cff_value(text: str, key: str, indent: str = "") -> str:
    match = re.search(rf"^{indent}{key}:\s*(.+)$", text, re.M)
    assert match, key
    return match.group(1).strip().strip('"')


def test_license_is_the_apache_2_text_that_pyproject_names():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "Apache-2.0"}
    text = (ROOT / "LICENSE").read_text()
    assert text.split()[:4] == ["Apache", "License", "Version", "2.0,"]
    assert "TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION" in text
    assert "END OF TERMS AND CONDITIONS" in text


def test_citation_names_the_software_and_the_rattle_paper():
    text = (ROOT / "CITATION.cff").read_text()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert _cff_value(text, "cff-version") == "1.2.0"
    assert _cff_value(text, "version") == project["version"] == rattle6d.__version__
    assert _cff_value(text, "license") == "Apache-2.0"
    paper = text[text.index("preferred-citation:") :]
    assert _cff_value(paper, "type", "  ") == "conference-paper"
    assert _cff_value(paper, "title", "  ") == (
        "Online Information-Aware Motion Planning with Inertial Parameter Learning for "
        "Robotic Free-Flyers"
    )
    families = re.findall(r"family-names:\s*(.+)", paper)
    assert families == ["Ekal", "Albee", "Coltin", "Ventura", "Linares", "Miller"]
    assert _cff_value(paper, "year", "  ") == "2021"
