"""Files in and out: bounded reads of regular files, text decoding, safe atomic writes.

Reads (:func:`read_file`, :func:`read_text`) accept regular files only — a
FIFO, a device or a folder is refused before anything is read, so nothing
hangs or grows without bound — and at most a size cap per kind of file
(:data:`SIZE_LIMITS`). Text is decoded as its byte-order mark or XML
declaration says, else as UTF-8, with a one-line message naming the file and
the byte when it cannot be.

Writes (:func:`write_atomically`: records, figures, pages and tables) go
through a temporary file in the same folder and ``os.replace``, so a reader
never sees half a file, and never replace anything but a regular file: an
output path that is a folder, a FIFO or a device is refused with
:class:`~gjmctl.exceptions.OutputError` and left as it is. A symbolic link
is followed (the file it names is replaced, the link kept).
:func:`check_output` makes the same checks before a long computation starts.
A Ctrl-C during a write is held until the file is written; the temporary file,
``.NAME.gjmctl.tmp``, is locked while it is written, removed on every failure,
and one left by a write that was killed (SIGKILL, a power cut) is taken over by
the next write to the same path. :func:`write_or_keep` writes a file that must
not be lost to the temporary folder when its own place fails.
"""

from __future__ import annotations

import codecs
import contextlib
import os
import re
import secrets
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, BinaryIO

from gjmctl.atomic import held_interrupts, temporary_file
from gjmctl.exceptions import GjmctlError, OutputError

#: Largest file gjmctl reads, per kind [bytes]. A URDF of the bundled or
#: example-robot-data robots is < 100 kB, a scenario < 10 kB; the record of a
#: 10⁶-step run of robot A (the most steps a scenario may have) is about 0.94 GB.
SIZE_LIMITS: dict[str, int] = {
    "robot description": 16 * 2**20,
    "target URDF": 16 * 2**20,
    "scenario": 2**20,
    "run record": 2**30,
    "sweep file": 64 * 2**20,
}
_XML_DECLARATION = re.compile(rb"^<\?xml[^>]*?encoding\s*=\s*[\"']([A-Za-z0-9._:-]+)[\"']")
_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32"),
    (codecs.BOM_UTF32_BE, "utf-32"),
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)
_UNSAFE_NAME = re.compile(r"[^A-Za-z0-9._+\-]+")


def file_kind(mode: int) -> str:
    """What ``st_mode`` describes, in words (``"folder"``, ``"FIFO"``, ...)."""
    for test, word in (
        (stat.S_ISREG, "regular file"),
        (stat.S_ISDIR, "folder"),
        (stat.S_ISFIFO, "FIFO (named pipe)"),
        (stat.S_ISCHR, "character device"),
        (stat.S_ISBLK, "block device"),
        (stat.S_ISSOCK, "socket"),
        (stat.S_ISLNK, "symbolic link"),
    ):
        if test(mode):
            return word
    return "special file"


def open_file(
    path: str | os.PathLike, what: str, error: type[GjmctlError], limit: int | None = None
) -> BinaryIO:
    """A regular file of at most ``limit`` bytes (default: ``what``'s cap), open for reading.

    Args:
        path: The file.
        what: Its kind in words, a key of :data:`SIZE_LIMITS` (e.g. ``"scenario"``).
        error: The exception class to raise.
        limit: Size cap [bytes].

    Raises:
        error: Missing, unreadable, not a regular file, or over the cap (named).
    """
    limit = SIZE_LIMITS[what] if limit is None else limit
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):  # refused before it is opened: a FIFO would block
            raise error(
                f"{what} {path} is a {file_kind(info.st_mode)}, not a regular file; "
                f"give the path of a {what} file"
            )
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError as exc:
        raise error(f"no such {what} file: {path}") from exc
    except (OSError, ValueError) as exc:  # ValueError: a NUL character in the path
        raise error(f"cannot read {what} {path!s}: {_reason(exc)}") from exc
    stream = os.fdopen(descriptor, "rb")
    info = os.fstat(descriptor)
    if not stat.S_ISREG(info.st_mode) or info.st_size > limit:  # replaced since the stat
        stream.close()
        if info.st_size > limit:
            raise error(_too_large(path, what, info.st_size, limit))
        raise error(f"{what} {path} is a {file_kind(info.st_mode)}, not a regular file")
    return stream


def read_file(
    path: str | os.PathLike, what: str, error: type[GjmctlError], limit: int | None = None
) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (see :func:`open_file`).

    Raises:
        error: Missing, unreadable, not a regular file, or over the cap (named).
    """
    limit = SIZE_LIMITS[what] if limit is None else limit
    with open_file(path, what, error, limit) as stream:
        try:
            data = stream.read(limit + 1)
        except OSError as exc:
            raise error(f"cannot read {what} {path}: {exc.strerror}") from exc
    if len(data) > limit:  # grew while it was read
        raise error(_too_large(path, what, len(data), limit))
    return data


def _too_large(path: str | os.PathLike, what: str, size: int, limit: int) -> str:
    return f"{what} {path} has {size} bytes, more than the {limit} bytes (cap) a {what} may have"


def read_text(
    path: str | os.PathLike, what: str, error: type[GjmctlError], xml: bool = False
) -> str:
    """A regular text file (see :func:`read_file`), decoded by :func:`decode_text`."""
    return decode_text(read_file(path, what, error), f"{what} {path}", error, xml=xml)


def decode_text(data: bytes, where: str, error: type[GjmctlError], xml: bool = False) -> str:
    """Text from bytes: as a byte-order mark says, else (``xml``) the XML declaration, else UTF-8.

    Raises:
        error: Binary data (NUL bytes), an unknown declared encoding, or bytes
            that are not text in the encoding used (the message names the offset).
    """
    encoding, declared = "utf-8", False
    for bom, name in _BOMS:
        if data.startswith(bom):
            encoding = name
            break
    else:
        match = _XML_DECLARATION.match(data) if xml else None
        if match is not None:
            encoding, declared = match.group(1).decode("ascii"), True
            try:
                codecs.lookup(encoding)
            except LookupError:
                raise error(
                    f"{where} declares the unknown encoding {encoding!r}; "
                    "save it as UTF-8 or declare an encoding Python knows (e.g. ISO-8859-1)"
                ) from None
        if b"\x00" in data:
            raise error(f"{where} is binary data (it has NUL bytes), not text")
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        byte = exc.object[exc.start : exc.start + 1].hex()
        hint = (
            "; save it as UTF-8 or declare its encoding, "
            'e.g. <?xml version="1.0" encoding="ISO-8859-1"?>'
            if xml and not declared
            else "; save it as UTF-8"
        )
        raise error(
            f"{where} is not {encoding} text (byte 0x{byte} at offset {exc.start}){hint}"
        ) from None
    return text.removeprefix("\ufeff")


def plain_file_name(name: str, suffix: str, default: str = "run") -> str:
    """``name`` reduced to a plain file name with ``suffix``, for a file in the working folder.

    Folders are dropped (``"../x"`` and ``"/tmp/x"`` give ``"x" + suffix``),
    characters other than letters, digits and ``._+-`` become ``_``, leading
    dots are removed (no hidden file), and an empty result is ``default``.
    """
    last = re.split(r"[/\\]", name)[-1]
    stem = _UNSAFE_NAME.sub("_", last).lstrip(".").strip()[:100] or default
    return stem + suffix


def check_output(path: str | os.PathLike, what: str = "output", example: str = "run.npz") -> Path:
    """Check that ``path`` can be written as a regular file; returns the file that will be written.

    An existing path must be a regular file (a symbolic link is followed) and
    writable; a missing one needs its nearest existing folder to be a folder
    that a file can be created in (missing folders are created when writing).
    ``example`` is the file name a message suggests inside a folder given instead.

    Raises:
        OutputError: The path is a folder, a FIFO, a device, ... or cannot be written.
    """
    if not os.fspath(path):
        raise OutputError(f"the {what} path is empty; give a file name")
    given = Path(path)
    try:
        target = Path(os.path.realpath(given)) if given.is_symlink() else given
        info = os.stat(target) if os.path.lexists(target) else None
    except (OSError, ValueError) as exc:
        raise OutputError(f"cannot use {given} as the {what}: {_reason(exc)}") from exc
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise OutputError(
                f"{what} {given} is a folder; give a file name, e.g. {given / example}"
            )
        if not stat.S_ISREG(info.st_mode):
            raise OutputError(
                f"{what} {given} is a {file_kind(info.st_mode)}, not a regular file; "
                "gjmctl never replaces one: give the path of a regular file"
            )
    folder = target.parent
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise OutputError(f"cannot write {what} {given}: {folder} is a file, not a folder")
    try:
        probe, name = tempfile.mkstemp(dir=folder, prefix=".gjmctl-probe-", suffix=".tmp")
        os.close(probe)
        os.unlink(name)
    except OSError as exc:
        raise OutputError(
            f"cannot write {what} {given}: folder {folder} is not writable ({_reason(exc)})"
        ) from exc
    if info is not None and not os.access(target, os.W_OK):
        raise OutputError(f"cannot write {what} {given}: the file is not writable")
    return target


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc)


def write_atomically(path: str | os.PathLike, write: Callable[[IO[bytes]], None]) -> Path:
    """Write a file through ``write(stream)`` into a temporary file, then ``os.replace`` it.

    A reader never sees half a file; the file gets the usual permissions
    (0666 less the umask). Only a regular file is ever replaced
    (:func:`check_output`). A Ctrl-C while it writes waits until the file is
    written (:func:`gjmctl.atomic.held_interrupts`). The temporary file
    (:func:`gjmctl.atomic.temporary_file`) is removed on any failure, and one left by a
    write that was killed is taken over by the next write to the same path.

    Returns:
        The path given.

    Raises:
        OutputError: The path is not a regular file, or writing failed
            (a full disk, a folder that cannot be created, ...).
    """
    with held_interrupts():
        given = Path(path)
        target = check_output(given, "file")
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            handle, temporary = temporary_file(target)
        except OSError as exc:
            raise OutputError(f"cannot write {given}: {_reason(exc)}") from exc
        try:  # the descriptor, and so the lock, is kept until the file is in place
            with os.fdopen(handle, "wb", closefd=False) as stream:
                write(stream)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temporary, 0o666 & ~umask)
            check_output(target, "file")  # still a regular file (or absent) right before replacing
            os.replace(temporary, target)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            if isinstance(exc, OSError):
                raise OutputError(f"cannot write {given}: {_reason(exc)}") from exc
            raise
        finally:
            os.close(handle)
    return given


def write_or_keep(
    path: str | os.PathLike, write: Callable[[Path], object], what: str, stem: str, suffix: str
) -> tuple[Path | None, str | None]:
    """``write(path)``; if that fails, ``write`` to a new file in the temporary folder.

    The new file is ``gjmctl-STEM-XXXXXXXX`` + ``suffix`` (nothing is made there before it
    is written whole: no empty file is left when that write fails too).

    Args:
        path: Where the file is asked for.
        write: Writes the file at the path it is given (atomically: :func:`write_atomically`).
        what: The file in words, for the message (``"the record"``).
        stem: A plain file name (:func:`plain_file_name`) for the fallback's name.
        suffix: The fallback's suffix (``".npz"``).

    Returns:
        Where it was written (``None``: nowhere), and why not at ``path`` (``None``: it was),
        a phrase that names where it went instead.
    """
    try:
        write(Path(path))
        return Path(path), None
    except (OutputError, OSError) as exc:
        reason = str(exc) if isinstance(exc, OutputError) else _reason(exc)
    folder = tempfile.gettempdir()
    try:
        fallback = _new_file_name(Path(folder), f"gjmctl-{stem}-", suffix)
        write(fallback)
    except (OutputError, OSError) as exc:
        failed = exc if isinstance(exc, OutputError) else _reason(exc)
        return None, f"{reason}; saving it in the temporary folder {folder} failed: {failed}"
    return fallback, f"{reason}; {what} is saved in {fallback} instead"


def _new_file_name(folder: Path, prefix: str, suffix: str) -> Path:
    """A name in ``folder`` that no file has (nothing is made)."""
    for _ in range(100):
        candidate = folder / f"{prefix}{secrets.token_hex(4)}{suffix}"
        if not os.path.lexists(candidate):
            return candidate
    raise OutputError(f"no free file name {prefix}*{suffix} in {folder}")
