"""A meshcat server whose web page listens on one host only.

meshcat's own server (``meshcat.servers.zmqserver``) serves its page on every
network interface. This one binds the page to ``--host`` (default 127.0.0.1)
and its ZeroMQ command socket to 127.0.0.1 always. Run as
``python -m gjmctl.viz._server --host H [--port P] [--parent PID]``; it
prints ``zmq_url=...`` and ``web_url=...`` lines, then serves until killed —
or, with ``--parent``, until the process PID is gone: a thread watches it
(polling every :data:`WATCH_PERIOD`), so the server ends with the gjmctl that
started it even when that one is killed with SIGKILL, which it cannot catch.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import threading
import time
from collections.abc import Sequence

from meshcat.servers.zmqserver import ZMQWebSocketBridge

#: Seconds between two looks at the parent process.
WATCH_PERIOD = 0.2


def watch_parent(parent: int) -> threading.Thread:
    """Exit this process as soon as ``parent`` is no longer its parent (it died)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_PERIOD)
        os._exit(0)

    watcher = threading.Thread(target=watch, name="gjmctl-parent-watch", daemon=True)
    watcher.start()
    return watcher


class BoundBridge(ZMQWebSocketBridge):
    """meshcat's ZeroMQ-to-WebSocket bridge with its web server bound to ``web_host``."""

    def __init__(self, web_host: str, port: int | None) -> None:
        self._web_host = web_host
        super().__init__(host="127.0.0.1", port=port)
        self.web_url = f"http://{web_host}:{self.fileserver_port}/static/"

    def make_app(self):
        app = super().make_app()
        app.listen = functools.partial(app.listen, address=self._web_host)
        return app


def main(argv: Sequence[str] | None = None) -> None:
    """Start the server and serve until killed."""
    parser = argparse.ArgumentParser(prog="python -m gjmctl.viz._server")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--parent", type=int, default=None, help="end when this process ends")
    arguments = parser.parse_args(argv)
    if arguments.parent is not None:
        watch_parent(arguments.parent)
    bridge = BoundBridge(arguments.host, arguments.port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main(sys.argv[1:])
