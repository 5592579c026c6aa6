"""The two pieces of an atomic write (:func:`gjmctl.file_io.write_atomically`) that must hold.

* Its temporary file (:func:`temporary_file`): a write to ``NAME`` goes through
  ``.NAME.gjmctl.tmp`` beside it, locked (``flock``) for as long as the write lasts, then
  renamed into place. A write that is killed (SIGKILL, a power cut) cannot remove it; but
  nobody holds its lock any more, so the next write to the same path takes it over — no
  folder is ever listed to find such files. While a write to the same path is under way, or
  where files cannot be locked (or on Windows), a fresh ``.NAME.gjmctl-XXXXXXXX.tmp``
  serves instead.
* Ctrl-C (:func:`held_interrupts`): Python raises :class:`KeyboardInterrupt` wherever the
  program is, in the middle of a write too; the write runs to its end first, then the
  Ctrl-C is delivered as it would have been. Only in the main thread, and only where the
  SIGINT handler was set from Python; elsewhere (a worker thread) it changes nothing.
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no locks, a killed write's temporary file stays
    fcntl = None  # type: ignore[assignment]


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def held_interrupts() -> Iterator[None]:
    """Run the block to its end; a Ctrl-C that came meanwhile is delivered after it.

    The handler that was installed gets the signal then (by default: ``KeyboardInterrupt``
    raised where the block ends).
    """
    previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
    if previous is None:  # not the main thread, or a handler Python did not install
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            signal.raise_signal(signal.SIGINT)  # to the handler that was there


#: The temporary file of a write to ``NAME``, beside it: ``.NAME`` + this.
TEMPORARY_SUFFIX = ".gjmctl.tmp"


def temporary_file(target: Path) -> tuple[int, Path]:
    """An empty temporary file beside ``target``, open for writing and locked (``flock``).

    It is ``.NAME.gjmctl.tmp``; one there that no writer holds locked (left by a write that
    was killed) is taken over, emptied. While another write to the same path holds it, or
    where files cannot be locked, a new ``.NAME.gjmctl-XXXXXXXX.tmp`` instead.
    """
    usual = target.parent / f".{target.name}{TEMPORARY_SUFFIX}"
    for _ in range(3) if fcntl is not None else ():
        handle = _open_usual(usual)
        if handle is None:
            break
        if handle < 0:  # gone between two looks: once more
            continue
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:  # a write to the same path under way, or no locks here
            opened = os.fstat(handle)
            os.close(handle)
            if not isinstance(exc, BlockingIOError) and opened.st_size == 0:
                with contextlib.suppress(OSError):  # made just now, of no use
                    os.unlink(usual)
            break
        opened = os.fstat(handle)
        try:
            there = os.lstat(usual)
        except FileNotFoundError:
            there = None
        if there is None or (opened.st_dev, opened.st_ino) != (there.st_dev, there.st_ino):
            os.close(handle)  # the write that held it put it in place meanwhile: once more
            continue
        if not stat.S_ISREG(opened.st_mode):
            os.close(handle)
            break
        os.ftruncate(handle, 0)
        os.set_blocking(handle, True)
        return handle, usual
    handle, name = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.gjmctl-", suffix=".tmp"
    )
    if fcntl is not None:
        with contextlib.suppress(OSError):
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return handle, Path(name)


def _open_usual(usual: Path) -> int | None:
    """The usual temporary file, opened (made if missing); ``None``: not usable, ``-1``: gone."""
    flags = os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        return os.open(usual, flags | os.O_CREAT, 0o600)
    except FileNotFoundError:
        return -1
    except OSError:  # a link, a folder, another's file: not usable
        return None
