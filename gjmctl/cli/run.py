"""``gjmctl run SCENARIO`` and ``gjmctl scenarios``: a scenario run, the bundled ones listed.

``run`` imports the simulation (:mod:`gjmctl.sim`) and, unless ``-q``, tqdm for its
progress bar, and nothing else: no design, sweep or viz module.
"""

from __future__ import annotations

import argparse
import contextlib
from typing import Any

from gjmctl.cli.common import INTERRUPTED, RUN_FAILED, Commands, say


def _progress_bar(total: int, name: str, quiet: bool) -> contextlib.AbstractContextManager[Any]:
    """A tqdm bar of ``total`` steps, or ``None`` (as a context) with ``-q``: no tqdm then."""
    if quiet:
        return contextlib.nullcontext()
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="step")


def _run(arguments: argparse.Namespace) -> int:
    from gjmctl.exceptions import DivergenceError
    from gjmctl.file_io import check_output, plain_file_name
    from gjmctl.sim import build, load_scenario, run
    from gjmctl.summary import summarize

    scenario = load_scenario(arguments.scenario)
    # A default name from the scenario is a plain file name in the working folder.
    output = arguments.output
    if output is None:
        output = plain_file_name(scenario.name, ".npz")
    check_output(output, "run record")  # before the (slow) build: refused outputs exit 2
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
            kept = record.save_error or f"partial record kept in {record.path}"
            say(f"gjmctl: {record.meta['status']}; {kept}")
            return INTERRUPTED
    summary = summarize(record)
    print(f"{scenario.name}: {record.meta['status']}, record {output}")
    if record.meta.get("route") == "python":  # the compiled period did not apply: say why
        print(f"route: the loop's Python step ({record.meta['route_reason']})")
    print("\n".join(summary.lines()))
    return 0


def _scenarios(arguments: argparse.Namespace) -> int:
    from gjmctl.sim import bundled_scenarios, load_scenario

    for name in bundled_scenarios():
        print(f"{name:<28} {load_scenario(name).description or ''}")
    return 0


def add_commands(commands: Commands) -> None:
    """``gjmctl run`` and ``gjmctl scenarios``."""
    run = commands.add_parser("run", help="run a scenario and save its record")
    run.add_argument("scenario", help="bundled scenario name (see `gjmctl scenarios`) or TOML path")
    run.add_argument("-o", "--output", help="run record to write (default SCENARIO.npz)")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=_run)
    listing = commands.add_parser("scenarios", help="list the bundled scenarios")
    listing.set_defaults(handler=_scenarios)
