"""Bad input at each public boundary: a one-line GjmctlError naming the culprit, nothing else.

One test (or a few) per defect class of docs/reliability.md that the property tests
(``tests/test_properties.py``) do not pin by name: files that are not what they seem, records
with damaged meta, values that are zero, negative or not finite, wrong types and shapes.
"""

from __future__ import annotations

import json
import os
import re
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from records import save_synthetic

import gjmctl
from gjmctl.exceptions import GjmctlError, ModelError, RunRecordError, ScenarioError, SweepError
from gjmctl.file_io import SIZE_LIMITS, read_text
from gjmctl.record import load_run
from gjmctl.sim import load_scenario, run_scenario
from gjmctl.sim.scenario_rules import MAX_STEPS
from gjmctl.sim.values import MAX_SAMPLES, parse_values


def one_line(error: BaseException) -> str:
    text = str(error)
    assert "\n" not in text, text
    return text


# --- files that are not what they seem ------------------------------------------------------


@pytest.mark.parametrize("kind", ["scenario", "record"])
def test_a_fifo_given_as_input_is_refused_at_once(tmp_path, kind):
    fifo = tmp_path / ("s.toml" if kind == "scenario" else "r.npz")
    os.mkfifo(fifo)
    started = time.monotonic()
    with pytest.raises(GjmctlError, match="FIFO") as raised:
        load_scenario(fifo) if kind == "scenario" else load_run(fifo)
    assert time.monotonic() - started < 2.0 and str(fifo) in one_line(raised.value)


def test_a_file_over_its_size_cap_is_refused_before_it_is_read(tmp_path):
    big = tmp_path / "big.toml"
    with big.open("wb") as stream:  # sparse: no disk used
        stream.truncate(SIZE_LIMITS["scenario"] + 1)
    with pytest.raises(ScenarioError, match="cap") as raised:
        load_scenario(big)
    assert str(big) in one_line(raised.value)


def test_text_is_decoded_as_its_xml_declaration_says(tmp_path):
    latin = tmp_path / "latin.urdf"
    latin.write_bytes(
        '<?xml version="1.0" encoding="ISO-8859-1"?><robot name="café"/>'.encode("latin-1")
    )
    assert 'name="café"' in read_text(latin, "robot description", ModelError, xml=True)


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (b'name = "caf\xe9"\n', "is not utf-8 text (byte 0xe9 at offset 11)"),
        (b"\x7fELF\x02\x01\x01\x00\x00", "binary data"),
    ],
)
def test_a_scenario_that_is_not_utf8_text_is_named(tmp_path, data, expected):
    path = tmp_path / "bad.toml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError, match=re.escape(expected)) as raised:
        load_scenario(path)
    assert str(path) in one_line(raised.value)


def _record_with(tmp_path: Path, meta: object, **channels: np.ndarray) -> Path:
    path = tmp_path / "damaged.npz"
    np.savez(path, meta=np.array(json.dumps(meta)), **channels)
    return path


@pytest.fixture
def good_meta(tmp_path) -> dict:
    return load_run(save_synthetic(tmp_path / "good.npz", steps=3)).meta


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda meta: [1, 2], "'meta' is a JSON list"),
        (lambda meta: {k: v for k, v in meta.items() if k != "complete"}, "lacks the keys"),
        (lambda meta: {**meta, "complete": "yes"}, r"meta\['complete'\] = 'yes'; expected a JSON"),
        (lambda meta: {**meta, "period": -0.01}, "expected a positive number"),
        (lambda meta: {**meta, "format": "other"}, "format 'other'"),
    ],
)
def test_a_record_with_damaged_meta_is_refused_naming_the_key(
    tmp_path, good_meta, damage, expected
):
    path = _record_with(tmp_path, damage(good_meta), time=np.zeros(3))
    with pytest.raises(RunRecordError, match=expected) as raised:
        load_run(path)
    assert str(path) in one_line(raised.value)


@pytest.mark.parametrize(
    ("channels", "expected"),
    [
        ({"q": np.zeros((3, 13))}, "no 'time' channel"),
        ({"time": np.zeros(3), "q": np.zeros((2, 13))}, "channel 'q' has 2 rows"),
        ({"time": np.array(["a", "b"])}, "channel 'time' is not numeric"),
        ({"time": np.zeros(0)}, "non-empty"),
    ],
)
def test_a_record_with_damaged_channels_is_refused(tmp_path, good_meta, channels, expected):
    with pytest.raises(RunRecordError, match=expected):
        load_run(_record_with(tmp_path, good_meta, **channels))


def test_a_npy_array_or_a_truncated_archive_is_not_a_record(tmp_path):
    array = tmp_path / "x.npz"
    np.save(tmp_path / "x.npy", np.zeros(3))
    (tmp_path / "x.npy").rename(array)
    with pytest.raises(RunRecordError, match=r"\.npy array"):
        load_run(array)
    whole = save_synthetic(tmp_path / "whole.npz", steps=3).read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(RunRecordError, match="not a readable run record"):
        load_run(cut)


def test_a_record_that_unpacks_past_its_cap_is_refused(tmp_path, good_meta, monkeypatch):
    import gjmctl.record_schema

    monkeypatch.setattr(gjmctl.record_schema, "UNPACKED_LIMIT", 1000)
    path = _record_with(tmp_path, good_meta, time=np.zeros(1000))
    with zipfile.ZipFile(path) as archive:
        assert sum(info.file_size for info in archive.infolist()) > 1000
    with pytest.raises(RunRecordError, match="unpacks to"):
        load_run(path)


# --- times, counts and sizes ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        ({"simulation.period": 0.0}, r"period = 0\.0; expected the control period T in s"),
        ({"simulation.duration": -1.0}, "positive and finite"),
        ({"simulation.duration": float("inf")}, "positive and finite"),
        ({"simulation.max_step": 0.0}, "max_step"),
        ({"simulation.duration": 1e-9}, "shorter than one period"),
        ({"simulation.duration": 1e9}, f"at most {MAX_STEPS}"),
        ({"simulation.max_step": 1e-9}, "steps per period"),
        ({"simulation.servo_time_constant": -1.0}, "≥ 0 and finite"),
        ({"target.start_time": -5.0}, "≥ 0 and finite"),
        ({"initial.theta": [float("nan"), 0.0, 0.0]}, "each finite"),
        ({"controller.KL": [float("inf"), 1.0]}, "finite numbers"),
    ],
)
def test_times_and_counts_are_checked_when_read(overrides, expected):
    with pytest.raises(ScenarioError, match=expected) as raised:
        load_scenario("planar_case1").with_overrides(overrides)
    message = one_line(raised.value)
    (name,) = overrides
    assert "planar_case1.toml" in message and name.split(".")[1] in message


def test_a_bad_override_is_named_as_one(capsys):
    with pytest.raises(ScenarioError) as raised:
        run_scenario("planar_case1", controller__kL=-1.0)
    message = one_line(raised.value)
    assert "override controller.kL = -1.0" in message


def test_a_cooperative_scenario_has_at_most_64_robots():
    with pytest.raises(ScenarioError, match="at most 64 robots"):
        load_scenario("coop_basic").with_overrides({"coop.robots": 10**9})


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (f"random:{MAX_SAMPLES + 1}", f"1 ≤ N ≤ {MAX_SAMPLES}"),
        ("random:3:low=-inf:high=1", "low='-inf'; expected a finite number"),
        ("random:3:spread=nan", "expected a finite number ≥ 0"),
        ("random:3:spread=-1", "expected a finite number ≥ 0"),
        ("random:3:seed=-4", "seed='-4'; expected an integer ≥ 0"),
        ("1e4,inf", "a finite number"),
    ],
)
def test_sweep_values_are_bounded_and_finite(text, expected):
    scenario = load_scenario("planar_case1")
    field = "controller.kL" if not text.startswith("random:3:spread") else "initial.theta"
    with pytest.raises(SweepError, match=expected):
        from gjmctl.sim.values import axis_values

        parse_values(scenario, field, text)
        axis_values(scenario, field, text)


# --- wrong types and shapes -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        ({"mass": "a", "inertia": (1.0, 2.0, 3.0)}, "mass must be a number"),
        ({"mass": 1.0, "inertia": ("x", "y", "z")}, "inertia must be 3 moments"),
        ({"mass": 1.0, "inertia": (1.0, 2.0)}, "inertia must be 3 moments"),
        ({"mass": float("nan"), "inertia": (1.0, 2.0, 3.0)}, "positive number of kg"),
        ({"mass": 1.0, "inertia": (1.0, 2.0, 3.0), "size": (1.0, -1.0, 1.0)}, "size"),
        ({"mass": 1.0, "inertia": (1.0, 1.0, 1.0), "color": (2.0, 0, 0, 1)}, "color"),
    ],
)
def test_a_base_body_of_wrong_types_or_shapes_is_a_model_error(arguments, expected):
    with pytest.raises(ModelError, match=expected) as raised:
        gjmctl.BaseBody(**arguments)
    one_line(raised.value)


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        ({"R": [["a"] * 3] * 3}, "Pose.R must hold real numbers"),
        ({"p": [0.0, float("nan"), 0.0]}, r"Pose.p must have shape \(3,\), finite"),
        ({"p": [[0.0, 0.0], [0.0]]}, "Pose.p must hold real numbers"),
    ],
)
def test_a_pose_of_wrong_types_is_a_state_error(arguments, expected):
    with pytest.raises(gjmctl.StateError, match=expected):
        gjmctl.Pose(**arguments)
