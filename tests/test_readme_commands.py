"""The manual's shell commands (README, docs/guide.md) run as written, in a fresh folder.

Each ```bash block runs line by line (a ``\\`` continues a line; ``#`` starts a comment) in one
temporary folder with ``docs/img/`` made, as a user would type it after a clone. Not run, each
for its reason (:data:`NOT_RUN`): the install commands and pytest itself (CI runs those), and
commands that need what a test folder cannot give (a remote Dask scheduler).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # about 2 min: every shell block of the manual, run as written

ROOT = Path(__file__).resolve().parent.parent
#: The manual: README and the guide it points to.
MANUAL = "\n".join(
    (ROOT / name).read_text(encoding="utf-8") for name in ("README.md", "docs/guide.md")
)
#: Commands not run here (matched at the start of a line), and why.
NOT_RUN = {
    "python -m pip install": "installs the package (CI and the Quick start do that)",
    "python -m pytest": "the test suite itself / the benchmarks",
    "gjmctl play": "blocks, serving playback until Ctrl-C (tests/test_cli_exits.py runs it)",
}
#: Arguments that name what a test folder cannot have.
NEEDS_OUTSIDE = ("tcp://HOST",)


def commands() -> list[list[str]]:
    """Each bash block's commands, in order, comments and continuations resolved."""
    blocks = []
    for block in re.findall(r"```bash\n(.+?)\n```", MANUAL, flags=re.DOTALL):
        joined = block.replace("\\\n", " ")
        lines = [shlex.split(line, comments=True) for line in joined.splitlines()]
        commands_of_block = []
        for words in lines:  # "a && b" is two commands, the second only if the first worked
            text = shlex.join(words)
            commands_of_block += [part.strip() for part in text.split(" '&&' ") if part.strip()]
        blocks.append(commands_of_block)
    return blocks


def runnable(command: str) -> bool:
    """Whether the test runs ``command`` (not in :data:`NOT_RUN`, nothing from outside)."""
    if any(command.startswith(prefix) for prefix in NOT_RUN):
        return False
    return not any(outside in command for outside in NEEDS_OUTSIDE)


BLOCKS = [block for block in commands() if any(runnable(command) for command in block)]


def test_every_gjmctl_command_in_the_readme_is_run_or_listed() -> None:
    every = [command for block in commands() for command in block]
    assert every, "no shell commands found"
    for command in every:
        assert (
            runnable(command)
            or any(command.startswith(p) for p in NOT_RUN)
            or any(outside in command for outside in NEEDS_OUTSIDE)
        ), command
    assert sum(runnable(c) for c in every) >= 5


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_a_readme_command_block_runs_as_written(index: int, tmp_path: Path) -> None:
    (tmp_path / "docs" / "img").mkdir(parents=True)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    }
    for command in BLOCKS[index]:
        if not runnable(command):
            continue
        words = shlex.split(command)
        if words[0] == "gjmctl":
            words = [sys.executable, "-m", "gjmctl", *words[1:]]
        result = subprocess.run(
            words, cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env, check=False
        )
        assert result.returncode == 0, (
            f"{command}\n{result.stdout[-1500:]}\n{result.stderr[-1500:]}"
        )
        assert "Traceback" not in result.stderr, command
