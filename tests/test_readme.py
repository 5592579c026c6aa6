"""README stays true: its Quick start matches .ci/run and it names every bundled scenario."""

from __future__ import annotations

import re
from pathlib import Path

from gjmctl.scenario import bundled_scenarios

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def quick_start_commands() -> list[str]:
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_quick_start_has_the_main_job_and_the_test_command():
    main_job, tests = quick_start_commands()
    assert main_job == "python -m pip install -e . && gjmctl run sixdof_basic"
    assert tests in (ROOT / ".ci" / "run").read_text()


def test_every_bundled_scenario_is_in_the_readme():
    for name in bundled_scenarios():
        base = re.sub(r"\d+$", "", name)  # planar_case1..3 appear as one row
        assert f"`{name}`" in README or f"`{base}" in README, name
