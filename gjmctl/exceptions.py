"""Exceptions raised by gjmctl.

Every exception a user can trigger derives from :class:`GjmctlError`, names the
file, field or frame at fault and, where there is a finite set of valid
choices, lists them. Pinocchio's own exceptions never reach the user for a
user mistake: they are caught and re-raised as one of these, ``from`` the
original so the cause stays visible in a traceback.

Every exception class of the package is defined here; the modules that raise
them import them from here (and the old import paths, such as
``gjmctl.record.RunRecordError``, keep working). The hierarchy, with the
built-in class each one also derives from where it has one::

    GjmctlError (Exception)
    ├── ModelFileError          a robot description file is missing or malformed
    ├── ModelError              a readable description that is not a valid robot
    │   └── GraspError          a grasp that does not put a hand on the object
    ├── UnknownNameError        (KeyError) a name that is not one of the valid ones
    ├── StateError              (ValueError) a state vector of the wrong size or values
    ├── GainError               (ValueError) an invalid controller parameter
    ├── ControllerError         (RuntimeError) a law that cannot compute or give a command
    ├── TrajectoryError         (ValueError) invalid trajectory parameters
    ├── ScenarioError           a scenario file's key, type or value
    ├── DivergenceError         a run that exploded; .record holds the partial record
    ├── RunRecordError          a file that is not a gjmctl run record
    ├── OutputError             an output path that cannot or must not be written
    │   └── RecordWriteError    a finished run whose record could not be saved where asked
    ├── SweepError              a sweep's fields, values, directory or cluster
    ├── PlaybackError           the meshcat server could not be started or reached
    ├── MissingDependencyError  (ImportError) an optional package that is not installed
    ├── ShareError              (ValueError) object shares A_h that are not valid
    ├── RobotIndexError         (IndexError) a robot index outside 0, …, M − 1
    ├── FaultError              (ValueError) a robot breakdown that cannot happen
    └── ObserverError           (ValueError) an invalid observer parameter

Every message is one line: a message given with line breaks in it (a NumPy
array, another library's text) is joined into one.

The word *error* is kept for pose errors in the control sense (e_L, e_A);
Python errors are called *exceptions* in this package's documentation.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from typing import Any


class GjmctlError(Exception):
    """Base class of every exception gjmctl raises on purpose; its message is one line."""

    def __init__(self, *args: object) -> None:
        if args and isinstance(args[0], str):
            args = (one_line(args[0]), *args[1:])
        super().__init__(*args)


def one_line(text: str) -> str:
    """``text`` on one line, as every message of a :class:`GjmctlError`.

    Line breaks (and the blanks around them) become one space; other control
    characters (say, in a file name) are written as Python escapes.
    """
    if "\n" in text or "\r" in text:
        text = " ".join(part.strip() for part in re.split(r"[\r\n]+", text) if part.strip())
    return _CONTROL.sub(lambda match: match.group().encode("unicode_escape").decode(), text)


_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029]")


class ModelFileError(GjmctlError):
    """A robot description file is missing, unreadable or malformed."""


class ModelError(GjmctlError):
    """A robot description is readable but not a valid free-floating robot."""


class UnknownNameError(GjmctlError, KeyError):
    """A name (model, frame, arm, scenario, field, ...) is not one of the valid ones.

    The message says which valid names are closest (:func:`did_you_mean`) and
    lists them all, unless there is a close one and a ``hint`` says where the
    whole list is (``gjmctl scenarios lists all``).

    Attributes:
        kind: What was looked up, e.g. ``"frame"``.
        name: The name asked for.
        valid: The names that would have been accepted.
        suggestions: The closest of them (:func:`close_names`), best first; may be empty.
    """

    def __init__(
        self, kind: str, name: str, valid: Iterable[str], where: str = "", hint: str = ""
    ) -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        self.suggestions = close_names(name, self.valid)
        location = f" in {where}" if where else ""
        listing = f"valid {kind} names: {', '.join(self.valid)}"
        if self.suggestions:
            tail = f"{did_you_mean(name, self.valid)} ({hint or listing})"
        else:
            tail = listing + (f" ({hint})" if hint else "")
        super().__init__(f"unknown {kind} {name!r}{location}; {tail}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


#: How many close names a "did you mean" offers at most, how alike they must be
#: (:class:`difflib.SequenceMatcher`'s ratio, 0 to 1), and how much less alike than the
#: closest one they may be.
CLOSE_NAMES, CLOSENESS, CLOSENESS_GAP = 3, 0.6, 0.1


def close_names(name: object, valid: Iterable[str]) -> list[str]:
    """The valid names closest to ``name``, best first (none alike enough: empty).

    Case is ignored (``kl`` finds ``kL`` and ``KL``, and nothing else then), and a
    name without a dot is also compared with the part after the dot of ``section.key``
    names (``duration`` finds ``simulation.duration``). Only names about as close as
    the closest are offered (within :data:`CLOSENESS_GAP` of its ratio).
    """
    text = str(name).lower()
    same = [candidate for candidate in dict.fromkeys(valid) if candidate.lower() == text]
    if same:  # only the case differs
        return sorted(same, key=lambda c: -difflib.SequenceMatcher(None, str(name), c).ratio())
    scores: dict[str, float] = {}
    for candidate in dict.fromkeys(valid):
        parts = [candidate.lower()]
        if "." not in text and "." in candidate:
            parts.append(candidate.rsplit(".", 1)[1].lower())
        scores[candidate] = max(difflib.SequenceMatcher(None, text, part).ratio() for part in parts)
    ranked = sorted(
        (-score, candidate) for candidate, score in scores.items() if score >= CLOSENESS
    )
    if not ranked:
        return []
    best = -ranked[0][0]
    return [candidate for score, candidate in ranked if -score >= best - CLOSENESS_GAP][
        :CLOSE_NAMES
    ]


def did_you_mean(name: object, valid: Iterable[str]) -> str:
    """``"did you mean 'a'?"`` for the closest valid names, or ``""`` when none is close.

    Two or three names read ``'a' or 'b'``, ``'a', 'b' or 'c'`` (:func:`close_names`).
    The one place every "did you mean" of the package is phrased: unknown
    names (:class:`UnknownNameError`), scenario sections and keys.
    """
    found = [repr(candidate) for candidate in close_names(name, valid)]
    if not found:
        return ""
    names = found[0] if len(found) == 1 else f"{', '.join(found[:-1])} or {found[-1]}"
    return f"did you mean {names}?"


class StateError(GjmctlError, ValueError):
    """A state vector (joint angles, rates, base pose) has the wrong size or values."""


class GainError(GjmctlError, ValueError):
    """A controller parameter (gain, saturation limit, period) is invalid.

    The message names the parameter and says what was expected.
    """


class ControllerError(GjmctlError, RuntimeError):
    """A controller cannot compute a command (e.g. an exactly singular GJM, a missing hold).

    Also: what a controller returned in a run is not a command, or it raised
    (:mod:`gjmctl.sim.controller_checks`: the controller, the period and what was wrong are
    named, its own exception is the ``__cause__``).
    """


class TrajectoryError(GjmctlError, ValueError):
    """A desired trajectory's parameters are invalid (shape, duration, rotation)."""


class ScenarioError(GjmctlError):
    """A scenario file is missing, not TOML, or has a wrong key or value."""


class DivergenceError(GjmctlError):
    """The simulated state became non-finite or exploded; ``record`` holds the steps so far.

    Attributes:
        record: The partial run record (``complete: false``).
    """

    def __init__(self, message: str, record: Any) -> None:  # a gjmctl.record.RunRecord
        super().__init__(message)
        self.record = record


class RunRecordError(GjmctlError):
    """A file is not a readable gjmctl run record."""


class OutputError(GjmctlError):
    """An output path that cannot or must not be written.

    Raised before a run starts when its record could not be saved there: the
    path is a folder, a FIFO, a device or another non-regular file (never
    replaced), or its folder cannot be created or written.
    """


class RecordWriteError(OutputError):
    """A run ended but its record could not be written where asked.

    The record was saved in the temporary folder instead; the message says
    where.

    Attributes:
        record: The run record; ``record.path`` is the copy in the temporary folder
            (``None`` if even that failed).
    """

    def __init__(self, message: str, record: Any) -> None:  # a gjmctl.record.RunRecord
        super().__init__(message)
        self.record = record


class SweepError(GjmctlError):
    """A sweep's fields, values, directory or cluster are not usable."""


class MissingDependencyError(GjmctlError, ImportError):
    """An optional package a feature needs is not installed; the message says what to install."""


class PlaybackError(GjmctlError):
    """The meshcat server could not be started or reached."""


class GraspError(ModelError):
    """A grasp pose does not put the robot's hand on the object (or there is one per robot)."""


class ShareError(GjmctlError, ValueError):
    """Object shares A_h (eq. (44)–(46)) that are not diagonal or do not sum to E."""


class RobotIndexError(GjmctlError, IndexError):
    """A robot index that is not one of the cooperative system's robots.

    Attributes:
        index: The index asked for.
        count: Number of robots M; the valid indices are 0, …, M − 1.
    """

    def __init__(self, index: object, count: int) -> None:
        self.index = index
        self.count = count
        valid = ", ".join(str(h) for h in range(count))
        super().__init__(
            f"unknown robot index {index!r}; this system has {count} robot(s), "
            f"valid robot indices: {valid}"
        )


class FaultError(GjmctlError, ValueError):
    """A robot breakdown that cannot happen: time outside the run, unknown mode, repeated."""


class ObserverError(GjmctlError, ValueError):
    """An observer parameter is invalid."""
