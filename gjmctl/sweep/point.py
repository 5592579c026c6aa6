"""One point of a sweep: its stable id and the scenario fields it sets."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep.

    Attributes:
        id: Stable hash of the parameters and the scenario text (16 hex digits).
        parameters: Field (``section.key``) -> value, in the order of the fields.
    """

    id: str
    parameters: dict[str, Any]

    @property
    def overrides(self) -> dict[str, Any]:
        """The parameters as :func:`~gjmctl.run_scenario` keywords."""
        return {field.replace(".", "__", 1): value for field, value in self.parameters.items()}
