"""The meshcat server of a playback: the address checked first, the server started and stopped.

:func:`check_address` tells at once whether the page can listen on a host and
port; :func:`start_viewer` starts :mod:`gjmctl.viz._server` in a subprocess
that ends with this process (it watches its parent, so also when this one is
killed with SIGKILL) and connects a meshcat visualizer to it.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import io
import os
import socket
import subprocess
import sys
import threading
import warnings

with warnings.catch_warnings():  # meshcat 0.3 imports zmq.eventloop.ioloop (deprecated)
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat

from gjmctl.exceptions import PlaybackError

#: Seconds to wait for the meshcat server to start.
SERVER_TIMEOUT = 30.0
#: Seconds to wait for a host name to resolve.
RESOLVE_TIMEOUT = 3.0
_VALID_HOSTS = (
    "valid hosts: 127.0.0.1 or localhost (this machine only), 0.0.0.0 (every interface) "
    "or an address of this machine"
)


def check_address(host: str, port: int | None) -> None:
    """Check at once that the page can listen on ``host`` (and ``port``, when given).

    A host name is resolved with a :data:`RESOLVE_TIMEOUT` limit; the address
    must be one of this machine's, and a given port free on it.

    Raises:
        PlaybackError: A port outside 1–65535, an unknown host, an address of
            another machine, or a port in use (the message says which).
    """
    if port is not None and (
        isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535
    ):
        raise PlaybackError(f"port {port!r} is not a TCP port; valid ports: 1-65535")
    if not isinstance(host, str) or not host or "\x00" in host:
        raise PlaybackError(f"host {host!r} is not a host name or address; {_VALID_HOSTS}")
    found: list = []

    def resolve() -> None:
        with contextlib.suppress(OSError, UnicodeError):
            found.extend(socket.getaddrinfo(host, port or 0, type=socket.SOCK_STREAM))

    resolver = threading.Thread(target=resolve, daemon=True)
    resolver.start()
    resolver.join(RESOLVE_TIMEOUT)
    if not found:
        reason = "no answer" if resolver.is_alive() else "unknown"
        raise PlaybackError(
            f"host {host!r} is not an address or a known name ({reason}); {_VALID_HOSTS}"
        )
    failure: OSError | None = None
    for family, kind, protocol, _, address in found:
        with socket.socket(family, kind, protocol) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(address)
                return
            except OSError as exc:
                failure = exc
    if failure is not None and failure.errno == errno.EADDRINUSE:
        raise PlaybackError(
            f"port {port} on {host} is in use; choose another port, or none (the first free "
            "from 7000)"
        )
    reason = failure.strerror if failure is not None else "no address"
    raise PlaybackError(f"cannot listen on host {host!r}: {reason}; {_VALID_HOSTS}")


def start_viewer(
    host: str, port: int | None, title: str | None = None
) -> tuple[meshcat.Visualizer, subprocess.Popen]:
    """Start :mod:`gjmctl.viz._server` and connect a meshcat visualizer to it.

    With ``title`` the server's page carries the playback controls
    (:mod:`gjmctl.viz.page_controls`) under that title.
    """
    command = [sys.executable, "-u", "-m", "gjmctl.viz._server", "--host", host]
    command += ["--parent", str(os.getpid())]  # the server ends when this process does
    if port is not None:
        command += ["--port", str(int(port))]
    if title is not None:
        command += ["--title", title]
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    atexit.register(stop_server, process)
    urls: dict[str, str] = {}

    def read_urls() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            key, _, value = line.strip().partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
            if len(urls) == 2:
                break

    reader = threading.Thread(target=read_urls, daemon=True)
    reader.start()
    reader.join(SERVER_TIMEOUT)
    if len(urls) < 2:
        stop_server(process)
        assert process.stderr is not None
        lines = [line.strip() for line in process.stderr.read().splitlines() if line.strip()]
        reason = lines[-1] if lines else f"no answer within {SERVER_TIMEOUT:.0f} s"
        where = f"{host}:{port}" if port is not None else host
        raise PlaybackError(f"cannot start the meshcat server on {where}: {reason}")
    # The server's stderr (websocket log lines) is not read again: drop it.
    threading.Thread(target=_drain, args=(process.stderr,), daemon=True).start()
    threading.Thread(target=_drain, args=(process.stdout,), daemon=True).start()
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
        window = meshcat.visualizer.ViewerWindow(
            zmq_url=urls["zmq_url"], start_server=False, server_args=[]
        )
    return meshcat.Visualizer(window=window), process


def _drain(stream: io.TextIOBase | None) -> None:
    if stream is None:
        return
    with contextlib.suppress(OSError, ValueError):
        for _ in stream:
            pass


def stop_server(process: subprocess.Popen) -> None:
    """Stop the server: SIGTERM, then SIGKILL after 5 s."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
