"""``gjmctl play RUN``: a run record in meshcat (browser), or exported as HTML.

It prints the page's address (or the HTML file's path) on stdout, and on
stderr what to do with it and, for the server, that Ctrl-C stops it (status 130,
as every Ctrl-C).
"""

from __future__ import annotations

import argparse
import sys

from gjmctl.cli.common import INTERRUPTED, PORT, Commands, say


def _play(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import export_html, load_run, play
    from gjmctl.viz.playback import check_address

    if arguments.html is None:  # a bad host or port is told at once, before anything starts
        check_address(arguments.host, arguments.port)
    run = load_run(arguments.run)
    if not run.complete:
        print(f"gjmctl: note: INCOMPLETE run: {run.meta.get('status')}", file=sys.stderr)
    if arguments.html is not None:
        print(export_html(run, arguments.html))
        print("gjmctl: open that file in a web browser (no server needed)", file=sys.stderr)
        return 0
    playback = play(run, host=arguments.host, port=arguments.port)
    print(playback.url, flush=True)
    print(
        "gjmctl: open that address in a web browser; Ctrl-C stops the playback server",
        file=sys.stderr,
        flush=True,
    )
    try:
        playback.wait()
    except KeyboardInterrupt:  # how the playback is meant to end: 130, as for every Ctrl-C
        playback.close()
        say("gjmctl: interrupted; the playback server is stopped")
        return INTERRUPTED
    return 0


def add_commands(commands: Commands) -> None:
    """``gjmctl play``."""
    play = commands.add_parser(
        "play",
        help="play a run record in meshcat (browser), or export it as HTML",
        description="Play a run record in meshcat in the browser (until Ctrl-C),\n"
        "or write it as a self-contained HTML page.",
        examples=(
            "gjmctl play sixdof_basic.npz",
            "gjmctl play sixdof_basic.npz --port 7010",
            "gjmctl play sixdof_basic.npz -o basic.html",
        ),
    )
    play.add_argument("run", help="run record (.npz)")
    play.add_argument("--host", default="127.0.0.1", help="interface to serve on (127.0.0.1)")
    play.add_argument(
        "--port", type=PORT, help=f"HTTP port, {PORT.range} (default: first free from 7000)"
    )
    play.add_argument(
        "-o",
        "--output",
        "--html",
        dest="html",
        metavar="FILE",
        help="write a self-contained HTML page and exit (--html FILE is the same)",
    )
    play.set_defaults(handler=_play, outputs=("html",))
