"""``gjmctl run SCENARIO`` and ``gjmctl scenarios``: a scenario run, the bundled ones listed.

``run`` imports the simulation (:mod:`gjmctl.sim`) and, unless ``-q``, tqdm for its
progress bar, and nothing else: no design, sweep or viz module. Without ``-o`` it writes
``STEM.npz`` in the working folder, STEM being the scenario file's name (a bundled
scenario's name), not the ``name`` the file may give.

``scenarios`` lists the bundled scenarios and says where their files are;
``scenarios --copy NAME`` writes an editable copy (:func:`gjmctl.sim.copy_scenario`).
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Any

from gjmctl.cli.common import INTERRUPTED, RUN_FAILED, Commands, say, watch
from gjmctl.cli.settings import add_set_argument, load_with_settings


def _progress_bar(total: int, name: str, quiet: bool) -> contextlib.AbstractContextManager[Any]:
    """A tqdm bar of ``total`` steps, or ``None`` (as a context) with ``-q``: no tqdm then."""
    if quiet:
        return contextlib.nullcontext()
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="step")


def _run(arguments: argparse.Namespace) -> int:
    from gjmctl.exceptions import DivergenceError
    from gjmctl.file_io import check_output, plain_file_name
    from gjmctl.sim import build, run
    from gjmctl.summary import summarize

    scenario = load_with_settings(arguments.scenario, arguments.set, "run")
    # A default name from the scenario's file is a plain file name in the working folder.
    output = arguments.output
    if output is None:
        stem = scenario.path.stem if scenario.path is not None else scenario.name
        output = plain_file_name(stem, ".npz")
    check_output(output, "run record")  # before the (slow) build: refused outputs exit 2
    watch(output)
    setup = build(scenario)
    steps = round(setup.duration / setup.period)
    with _progress_bar(steps, scenario.name, arguments.quiet) as bar:
        progress = None if bar is None else lambda step, _: bar.update(1)
        try:
            record = run(setup, output, progress=progress)
        except DivergenceError as exc:
            if bar is not None:
                bar.close()
            kept = exc.record.save_error or f"partial record kept in {exc.record.path}"
            say(f"gjmctl: error: {exc}; {kept}")
            return RUN_FAILED
        except KeyboardInterrupt as interrupt:
            if bar is not None:
                bar.close()
            record = getattr(interrupt, "record", None)
            if record is None:
                raise
            say(f"gjmctl: {_interrupted(record)}")
            return INTERRUPTED
    try:
        summary = summarize(record)
        print(f"{scenario.name}: {record.meta['status']}, record {output}")
        if scenario.overrides:
            print(f"set: {', '.join(scenario.overrides)} (the record keeps the values)")
        if record.meta.get("route") == "python":  # the compiled period did not apply: say why
            print(f"route: the loop's Python step ({record.meta['route_reason']})")
        print("\n".join(summary.lines()))
        if "capture" in record.meta:  # a capture run: what it achieved
            from gjmctl.capture.metrics import capture_metrics

            print("\n".join(capture_metrics(record).lines()))
    except KeyboardInterrupt:  # the record is saved: say where
        say(f"gjmctl: {_interrupted(record)}")
        return INTERRUPTED
    return 0


def _interrupted(record: Any) -> str:
    """What a Ctrl-C of ``gjmctl run`` left: the partial or the complete record, and where."""
    if record.complete:
        return f"interrupted once the run was complete; the record is kept in {record.path}"
    return (
        f"{record.meta['status']}; {record.save_error or f'partial record kept in {record.path}'}"
    )


def _scenarios(arguments: argparse.Namespace) -> int:
    from gjmctl.sim import bundled_scenarios, load_scenario

    if arguments.copy is not None:
        return _copy(arguments)
    if arguments.output is not None:
        from gjmctl.exceptions import GjmctlError

        raise GjmctlError("-o/--output is where --copy NAME writes; give --copy NAME too")
    bundled = bundled_scenarios()
    for name in bundled:
        print(f"{name:<28} {load_scenario(name).description or ''}")
    folder = next(iter(bundled.values())).parent if bundled else None
    print(f"\nfiles: {folder}{'/' if folder else ''}NAME.toml")
    print("an editable copy: gjmctl scenarios --copy NAME [-o FILE_OR_FOLDER]")
    return 0


def _copy(arguments: argparse.Namespace) -> int:
    from gjmctl.sim import copy_scenario, load_scenario
    from gjmctl.sim.scenario_copy import copy_target

    source = load_scenario(arguments.copy)
    stem = source.path.stem if source.path is not None else source.name
    watch(copy_target(arguments.output, stem))
    target = copy_scenario(arguments.copy, arguments.output)
    print(f"{target} (from {source.path}); run it: gjmctl run {_shown(target)}")
    return 0


def _shown(path: Path) -> str:
    import shlex

    return shlex.quote(str(path))


def add_commands(commands: Commands) -> None:
    """``gjmctl run`` and ``gjmctl scenarios``."""
    run = commands.add_parser(
        "run",
        help="run a scenario and save its record",
        description="Run a scenario, save its record and print a summary.",
        examples=(
            "gjmctl run sixdof_basic",
            "gjmctl run sixdof_basic --set simulation.duration=2 --set controller.kL=100",
            "gjmctl run mybasic.toml -o runs/first.npz -q",
        ),
    )
    run.add_argument("scenario", help="bundled scenario name (see `gjmctl scenarios`) or TOML path")
    add_set_argument(run)
    run.add_argument(
        "-o", "--output", help="run record to write (default: STEM.npz, the scenario file's stem)"
    )
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=_run)
    listing = commands.add_parser(
        "scenarios",
        help="list the bundled scenarios, or copy one to edit",
        description="List the bundled scenarios and where their files are, or copy one.",
        examples=(
            "gjmctl scenarios",
            "gjmctl scenarios --copy sixdof_basic -o mybasic.toml",
            "gjmctl scenarios --copy planar_case1 -o my_scenarios/",
        ),
    )
    listing.add_argument(
        "--copy", metavar="NAME", help="write an editable copy of scenario NAME (or a TOML file)"
    )
    listing.add_argument(
        "-o",
        "--output",
        metavar="FILE_OR_FOLDER",
        help="with --copy: the copy, or a folder for NAME.toml (default: NAME.toml here)",
    )
    listing.set_defaults(handler=_scenarios)
