"""Property-based tests: bad input at the four entry points never crashes, hangs or loses a run.

The property, for every generated input: either a :class:`gjmctl.GjmctlError` whose message is
one line naming the file, key or frame at fault, or a correct result — never another
exception, a hang (each example has a SIGALRM time limit) or a partial file. A correct run's
record loads back, its ``complete`` flag matches how the run ended, its momentum stays at
rounding level (where the motion is gentle enough for RK4's truncation error to be below
rounding) and no temporary file is left.

Entry points: scenario files (mutated from the bundled ones by strategies derived from the typed
spec, and valid variations of them), URDF files (structural and numeric mutations), run records
(damaged meta, channels, stored model or bytes) and the command line (argument lists run
in-process through ``gjmctl.cli.main``; ``play`` only with ``--html`` or arguments it
refuses at once; a sweep's points are not run). Profiles and counts: ``tests/fuzz.py``.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import stat
import tempfile
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from fuzz import (
    COUNTS,
    EXAMPLES,
    PROFILE,
    count,
    damaged_record,
    damaged_text,
    examples,
    field_meta,
    good_value,
    mutated_tables,
    mutated_urdf,
    refused,
    temporaries,
    time_limit,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from records import save_synthetic

from gjmctl.cli import main
from gjmctl.descriptions import bundled_urdf, mounted_arm_urdf
from gjmctl.exceptions import DivergenceError, GjmctlError
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.record import load_run
from gjmctl.robot import load_robot
from gjmctl.sim import build, load_scenario, run
from gjmctl.sim.limits import system_robots
from gjmctl.sim.spec import field_info
from gjmctl.summary import summarize
from gjmctl.viz.recorded_models import recorded_robots

#: Bundled scenarios the mutations start from: torque, velocity-servo, inverse law, mounted
#: arm, cooperative.
BASES = (
    "planar_case1",
    "sixdof_basic",
    "planar_tracking_velocity",
    "singularity_inverse",
    "ur5_satellite",
    "coop_basic",
    "coop_velocity",
)
#: Longest simulated run of an example [s] (and at most 20 periods).
SIMULATED = 0.05
#: Largest momentum per unit of mass × speed × length that counts as rounding.
MOMENTUM_ROUNDING = 1e-9
#: Joint motion per period [rad] (and GENTLE² for its change from one period to the next)
#: below which RK4's truncation error in the momentum is below rounding, so that the momentum
#: check applies; violent motions are checked for everything else (measured: planar_case1
#: with its line in 0.125 s, Δθ̇·T = 3e-3 rad, drifts 5e-5 kg·m/s at T = 0.01 s and 9e-9 at
#: T = 1 ms, RK4's h⁴; with the bundled 10 s line, 1.5e-18).
GENTLE = 0.01
MINIMUM_BAD = 50  # per entry point, ci profile


@pytest.fixture(scope="module")
def tables() -> dict[str, dict]:
    return {name: load_scenario(name).to_dict() for name in BASES}


def _fresh(root: Path) -> Path:
    return Path(tempfile.mkdtemp(dir=root))


def _cheap(scenario):
    """The scenario with its cost bounded: ≤ SIMULATED s, ≤ 20 periods, ≤ 50 steps a period."""
    simulation = scenario.simulation
    overrides = {}
    duration = max(simulation.period, min(simulation.duration, SIMULATED, 20 * simulation.period))
    if duration != simulation.duration:
        overrides["simulation.duration"] = duration
    if simulation.max_step is not None and simulation.period / simulation.max_step > 50:
        overrides["simulation.max_step"] = simulation.period / 50
    if simulation.rate_period is not None and simulation.period / simulation.rate_period > 50:
        overrides["simulation.rate_period"] = simulation.period / 10
        overrides["simulation.max_step"] = simulation.period / 10
    return scenario.with_overrides(overrides) if overrides else scenario


def _mass_speed_length(setup, record) -> float:
    mass = sum(robot.total_mass for _, robot, _ in system_robots(setup.system))
    speed = 1.0 + float(np.nanmax(np.abs(record["v"])))
    length = 1.0 + float(np.nanmax(np.abs(record["frame_position"])))
    return mass * speed * length


def _run_checked(entry: str, path: Path, folder: Path, touched: str) -> None:
    """Load, build and run one scenario file; check the outcome (module docstring)."""
    output = folder / "out" / "run.npz"
    try:
        setup = build(_cheap(load_scenario(path)))
        try:
            record = run(setup, output)
        except DivergenceError as exc:
            record = exc.record
            assert "\n" not in str(exc) and not record.complete
        loaded = load_run(output)
    except DivergenceError:
        raise
    except GjmctlError as exc:
        refused(entry, exc, str(path), path.name, touched)
        assert not output.exists() and temporaries(folder) == []
        return
    assert loaded.complete == record.complete
    assert loaded.steps == record.steps >= 1
    rates = np.nan_to_num(loaded["theta_dot"], nan=np.inf)
    motion = float(np.abs(rates).max(initial=0.0)) * setup.period
    change = float(np.abs(np.diff(rates, axis=0)).max(initial=0.0)) * setup.period
    if record.complete and motion <= GENTLE and change <= GENTLE**2:
        drift = summarize(loaded).momentum_drift
        assert drift <= MOMENTUM_ROUNDING * _mass_speed_length(setup, loaded), drift
        count(entry, "momentum checked")
    assert temporaries(folder) == []
    count(entry, "accepted" if record.complete else "diverged (partial record checked)")


def test_bad_scenarios_give_a_named_error_or_a_correct_run(tables, tmp_path):
    cases = st.sampled_from(BASES).flatmap(lambda name: mutated_tables(tables[name]))

    @settings(max_examples=examples("scenario"))
    @given(cases, st.data())
    def check(case, data):
        data_tables, touched = case
        folder = _fresh(tmp_path)
        path = folder / "mutated.toml"
        text = tomli_w.dumps(data_tables)
        damaged = data.draw(st.integers(0, 7)) == 0
        path.write_bytes(damaged_text(data.draw, text) if damaged else text.encode())
        count("scenario", "bad")
        with time_limit():
            _run_checked("scenario", path, folder, touched)
        shutil.rmtree(folder)

    check()
    assert COUNTS["scenario"]["bad"] >= min(MINIMUM_BAD, EXAMPLES["scenario"])


def test_valid_variations_of_the_bundled_scenarios_run_correctly(tables, tmp_path):
    names = sorted({name for name in _varied_fields()})

    @st.composite
    def varied(draw):
        base = draw(st.sampled_from(BASES))
        data = json.loads(json.dumps(tables[base]))
        for name in draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True)):
            section, key = name.split(".")
            current = data.get(section, {}).get(key)
            info = field_info(name)
            value = draw(good_value(info.kind, info.choices, current, field_meta(name)))
            if value is not None and section in data:
                data[section][key] = value
        return data

    @settings(max_examples=examples("valid scenario"))
    @given(varied())
    def check(data):
        folder = _fresh(tmp_path)
        path = folder / "varied.toml"
        path.write_text(tomli_w.dumps(data))
        count("valid scenario", "generated")
        with time_limit():
            _run_checked("valid scenario", path, folder, "")
        shutil.rmtree(folder)

    check()
    assert COUNTS["valid scenario"]["accepted"] >= EXAMPLES["valid scenario"] // 3


def _varied_fields() -> list[str]:
    """Fields whose valid variations keep a scenario runnable (numbers and lists of them)."""
    return [
        "initial.theta",
        "initial.theta_dot",
        "initial.base_position",
        "initial.base_rpy",
        "target.position",
        "target.rpy",
        "target.duration",
        "controller.kL",
        "controller.kA",
        "controller.eL_max",
        "simulation.period",
        "coop.object_mass",
        "coop.grasp_angles",
    ]


URDF_BASES = {
    **{name: bundled_urdf(name).read_text() for name in ("sixdof", "planar3", "planar3_arm")},
}


def _urdf_bases() -> dict[str, str]:
    from gjmctl.sim.build import DEFAULT_BASE

    return {**URDF_BASES, "ur5": mounted_arm_urdf("ur5", DEFAULT_BASE)[0]}


def _check_model(robot) -> None:
    """A loaded model is a usable free-floating robot: finite J*, positive definite H*."""
    rng = np.random.default_rng(0)
    for theta in (np.zeros(robot.n), rng.uniform(-1.0, 1.0, robot.n)):
        state = robot.state(theta, rng.uniform(-0.1, 0.1, robot.n))
        assert np.isfinite(state.gjm).all() and np.isfinite(state.reduced_bias).all()
        inertia = state.reduced_inertia
        assert np.allclose(inertia, inertia.T) and np.linalg.eigvalsh(inertia).min() > 0.0
        assert math.isfinite(state.kinetic_energy) and state.kinetic_energy >= 0.0
    plant = TorquePlant(robot, max_step=0.01)
    start = robot.state(np.zeros(robot.n))
    after = plant.advance(PlantState(start.q.copy(), start.v.copy()), np.zeros(robot.n), 0.01)
    assert np.isfinite(after.q).all() and np.isfinite(after.v).all()


def test_mutated_urdfs_give_a_named_error_or_a_usable_model(tmp_path):
    bases = _urdf_bases()
    cases = st.sampled_from(sorted(bases)).flatmap(lambda name: mutated_urdf(bases[name]))

    @settings(max_examples=examples("urdf"))
    @given(cases)
    def check(case):
        data, frame = case
        folder = _fresh(tmp_path)
        path = folder / "mutated.urdf"
        path.write_bytes(data)
        count("urdf", "bad")
        with time_limit():
            try:
                robot = load_robot(path, frame=frame)
                _check_model(robot)
            except GjmctlError as exc:
                refused("urdf", exc, str(path), path.name, frame or "")
            else:
                count("urdf", "accepted")
        shutil.rmtree(folder)

    check()
    assert COUNTS["urdf"]["bad"] >= min(MINIMUM_BAD, EXAMPLES["urdf"])


@pytest.fixture(scope="module")
def record_bases(tmp_path_factory) -> list[Path]:
    folder = tmp_path_factory.mktemp("records")
    paths = [save_synthetic(folder / "synthetic.npz", steps=5)]
    for name in ("planar_case1", "coop_basic"):
        setup = build(load_scenario(name).with_overrides({"simulation.duration": SIMULATED}))
        paths.append(run(setup, folder / f"{name}.npz").path)
    return paths


def test_damaged_records_give_a_named_error_or_a_loaded_record(record_bases, tmp_path):
    cases = st.sampled_from(record_bases).flatmap(lambda path: damaged_record(path, mutated_urdf))

    @settings(max_examples=examples("record"))
    @given(cases)
    def check(data):
        folder = _fresh(tmp_path)
        path = folder / "damaged.npz"
        path.write_bytes(data)
        count("record", "bad")
        with time_limit():
            try:
                record = load_run(path)
                summary = summarize(record)
                recorded_robots(record)
            except GjmctlError as exc:
                refused("record", exc, str(path))
            else:
                assert summary.simulated_time == float(record["time"][-1])
                count("record", "accepted")
        shutil.rmtree(folder)

    check()
    assert COUNTS["record"]["bad"] >= min(MINIMUM_BAD, EXAMPLES["record"])


@pytest.fixture
def cli_paths(tmp_path, record_bases, monkeypatch) -> dict[str, str]:
    """Files the argument lists name: good ones, damaged ones, FIFOs, folders."""
    from gjmctl.sweep import runner  # (gjmctl.sweep is also the function)

    monkeypatch.setattr(runner, "_run_pending", lambda *args, **kwargs: None)
    root = tmp_path / "cli"
    root.mkdir()
    text = Path(load_scenario("planar_case1").path).read_text()
    (root / "short.toml").write_text(text.replace("duration = 15.0", f"duration = {SIMULATED}"))
    (root / "broken.toml").write_text(text.replace("period = 0.01", "period = -0.01"))
    (root / "plain").write_text("a file")
    (root / "folder").mkdir()
    for fifo in ("fifo.toml", "fifo.npz", "fifo_out.npz", "fifo.urdf"):
        os.mkfifo(root / fifo)
    shutil.copy(record_bases[1], root / "good.npz")
    (root / "damaged.npz").write_bytes((root / "good.npz").read_bytes()[:500])
    (root / "robot.urdf").write_text(bundled_urdf("planar3_arm").read_text())
    legacy = Path(__file__).parent / "fixtures" / "legacy" / "sweep_v1"
    shutil.copytree(legacy, root / "sweep_v1")
    monkeypatch.chdir(root)
    return {
        "scenario": ["short.toml", "broken.toml", "fifo.toml", "folder", "plain", "no.toml", "x"],
        "record": ["good.npz", "damaged.npz", "fifo.npz", "folder", "plain", "missing.npz"],
        "output": ["fifo_out.npz", "folder", "plain/x.npz", "new/run.npz", "plain", "out.npz"],
        "figure": ["fig.png", "fig.txt", "folder", "plain/fig.png", "fifo_out.npz"],
        "model": ["planar3", "robot.urdf", "fifo.urdf", "plain", "folder", "nomodel", "x.urdf"],
        "sweep": ["sweep_v1", "folder", "plain", "nothing"],
    }


TEXT = st.text(max_size=10)


def settings_of_a_run() -> st.SearchStrategy[str]:
    """One ``--set`` of ``gjmctl run``: mostly bad, never a long run (the duration is drawn
    from a list)."""
    duration = st.sampled_from(["0.02", "abc", "-1", "0", "0.01,0.02", "[1", "random:2", ""])
    theta = st.one_of(st.sampled_from(["[0.1, 0.2, 0.3]", "[[1]]", "[1,2", "random:1"]), TEXT)
    gain = st.one_of(st.sampled_from(["1e4", "1e300", "nan", "1,2", "[1, 2]", "'x'"]), TEXT)
    field = st.sampled_from(["x.y", "simulaton.duration", "controller.kl", "duration", "", "a=b"])
    return st.one_of(
        duration.map(lambda text: f"simulation.duration={text}"),
        theta.map(lambda text: f"initial.theta={text}"),
        gain.map(lambda text: f"controller.kL={text}"),
        st.tuples(field, TEXT).map(lambda pair: f"{pair[0]}={pair[1]}"),
        st.sampled_from(["nokey", "=1", "controller.law=inverse", "controller.law=nope"]),
    )


@st.composite
def argument_lists(draw, paths):
    """An argument list of any subcommand, most of its arguments bad."""

    def pick(kind):
        return draw(st.one_of(st.sampled_from(paths[kind]), TEXT))

    commands = ["run", "info", "plot", "play", "sweep", "sweep-plot", "scenarios", "misc"]
    command = draw(st.sampled_from(commands))
    if command == "run":
        argv = ["run", pick("scenario"), "-q"]
        if draw(st.booleans()):
            argv += ["-o", pick("output")]
        for _ in range(draw(st.integers(0, 2))):
            argv += ["--set", draw(settings_of_a_run())]
    elif command == "info":
        argv = ["info", pick("model")]
        if draw(st.booleans()):
            argv += ["--frame", draw(st.sampled_from(["universe", "hand", "nope", "link1", ""]))]
    elif command == "plot":
        argv = ["plot", *[pick("record") for _ in range(draw(st.integers(0, 2)))]]
        extra = draw(st.sampled_from([[], ["--motion"], ["--label", "a"]]))
        argv += ["-o", pick("figure"), *extra]
    elif command == "play":
        record = pick("record")
        tail = draw(
            st.sampled_from(
                [
                    ["--html", "page.html"],
                    ["--html", "fifo_out.npz"],
                    ["--port", "0"],
                    ["--port", "70000"],
                    ["--port", "-1"],
                    ["--port", "http"],
                    ["--host", "8.8.8.8"],
                    ["--host", "999.1.1.1"],
                    ["--host", ""],
                    ["--host", "no such host"],
                ]
            )
        )
        argv = ["play", record, *tail]
    elif command == "sweep":
        field = draw(st.sampled_from(["controller.kL", "initial.theta", "coop.robots", "x.y", ""]))
        values = draw(
            st.one_of(
                st.sampled_from(["1e4,5e4", "random:3", "random:0", "random:1e9", "[1,2", "inf"]),
                TEXT,
            )
        )
        argv = ["sweep", pick("scenario"), "--set", f"{field}={values}", "-o", pick("sweep"), "-q"]
        argv += draw(st.sampled_from([[], ["--workers", "0"], ["--workers", "two"]]))
    elif command == "sweep-plot":
        argv = ["sweep-plot", pick("sweep"), "--x", draw(st.sampled_from(["controller.kL", "q"]))]
        argv += ["--y", draw(st.sampled_from(["settling_time", "nope"])), "-o", pick("figure")]
    elif command == "scenarios":
        argv = ["scenarios", "--copy", pick("scenario")]
        if draw(st.booleans()):
            argv += ["-o", draw(st.one_of(st.sampled_from(["copy.toml", "new/", "folder"]), TEXT))]
    else:
        argv = draw(
            st.one_of(
                st.just(["scenarios"]),
                st.just([]),
                st.lists(st.one_of(TEXT, st.sampled_from(["--help", "-o", "run"])), max_size=4),
            )
        )
    if draw(st.integers(0, 5)) == 0:
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(["--bogus", "-z", "--"])))
    return argv


def test_argument_lists_give_one_line_errors_or_a_correct_result(cli_paths, tmp_path):
    root = Path.cwd()
    fifos = [root / name for name in ("fifo.toml", "fifo.npz", "fifo_out.npz", "fifo.urdf")]

    @settings(max_examples=examples("cli"))
    @given(argument_lists(cli_paths))
    def check(argv):
        out, err = io.StringIO(), io.StringIO()
        count("cli", "bad")
        with time_limit(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(argv)
        text = err.getvalue()
        assert status in (0, 1, 2), (argv, status, text)
        assert "Traceback" not in text, text
        assert "\r" not in text, text
        lines = [line for line in text.split("\n") if line.strip()]
        if status == 2:
            errors = [line for line in lines if line.startswith("gjmctl: error: ")]
            assert len(errors) == 1 and "\n" not in errors[0], (argv, text)
            assert all(line.startswith("gjmctl: ") for line in lines), (argv, text)
            count("cli", "refused")
        elif status == 1:
            assert any(word in text for word in ("diverged", "failed at", "saved in")), text
            count("cli", "failed run reported")
        else:
            if argv[:1] == ["run"]:
                output = argv[argv.index("-o") + 1] if "-o" in argv else "short.npz"
                assert load_run(output).complete
            count("cli", "accepted")
        assert all(stat.S_ISFIFO(os.lstat(fifo).st_mode) for fifo in fifos)
        assert temporaries(root) == []

    check()
    assert COUNTS["cli"]["bad"] >= min(MINIMUM_BAD, EXAMPLES["cli"])


def test_the_profile_made_enough_bad_input():
    entries = ("scenario", "urdf", "record", "cli")
    if not all(entry in COUNTS for entry in entries):
        pytest.skip("runs after the four property tests (some were deselected)")
    total = sum(COUNTS[entry]["bad"] for entry in entries)
    print(f"\nhypothesis profile {PROFILE}: {total} bad inputs", flush=True)
    assert total >= 300 and all(COUNTS[entry]["bad"] >= MINIMUM_BAD for entry in entries)
