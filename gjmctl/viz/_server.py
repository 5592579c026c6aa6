"""A meshcat server whose web page listens on one host only.

meshcat's own server (``meshcat.servers.zmqserver``) serves its page on every
network interface. This one binds the page to ``--host`` (default 127.0.0.1)
and its ZeroMQ command socket to 127.0.0.1 always; with ``--title`` its page
carries the playback controls (:mod:`gjmctl.viz.page_controls`). Every request, page and
WebSocket alike, whose ``Host`` header is not the address the page is bound to is refused
with 403 (:mod:`gjmctl.viz.host_check`: no DNS rebinding), before meshcat's handlers and
Tornado's WebSocket Origin check see it. Run as
``python -m gjmctl.viz._server --host H [--port P] [--parent PID] [--title T]``; it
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
from pathlib import Path

import tornado.routing
import tornado.web
from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, ZMQWebSocketBridge

from gjmctl.viz.host_check import HostRule, url_host
from gjmctl.viz.page_controls import with_controls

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


class ControlsPage(tornado.web.RequestHandler):
    """meshcat's page (``/static/``, ``/static/index.html``) with the playback controls."""

    def initialize(self, title: str) -> None:
        self._title = title

    def get(self) -> None:
        page = (Path(VIEWER_ROOT) / VIEWER_HTML).read_text(encoding="utf-8")
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.set_header("Cache-Control", "no-store, no-cache, must-revalidate, max-age=0")
        self.write(with_controls(page, self._title))


class HostRefused(tornado.web.RequestHandler):
    """403 and one line of text for a request whose Host header is not the server's."""

    def initialize(self, bridge: BoundBridge) -> None:
        self._bridge = bridge

    def prepare(self) -> None:
        self.set_status(403)
        self.set_header("Content-Type", "text/plain; charset=utf-8")
        self.finish(self._bridge.host_rule.refusal(self.request.headers.get("Host")) + "\n")


class ForeignHost(tornado.routing.Matcher):
    """Matches the requests whose Host header the bridge's :class:`HostRule` refuses."""

    def __init__(self, bridge: BoundBridge) -> None:
        self._bridge = bridge

    def match(self, request) -> dict | None:
        return None if self._bridge.host_rule.allows(request.headers.get("Host")) else {}


class BoundBridge(ZMQWebSocketBridge):
    """meshcat's ZeroMQ-to-WebSocket bridge with its web server bound to ``web_host``.

    It answers only the Host headers of :attr:`host_rule`. With a ``title`` its page
    carries the playback controls under that title.

    Attributes:
        host_rule: The Host headers answered: ``web_host`` and the bound port.
    """

    def __init__(self, web_host: str, port: int | None, title: str | None = None) -> None:
        self._web_host = web_host
        self._title = title
        super().__init__(host="127.0.0.1", port=port)  # listens: the port is known after
        self.host_rule = HostRule.bound_to(web_host, self.fileserver_port)
        self.web_url = f"http://{url_host(web_host)}:{self.fileserver_port}/static/"

    def make_app(self):
        app = super().make_app()
        if self._title is not None:  # host rules added later are matched first
            rule = (r"/static/(?:index\.html)?", ControlsPage, {"title": self._title})
            app.add_handlers(r".*", [rule])
        # Before every other rule: a foreign Host meets no handler of meshcat's.
        refusal = tornado.routing.Rule(ForeignHost(self), HostRefused, {"bridge": self})
        app.default_router.rules.insert(0, refusal)
        app.listen = functools.partial(app.listen, address=self._web_host)
        return app


def main(argv: Sequence[str] | None = None) -> None:
    """Start the server and serve until killed."""
    parser = argparse.ArgumentParser(prog="python -m gjmctl.viz._server")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=None)
    parser.add_argument("--parent", type=int, default=None, help="end when this process ends")
    parser.add_argument("--title", default=None, help="the page's title; adds the controls")
    arguments = parser.parse_args(argv)
    if arguments.parent is not None:
        watch_parent(arguments.parent)
    bridge = BoundBridge(arguments.host, arguments.port, arguments.title)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main(sys.argv[1:])
