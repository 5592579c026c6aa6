"""Playback in a notebook: docs/playback.ipynb run by a real kernel, its cell shown in Chromium.

The notebook runs in a fresh IPython kernel (nbclient, a ``test`` extra) whose working
folder, Jupyter and IPython folders are all in the test's ``tmp_path``. Its cell frames the
page file the notebook writes; Chromium (the fixture and helpers of ``tests/test_playback.py``,
same skip reasons) scrubs it as Jupyter shows it: the cell on a page, the file beside it served
sandboxed as the Jupyter server's ``/files/`` serves it (``Content-Security-Policy: sandbox
allow-scripts``), by a server of the test's on 127.0.0.1. Where Jupyter Notebook itself is
installed (``pip install 'gjmctl[notebook]'``), the saved notebook is also opened in it.
Measured on 2 shared cores: 40 s to 90 s for the module as the load varies (Chromium draws in
software), 30 s to 45 s more with Jupyter Notebook.
"""

from __future__ import annotations

import functools
import html.parser
import http.server
import importlib.util
import json
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from records import synthetic_record
from test_playback import (
    BLUE_HUE,
    GOLD_HUE,
    _changed,
    _dilate,
    _hide_page_controls,
    _hue_pixels,
    _pause,
    _screenshot,
    _scrub,
    _set_visible,
    browser,  # noqa: F401 (the fixture)
)

from gjmctl.exceptions import OutputError, PlaybackError
from gjmctl.viz import notebook_view, play

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "playback.ipynb"
#: The notebook's cell that shows the run, the page file it writes, and the run's last time
#: [s] (sixdof_basic, 1 s).
VIEW_CELL, PAGE, DURATION = 2, "sixdof_basic.html", 1.0
#: Most bytes of one cell's outputs as the notebook file stores them (issue: ~1 MB a cell).
OUTPUT_CAP = 100_000
#: What the Jupyter server's /files/ sends with a page (jupyter_server.files.handlers).
SANDBOX = "frame-ancestors 'self'; sandbox allow-scripts"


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


def _stored_size(outputs: list) -> int:
    """Bytes of a cell's outputs in the notebook file (JSON, as nbformat writes it)."""
    return len(json.dumps(outputs, indent=1, ensure_ascii=False).encode("utf-8"))


@pytest.fixture(scope="module", autouse=True)
def home(tmp_path_factory) -> Iterator[Path]:
    """A home, temporary and Jupyter folders inside the test's tmp_path, for the whole module.

    The kernel, its meshcat server, Jupyter and Chromium (started after this) write there only.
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
    return notebook, cwd


@pytest.fixture(scope="module")
def cell_html(executed) -> str:
    """The notebook's view cell as Jupyter renders it: its one result's HTML."""
    notebook, _ = executed
    outputs = notebook.cells[VIEW_CELL].outputs
    assert [output.output_type for output in outputs] == ["execute_result"]
    return outputs[0].data["text/html"]


class _FilesLikeJupyter(http.server.SimpleHTTPRequestHandler):
    """The notebook's folder as the Jupyter server serves it, and the cell at ``/cell.html``."""

    cell = ""

    def do_GET(self) -> None:
        if self.path != "/cell.html":
            super().do_GET()
            return
        body = (
            '<!DOCTYPE html><html><head><meta charset="utf-8"></head><body>'
            f"{self.cell}</body></html>"
        ).encode()
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def end_headers(self) -> None:
        if self.path != "/cell.html":  # a notebook's files: sandboxed, as Jupyter's /files/
            self.send_header("Content-Security-Policy", SANDBOX)
        super().end_headers()

    def log_message(self, *args) -> None:
        pass


@pytest.fixture(scope="module")
def served_cell(executed, cell_html) -> Iterator[str]:
    """The address of the cell's page, its page file beside it, on 127.0.0.1."""
    _, cwd = executed
    handler = type("Handler", (_FilesLikeJupyter,), {"cell": cell_html})
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(handler, directory=str(cwd))
    )
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/cell.html"
    server.shutdown()
    server.server_close()


def test_every_output_cell_of_the_run_notebook_is_at_most_100_kB(executed, cell_html):
    notebook, cwd = executed
    sizes = [_stored_size(cell.get("outputs", [])) for cell in notebook.cells]
    # Measured: the view cell 404 bytes; with the page in the frame (srcdoc) it was 1,102,825.
    assert max(sizes) <= OUTPUT_CAP, f"output bytes per cell: {sizes}"
    assert sizes[VIEW_CELL] > 0  # the view cell has its output
    (frame,) = _frames(cell_html)
    assert frame["src"] == PAGE and "srcdoc" not in frame
    assert sorted(path.name for path in cwd.iterdir()) == [PAGE]  # that page, no temporary file
    page = (cwd / PAGE).read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in page and "handle_command_bytearray" in page
    assert "http://" not in page.split("<script>")[-1]  # no server: the scene is inline data
    assert "127.0.0.1" not in cell_html
    assert PAGE in notebook.cells[VIEW_CELL].outputs[0].data["text/plain"]


def test_the_committed_notebook_has_no_outputs_and_shows_the_small_cell():
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    assert all(_stored_size(cell.get("outputs", [])) <= OUTPUT_CAP for cell in cells)
    assert all(not cell.get("outputs") for cell in cells)  # a few kB in git, no page
    sources = ["".join(cell["source"]) for cell in cells]
    assert f'notebook_view(record, path="{PAGE}")' in sources[VIEW_CELL]


def test_chromium_plays_the_notebook_cell_and_the_robot_moves(browser, served_cell):  # noqa: F811
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(served_cell)
    browser.switch_to.frame(browser.find_element(By.TAG_NAME, "iframe"))
    try:
        WebDriverWait(browser, 20).until(
            lambda d: d.execute_script(
                "return typeof viewer !== 'undefined' && viewer.animator.duration > 0"
            )
        )
        assert browser.execute_script("return window.origin") == "null"  # sandboxed, as Jupyter
        assert browser.execute_script("return viewer.animator.duration") == pytest.approx(
            DURATION, abs=1e-3
        )
        _pause(browser)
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


def test_jupyter_notebook_shows_the_saved_notebook_and_its_robot(browser, executed, home):  # noqa: F811
    if importlib.util.find_spec("notebook") is None:
        pytest.skip("Jupyter Notebook is not installed (pip install 'gjmctl[notebook]')")
    import nbformat
    from nbformat.sign import NotebookNotary
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    notebook, cwd = executed
    saved = cwd / "playback.ipynb"
    NotebookNotary(data_dir=str(home / "jupyter-data")).sign(notebook)  # as Jupyter on save
    nbformat.write(notebook, saved)
    token = "gjmctl-test"
    command = [sys.executable, "-m", "notebook", "--no-browser", "--allow-root", "--port=0"]
    command += [
        "--ip=127.0.0.1",
        f"--IdentityProvider.token={token}",
        f"--ServerApp.root_dir={cwd}",
    ]
    command += ["--LabApp.news_url=None", "--LabApp.extension_manager=readonly"]  # no fetching
    command += ["--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]
    server = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        found, deadline = [], time.monotonic() + 60
        while not found and time.monotonic() < deadline and server.poll() is None:
            time.sleep(0.5)
            found = list((home / "jupyter-runtime").glob("jpserver-*.json"))
        assert found, "Jupyter Notebook did not start within 60 s"
        port = json.loads(found[0].read_text())["port"]
        browser.get(f"http://127.0.0.1:{port}/notebooks/{saved.name}?token={token}")
        output = ".jp-OutputArea-output iframe"
        WebDriverWait(browser, 60).until(lambda d: d.find_elements(By.CSS_SELECTOR, output))
        frame = browser.find_element(By.CSS_SELECTOR, output)
        assert f"/files/{PAGE}" in frame.get_attribute("src")  # Jupyter serves the file
        browser.execute_script("arguments[0].scrollIntoView()", frame)
        browser.switch_to.frame(frame)
        try:
            WebDriverWait(browser, 30).until(
                lambda d: d.execute_script(
                    "return typeof viewer !== 'undefined' && viewer.animator.duration > 0"
                )
            )
            _set_visible(browser, "markers", False)
            shot = _screenshot(browser)
            _set_visible(browser, "robots", False)
            mask = _changed(shot, _screenshot(browser))
            # Measured: 17,000 robot pixels, 14,000 of them gold.
            assert mask.sum() > 5000 and _hue_pixels(shot, mask, GOLD_HUE) > 5000
        finally:
            browser.switch_to.default_content()
    finally:
        server.terminate()
        server.wait(timeout=30)
        saved.unlink()


def test_a_cell_with_a_path_frames_the_page_file_by_its_address(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    view = notebook_view(synthetic_record("planar3", steps=20), path="runs/a b.html")
    cell = view._repr_html_()
    (frame,) = _frames(cell)
    assert frame["src"] == "runs/a%20b.html" and "srcdoc" not in frame
    assert (tmp_path / "runs" / "a b.html").read_text(encoding="utf-8") == view.page
    assert len(cell.encode()) < 1000 < 100 * len(cell.encode()) < len(view.page)
    inline = notebook_view(synthetic_record("planar3", steps=20))._repr_html_()
    assert len(inline.encode()) > 500_000  # without a path the cell holds the page (~1 MB)


def test_a_live_playback_shows_its_scene_inline_and_links_its_viewer(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    playback = play(synthetic_record("planar3", steps=20))
    try:
        cell = playback._repr_html_()
        (frame,) = _frames(cell)
        assert frame["srcdoc"] == playback.static_page()  # escaped and read back intact
        assert 'id="gjmctl-slider"' in frame["srcdoc"]
        assert f'href="{playback.url}"' in cell
        (frame,) = _frames(notebook_view(playback, live=True, height=300)._repr_html_())
        assert frame["src"] == playback.url and "srcdoc" not in frame
        cell = notebook_view(playback, path="live.html")._repr_html_()
        (frame,) = _frames(cell)
        assert frame["src"] == "live.html" and f'href="{playback.url}"' in cell
        assert 'id="gjmctl-slider"' in (tmp_path / "live.html").read_text(encoding="utf-8")
    finally:
        playback.close()
    assert playback._repr_html_() is None  # a stopped playback shows its URL only
    with pytest.raises(PlaybackError, match=r"is stopped; show the record instead"):
        notebook_view(playback)


@pytest.mark.parametrize(
    ("arguments", "error", "message"),
    [
        ({"height": 0}, PlaybackError, r"height 0 is not a whole number of pixels >= 1"),
        ({"height": 2.5}, PlaybackError, r"height 2.5 is not a whole number"),
        ({"live": True}, PlaybackError, r"live=True needs a running playback"),
        ({"live": True, "path": "x.html"}, PlaybackError, r"give one of them"),
        (
            {"path": "."},
            OutputError,
            r"playback page \. is a folder; give a file name, e\.g\. playback\.html",
        ),
    ],
)
def test_bad_notebook_view_arguments_are_refused_in_one_line(
    arguments, error, message, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(error, match=message) as caught:
        notebook_view(synthetic_record("planar3", steps=5), **arguments)
    assert "\n" not in str(caught.value)
    assert not list(tmp_path.iterdir())
