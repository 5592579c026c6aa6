"""Playback in a Jupyter notebook: the run inline in a cell, with no server to reach.

:func:`notebook_view` puts a run's self-contained meshcat page (the one
:func:`gjmctl.viz.export_html` writes) in an ``<iframe srcdoc>`` of the
cell's output, so the animation plays on a remote kernel whose 127.0.0.1 the
browser cannot reach, and in the notebook file once saved. Given the value
:func:`gjmctl.play` returns, it shows that live scene the same way, with a link
to the live viewer (``live=True`` puts the live viewer itself in the frame,
for a kernel on the browser's machine). A :class:`~gjmctl.viz.Playback` left
as the last expression of a cell shows itself like ``notebook_view(playback)``.
"""

from __future__ import annotations

import os

from gjmctl.exceptions import PlaybackError
from gjmctl.record import RunRecord
from gjmctl.viz.playback import CELL_HEIGHT, Playback, inline_frame, static_page


class NotebookView:
    """A run's playback as a notebook cell shows it (``_repr_html_``).

    Attributes:
        page: The self-contained meshcat page shown in the frame.
        url: The live viewer's page, or ``None`` for a record.
        height: Height of the frame [px].
        live: Whether the frame shows the live viewer at ``url`` instead of ``page``.
    """

    def __init__(self, page: str, url: str | None, height: int, live: bool) -> None:
        self.page = page
        self.url = url
        self.height = height
        self.live = live

    def _repr_html_(self) -> str:
        return inline_frame(self.page, height=self.height, url=self.url, live=self.live)

    def __repr__(self) -> str:
        shown = f"live viewer at {self.url}" if self.live else f"{len(self.page)} chars of page"
        return f"<gjmctl playback in a notebook: {shown}>"


def notebook_view(
    run: RunRecord | str | os.PathLike | Playback,
    height: int = CELL_HEIGHT,
    live: bool = False,
    autoplay: bool = True,
) -> NotebookView:
    """Show a run inline in a notebook cell (make it the cell's last expression).

    Args:
        run: A run record, the path of one, or a running playback (:func:`gjmctl.play`).
        height: Height of the frame [px].
        live: Show the live viewer of the running playback ``run`` in the frame;
            it shows only when the browser can reach the playback's address.
        autoplay: Start playing when the cell shows (a record only; a playback
            keeps its own setting).

    Returns:
        The view; Jupyter renders it as an ``<iframe>`` holding the run's static page.

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        PlaybackError: ``height`` is not a whole number >= 1, ``live`` without a
            running playback, a stopped playback, or a meshcat server that
            could not start.

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
    """
    if isinstance(height, bool) or not isinstance(height, int) or height < 1:
        raise PlaybackError(f"height {height!r} is not a whole number of pixels >= 1")
    if not isinstance(run, Playback):
        if live:
            raise PlaybackError(
                "live=True needs a running playback: notebook_view(gjmctl.play(run), live=True)"
            )
        return NotebookView(static_page(run, autoplay=autoplay), None, height, live)
    if run.process.poll() is not None:
        raise PlaybackError(
            f"the playback at {run.url} is stopped; show the record instead: notebook_view(run)"
        )
    return NotebookView(run.static_page(), run.url, height, live)
