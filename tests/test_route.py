"""The loop's one routing call (gjmctl.sim.compiled.route): chosen once, recorded, askable.

Which route each bundled scenario takes is stated in docs/performance.md (the table under
"Routes of the bundled scenarios"); this test holds the code to it, so a change of route is a
change of that table, not a silent change of speed.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import gjmctl
from gjmctl.control import TransposeLaw
from gjmctl.exceptions import ScenarioError
from gjmctl.native import compiled
from gjmctl.sim import build, bundled_scenarios, load_scenario, run
from gjmctl.sim.compiled import choose_route
from tests.conftest import SIXDOF_SCENARIO

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "gjmctl"
PERFORMANCE = ROOT / "docs" / "performance.md"

needs_module = pytest.mark.skipif(compiled is None, reason="gjmctl._native is not built")


def _calls(tree: ast.AST, name: str) -> int:
    """Calls of a function named ``name`` in a parsed module."""
    return sum(
        isinstance(node, ast.Call)
        and (getattr(node.func, "id", None) == name or getattr(node.func, "attr", None) == name)
        for node in ast.walk(tree)
    )


def test_the_loop_routes_once_and_nothing_else_routes() -> None:
    """One call of choose_route in gjmctl (in the loop); no type-identity tests anywhere."""
    calls = {}
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if count := _calls(tree, "choose_route"):
            calls[path.relative_to(PACKAGE).as_posix()] = count
        source = path.read_text(encoding="utf-8")
        assert not re.search(r"\btype\([^()]*\) (is|in)\b", source), path
        assert "._loop" not in source, path
    assert calls == {"sim/loop.py": 1}


def documented_routes() -> dict[str, str]:
    """Scenario -> route, from the table in docs/performance.md."""
    text = PERFORMANCE.read_text(encoding="utf-8")
    section = text.split("### Routes of the bundled scenarios", 1)[1].split("\n#", 1)[0]
    rows = re.findall(r"^\| `(\w+)` \| (compiled|python) \|", section, flags=re.MULTILINE)
    return dict(rows)


@needs_module
def test_each_bundled_scenario_takes_the_documented_route() -> None:
    documented = documented_routes()
    assert set(documented) == set(bundled_scenarios())
    taken = {name: choose_route(build(load_scenario(name))).route for name in documented}
    for name, route in taken.items():
        assert route.name == documented[name], (name, route.reason)
        assert (route.reason is None) == (route.name == "compiled"), name


@needs_module
def test_the_record_keeps_the_route_and_why() -> None:
    compiled_run = gjmctl.run_scenario("sixdof_basic", simulation__duration=0.05)
    assert compiled_run.meta["route"] == "compiled"
    assert compiled_run.meta["route_reason"] is None
    dispersed = gjmctl.run_scenario("sixdof_dispersed", simulation__duration=0.05)
    assert dispersed.meta["route"] == "python"
    assert "dispersed plant" in dispersed.meta["route_reason"]
    servos = gjmctl.run_scenario(
        "planar_tracking_velocity", simulation__duration=0.05, digital__delay=0.5
    )
    assert servos.meta["route"] == "python"
    assert "servo periods in Python: digital effects" in servos.meta["route_reason"]


class HalfTorque(TransposeLaw):
    """A law that redefines the torque of (18): it may not take the compiled law."""

    def torque(self, state, errors, gains):
        return 0.5 * super().torque(state, errors, gains)


@needs_module
def test_a_redefined_law_takes_the_python_step_and_the_record_names_the_method() -> None:
    setup = build(
        gjmctl.sim.parse_scenario(SIXDOF_SCENARIO).with_overrides({"simulation.duration": 0.05})
    )
    law = HalfTorque(setup.robot, 150.0, 150.0, [300.0, 150.0, 600.0], [10.0, 10.0, 50.0])
    record = run(setup.with_controller(law))
    assert record.meta["route"] == "python"
    assert "HalfTorque redefines torque of TransposeLaw" in record.meta["route_reason"]


def test_a_user_may_ask_for_the_python_step() -> None:
    record = gjmctl.run_scenario(
        "sixdof_basic", simulation__duration=0.05, simulation__route="python"
    )
    assert record.meta["route"] == "python"
    assert record.meta["route_reason"] == "asked for (route = 'python')"


def test_asking_for_the_compiled_period_where_it_cannot_apply_names_the_reason() -> None:
    with pytest.raises(ScenarioError, match=r"route = 'compiled' does not apply: .*dense"):
        gjmctl.run_scenario(
            "sixdof_basic",
            simulation__duration=0.05,
            simulation__dense_samples=4,
            simulation__route="compiled",
        )


def test_an_unknown_route_is_refused_with_the_valid_ones() -> None:
    with pytest.raises(
        ScenarioError, match=r"simulation.route = 'fast'; valid values: auto, python"
    ):
        load_scenario("sixdof_basic").with_overrides({"simulation.route": "fast"})


@needs_module
def test_a_users_law_on_velocity_servos_keeps_the_compiled_servo_period() -> None:
    """Your own law inside the two-rate converter: the law in Python, the servo periods compiled.

    In Python they would take 2.5x as long (docs/performance.md, "Routes").
    """
    from gjmctl.control import TwoRateConverter

    setup = build(
        load_scenario("planar_tracking_velocity").with_overrides({"simulation.duration": 0.05})
    )
    law = setup.controller.law
    own = HalfTorque(law.robot, 10.0, 10.0, 1.0, 1.0)
    record = run(setup.with_controller(TwoRateConverter(own, setup.period, setup.rate_period)))
    assert record.meta["route"] == "python"
    assert record.meta["route_reason"].endswith("; servo periods compiled")
