"""Every script of examples/ runs as a user runs it: a fresh process in a fresh folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: script -> (a line its output must hold, the files it writes).
EXPECTED = {
    "own_urdf_gjm.py": ("GJM J* (eq. (4))", ()),
    "own_controller.py": ("final joint error", ("pd.npz",)),
    "design_then_run.py": ("bound by", ("designed.toml",)),
    "sweep_to_pandas.py": ("final_position_error", ("gains_sweep/results.csv",)),
    "playback.py": ("open", ("basic.html",)),
}


def test_every_example_is_listed() -> None:
    assert {path.name for path in EXAMPLES.glob("*.py")} == set(EXPECTED)
    listed = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    assert all(f"`{name}`" in listed for name in EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_an_example_runs(name: str, tmp_path: Path) -> None:
    root = str(EXAMPLES.parent)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])),
    }
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    line, files = EXPECTED[name]
    assert line in result.stdout, result.stdout[-2000:]
    for written in files:
        assert (tmp_path / written).is_file(), written
    assert "Traceback" not in result.stderr
