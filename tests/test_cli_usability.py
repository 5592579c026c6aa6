"""A newcomer's first hour on the command line: --set, default names, notes, --version,
examples in every help, did you mean, and editable copies of the bundled scenarios."""

from __future__ import annotations

import os
import re
import shlex
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.cli import build_parser, main
from gjmctl.sim.spec import bundled_scenarios, load_scenario, parse_scenario

FIXTURES = Path(__file__).parent / "fixtures"
#: Every subcommand, for the checks of every help.
COMMANDS = ("info", "scenarios", "run", "plot", "play", "sweep", "sweep-plot", "design")


def run_cli(*arguments: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m gjmctl ARGUMENTS`` in a fresh process, in folder ``cwd``."""
    return subprocess.run(
        [sys.executable, "-m", "gjmctl", *arguments],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        timeout=300,
    )


def one_error(capsys) -> str:
    """The one line a refused command printed (nothing on stdout)."""
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and captured.err.startswith("gjmctl: error: ")
    return captured.err


def test_run_sets_fields_and_the_record_replays_to_the_same_run(tmp_path):
    result = run_cli(
        "run",
        "sixdof_basic",
        "--set",
        "simulation.duration=2",
        "--set",
        "controller.kL=100",
        "-q",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    assert "set: simulation.duration, controller.kL" in result.stdout
    record = gjmctl.load_run(tmp_path / "sixdof_basic.npz")
    assert record.complete and record.meta["scenario_overrides"] == [
        "simulation.duration",
        "controller.kL",
    ]
    kept = parse_scenario(record.meta["scenario_text"])
    assert kept.simulation.duration == 2.0 and kept.controller.kL == 100.0
    assert record.channels["time"][-1] == pytest.approx(2.0)
    again = gjmctl.run_scenario(kept)
    assert sorted(again.channels) == sorted(record.channels)
    for name, values in record.channels.items():
        np.testing.assert_array_equal(again.channels[name], values, err_msg=name)


def test_a_vector_is_written_as_in_toml_and_a_word_quoted_or_not(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    theta = "[-0.4, -1.0, 2.0, 0.0, 0.5707963267948966, 0.0]"
    argv = ["run", "sixdof_basic", "-q", "--set", "simulation.duration=0.1"]
    assert (
        main([*argv, "--set", f"initial.theta={theta}", "--set", 'controller.law="transpose"']) == 0
    )
    record = gjmctl.load_run("sixdof_basic.npz")
    assert record.channels["q"][0, -6] == pytest.approx(-0.4)  # q = base pose, then θ
    assert "initial.theta" in record.meta["scenario_overrides"]
    assert "replaced" not in capsys.readouterr().err


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        ("nokey", "--set 'nokey': expected SECTION.KEY=VALUE, e.g. simulation.duration=2"),
        ("=2", "expected SECTION.KEY=VALUE"),
        ("simulation.duration=abc", "override simulation.duration = 'abc' has the wrong type"),
        ("simulation.duration=-1", "simulation.duration"),
        ("x.y=1", "unknown scenario section 'x' in field 'x.y'; valid scenario section names"),
        ("simulaton.duration=2", "did you mean 'simulation'?"),
        ("controller.kl=100", "did you mean 'controller.kL' or 'controller.KL'?"),
        ("duration=2", "did you mean 'simulation.duration' or 'target.duration'?"),
        (
            "controller.kL=100,200",
            "2 values; gjmctl run takes one value a field (a run per value: gjmctl sweep "
            "sixdof_basic --set controller.kL=100,200 -o DIR)",
        ),
        ("initial.theta=[0.1, 0.2], [0.3, 0.4]", "gjmctl sweep sixdof_basic --set"),
        ("simulation.duration=random:3", "3 values"),
        ("initial.theta=[0.1, 0.2, 0.3]", "with overrides initial.theta: theta must have 6"),
        ("initial.theta=[0.1, 0.2", "unbalanced '['"),
        ("controller.law=nope", "controller.law"),
    ],
)
def test_a_bad_set_is_one_line_naming_the_field_before_anything_runs(
    setting, expected, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "sixdof_basic", "-q", "--set", setting]) == 2
    assert expected in one_error(capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_field_set_twice_is_refused(capsys):
    argv = ["--set", "simulation.duration=1", "--set", "simulation.duration=2"]
    assert main(["run", "sixdof_basic", *argv]) == 2
    assert "--set simulation.duration is given twice; give it once" in one_error(capsys)
    assert main(["sweep", "sixdof_basic", *argv, "-o", "never"]) == 2
    assert "put all its values in one" in one_error(capsys)


def test_design_takes_set_too(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["design", "sixdof_basic", "--set", "controller.kL=100,200"]) == 2
    assert "gjmctl design takes one value a field" in one_error(capsys)
    argv = ["design", "sixdof_basic", "--set", "simulation.duration=2", "-o", "short.toml"]
    assert main(argv) == 0
    assert "over 2.00 s" in capsys.readouterr().out
    assert load_scenario(tmp_path / "short.toml").simulation.duration == 2.0


def test_the_default_record_is_named_after_the_scenario_file_and_a_replace_is_noted(tmp_path):
    text = (Path(gjmctl.__file__).parents[1] / "scenarios" / "sixdof_basic.toml").read_text()
    assert 'name = "sixdof_basic"' in text
    (tmp_path / "mybasic.toml").write_text(text)
    argv = ("run", "mybasic.toml", "-q", "--set", "simulation.duration=0.1")
    first = run_cli(*argv, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "record mybasic.npz" in first.stdout and "replaced" not in first.stderr
    assert sorted(path.name for path in tmp_path.iterdir()) == ["mybasic.npz", "mybasic.toml"]
    second = run_cli(*argv, cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert second.stderr.splitlines() == ["gjmctl: note: replaced mybasic.npz"]


def test_version_is_one_line_with_pinocchio_s(tmp_path):
    result = run_cli("--version", cwd=tmp_path)
    assert result.returncode == 0 and result.stderr == ""
    pattern = rf"gjmctl {re.escape(gjmctl.__version__)} \(Pinocchio \d+\.\d+\.\d+, Python 3\.\d+"
    assert re.fullmatch(pattern + r"\.\d+\)\n", result.stdout), result.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_every_help_ends_with_real_examples(command, capsys):
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    examples = text.split("\nexamples:\n", 1)[1].rstrip().splitlines()
    assert 1 <= len(examples) <= 3
    assert all(f"{line} ".startswith(f"  gjmctl {command} ") for line in examples), examples
    for line in examples:  # each parses as written
        assert build_parser().parse_args(shlex.split(line)[1:]).command == command
    if command not in ("info", "scenarios"):  # one spelling for the main output
        assert "-o " in text and "--output" in text
    if command in ("run", "sweep"):  # progress is shown
        assert "-q, --quiet" in text


def test_the_top_level_help_has_examples_and_version(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "--version" in text and "examples:\n  gjmctl run sixdof_basic --set" in text


def test_play_writes_html_with_o_or_html_and_notes_the_replace(tmp_path, monkeypatch, capsys):
    from records import synthetic_record

    monkeypatch.chdir(tmp_path)
    synthetic_record("planar3", steps=5).save(tmp_path / "run.npz")
    assert main(["play", "run.npz", "-o", "page.html"]) == 0
    assert "replaced" not in capsys.readouterr().err
    assert "MeshCat.Viewer" in (tmp_path / "page.html").read_text()
    assert main(["play", "run.npz", "--html", "page.html"]) == 0
    said = capsys.readouterr().err.splitlines()
    assert said[-1] == "gjmctl: note: replaced page.html"  # after play's own "open that file"
    assert said.count("gjmctl: note: replaced page.html") == 1


def test_did_you_mean_for_scenarios_models_and_sweep_columns(tmp_path, capsys):
    assert main(["run", "sixdof_basc"]) == 2
    assert one_error(capsys) == (
        "gjmctl: error: unknown scenario 'sixdof_basc'; did you mean 'sixdof_basic'? "
        "(gjmctl scenarios lists all)\n"
    )
    assert main(["info", "sixdf"]) == 2
    assert "unknown model 'sixdf' in the bundled models; did you mean 'sixdof'?" in one_error(
        capsys
    )
    sweep = FIXTURES / "legacy" / "sweep_v1"
    argv = ["sweep-plot", str(sweep), "--x", "controller.kL", "--y", "settle"]
    assert main([*argv, "-o", str(tmp_path / "f.png")]) == 2
    assert "did you mean 'settling_time'?" in one_error(capsys)


def test_scenarios_says_where_the_files_are(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    folder = next(iter(bundled_scenarios().values())).parent
    assert f"files: {folder}/NAME.toml" in lines
    assert "an editable copy: gjmctl scenarios --copy NAME [-o FILE_OR_FOLDER]" in lines


def test_scenarios_copy_writes_an_editable_copy_that_runs(tmp_path):
    result = run_cli("scenarios", "--copy", "sixdof_basic", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    original = bundled_scenarios()["sixdof_basic"]
    assert (tmp_path / "sixdof_basic.toml").read_text() == original.read_text()  # comments kept
    assert "run it: gjmctl run sixdof_basic.toml" in result.stdout
    into = run_cli("scenarios", "--copy", "planar_case1", "-o", "mine/", cwd=tmp_path)
    assert into.returncode == 0, into.stderr
    assert (tmp_path / "mine" / "planar_case1.toml").is_file()
    named = run_cli("scenarios", "--copy", "planar_case1", "-o", "mine", cwd=tmp_path)
    assert named.stderr == "gjmctl: note: replaced mine/planar_case1.toml\n"  # a folder: in it
    ran = run_cli(
        "run", "mine/planar_case1.toml", "-q", "--set", "simulation.duration=0.1", cwd=tmp_path
    )
    assert ran.returncode == 0, ran.stderr
    assert (tmp_path / "planar_case1.npz").is_file()


def test_a_copy_keeps_its_relative_model_path_working(tmp_path):
    project = tmp_path / "project"
    (project / "robots").mkdir(parents=True)
    urdf = Path(gjmctl.__file__).parents[1] / "models" / "urdf" / "sixdof.urdf"
    (project / "robots" / "arm.urdf").write_text(urdf.read_text())
    text = bundled_scenarios()["sixdof_basic"].read_text()
    assert text.count('model = "sixdof"\n') == 1
    source = project / "case.toml"
    mine = 'model = "robots/arm.urdf"  # beside\nframe = "end_effector"\n'
    source.write_text(text.replace('model = "sixdof"\n', mine))
    copy = gjmctl.sim.copy_scenario(source, tmp_path / "elsewhere" / "mine.toml")
    assert copy == tmp_path / "elsewhere" / "mine.toml"
    copied = copy.read_text()
    assert 'model = "../project/robots/arm.urdf"  # beside' in copied  # the comment kept
    scenario = load_scenario(copy)
    assert Path(scenario.resolve(scenario.robot.model)).resolve() == project / "robots/arm.urdf"
    assert gjmctl.build(scenario).duration > 0  # the model loads
    same_folder = gjmctl.sim.copy_scenario(source, project / "again.toml")
    assert same_folder.read_text() == source.read_text()


def test_a_copy_never_replaces_a_fifo_or_a_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    os.mkfifo("pipe.toml")
    assert main(["scenarios", "--copy", "sixdof_basic", "-o", "pipe.toml"]) == 2
    assert "scenario copy pipe.toml is a FIFO" in one_error(capsys)
    assert stat.S_ISFIFO(os.lstat("pipe.toml").st_mode)
    assert main(["scenarios", "--copy", "sixdof_basc"]) == 2
    assert "did you mean 'sixdof_basic'?" in one_error(capsys)
    Path("mine.toml").write_text(bundled_scenarios()["sixdof_basic"].read_text())
    assert main(["scenarios", "--copy", "mine.toml"]) == 2  # onto itself
    assert "the copy mine.toml would be the scenario itself" in one_error(capsys)
    Path("mine.toml").unlink()
    assert main(["scenarios", "-o", "x.toml"]) == 2
    assert "give --copy NAME too" in one_error(capsys)
    assert sorted(os.listdir()) == ["pipe.toml"]
