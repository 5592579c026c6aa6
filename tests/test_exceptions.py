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
