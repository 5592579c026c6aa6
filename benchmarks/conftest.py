"""Collect ``bench_*.py`` modules when pytest is pointed at ``benchmarks/``.

The benchmarks are not part of the test suite: ``pyproject.toml`` sets
``testpaths = ["tests"]``, so a bare ``python -m pytest`` never reaches this
folder. Run them with ``python -m pytest benchmarks --benchmark-only``.
"""

from __future__ import annotations

from pathlib import Path

import pytest


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Module | None:
    """Treat ``bench_*.py`` as test modules (pytest's default pattern is ``test_*.py``)."""
    if file_path.suffix != ".py" or not file_path.name.startswith("bench_"):
        return None
    if parent.session.isinitpath(file_path):
        return None  # named on the command line: pytest's own collector already takes it
    return pytest.Module.from_parent(parent, path=file_path)
