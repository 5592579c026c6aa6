"""What every command group shares: the exit statuses, one-line messages, the parser.

The parser is :class:`Parser`: argparse with one-line errors, and a subcommand's
arguments added only when that subcommand is parsed or its help shown (``arguments=``),
so that building the whole command line imports none of the modules a subcommand needs.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NoReturn

from gjmctl.exceptions import one_line

#: Exit statuses: a user mistake or refused output, a divergence or failed final write, Ctrl-C,
#: a closed output pipe (128 + SIGPIPE, as a shell tool killed by it).
USER_ERROR, RUN_FAILED, INTERRUPTED, BROKEN_PIPE = 2, 1, 130, 141

#: What a command group adds to the parser: its subcommands, each with its handler.
Commands = argparse._SubParsersAction


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``gjmctl: error: ...``, status 2), as every other mistake.

    Args:
        *args: As :class:`argparse.ArgumentParser`.
        arguments: Adds this parser's arguments when it is first used (parsed, or its
            usage or help formatted) rather than when the command line is built; a
            subcommand whose arguments need a heavy module imports it only then.
        **kwargs: As :class:`argparse.ArgumentParser`.
    """

    def __init__(
        self,
        *args: Any,
        arguments: Callable[[argparse.ArgumentParser], None] | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(*args, **kwargs)
        self._pending = arguments

    def _complete(self) -> None:
        if self._pending is not None:
            add, self._pending = self._pending, None
            add(self)

    def parse_known_args(
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        """As :meth:`argparse.ArgumentParser.parse_known_args`, the arguments added first."""
        self._complete()
        return super().parse_known_args(args, namespace)

    def format_usage(self) -> str:
        """As :meth:`argparse.ArgumentParser.format_usage`, the arguments added first."""
        self._complete()
        return super().format_usage()

    def format_help(self) -> str:
        """As :meth:`argparse.ArgumentParser.format_help`, the arguments added first."""
        self._complete()
        return super().format_help()

    def error(self, message: str) -> NoReturn:
        """Print the mistake as one line and exit with status 2."""
        hint = f" (see {self.prog} --help)"
        self.exit(USER_ERROR, f"gjmctl: error: {one_line(message)}{hint}\n")


def say(line: str) -> None:
    """One line on stderr (never an exception: stderr may be closed too)."""
    with contextlib.suppress(OSError, ValueError):
        print(one_line(line), file=sys.stderr, flush=True)


def port(text: str) -> int:
    """A TCP port number, 1–65535 (argparse type)."""
    try:
        number = int(text)
    except ValueError:
        number = -1
    if not 1 <= number <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port; valid ports: 1-65535")
    return number


def positive(text: str) -> int:
    """A whole number ≥ 1 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number, at least 1")
    return value


@contextlib.contextmanager
def one_line_warnings() -> Iterator[None]:
    """Print each warning as ``gjmctl: warning: ...`` on one line, while the command runs."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        say(f"gjmctl: warning: {one_line(str(message))}")

    shown = warnings.showwarning
    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = shown


def quiet_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null so the exit flush raises nothing."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
