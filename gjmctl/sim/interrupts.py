"""Ctrl-C during a run (:func:`gjmctl.sim.run`): between two control periods, never in a save.

Python raises :class:`KeyboardInterrupt` wherever the program is: inside a control period,
before its row is recorded (a record of none, if it is the first), or while the record is
written. :class:`PeriodInterrupts` moves it: the run stops after the period it is in, whose
row is recorded, and a Ctrl-C while the record is saved only waits; the record (the complete
one, if the run had finished) is kept and is the exception's ``record``. A period that does
not end (your own law stuck) stops at a further Ctrl-C given :data:`STUCK` seconds after the
first.

It acts only in the main thread and while Python's own handler
(:func:`signal.default_int_handler`) is installed; elsewhere (a sweep's worker thread, a
program with its own SIGINT handling) it changes nothing.
"""

from __future__ import annotations

import signal
import threading
import time
from types import FrameType
from typing import Any

#: Seconds after a first Ctrl-C from which a further one stops a run inside its period [s].
STUCK = 1.0


class PeriodInterrupts:
    """Ctrl-C during one run: raised between periods, held while the record is saved.

    Installed when made, removed by :meth:`close`. The loop calls :meth:`check` after each
    period and sets :attr:`saving` before it saves the record.
    """

    def __init__(self) -> None:
        self.pending = False
        """Whether a Ctrl-C came."""
        self.saving = False
        """Whether the record is being saved (a Ctrl-C then only waits)."""
        self._first: float | None = None
        self._raised = False
        self._previous: Any = None
        main = threading.current_thread() is threading.main_thread()
        if main and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._interrupted)

    def _interrupted(self, signum: int, frame: FrameType | None) -> None:
        now = time.monotonic()
        if self._first is None:
            self._first = now
        elif not self.saving and not self._raised and now - self._first >= STUCK:
            self._raised = True  # a period that does not end: stop inside it
            raise KeyboardInterrupt
        self.pending = True

    def check(self, record: Any = None) -> None:
        """Raise the Ctrl-C that came, once.

        Args:
            record: The run's record, for the exception's ``record`` attribute (after the
                last period; between periods the loop adds the partial one).

        Raises:
            KeyboardInterrupt: A Ctrl-C came and was not raised yet.
        """
        if self.pending and not self._raised:
            self._raised = True
            interrupt = KeyboardInterrupt()
            if record is not None:
                interrupt.record = record  # type: ignore[attr-defined]
            raise interrupt

    def close(self) -> None:
        """Put back the handler that was installed before."""
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
