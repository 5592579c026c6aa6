"""The playback page's own controls: a title, the time, a play button, a time slider and loop.

meshcat's page hides its controls behind "Open Controls" and shows neither
the time nor what is playing. :func:`with_controls` adds to a meshcat page (the
self-contained one :func:`gjmctl.viz.export_html` writes, or the one the
playback server serves, :mod:`gjmctl.viz._server`):

* the page title and a caption at the top left: the scenario and the controller;
* a bar at the bottom: a play/pause button, a slider over the animation's time
  (dragging it scrubs), the current time "t = 1.25 s / 15.00 s" and a "loop"
  box (ticked: the animation repeats). meshcat's own controls stay one click
  away at the top right; opened, the bar stops short of them.

The script drives meshcat's ``viewer.animator`` (``seek``, ``play``,
``pause``, its actions' ``time``) and polls it once per frame, so it works the
same whether the animation is in the page or arrives later over the websocket.
Element ids: ``gjmctl-title``, ``gjmctl-play``, ``gjmctl-slider``,
``gjmctl-time``, ``gjmctl-loop``.
"""

from __future__ import annotations

import html
import re

#: The page's <title> after the run's title.
TITLE_SUFFIX = "gjmctl playback"

_CONTROLS = """
<div id="gjmctl-title">@CAPTION@</div>
<div id="gjmctl-bar">
  <button id="gjmctl-play" type="button" title="play or pause (space)">play</button>
  <input id="gjmctl-slider" type="range" min="0" max="0" step="any" value="0"
         aria-label="animation time [s]" title="drag to scrub through the run">
  <span id="gjmctl-time">t = 0.00 s</span>
  <label title="repeat the animation"><input id="gjmctl-loop" type="checkbox" checked> loop</label>
</div>
<style>
  #gjmctl-title {
    position: fixed; top: 8px; left: 8px; z-index: 10; max-width: calc(100vw - 270px);
    padding: 4px 10px; border-radius: 4px; background: rgba(20, 24, 36, 0.75); color: #fff;
    font: 15px/1.4 system-ui, sans-serif; pointer-events: none;
  }
  #gjmctl-bar {
    position: fixed; left: 0; right: 0; bottom: 0; z-index: 10; display: flex;
    align-items: center; gap: 12px; padding: 6px 12px; background: rgba(20, 24, 36, 0.8);
    color: #fff; font: 14px/1.4 system-ui, sans-serif;
  }
  #gjmctl-bar button { min-width: 72px; font: inherit; cursor: pointer; }
  #gjmctl-slider { flex: 1; min-width: 80px; cursor: pointer; }
  #gjmctl-time { min-width: 150px; font-variant-numeric: tabular-nums; white-space: nowrap; }
  #gjmctl-bar label { white-space: nowrap; cursor: pointer; }
</style>
<script>
(function () {
  var REPEAT = 2201, ONCE = 2200;  // THREE.LoopRepeat, THREE.LoopOnce
  var slider = document.getElementById("gjmctl-slider");
  var clock = document.getElementById("gjmctl-time");
  var button = document.getElementById("gjmctl-play");
  var loop = document.getElementById("gjmctl-loop");
  var bar = document.getElementById("gjmctl-bar");
  var dragging = false, looped = [];
  function animator() {
    return typeof viewer !== "undefined" && viewer.animator ? viewer.animator : null;
  }
  function current(a) {
    return a.actions.reduce(function (t, action) { return Math.max(t, action.time); }, 0);
  }
  function setLoop(a) {
    a.actions.forEach(function (action) {
      action.setLoop(loop.checked ? REPEAT : ONCE, loop.checked ? Infinity : 1);
    });
    looped = a.actions.slice();
  }
  function seek(t) {
    var a = animator();
    if (!a) { return; }
    a.seek(t);
    a.display_progress(t);
  }
  function giveWay() {  // the bar stops short of meshcat's controls when they reach down to it
    var gui = typeof viewer !== "undefined" && viewer.gui ? viewer.gui.domElement : null;
    var box = gui ? gui.getBoundingClientRect() : null;
    var under = box && box.width > 0 && box.bottom > window.innerHeight - bar.offsetHeight;
    bar.style.right = under ? Math.max(0, window.innerWidth - box.left) + "px" : "0";
  }
  function tick() {
    var a = animator();
    giveWay();
    if (a && a.duration > 0) {
      if (looped.length !== a.actions.length || looped[0] !== a.actions[0]) { setLoop(a); }
      if (Number(slider.max) !== a.duration) { slider.max = String(a.duration); }
      var t = dragging ? Number(slider.value) : current(a);
      if (!dragging) { slider.value = String(t); }
      clock.textContent = "t = " + t.toFixed(2) + " s / " + a.duration.toFixed(2) + " s";
      button.textContent = a.playing ? "pause" : "play";
    }
    window.requestAnimationFrame(tick);
  }
  slider.addEventListener("pointerdown", function () { dragging = true; });
  window.addEventListener("pointerup", function () { dragging = false; });
  slider.addEventListener("input", function () { seek(Number(slider.value)); });
  slider.addEventListener("change", function () { seek(Number(slider.value)); dragging = false; });
  button.addEventListener("click", function () {
    var a = animator();
    if (!a) { return; }
    if (a.playing) { a.pause(); } else { a.play(); }
  });
  loop.addEventListener("change", function () { var a = animator(); if (a) { setLoop(a); } });
  window.addEventListener("keydown", function (event) {
    if (event.code === "Space" && event.target === document.body) {
      event.preventDefault();
      button.click();
    }
  });
  window.requestAnimationFrame(tick);
})();
</script>
"""


def with_controls(page: str, title: str) -> str:
    """``page`` (a meshcat page) titled ``title``, with the controls of the module doc.

    The controls go just before ``</body>`` (at the end when the page has
    none); the page's ``<title>`` becomes ``"<title> · gjmctl playback"``.
    """
    caption = html.escape(title)
    controls = _CONTROLS.replace("@CAPTION@", caption)
    head = f"<title>{caption} · {TITLE_SUFFIX}</title>"
    page, titled = re.subn(r"<title>.*?</title>", lambda _: head, page, count=1, flags=re.S)
    if not titled:
        controls = head + controls
    end = page.rfind("</body>")
    if end < 0:
        return page + controls
    return page[:end] + controls + page[end:]
