"""Playback in a notebook: docs/playback.ipynb run by a real kernel, its cell shown in Chromium.

The notebook runs in a fresh IPython kernel (nbclient, a ``test`` extra) whose working
folder, Jupyter and IPython folders are all in the test's ``tmp_path``; its inline cell,
written to an HTML page there, is scrubbed in the headless Chromium of
``tests/test_playback.py`` (same fixture and helpers, same skip reasons) once the kernel and
its meshcat server are gone. Measured: about 10 s for the module on 2 shared cores.
"""

from __future__ import annotations

import html.parser
import json
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from records import synthetic_record
from test_playback import (
    BLUE_HUE,
    GOLD_HUE,
    _changed,
    _control,
    _dilate,
    _hide_page_controls,
    _hue_pixels,
    _screenshot,
    _scrub,
    _set_visible,
    _toggle_controls,
    browser,  # noqa: F401 (the fixture)
)

from gjmctl.exceptions import PlaybackError
from gjmctl.viz import notebook_view, play

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "playback.ipynb"
#: The notebook's cell that shows the run, and the run's last time [s] (sixdof_basic, 1 s).
VIEW_CELL, DURATION = 2, 1.0


class _Frames(html.parser.HTMLParser):
    """The attributes of every ``<iframe>`` of a page, unescaped as a browser reads them."""

    def __init__(self) -> None:
        super().__init__()
        self.frames: list[dict[str, str | None]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "iframe":
            self.frames.append(dict(attrs))


def _frames(text: str) -> list[dict[str, str | None]]:
    parser = _Frames()
    parser.feed(text)
    return parser.frames


@pytest.fixture(scope="module", autouse=True)
def home(tmp_path_factory) -> Iterator[Path]:
    """A home, temporary and Jupyter folders inside the test's tmp_path, for the whole module.

    The kernel, its meshcat server and Chromium (started after this) write there only.
    """
    root = tmp_path_factory.mktemp("home")
    with pytest.MonkeyPatch.context() as patch:
        for name, folder in (
            ("HOME", "."),
            ("TMPDIR", "tmp"),
            ("XDG_CONFIG_HOME", ".config"),
            ("XDG_CACHE_HOME", ".cache"),
            ("XDG_DATA_HOME", ".local/share"),
            ("JUPYTER_PATH", "jupyter"),
            ("JUPYTER_DATA_DIR", "jupyter-data"),
            ("JUPYTER_CONFIG_DIR", "jupyter-config"),
            ("JUPYTER_RUNTIME_DIR", "jupyter-runtime"),
            ("IPYTHONDIR", "ipython"),
            ("MPLCONFIGDIR", "matplotlib"),
        ):
            (root / folder).mkdir(parents=True, exist_ok=True)
            patch.setenv(name, str(root / folder))
        patch.setenv("PYTHONDONTWRITEBYTECODE", "1")
        patch.setattr(tempfile, "tempdir", str(root / "tmp"))
        yield root


@pytest.fixture(scope="module")
def executed(home):
    """docs/playback.ipynb executed in a fresh kernel (working folder: ``home/cwd``)."""
    nbclient = pytest.importorskip(
        "nbclient", reason="nbclient is not installed (pip install 'gjmctl[test]')"
    )
    import nbformat

    kernel = home / "jupyter" / "kernels" / "gjmctl-test"
    kernel.mkdir(parents=True)
    (kernel / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "gjmctl test",
                "language": "python",
            }
        )
    )
    cwd = home / "cwd"
    cwd.mkdir()
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(
        notebook, timeout=120, kernel_name="gjmctl-test", resources={"metadata": {"path": str(cwd)}}
    ).execute()
    return notebook, home


@pytest.fixture(scope="module")
def cell_page(executed) -> Path:
    """The notebook's inline cell as Jupyter renders it, on an HTML page of its own."""
    notebook, root = executed
    outputs = notebook.cells[VIEW_CELL].outputs
    assert [output.output_type for output in outputs] == ["execute_result"]
    page = root / "cell.html"
    page.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>'
        + outputs[0].data["text/html"]
        + "</body></html>",
        encoding="utf-8",
    )
    return page


def test_the_notebook_cell_is_the_static_page_and_needs_no_server(executed, cell_page):
    notebook, root = executed
    assert not list((root / "cwd").iterdir())  # the notebook writes nothing
    text = cell_page.read_text(encoding="utf-8")
    (frame,) = _frames(text)
    assert "src" not in frame
    assert "MeshCat.Viewer" in frame["srcdoc"] and "handle_command_bytearray" in frame["srcdoc"]
    assert "127.0.0.1" not in text and "http://" not in frame["srcdoc"].split("<script>")[-1]
    assert "text/plain" in notebook.cells[VIEW_CELL].outputs[0].data


def test_chromium_plays_the_notebook_cell_and_the_robot_moves(browser, cell_page):  # noqa: F811
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(cell_page.as_uri())
    browser.switch_to.frame(browser.find_element(By.TAG_NAME, "iframe"))
    try:
        WebDriverWait(browser, 20).until(
            lambda d: d.execute_script(
                "return typeof viewer !== 'undefined' && viewer.animator.duration > 0"
            )
        )
        assert browser.execute_script("return viewer.animator.duration") == pytest.approx(
            DURATION, abs=1e-3
        )
        _toggle_controls(browser)
        _control(browser, "pause").click()
        _toggle_controls(browser)
        _set_visible(browser, "markers", False)
        _hide_page_controls(browser)  # the page's time display changes too
        shots, robot = {}, False
        for seconds in (0.0, DURATION):
            _scrub(browser, seconds)
            shots[seconds] = _screenshot(browser)
            _set_visible(browser, "robots", False)
            hidden = _screenshot(browser)
            _set_visible(browser, "robots", True)
            mask = _changed(shots[seconds], hidden)
            robot = robot | mask
            # Measured in the 400 px cell: 18,700 robot pixels, 15,000 gold, 2,400-2,700 blue.
            assert mask.sum() > 5000
            assert _hue_pixels(shots[seconds], mask, GOLD_HUE) > 5000
            assert _hue_pixels(shots[seconds], mask, BLUE_HUE) > 1000
        motion = _changed(shots[0.0], shots[DURATION])
        assert motion.sum() > 1000, "the two animation times look the same"  # measured 2,500
        inside = np.count_nonzero(motion & _dilate(robot)) / np.count_nonzero(motion)
        assert inside > 0.95, f"only {inside:.0%} of the changed pixels are where the robot is"
    finally:
        browser.switch_to.default_content()


def test_a_live_playback_shows_its_scene_inline_and_links_its_viewer():
    playback = play(synthetic_record("planar3", steps=20))
    try:
        cell = playback._repr_html_()
        (frame,) = _frames(cell)
        assert frame["srcdoc"] == playback.static_page()  # escaped and read back intact
        assert 'id="gjmctl-slider"' in frame["srcdoc"]
        assert f'href="{playback.url}"' in cell
        (frame,) = _frames(notebook_view(playback, live=True, height=300)._repr_html_())
        assert frame["src"] == playback.url and "srcdoc" not in frame
    finally:
        playback.close()
    assert playback._repr_html_() is None  # a stopped playback shows its URL only
    with pytest.raises(PlaybackError, match=r"is stopped; show the record instead"):
        notebook_view(playback)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"height": 0}, r"height 0 is not a whole number of pixels >= 1"),
        ({"height": 2.5}, r"height 2.5 is not a whole number"),
        ({"live": True}, r"live=True needs a running playback"),
    ],
)
def test_bad_notebook_view_arguments_are_refused_in_one_line(arguments, message):
    with pytest.raises(PlaybackError, match=message) as caught:
        notebook_view(synthetic_record("planar3", steps=5), **arguments)
    assert "\n" not in str(caught.value)


def test_the_notebook_has_no_stored_outputs():
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    assert all(not cell.get("outputs") for cell in cells)  # a few kB in git, not a page per cell
    assert any("notebook_view(record)" in "".join(cell["source"]) for cell in cells)
