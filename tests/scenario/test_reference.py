"""The scenario reference in docs/ is the one the code generates, and it names every key."""

import dataclasses
from pathlib import Path

from rattle6d.scenario import SECTIONS
from rattle6d.scenario.reference import scenario_reference
from rattle6d.settings import Settings

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario-reference.md"


def test_docs_reference_is_generated_from_the_code():
    assert DOC.read_text() == scenario_reference(), "run python tools/scenario_reference.py"


def test_every_settings_key_is_documented_with_type_range_and_default():
    text = scenario_reference()
    for key, cls in SECTIONS.items():
        assert f"## `[{key}]`" in text
        default = cls()
        for f in dataclasses.fields(cls):
            if isinstance(getattr(default, f.name), Settings):
                assert f"## `[{key}.{f.name}]`" in text
                continue
            row = next((ln for ln in text.splitlines() if ln.startswith(f"| `{f.name}` |")), None)
            assert row is not None, f"{key}.{f.name}"
            cells = [c.strip() for c in row.split("|")]
            assert cells[2] and cells[5] and cells[6], f"{key}.{f.name}: {row}"
