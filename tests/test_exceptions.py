"""One exception hierarchy: every class in gjmctl.exceptions, none defined elsewhere."""

from __future__ import annotations

import ast
import builtins
import inspect
from pathlib import Path

import pytest

import gjmctl
from gjmctl import exceptions

PACKAGE = Path(gjmctl.__file__).parent
EXCEPTION_CLASSES = [
    value
    for value in vars(exceptions).values()
    if inspect.isclass(value)
    and issubclass(value, BaseException)
    and value.__module__ == exceptions.__name__
]
#: Built-in exception classes; warnings are not exceptions a user handles, so they may
#: live beside the code that issues them.
BUILTIN_EXCEPTIONS = {
    name
    for name, value in vars(builtins).items()
    if inspect.isclass(value)
    and issubclass(value, BaseException)
    and not issubclass(value, Warning)
}


def _is_exception_base(base: ast.expr) -> bool:
    """Whether a class base, as written, names an exception class."""
    name = base.attr if isinstance(base, ast.Attribute) else getattr(base, "id", "")
    return (
        name in BUILTIN_EXCEPTIONS
        or name in {cls.__name__ for cls in EXCEPTION_CLASSES}
        or name.endswith(("Error", "Exception"))
    )


def test_hierarchy_has_the_documented_classes() -> None:
    names = {cls.__name__ for cls in EXCEPTION_CLASSES}
    for documented in ("GraspError", "DivergenceError", "RunRecordError", "ScenarioError"):
        assert documented in names
    for name in names:  # the module docstring's tree names every class
        assert name in exceptions.__doc__


@pytest.mark.parametrize("cls", EXCEPTION_CLASSES, ids=lambda cls: cls.__name__)
def test_every_exception_derives_from_gjmctl_error(cls: type) -> None:
    assert issubclass(cls, exceptions.GjmctlError)


def test_no_module_but_exceptions_defines_an_exception() -> None:
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "exceptions.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef) and any(map(_is_exception_base, node.bases)):
                offenders.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno} {node.name}")
    assert not offenders, "exception classes outside gjmctl/exceptions.py: " + ", ".join(offenders)


def test_old_import_paths_still_work() -> None:
    from gjmctl.coop.observer import ObserverError
    from gjmctl.record import RunRecordError
    from gjmctl.sim.spec import ScenarioError

    assert ObserverError is exceptions.ObserverError
    assert RunRecordError is exceptions.RunRecordError
    assert ScenarioError is exceptions.ScenarioError
    assert gjmctl.DivergenceError is exceptions.DivergenceError
    assert gjmctl.coop.GraspError is exceptions.GraspError


def test_divergence_error_carries_its_record() -> None:
    record = object()
    error = exceptions.DivergenceError("exploded", record)
    assert error.record is record
    assert str(error) == "exploded"


@pytest.mark.parametrize(
    ("name", "valid", "expected"),
    [
        ("sixdof_basc", ["sixdof_basic", "sixdof_fast", "planar_case1"], ["sixdof_basic"]),
        ("kl", ["law", "kL", "kA", "KL", "KA"], ["kL", "KL"]),  # case only: nothing else
        ("duration", ["simulation.duration", "initial.theta"], ["simulation.duration"]),
        ("simulaton", ["robot", "simulation", "target"], ["simulation"]),
        ("zzz", ["robot", "simulation", "target"], []),
        ("", ["robot"], []),
    ],
)
def test_close_names_offer_only_names_about_as_close_as_the_closest(name, valid, expected):
    assert exceptions.close_names(name, valid) == expected


def test_did_you_mean_phrases_one_two_or_three_names():
    assert exceptions.did_you_mean("zzz", ["a"]) == ""
    assert exceptions.did_you_mean("sixdf", ["sixdof"]) == "did you mean 'sixdof'?"
    assert exceptions.did_you_mean("kl", ["kL", "KL"]) == "did you mean 'kL' or 'KL'?"
    three = exceptions.did_you_mean("ab", ["abc", "abd", "abe", "abf"])
    assert three == "did you mean 'abc', 'abd' or 'abe'?"


def test_an_unknown_name_says_the_closest_and_lists_them_or_says_where_they_are():
    listed = exceptions.UnknownNameError("model", "sixdf", ["sixdof", "planar3"], "the models")
    assert str(listed) == (
        "unknown model 'sixdf' in the models; did you mean 'sixdof'? "
        "(valid model names: planar3, sixdof)"
    )
    assert listed.suggestions == ["sixdof"] and listed.valid == ["planar3", "sixdof"]
    hinted = exceptions.UnknownNameError("scenario", "sixdof_basc", ["sixdof_basic"], hint="see X")
    assert str(hinted) == "unknown scenario 'sixdof_basc'; did you mean 'sixdof_basic'? (see X)"
    far = exceptions.UnknownNameError("scenario", "zzz", ["sixdof_basic"], hint="see X")
    assert str(far) == "unknown scenario 'zzz'; valid scenario names: sixdof_basic (see X)"
    assert far.suggestions == [] and isinstance(far, KeyError)


def test_the_api_says_did_you_mean_for_scenarios_fields_sections_and_keys():
    from gjmctl.sim.spec import field_info, load_scenario, parse_scenario

    with pytest.raises(exceptions.UnknownNameError, match="did you mean 'sixdof_basic'"):
        load_scenario("sixdof_basc")
    with pytest.raises(exceptions.UnknownNameError, match="did you mean 'simulation'"):
        field_info("simulaton.duration")
    with pytest.raises(exceptions.UnknownNameError, match=r"did you mean 'controller\.kL' or"):
        field_info("controller.kl")
    scenario = load_scenario("sixdof_basic")
    with pytest.raises(exceptions.ScenarioError, match=r"\[controller\]; did you mean 'kL' or"):
        scenario.with_overrides({"controller.kl": 1.0})
    with pytest.raises(exceptions.ScenarioError, match=r"\[simulaton\]; did you mean"):
        scenario.with_overrides({"simulaton.duration": 1.0})
    text = scenario.text.replace("[simulation]", "[simulaton]")
    with pytest.raises(exceptions.ScenarioError, match=r"did you mean 'simulation'\?"):
        parse_scenario(text)
