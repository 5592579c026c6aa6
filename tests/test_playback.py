"""Meshcat playback: a real headless Chromium scrubs the exported animation.

The browser test needs ``chromium``, ``/usr/bin/chromedriver`` and selenium
(``apt-get install -y chromium chromium-driver``, ``pip install selenium``);
without them it skips and says which is missing.
"""

from __future__ import annotations

import colorsys
import importlib.util
import io
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import pytest
from records import record_with_edited_model, synthetic_record

import gjmctl
from gjmctl.record import RunRecordError
from gjmctl.viz import ModelChangedWarning, check_model, export_html, play
from gjmctl.viz.playback import frame_indices
from gjmctl.viz.recorded_models import MissingMeshWarning

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = "/usr/bin/chromedriver"
#: URDF material colours of robot A (models/urdf/sixdof.urdf): gold base, blue links.
GOLD_HUE = colorsys.rgb_to_hsv(0.85, 0.70, 0.25)[0] * 360.0
BLUE_HUE = colorsys.rgb_to_hsv(0.20, 0.40, 0.85)[0] * 360.0
#: Two animation times [s] of the 60-step, T = 0.05 s synthetic run.
TIMES = (0.0, 2.9)


def _browser_missing() -> str | None:
    if CHROMIUM is None:
        return "chromium is not installed (apt-get install -y chromium chromium-driver)"
    if not Path(CHROMEDRIVER).exists():
        return f"{CHROMEDRIVER} is missing (apt-get install -y chromium-driver)"
    if importlib.util.find_spec("selenium") is None:
        return "selenium is not installed (pip install 'gjmctl[test]')"
    return None


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium driven by Selenium, with software WebGL (see shared/browser.md)."""
    reason = _browser_missing()
    if reason:
        pytest.skip(reason)
    driver, profile = start_browser()
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def start_browser() -> tuple[object, str]:
    """A headless Chromium (Selenium's driver) and its temporary profile folder."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="gjmctl-chromium-")
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--use-gl=angle",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--window-size=800,600",
    ):
        options.add_argument(argument)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options), profile


#: The exported page's title: the scenario, and the law its scenario text names.
TITLE = "synthetic_sixdof — transpose law (18)"
FIXTURES = Path(__file__).parent / "fixtures"


def _record(robot="sixdof", **options):
    run = synthetic_record(robot, **options)
    run.meta["scenario_text"] = '[controller]\nlaw = "transpose"\n'
    return run


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("playback") / "sixdof.html"
    return export_html(_record("sixdof", steps=60, period=0.05), path)


def _open(driver, url: str) -> None:
    """Load a playback page and wait for its animation."""
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get(url)
    WebDriverWait(driver, 30).until(
        lambda d: d.execute_script(
            "return typeof viewer !== 'undefined' && viewer.animator.duration > 0"
        )
    )


def _shown_time(driver) -> float:
    """The time the page's display shows: "t = 1.25 s / 2.95 s" -> 1.25."""
    from selenium.webdriver.common.by import By

    text = driver.find_element(By.ID, "gjmctl-time").text
    assert text.startswith("t = ") and text.endswith(" s"), text
    return float(text.split()[2])


def _hide_page_controls(driver) -> None:
    """Hide the page's own title and bar, so that screenshots show the scene only."""
    driver.execute_script(
        "for (const id of ['gjmctl-title', 'gjmctl-bar'])"
        " document.getElementById(id).style.display = 'none';"
    )


def _control(driver, name: str):
    """The dat.GUI row of meshcat's control named ``name`` (controls must be open).

    Found in one script: a WebDriver call per row (meshcat has one for every scene node)
    took a minute on a loaded machine.
    """
    row = driver.execute_script(
        "for (const row of document.querySelectorAll('li.cr')) {"
        "  const label = row.querySelector('span.property-name');"
        "  if (label && label.textContent === arguments[0] && row.getClientRects().length)"
        "    return row;"
        "}"
        "return null;",
        name,
    )
    if row is None:
        raise AssertionError(f"meshcat has no control {name!r} shown")
    return row


def _toggle_controls(driver) -> None:
    from selenium.webdriver.common.by import By

    driver.find_element(By.CSS_SELECTOR, "div.close-button").click()


def _pause(driver) -> None:
    """Pause the animation from meshcat's controls, and close them again."""
    _toggle_controls(driver)
    _control(driver, "pause").click()
    _toggle_controls(driver)


def _scrub(driver, seconds: float) -> None:
    """Type a time into meshcat's animation "time" slider, as a user does."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    _toggle_controls(driver)  # open
    box = _control(driver, "time").find_element(By.CSS_SELECTOR, "input")
    box.click()
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(f"{seconds}", Keys.ENTER)
    _toggle_controls(driver)  # close, so the screenshots show the scene only


def _screenshot(driver) -> np.ndarray:
    from PIL import Image

    driver.execute_script("viewer.set_dirty();")
    driver.execute_script("return new Promise(r => requestAnimationFrame(() => r()));")
    png = driver.get_screenshot_as_png()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255.0


def _set_visible(driver, node: str, visible: bool) -> None:
    driver.execute_script(
        f"viewer.set_property(['meshcat', '{node}'], 'visible', {str(visible).lower()});"
    )


def _changed(a: np.ndarray, b: np.ndarray, threshold: float = 0.08) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > threshold


def _dilate(mask: np.ndarray, radius: int = 2) -> np.ndarray:
    grown = mask.copy()
    for dx in range(-radius, radius + 1):
        for dy in range(-radius, radius + 1):
            grown |= np.roll(np.roll(mask, dx, axis=0), dy, axis=1)
    return grown


def _hue_pixels(image: np.ndarray, mask: np.ndarray, hue: float, tolerance: float = 10.0) -> int:
    """Pixels under ``mask`` whose hue is within ``tolerance`` degrees of ``hue`` (saturated)."""
    pixels = image[mask]
    if len(pixels) == 0:
        return 0
    high, low = pixels.max(axis=1), pixels.min(axis=1)
    saturation = np.where(high > 0, (high - low) / np.maximum(high, 1e-9), 0.0)
    r, g, b = pixels.T
    delta = np.maximum(high - low, 1e-9)
    hues = (
        np.select(
            [high == r, high == g],
            [((g - b) / delta) % 6.0, (b - r) / delta + 2.0],
            (r - g) / delta + 4.0,
        )
        * 60.0
    )
    distance = np.abs((hues - hue + 180.0) % 360.0 - 180.0)
    return int(np.count_nonzero((distance < tolerance) & (saturation > 0.35) & (high > 0.15)))


def test_browser_scrubs_the_animation_and_the_robot_moves_in_its_colours(browser, exported):
    _open(browser, exported.as_uri())
    _hide_page_controls(browser)
    duration = browser.execute_script("return viewer.animator.duration")
    assert duration == pytest.approx(2.95, abs=1e-3)  # the record's last time [s]
    _pause(browser)
    _set_visible(browser, "markers", False)  # only the robot moves in the pictures
    shots, masks = {}, {}
    for seconds in TIMES:
        _scrub(browser, seconds)
        state = browser.execute_script(
            "return [viewer.animator.playing, viewer.animator.actions.map(a => a.time)]"
        )
        assert state[0] is False
        assert np.allclose(state[1], seconds, atol=1e-6)
        shots[seconds] = _screenshot(browser)
        _set_visible(browser, "robots", False)
        hidden = _screenshot(browser)
        _set_visible(browser, "robots", True)
        masks[seconds] = _changed(shots[seconds], hidden)
        # The robot is there and shows its URDF colours; without it they are gone.
        assert masks[seconds].sum() > 2000
        assert _hue_pixels(shots[seconds], masks[seconds], GOLD_HUE) > 1000
        assert _hue_pixels(shots[seconds], masks[seconds], BLUE_HUE) > 100
        assert _hue_pixels(hidden, np.ones(hidden.shape[:2], bool), GOLD_HUE) < 50
    motion = _changed(shots[TIMES[0]], shots[TIMES[1]])
    assert motion.sum() > 500, "the two animation times look the same"
    robot = _dilate(masks[TIMES[0]] | masks[TIMES[1]])
    inside = np.count_nonzero(motion & robot) / np.count_nonzero(motion)
    assert inside > 0.95, f"only {inside:.0%} of the changed pixels are where the robot is"


def test_the_page_shows_its_title_the_time_a_slider_and_loops(browser, exported):
    """The newcomer's page: what plays, the time running, controls in sight, no ground grid."""
    from selenium.webdriver.common.by import By

    _open(browser, exported.as_uri())
    assert browser.title == f"{TITLE} · gjmctl playback"
    assert browser.find_element(By.ID, "gjmctl-title").text == TITLE
    for control in ("gjmctl-play", "gjmctl-slider", "gjmctl-time", "gjmctl-loop"):
        assert browser.find_element(By.ID, control).is_displayed(), control
    slider = browser.find_element(By.ID, "gjmctl-slider")
    assert float(slider.get_attribute("max")) == pytest.approx(2.95, abs=1e-3)
    # Playing: the time display runs.
    first = _shown_time(browser)
    time.sleep(0.6)
    assert _shown_time(browser) != first
    assert browser.find_element(By.ID, "gjmctl-play").text == "pause"
    # It loops: at 20x speed the 2.95 s run ends within 0.15 s, yet it still plays later.
    browser.execute_script("viewer.animator.mixer.timeScale = 20;")
    time.sleep(1.0)
    assert browser.execute_script("return viewer.animator.playing") is True
    browser.execute_script("viewer.animator.mixer.timeScale = 1;")
    # No ground in space: meshcat's grid and origin axes are hidden.
    hidden = browser.execute_script(
        "return ['Grid', 'Axes'].map(n => viewer.scene_tree.find([n]).object.visible)"
    )
    assert hidden == [False, False]


def test_the_slider_scrubs_the_paused_animation(browser, exported):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    _open(browser, exported.as_uri())
    browser.find_element(By.ID, "gjmctl-play").click()  # pause
    assert browser.execute_script("return viewer.animator.playing") is False
    slider = browser.find_element(By.ID, "gjmctl-slider")
    width = slider.size["width"]
    shots, times = [], []
    for fraction in (0.2, 0.8):
        # Click the slider at this fraction of its length (Selenium offsets are from its centre).
        ActionChains(browser).move_to_element_with_offset(
            slider, int((fraction - 0.5) * width), 0
        ).click().perform()
        time.sleep(0.2)
        shown = _shown_time(browser)
        actions = browser.execute_script("return viewer.animator.actions.map(a => a.time)")
        assert shown == pytest.approx(fraction * 2.95, abs=0.15)
        assert np.allclose(actions, float(slider.get_attribute("value")), atol=1e-6)
        assert browser.execute_script("return viewer.animator.playing") is False
        times.append(shown)
        _set_visible(browser, "markers", False)
        _hide_page_controls(browser)
        shots.append(_screenshot(browser))
        browser.execute_script(
            "for (const id of ['gjmctl-title', 'gjmctl-bar'])"
            " document.getElementById(id).style.display = '';"
        )
    assert times[1] > times[0]
    assert _changed(*shots).sum() > 500, "scrubbing did not move the robot"


def test_a_model_with_missing_meshes_plays_as_its_skeleton(browser, tmp_path):
    """package://nowhere/mesh.stl: a warning naming it, and the page shows the skeleton."""
    robot = gjmctl.load_robot(FIXTURES / "missing_mesh.urdf", frame="tool")
    with pytest.warns(MissingMeshWarning, match=r"package://nowhere/mesh\.stl") as caught:
        page = export_html(_record(robot, steps=20), tmp_path / "skeleton.html")
    assert len([w for w in caught if w.category is MissingMeshWarning]) == 1
    _open(browser, page.as_uri())
    _set_visible(browser, "markers", False)
    _set_visible(browser, "paths", False)
    _hide_page_controls(browser)
    names = browser.execute_script(
        "const found = [];"
        " viewer.scene.traverse(o => { if (o.name.startsWith('skeleton_')) found.push(o.name); });"
        " return found;"
    )
    assert {"skeleton_link_0", "skeleton_link_1", "skeleton_link_2"} <= set(names)
    shot = _screenshot(browser)
    _set_visible(browser, "robots", False)
    assert _changed(shot, _screenshot(browser)).sum() > 1000  # the robot is drawn


def test_exported_page_is_self_contained(exported):
    html = exported.read_text()
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "http://" not in html.split("<script>")[-1]  # commands are inline data: URLs
    assert exported.stat().st_size < 5_000_000
    assert not list(exported.parent.glob(".*.tmp"))


def test_play_serves_on_localhost_only():
    playback = play(synthetic_record("planar3", steps=20))
    try:
        assert playback.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(playback.url, timeout=10) as response:
            page = response.read().decode()
        assert "meshcat" in page.lower()
        assert (
            "<title>synthetic_planar3 — controller not recorded · gjmctl playback</title>" in page
        )
        assert 'id="gjmctl-slider"' in page
        port = int(playback.url.rsplit(":", 1)[1].split("/")[0])
        listening = {
            line.split()[1]
            for line in Path("/proc/net/tcp").read_text().splitlines()[1:]
            if line.split()[3] == "0A"
        } | {
            line.split()[1]
            for line in Path("/proc/net/tcp6").read_text().splitlines()[1:]
            if line.split()[3] == "0A"
        }
        bound = {address for address in listening if int(address.split(":")[1], 16) == port}
        assert bound == {f"0100007F:{port:04X}"}
    finally:
        playback.close()
    assert playback.process.poll() is not None


def test_the_served_page_has_the_same_controls_and_its_time_runs(browser):
    playback = play(_record("sixdof", steps=60, period=0.05))
    try:
        _open(browser, playback.url)
        assert browser.title == f"{TITLE} · gjmctl playback"
        first = _shown_time(browser)
        time.sleep(0.6)
        assert _shown_time(browser) != first
    finally:
        playback.close()


def test_frames_are_subsampled_evenly_with_both_ends():
    frames = frame_indices(10_000, 300)
    assert len(frames) == 300 and frames[0] == 0 and frames[-1] == 9_999
    assert list(frame_indices(5, 300)) == [0, 1, 2, 3, 4]


def test_a_file_that_is_not_a_record_is_refused(tmp_path):
    bogus = tmp_path / "notes.npz"
    bogus.write_text("not a zip")
    with pytest.raises(RunRecordError, match="not a gjmctl run record"):
        export_html(bogus, tmp_path / "out.html")
    assert not (tmp_path / "out.html").exists()


def test_a_changed_model_warns_with_both_hashes(tmp_path):
    run, urdf = record_with_edited_model(tmp_path)
    from gjmctl.descriptions import file_sha256

    with pytest.warns(ModelChangedWarning) as caught:
        export_html(run, tmp_path / "run.html")
    message = str(caught[0].message)
    assert run.meta["model_sha256"] in message
    assert file_sha256(urdf.read_text()) in message
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelChangedWarning)
        urdf.write_text(run.meta["model_urdf"])
        check_model(run)  # unchanged file: no warning


def test_cli_play_html_writes_the_page_and_exits(tmp_path):
    record = synthetic_record("planar3", steps=20, complete=False, status="stopped by user")
    path = record.save(tmp_path / "run.npz")
    result = subprocess.run(
        [sys.executable, "-m", "gjmctl", "play", str(path), "--html", str(tmp_path / "run.html")],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == str(tmp_path / "run.html")
    assert "INCOMPLETE run: stopped by user" in result.stderr
    assert "gjmctl: open that file in a web browser (no server needed)" in result.stderr
    page = (tmp_path / "run.html").read_text()
    assert "MeshCat.Viewer" in page
    assert "synthetic_planar3 — controller not recorded (INCOMPLETE: stopped by user)" in page


def test_cli_play_says_what_to_open_and_that_ctrl_c_stops_it(tmp_path):
    path = synthetic_record("planar3", steps=10).save(tmp_path / "run.npz")
    process = subprocess.Popen(
        [sys.executable, "-m", "gjmctl", "play", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = process.stdout.readline().strip()
        hint = process.stderr.readline().strip()
        assert url.startswith("http://127.0.0.1:") and url.endswith("/static/"), url
        assert hint == (
            "gjmctl: open that address in a web browser; Ctrl-C stops the playback server"
        )
        with urllib.request.urlopen(url, timeout=10) as response:
            assert b"gjmctl-slider" in response.read()
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 130  # as every Ctrl-C (README)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
