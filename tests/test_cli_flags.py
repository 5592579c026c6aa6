"""Every numeric flag of every command has a stated range, checked as the command line is parsed.

The flags are found in the parser itself (every argument with a ``type``), so a new numeric
flag is tried here without new code, and fails the first test until it has a range. Values
are generated with hypothesis (derandomized, no example database, as the other property
tests' ``ci`` profile): out of range, non-finite, huge, not numbers, fractions for whole
numbers — one ``gjmctl: error:`` line naming the flag and its valid range, exit 2, nothing
written — and values in range, which parse to themselves. gjmctl runs in-process
(``gjmctl.cli.main``) except for the three defects of the issue, run as a user runs them.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gjmctl.cli import build_parser, main
from gjmctl.cli.common import Bounded
from gjmctl.cli.design_flags import check_run_flags
from gjmctl.sim.digital import MAX_DELAY
from gjmctl.sim.scenario_rules import MAX_STEPS
from gjmctl.sim.spec import load_scenario

#: The arguments a command's numeric flag is tried with (``FLAG=VALUE`` appended); ``{out}`` is
#: an empty temporary folder, which a refused command leaves empty.
COMMANDS = {
    "design": ["design", "sixdof_basic", "-q", "-o", "{out}/designed.toml"],
    "sweep": ["sweep", "planar_case1", "--set", "controller.kL=1e4", "-q", "-o", "{out}/sweep"],
    "play": ["play", "{out}/run.npz", "-o", "{out}/page.html"],
    "plot": ["plot", "{out}/run.npz", "--motion", "-o", "{out}/motion.png"],
}
#: Texts no range takes: non-finite, too long to read, empty, not numbers.
JUNK = ("nan", "NaN", "-nan", "inf", "+inf", "-inf", "1e999", "-1e999", "", " ", "abc", "0x10")
JUNK += ("1,5", "1e", "--", "½", "9" * 5000, "1" + "0" * 400)
#: The design's scenario: its period T and run length.
SCENARIO = load_scenario("sixdof_basic")
PERIOD = SCENARIO.simulation.period
#: Relative margin kept from the duration's edges in periods, where ``duration / T`` rounds.
EDGE = 1e-9


def numeric_flags() -> list[tuple[str, argparse.Action]]:
    """(command, action) for every argument with a ``type``, the top level's included."""
    parser = build_parser()
    (commands,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = [("", action) for action in parser._actions if action.type is not None]
    for name, command in commands.choices.items():
        command.format_help()  # adds the arguments a subcommand adds when it is parsed
        found += [(name, action) for action in command._actions if action.type is not None]
    return found


FLAGS = numeric_flags()


def in_range(bounded: Bounded, text: str) -> bool:
    """Whether ``text`` is a number ``bounded`` takes (the oracle: Python's own parsers)."""
    try:
        value = int(text) if bounded.whole else float(text)
    except ValueError:
        return False
    low_ok = bounded.low < value if bounded.open_low else bounded.low <= value
    return low_ok and value <= bounded.high  # NaN compares false, infinities are out


def outside(bounded: Bounded) -> st.SearchStrategy[str]:
    """Texts out of ``bounded``'s range: below, above, fractions of whole numbers, junk."""
    if bounded.whole:
        low, high = int(bounded.low) + bounded.open_low, int(bounded.high)
        numbers = st.one_of(
            st.integers(max_value=low - 1).map(str),
            st.integers(min_value=high + 1).map(str),
            st.floats(low, high).filter(lambda x: not x.is_integer()).map(repr),
            st.integers(low, high).map(lambda n: f"{n}.0"),  # a float's text: not whole
        )
    else:
        numbers = st.one_of(
            st.floats(max_value=bounded.low, exclude_max=not bounded.open_low).map(repr),
            st.floats(min_value=bounded.high, exclude_min=True).map(repr),
        )
    texts = st.one_of(numbers, st.sampled_from(JUNK), st.text(max_size=8))
    return texts.filter(lambda text: not in_range(bounded, text))  # -0.0 is 0, "1" is 1


def inside(bounded: Bounded) -> st.SearchStrategy[str]:
    """Texts in ``bounded``'s range, as a user writes them (repr, str, exponents)."""
    if bounded.whole:
        return st.integers(int(bounded.low) + bounded.open_low, int(bounded.high)).map(str)
    values = st.floats(bounded.low, bounded.high, exclude_min=bounded.open_low)
    return st.one_of(values.map(repr), values.map(lambda x: f"{x:.3e}")).filter(
        lambda text: in_range(bounded, text)  # a rounded exponent form may leave the range
    )


def run(argv: list[str]) -> tuple[int, str, str]:
    """``gjmctl ARGV`` in-process: the status, stdout and stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def argv_for(command: str, folder: Path, *extra: str) -> list[str]:
    return [part.format(out=folder) for part in COMMANDS[command]] + list(extra)


def one_error(status: int, out: str, err: str) -> str:
    """The one error line of a refused command (status 2, nothing else printed)."""
    assert status == 2, (status, err)
    assert out == "" and "Traceback" not in err, err
    assert err.count("\n") == 1 and err.startswith("gjmctl: error: "), err
    return err


def test_every_numeric_flag_states_its_range_in_its_help() -> None:
    assert {command for command, _ in FLAGS} <= set(COMMANDS)  # each command is tried below
    assert len(FLAGS) >= 6  # design's four, sweep's --workers, play's --port
    for command, action in FLAGS:
        flag = action.option_strings[-1]
        assert isinstance(action.type, Bounded), (command, flag, action.type)
        assert action.type.range in " ".join(action.help.split()), (command, flag)
        status, out, _ = run([command, "--help"] if command else ["--help"])
        assert status == 0 and action.type.range in " ".join(out.split()), (command, flag)


def test_out_of_range_values_are_one_line_naming_the_flag_and_its_range(tmp_path: Path) -> None:
    tried: set[str] = set()

    @settings(max_examples=400, deadline=None, derandomize=True, database=None)
    @given(st.data())
    def check(data: st.DataObject) -> None:
        command, action = data.draw(st.sampled_from(FLAGS))
        text = data.draw(outside(action.type))
        flag = action.option_strings[-1]
        folder = tmp_path / "out"
        folder.mkdir(exist_ok=True)
        error = one_error(*run(argv_for(command, folder, f"{flag}={text}")))
        assert error.startswith(f"gjmctl: error: argument {flag}: "), error
        assert f"valid: {action.type.range}" in error, error
        assert list(folder.iterdir()) == []  # refused before anything was written
        tried.add(flag)

    check()
    assert tried == {action.option_strings[-1] for _, action in FLAGS}


def test_values_in_range_parse_to_themselves(tmp_path: Path) -> None:
    @settings(max_examples=300, deadline=None, derandomize=True, database=None)
    @given(st.data())
    def check(data: st.DataObject) -> None:
        command, action = data.draw(st.sampled_from(FLAGS))
        text = data.draw(inside(action.type))
        flag = action.option_strings[-1]
        parsed = build_parser().parse_args(argv_for(command, tmp_path, f"{flag}={text}"))
        value = getattr(parsed, action.dest)
        if isinstance(action, argparse._AppendAction):  # a repeatable flag, given once
            (value,) = value
        expected = int(text) if action.type.whole else float(text)
        assert value == expected and type(value) is type(expected), (flag, text, value)

    check()


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(
    duration=st.floats(PERIOD, MAX_STEPS * PERIOD * (1 - EDGE)),
    fraction=st.floats(0.0, 1.0),
)
def test_a_duration_and_delay_within_the_run_are_accepted(duration: float, fraction: float):
    periods = round(duration / PERIOD)
    delay = fraction * min(MAX_DELAY, periods)
    check_run_flags(SCENARIO, delay, duration)  # raises nothing
    check_run_flags(SCENARIO, None, duration)


def test_a_duration_or_delay_the_run_cannot_hold_is_one_line(tmp_path: Path) -> None:
    steps = f"valid: 1 to {MAX_STEPS} periods ({PERIOD:g} to {MAX_STEPS * PERIOD:g} s)"

    @settings(max_examples=200, deadline=None, derandomize=True, database=None)
    @given(
        st.one_of(
            st.tuples(
                st.one_of(  # more than MAX_STEPS periods, or less than half of one
                    st.floats(MAX_STEPS * PERIOD * (1 + EDGE), 1e15),
                    st.floats(0.0, 0.5 * PERIOD * (1 - EDGE), exclude_min=True),
                ),
                st.none(),
            ),
            st.tuples(  # a run of fewer periods than the delay
                # from 1 % of the way to MAX_DELAY: a delay that rounds to the periods is theirs
                st.floats(PERIOD, (MAX_DELAY - 1) * PERIOD),
                st.floats(0.01, 1.0),
            ),
        )
    )
    def check(case: tuple[float, float | None]) -> None:
        duration, fraction = case
        flags = [f"--duration={duration!r}"]
        periods = round(duration / PERIOD)
        if fraction is not None:
            delay = periods + fraction * (MAX_DELAY - periods)
            flags.append(f"--delay={delay!r}")
        error = one_error(*run(argv_for("design", tmp_path, *flags)))
        if fraction is None:
            assert (
                error.startswith(f"gjmctl: error: --duration {duration:g} s is ") and steps in error
            )
        else:
            assert error.startswith("gjmctl: error: --delay ")
            assert f"valid: 0 to {periods} periods" in error, error
        assert list(tmp_path.iterdir()) == []

    check()


@pytest.mark.parametrize("flag", ["--margin=0.5", "--delay=1", "--duration=2", "--dispersion=3"])
def test_the_delay_region_refuses_the_numeric_flags_it_does_not_use(flag: str):
    error = one_error(*run(["design", "sixdof_basic", "--delay-region", "-q", flag]))
    assert f"{flag.split('=')[0]} does not apply" in error


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["design", "sixdof_basic", "--delay", "1e9"], "valid: numbers from 0 to 100"),
        (["design", "sixdof_dispersed", "--dispersion", "100000000"], "from 1 to 100000"),
        (["sweep", "planar_case1", "--set", "controller.kL=1", "--workers", "100000"], "to 256"),
    ],
)
def test_the_issues_flags_end_in_one_line_at_once(argv: list[str], expected: str, tmp_path: Path):
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "gjmctl", *argv, "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
        timeout=120,
    )
    seconds = time.perf_counter() - started
    error = one_error(done.returncode, done.stdout, done.stderr)
    assert f"argument {argv[-2]}: '{argv[-1]}'" in error and expected in error
    assert list(tmp_path.iterdir()) == []
    # Parsed before anything loads: the interpreter's start and the imports (about 1 s here,
    # against a traceback for --delay 1e9 and months for --dispersion 1e8); 30 s on a busy CI.
    assert seconds < 30.0, seconds


def test_the_python_api_keeps_the_same_limits(tmp_path: Path) -> None:
    from gjmctl.design.dispersed import MAX_MODELS, check_models
    from gjmctl.design.suggest import design_scenario
    from gjmctl.exceptions import GainError, ScenarioError, SweepError
    from gjmctl.sweep import sweep
    from gjmctl.sweep.cluster import MAX_WORKERS

    for delay in (-1.0, math.nextafter(MAX_DELAY, math.inf), math.nan, 1e9):  # before any run
        with pytest.raises(GainError, match=f"from 0 to {MAX_DELAY:g} .* got {delay!r}$"):
            design_scenario(SCENARIO, delay=delay)
    with pytest.raises(ScenarioError, match=f"from 1 to {MAX_MODELS}, got {MAX_MODELS + 1}$"):
        check_models(MAX_MODELS + 1)
    with pytest.raises(
        SweepError, match=f"workers = {MAX_WORKERS + 1}; .* from 1 to {MAX_WORKERS}"
    ):
        sweep("planar_case1", {"controller.kL": "1e4"}, tmp_path / "sweep", workers=MAX_WORKERS + 1)
    assert not (tmp_path / "sweep").exists()
