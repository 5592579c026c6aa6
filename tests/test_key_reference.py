"""docs/scenarios.md is the typed spec's own reference: every section and key, current."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from gjmctl.sim.key_reference import key_reference
from gjmctl.sim.sections import SECTIONS

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenarios.md"


def test_the_committed_reference_is_the_generated_one() -> None:
    """Regenerate with: python -m gjmctl.sim.key_reference > docs/scenarios.md"""
    assert DOC.read_text(encoding="utf-8") == key_reference()


def test_every_key_has_a_row_with_a_meaning() -> None:
    text = key_reference()
    for section, cls in SECTIONS.items():
        assert f"## [{section}]" in text
        for spec in dataclasses.fields(cls):
            row = next(line for line in text.splitlines() if line.startswith(f"| `{spec.name}` |"))
            cells = [cell.strip() for cell in row.replace("\\|", "/").split("|")]
            assert len(cells) == 6 and len(cells[4]) > 3, row  # key, value, default, meaning
    assert "[s]" in text and "[rad]" in text  # units come with the meanings
