"""The ``gjmctl`` command line: a thin layer over the Python API.

Every subcommand is a few calls into :mod:`gjmctl`; ``main(argv)`` returns the
exit status so tests can call it directly. Nothing ends in a traceback:

* a user mistake (a bad argument, file, scenario, ...; a
  :class:`gjmctl.GjmctlError`) or an output refused before a run prints one
  line, ``gjmctl: error: ...``, and exits with status 2;
* a diverging run, or a finished run whose record could not be written where
  asked (it is then saved in the temporary folder, and the line says where),
  exits with status 1;
* Ctrl-C prints one line (with the partial record's path for ``run``) and
  exits with status 130;
* an existing file a command replaces is named on stderr after it ran
  (``gjmctl: note: replaced run.npz``);
* a closed output pipe (``gjmctl scenarios | head``) ends quietly with status 141.

Warnings are printed as one line each, ``gjmctl: warning: ...``.

One module per command group, each adding its subcommands to the parser and
importing what a subcommand runs only inside its handler (``gjmctl run`` loads no
design, sweep or viz module, nor Dask, meshcat or matplotlib):

* :mod:`~gjmctl.cli.info` — ``info``;
* :mod:`~gjmctl.cli.run` — ``run``, ``scenarios``;
* :mod:`~gjmctl.cli.play` — ``play``;
* :mod:`~gjmctl.cli.plot` — ``plot``;
* :mod:`~gjmctl.cli.sweep` — ``sweep``, ``sweep-plot``;
* :mod:`~gjmctl.cli.design` — ``design`` (with ``--dispersion N``, ``--delay-region``),
  its arguments and the checks of its numeric flags in :mod:`~gjmctl.cli.design_flags`;
* :mod:`~gjmctl.cli.settings` — ``--set SECTION.KEY=VALUE`` (``run``, ``design``, ``sweep``);
* :mod:`~gjmctl.cli.common` — the exit statuses, one-line messages, the parser (every
  help ends with examples), the ranges of numeric flags (:class:`~gjmctl.cli.common.Bounded`),
  ``--version`` and the note of a replaced file.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from gjmctl.cli import design, info, play, plot, run, sweep
from gjmctl.cli.common import (
    BROKEN_PIPE,
    INTERRUPTED,
    RUN_FAILED,
    USER_ERROR,
    Parser,
    Version,
    noting_replaced,
    one_line_warnings,
    quiet_stdout,
    say,
)
from gjmctl.exceptions import GjmctlError, RecordWriteError

#: The command groups, in the order ``gjmctl --help`` lists their subcommands.
GROUPS = (info, run, play, plot, sweep, design)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gjmctl``."""
    parser = Parser(
        prog="gjmctl",
        description="Transpose-GJM control of free-floating space robots.",
        examples=(
            "gjmctl run sixdof_basic --set simulation.duration=2",
            "gjmctl scenarios --copy sixdof_basic -o mybasic.toml",
            "gjmctl plot sixdof_basic.npz -o basic.png",
        ),
    )
    parser.add_argument("--version", action=Version)
    commands = parser.add_subparsers(dest="command", required=True)
    for group in GROUPS:
        group.add_commands(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (module docstring)."""
    try:
        with one_line_warnings():
            try:
                arguments = build_parser().parse_args(argv)
            except SystemExit as exc:  # after --help, or a bad argument: already printed
                return exc.code if isinstance(exc.code, int) else USER_ERROR
            with noting_replaced(arguments):
                status = arguments.handler(arguments)
                sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
            return status
    except RecordWriteError as exc:
        say(f"gjmctl: error: {exc}")
        return RUN_FAILED
    except GjmctlError as exc:
        say(f"gjmctl: error: {exc}")
        return USER_ERROR
    except KeyboardInterrupt:
        say("gjmctl: interrupted")
        return INTERRUPTED
    except BrokenPipeError:
        quiet_stdout()
        return BROKEN_PIPE


__all__ = ["BROKEN_PIPE", "INTERRUPTED", "RUN_FAILED", "USER_ERROR", "build_parser", "main"]
