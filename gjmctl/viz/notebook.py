"""Playback in a Jupyter notebook: the run in a cell, with no meshcat server to reach.

:func:`notebook_view` shows a run's self-contained meshcat page (the one
:func:`gjmctl.viz.export_html` writes) in a frame of the cell's output, so the animation
plays also on a remote kernel whose 127.0.0.1 the browser cannot reach:

* with ``path``, the page is written to that file and the frame loads it by its address
  relative to the notebook, which the Jupyter server serves (``/files/``): the cell is a few
  hundred bytes, and the saved notebook shows the run while the file sits beside it;
* without, the frame holds the whole page (``<iframe srcdoc>``): about 1 MB a cell
  (meshcat's viewer alone is 850 kB), carried by the saved notebook, which then needs
  nothing else.

Given the value :func:`gjmctl.play` returns, it shows that live scene the same way, with a
link to the live viewer (``live=True`` puts the live viewer itself in the frame, for a
kernel on the browser's machine). A :class:`~gjmctl.viz.Playback` left as the last
expression of a cell shows itself like ``notebook_view(playback)``.
"""

from __future__ import annotations

import os
import urllib.parse
from pathlib import Path

from gjmctl.exceptions import PlaybackError
from gjmctl.file_io import check_output
from gjmctl.record import RunRecord
from gjmctl.viz.playback import CELL_HEIGHT, Playback, inline_frame, static_page, write_page


class NotebookView:
    """A run's playback as a notebook cell shows it (``_repr_html_``).

    Attributes:
        page: The self-contained meshcat page shown in the frame.
        url: The live viewer's page, or ``None`` for a record.
        height: Height of the frame [px].
        src: The address the frame loads (the live viewer's, or the page file's relative
            to the kernel's working folder), or ``None``: the frame holds ``page``.
    """

    def __init__(self, page: str, url: str | None, height: int, src: str | None) -> None:
        self.page = page
        self.url = url
        self.height = height
        self.src = src

    def _repr_html_(self) -> str:
        return inline_frame(self.page, height=self.height, url=self.url, src=self.src)

    def __repr__(self) -> str:
        shown = f"{len(self.page)} chars of page" if self.src is None else f"the page at {self.src}"
        return f"<gjmctl playback in a notebook: {shown}>"


def notebook_view(
    run: RunRecord | str | os.PathLike | Playback,
    height: int = CELL_HEIGHT,
    live: bool = False,
    autoplay: bool = True,
    path: str | os.PathLike | None = None,
) -> NotebookView:
    """Show a run in a notebook cell (make it the cell's last expression).

    Args:
        run: A run record, the path of one, or a running playback (:func:`gjmctl.play`).
        height: Height of the frame [px].
        live: Show the live viewer of the running playback ``run`` in the frame;
            it shows only when the browser can reach the playback's address.
        autoplay: Start playing when the cell shows (a record only; a playback
            keeps its own setting).
        path: Write the page to this file (replaced if it exists) and let the frame load
            it: a cell of a few hundred bytes instead of about 1 MB. Relative to the
            notebook's folder (Jupyter's working folder for its kernel), inside the
            folder the Jupyter server serves.

    Returns:
        The view; Jupyter renders it as an ``<iframe>`` showing the run's static page.

    Raises:
        RunRecordError: ``run`` is not a readable run record.
        OutputError: ``path`` is a folder, a FIFO or a device, or cannot be written.
        PlaybackError: ``height`` is not a whole number >= 1, ``live`` without a
            running playback or together with ``path``, a stopped playback, or a
            meshcat server that could not start.

    Warns:
        ModelChangedWarning: The URDF file changed since the run was recorded.
    """
    if isinstance(height, bool) or not isinstance(height, int) or height < 1:
        raise PlaybackError(f"height {height!r} is not a whole number of pixels >= 1")
    if live and path is not None:
        raise PlaybackError("live=True shows the live viewer, path a page file: give one of them")
    if path is not None:
        check_output(path, "playback page", "playback.html")  # before the page is built
    if not isinstance(run, Playback):
        if live:
            raise PlaybackError(
                "live=True needs a running playback: notebook_view(gjmctl.play(run), live=True)"
            )
        page = static_page(run, autoplay=autoplay)
    elif run.process.poll() is not None:
        raise PlaybackError(
            f"the playback at {run.url} is stopped; show the record instead: notebook_view(run)"
        )
    else:
        page = run.static_page()
    if live:
        return NotebookView(page, run.url, height, src=run.url)
    url = run.url if isinstance(run, Playback) else None
    if path is None:
        return NotebookView(page, url, height, src=None)
    address = Path(os.path.relpath(write_page(page, path))).as_posix()
    return NotebookView(page, url, height, src=urllib.parse.quote(address))
