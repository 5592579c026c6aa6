"""What every command group shares: the exit statuses, one-line messages, the parser.

The parser is :class:`Parser`: argparse with one-line errors, examples at the end of
each help (``examples=``), and a subcommand's arguments added only when that subcommand
is parsed or its help shown (``arguments=``), so that building the whole command line
imports none of the modules a subcommand needs. Every numeric flag's type is a
:class:`Bounded` range, checked as the command line is parsed (before any scenario,
model or cluster is loaded) and stated in the flag's help.

A command that replaces an existing file says so on stderr, one line after it ran
(``gjmctl: note: replaced run.npz``): :func:`noting_replaced` watches the outputs a
subcommand names (``set_defaults(outputs=(...))``) and those its handler passes to
:func:`watch` (a default output it works out).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import stat
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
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
        examples: Command lines the help ends with, under ``examples:`` (the help's
            text is kept as written: :class:`argparse.RawDescriptionHelpFormatter`).
        **kwargs: As :class:`argparse.ArgumentParser`.
    """

    def __init__(
        self,
        *args: Any,
        arguments: Callable[[argparse.ArgumentParser], None] | None = None,
        examples: Sequence[str] = (),
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        if examples:
            kwargs.setdefault("epilog", "examples:\n" + "\n".join(f"  {x}" for x in examples))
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

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        """As argparse's, except that ``--flag=--`` gives the flag the value ``--``.

        Python 3.11's argparse drops a ``--`` given as an option's value and sets the
        option to ``[]``, past its type: ``--delay=--`` would reach the command as a list.
        """
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            value = self._get_value(action, "--")
            self._check_value(action, value)
            return value
        return super()._get_values(action, arg_strings)

    def error(self, message: str) -> NoReturn:
        """Print the mistake as one line and exit with status 2."""
        hint = f" (see {self.prog} --help)"
        self.exit(USER_ERROR, f"gjmctl: error: {one_line(message)}{hint}\n")


class Version(argparse.Action):
    """``--version``: one line, ``gjmctl X.Y.Z (Pinocchio A.B.C, Python D.E.F)``, then exit 0.

    The line is made when asked; it loads nothing the package has not loaded.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        kwargs.setdefault("help", "print the versions of gjmctl, Pinocchio and Python, and exit")
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> NoReturn:
        """Print the line and exit with status 0."""
        print(version_line())
        parser.exit(0)


def version_line() -> str:
    """``gjmctl X.Y.Z (Pinocchio A.B.C, Python D.E.F)``."""
    import platform

    import pinocchio  # loaded already: the package runs on it

    from gjmctl._version import __version__

    return (
        f"gjmctl {__version__} (Pinocchio {pinocchio.__version__}, "
        f"Python {platform.python_version()})"
    )


_WATCHED: dict[str, tuple[int, ...] | None] = {}


def _signature(path: str) -> tuple[int, ...] | None:
    """A regular file's device, inode, time and size (``None``: no regular file there)."""
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    if not stat.S_ISREG(info.st_mode):
        return None
    return info.st_dev, info.st_ino, info.st_mtime_ns, info.st_size


def watch(path: str | os.PathLike | None) -> None:
    """Note the file at ``path`` now, so that the command says if it replaces it (module doc)."""
    if path is not None and os.fspath(path):
        _WATCHED.setdefault(os.fspath(path), _signature(os.fspath(path)))


@contextlib.contextmanager
def noting_replaced(arguments: argparse.Namespace) -> Iterator[None]:
    """After the command: ``gjmctl: note: replaced PATH`` for each watched file it replaced.

    The outputs named by ``arguments.outputs`` (attribute names) are watched first.
    """
    _WATCHED.clear()
    _KEPT_ELSEWHERE.clear()
    for name in getattr(arguments, "outputs", ()):
        value = getattr(arguments, name, None)
        watch(value if isinstance(value, str) else None)
    try:
        yield
    finally:
        for path, before in _WATCHED.items():
            if before is not None and _signature(path) not in (None, before):
                say(f"gjmctl: note: replaced {path}")
        _WATCHED.clear()


_KEPT_ELSEWHERE: list[str] = []


def keep(path: str, what: str, write: Callable[..., object], *before: object) -> Path | str:
    """``write(*before, path)``, or, when that fails, into the temporary folder.

    For ``design``'s outputs: the command's last line then says where (:func:`kept_elsewhere`),
    as ``run`` does for its record (:func:`gjmctl.file_io.write_or_keep`).

    Returns:
        Where it was written, or ``"(not written)"``.
    """
    from gjmctl.file_io import plain_file_name, write_or_keep

    stem = plain_file_name(Path(path).stem, "")
    written, why = write_or_keep(path, lambda to: write(*before, to), what, stem, Path(path).suffix)
    if why is not None:
        _KEPT_ELSEWHERE.append(why)
    return written or "(not written)"


def kept_elsewhere() -> int:
    """The status after :func:`keep`: 0, or 1 (:data:`RUN_FAILED`) after one line saying where.

    The line names each output that could not be written and where it went instead.
    """
    if not _KEPT_ELSEWHERE:
        return 0
    say(f"gjmctl: error: {'; '.join(_KEPT_ELSEWHERE)}")
    _KEPT_ELSEWHERE.clear()
    return RUN_FAILED


def say(line: str) -> None:
    """One line on stderr (never an exception: stderr may be closed too)."""
    with contextlib.suppress(OSError, ValueError):
        print(one_line(line), file=sys.stderr, flush=True)


@dataclasses.dataclass(frozen=True)
class Bounded:
    """An argparse type: a finite number in a stated range, which its error and help state.

    ``Bounded("a TCP port", 1, 65535, whole=True)("70000")`` raises
    ``'70000' is not a TCP port; valid: whole numbers from 1 to 65535``, which argparse
    prints after the flag's name; ``nan``, ``inf`` and numbers too long to read are out
    of every range.

    Attributes:
        what: What the number is, for the message (``"a TCP port"``).
        low: The smallest valid value (excluded with ``open_low``).
        high: The largest valid value.
        whole: Whole numbers (``int``) only, else any real number (``float``).
        open_low: ``low`` itself is not valid (a range ``(low, high]``).
    """

    what: str
    low: float
    high: float
    whole: bool = False
    open_low: bool = False

    @property
    def range(self) -> str:
        """The valid values in words: ``whole numbers from 1 to 256``, ``numbers in (0, 1]``."""
        kind = "whole numbers" if self.whole else "numbers"
        if self.open_low:
            return f"{kind} in ({self.low:g}, {self.high:g}]"
        return f"{kind} from {self.low:g} to {self.high:g}"

    def __call__(self, text: str) -> int | float:
        """The number ``text`` says (an ``int`` if :attr:`whole`).

        Raises:
            argparse.ArgumentTypeError: Not a number, or not in the range.
        """
        try:
            value = int(text) if self.whole else float(text) + 0.0  # + 0.0: no -0.0
        except ValueError:  # not a number, or an int of more digits than Python reads
            value = math.nan
        above_low = self.low < value if self.open_low else self.low <= value
        if not (above_low and value <= self.high):  # NaN is in no range
            shown = text if len(text) <= 40 else text[:37] + "..."
            raise argparse.ArgumentTypeError(f"{shown!r} is not {self.what}; valid: {self.range}")
        return value


#: ``--port``: a TCP port.
PORT = Bounded("a TCP port", 1, 65535, whole=True)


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
