"""The two backends: the compiled module (gjmctl._native) and Python.

Each scenario runs once in a fresh interpreter where the compiled module is
unavailable (``sys.modules["gjmctl._native"] = None`` before ``import gjmctl``):
it completes, with exactly one :class:`~gjmctl.native.CompiledModuleWarning`
naming the cause. Its record is then compared with the same scenario run here
on the compiled RK4 loop and the compiled per-period dynamics.

Tolerance: every channel within 1e-9 of its largest magnitude. The RK4 loops
make the same stages in the same order from the same Pinocchio library
(``pin.aba`` in the WORLD convention and ``pin.integrate`` from Python,
``pinocchio::aba``/``integrate`` of libpinocchio_default from C++) and the same
element-wise vector arithmetic. The per-period dynamics differ in rounding
only: the same CRBA and RNEA, but Eigen's products instead of NumPy's BLAS
calls, and the momentum from M v instead of a centroidal pass (per state
≤ 2e-14 of each quantity's size, ``tests/test_native.py``). The closed loop
carries such differences along: a 1e-14 perturbation of the start moves the
channels by at most 3e-11 of their maxima. The channels that are rounding noise by design
(total momentum, centre-of-mass drift) are held to absolute bounds instead,
as everywhere else in the suite.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
import gjmctl.control.task
import gjmctl.dynamics_pass
import gjmctl.native
import gjmctl.plant
from gjmctl.dynamics import State
from gjmctl.exceptions import ModelError
from gjmctl.native import CompiledModuleWarning
from gjmctl.plant import PythonHeldTorqueRK4, held_torque_loop

#: Relative tolerance against each channel's largest magnitude (module docstring).
RELATIVE = 1e-9
#: Channels that are rounding noise by design, held to absolute bounds.
NOISE = {"momentum_linear", "momentum_angular", "center_of_mass"}
MOMENTUM_BOUND = 1e-8  # [kg·m/s], [kg·m²/s]
COM_BOUND = 1e-8  # [m]
#: A whole bundled scenario and shortened ones: cooperative on torques and on velocity servos
#: (compiled: one call a period, gjmctl.coop.servo_period), a single robot on velocity servos
#: (compiled: gjmctl.sim.compiled_period), with their overrides.
SCENARIOS = {
    "sixdof_basic": {},
    "coop_basic": {"simulation__duration": 0.5},
    "coop_velocity": {"simulation__duration": 0.3},
    "planar_tracking_velocity": {"simulation__duration": 2.0},
}

#: Run in a fresh interpreter without the compiled module; "always" shows every warn() call.
WITHOUT_COMPILED = """
import json, sys, warnings
sys.modules["gjmctl._native"] = None
warnings.simplefilter("always")
import gjmctl
name, output, overrides = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
gjmctl.run_scenario(name, output=output, **overrides)
"""


def _python_backend_run(name: str, overrides: dict, output: Path) -> tuple[gjmctl.RunRecord, str]:
    """The scenario's record on the Python backend, and the interpreter's stderr."""
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_COMPILED, name, str(output), json.dumps(overrides)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return gjmctl.load_run(output), done.stderr


@pytest.fixture(scope="module", params=sorted(SCENARIOS))
def python_run(request, tmp_path_factory) -> tuple[str, gjmctl.RunRecord, str]:
    name = request.param
    output = tmp_path_factory.mktemp("python_backend") / f"{name}.npz"
    return (name, *_python_backend_run(name, SCENARIOS[name], output))


def test_a_scenario_runs_without_the_compiled_module(python_run):
    _, record, stderr = python_run
    assert record.complete, record.meta["status"]
    assert stderr.count("CompiledModuleWarning") == 1, stderr
    cause = "ModuleNotFoundError: import of gjmctl._native halted; None in sys.modules"
    assert f"gjmctl._native is not available ({cause})" in stderr


def test_both_backends_record_the_same_run(python_run):
    pytest.importorskip("gjmctl._native")
    name, python, _ = python_run
    compiled = gjmctl.run_scenario(name, **SCENARIOS[name])
    assert compiled.steps == python.steps
    assert set(compiled.channels) == set(python.channels)
    for channel, expected in compiled.channels.items():
        actual = python[channel]
        assert actual.shape == expected.shape, channel
        if channel in NOISE:
            continue
        assert np.array_equal(np.isnan(actual), np.isnan(expected)), channel
        finite = ~np.isnan(expected)
        scale = np.abs(expected[finite]).max(initial=0.0)
        deviation = np.abs(actual[finite] - expected[finite]).max(initial=0.0)
        assert deviation <= RELATIVE * max(scale, 1e-300), (channel, deviation, scale)
    for record in (python, compiled):
        for channel in ("momentum_linear", "momentum_angular"):
            assert np.abs(record[channel]).max() < MOMENTUM_BOUND, channel
        com = record["center_of_mass"]
        assert np.abs(com - com[0]).max() < COM_BOUND


def test_without_the_module_python_runs_and_warns_once(monkeypatch):
    """The RK4 loop and the dynamics pass fall back to Python, with one warning for both."""
    monkeypatch.setattr(gjmctl.plant, "HeldTorqueRK4", None)
    monkeypatch.setattr(gjmctl.dynamics_pass, "compiled", None)
    monkeypatch.setattr(gjmctl.control.task, "compiled", None)
    monkeypatch.setattr(gjmctl.native, "MISSING", "ImportError: test")
    gjmctl.native.warn_missing.cache_clear()
    with pytest.warns(CompiledModuleWarning, match=r"ImportError: test") as caught:
        robot = gjmctl.load_robot("planar3")
        loops = [held_torque_loop(robot.model, "planar3") for _ in range(3)]
    assert len(caught) == 1
    assert all(isinstance(loop, PythonHeldTorqueRK4) for loop in loops)
    state = robot.state([0.1, 0.2, 0.3], [0.3, -0.1, 0.2])
    assert type(state) is State and "gjm" not in vars(state)  # the lazy Python state
    gjmctl.native.warn_missing.cache_clear()


def test_a_model_with_non_finite_dynamics_is_a_model_error():
    """pin.aba itself non-finite (a massless leaf body): the model is at fault, not the build."""
    robot = gjmctl.load_robot("planar3")
    model = robot.model.copy()
    model.inertias[model.njoints - 1] = pin.Inertia.Zero()
    with pytest.raises(ModelError, match="non-finite accelerations") as caught:
        held_torque_loop(model, "a massless planar3")
    assert "reinstall" not in str(caught.value)
