"""What the command line and ``import gjmctl`` load: only what they run.

Each check starts a fresh interpreter (the modules an earlier test loaded would hide a
missing lazy import) and reads what it imported from ``-X importtime``, which lists every
module the process imports.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import gjmctl
import gjmctl.__main__
import gjmctl.cli

#: Loaded by no ``gjmctl run``: the design, sweep and viz packages, and the heavy
#: packages only they (or a progress bar, tqdm, not shown with ``-q``) use.
NOT_RUN = (
    "gjmctl.design",
    "gjmctl.sweep",
    "gjmctl.viz",
    "dask",
    "distributed",
    "meshcat",
    "matplotlib",
    "pandas",
    "yourdfpy",
    "trimesh",
    "tqdm",
)
#: Loaded by no ``import gjmctl``.
NOT_IMPORTED = ("matplotlib", "dask", "distributed", "meshcat", "gjmctl.viz", "gjmctl.sweep")


def _imported(*arguments: str, cwd: str | None = None) -> set[str]:
    """The modules ``python -X importtime ARGUMENTS`` imports (it must exit with status 0)."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", *arguments],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return {
        line.rsplit("|", 1)[1].strip()
        for line in done.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    } - {"imported package"}


def _among(modules: set[str], packages: tuple[str, ...]) -> list[str]:
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in packages))


def test_gjmctl_run_imports_no_design_sweep_or_viz_module(tmp_path):
    record = tmp_path / "run.npz"
    modules = _imported("-m", "gjmctl", "run", "sixdof_basic", "-q", "-o", str(record))
    assert gjmctl.load_run(record).complete
    assert "gjmctl.cli.run" in modules and "gjmctl.sim" in modules  # the scan saw the run
    assert _among(modules, NOT_RUN) == []


def test_run_with_set_reads_values_without_the_sweep_package(tmp_path):
    record = tmp_path / "run.npz"
    argv = ["run", "sixdof_basic", "-q", "--set", "simulation.duration=0.1", "-o", str(record)]
    modules = _imported("-m", "gjmctl", *argv)
    assert gjmctl.load_run(record).meta["scenario_overrides"] == ["simulation.duration"]
    assert "gjmctl.sim.values" in modules and _among(modules, NOT_RUN) == []


def test_version_loads_nothing_the_help_does_not():
    assert _imported("-m", "gjmctl", "--version") <= _imported("-m", "gjmctl", "--help")


def test_import_gjmctl_loads_no_plotting_playback_or_dask():
    modules = _imported("-c", "import gjmctl")
    assert "gjmctl.sim" in modules
    assert _among(modules, NOT_IMPORTED) == []


def test_the_parser_and_a_help_load_no_command_s_modules():
    script = "from gjmctl.cli import build_parser; build_parser().format_help()"
    assert _among(_imported("-c", script), NOT_RUN) == []


def test_design_arguments_are_added_when_design_is_parsed(capsys):
    assert gjmctl.cli.main(["design", "--help"]) == 0
    assert "--dispersion-figure" in capsys.readouterr().out
    assert gjmctl.cli.main(["design", "sixdof_basic", "--change", "nope"]) == 2
    error = capsys.readouterr().err
    assert "invalid choice" in error and "gains" in error and "period" in error


def test_python_m_gjmctl_is_the_cli():
    assert gjmctl.__main__.main is gjmctl.cli.main


_SWEEP_CHECKS = """
    import inspect
    import gjmctl
    from gjmctl.sweep import SweepTable, load_sweep
    from gjmctl.sweep.runner import sweep as sweep_function

    assert gjmctl.sweep is sys.modules["gjmctl.sweep"]  # the package ...
    assert gjmctl.sweep.SweepTable is SweepTable is gjmctl.SweepTable
    assert gjmctl.load_sweep is load_sweep
    from gjmctl import sweep
    assert sweep is gjmctl.sweep
    assert callable(gjmctl.sweep)  # ... callable as the function, which it calls:
    assert inspect.signature(gjmctl.sweep) == inspect.signature(sweep_function)
    try:
        gjmctl.sweep("sixdof_basic", {"controller.nope": "1,2"}, sys.argv[1])
    except gjmctl.UnknownNameError as exc:
        assert "nope" in str(exc)
    else:
        raise AssertionError("gjmctl.sweep(...) did not call the sweep")
    assert not any(name.split(".")[0] in ("dask", "distributed") for name in sys.modules)
"""


@pytest.mark.parametrize(
    "first",
    [
        "import gjmctl; gjmctl.sweep",  # the attribute first, then the package
        "import gjmctl.sweep",  # the package first, then the attribute
        "from gjmctl import sweep",
        "from gjmctl.sweep import sweep",
    ],
)
def test_gjmctl_sweep_is_the_package_and_the_function_in_either_order(first, tmp_path):
    script = f"import sys\n{first}\n{textwrap.dedent(_SWEEP_CHECKS)}"
    output = tmp_path / "sweep"
    done = subprocess.run(
        [sys.executable, "-c", script, str(output)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert not output.exists()  # refused before anything ran
