"""Sweep metrics (gjmctl/sweep/metrics.py): the settling time of a record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gjmctl.record import RunRecord
from gjmctl.sweep import settling_time


def test_settling_time() -> None:
    time_ = np.arange(6) * 0.1
    norms = np.array([1.0, 0.5, 0.005, 0.02, 0.009, 0.001])
    error = np.stack([norms, np.zeros(6), np.zeros(6)], axis=1)
    record = RunRecord({"time": time_, "position_error": error}, {"complete": True})
    assert settling_time(record) == pytest.approx(0.4)  # band 1 % of 1 m = 0.01 m
    assert settling_time(record, relative=0.0, absolute=0.05) == pytest.approx(0.2)
    assert math.isnan(settling_time(record, relative=0.0, absolute=1e-4))
    assert settling_time(record, relative=2.0) == 0.0
    record.meta["complete"] = False
    assert math.isnan(settling_time(record))
