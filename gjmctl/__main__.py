"""The ``gjmctl`` command line: a thin layer over the Python API.

Every subcommand is a few calls into :mod:`gjmctl`; ``main(argv)`` returns the
exit status so tests can call it directly. Nothing ends in a traceback:

* a user mistake (a bad argument, file, scenario, ...; a
  :class:`gjmctl.GjmctlError`) or an output refused before a run prints one
  line, ``gjmctl: error: ...``, and exits with status 2;
* a diverging run, or a finished run whose record could not be written where
  asked (it is then saved in the temporary folder, and the line says where),
  exits with status 1;
* Ctrl-C prints one line (with the partial record's path for ``run``) and
  exits with status 130;
* a closed output pipe (``gjmctl scenarios | head``) ends quietly with status 141.

Warnings are printed as one line each, ``gjmctl: warning: ...``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from typing import NoReturn

import numpy as np

from gjmctl.exceptions import GjmctlError, RecordWriteError, one_line
from gjmctl.files import plain_file_name
from gjmctl.robot import Robot, load_robot

#: Exit statuses: a user mistake or refused output, a divergence or failed final write, Ctrl-C,
#: a closed output pipe (128 + SIGPIPE, as a shell tool killed by it).
USER_ERROR, RUN_FAILED, INTERRUPTED, BROKEN_PIPE = 2, 1, 130, 141


def _format_matrix(matrix: np.ndarray) -> str:
    return np.array2string(matrix, precision=4, suppress_small=True, max_line_width=120)


def describe(robot: Robot) -> str:
    """A human-readable summary: bodies, masses, joints, frame, J* and H* at θ = 0."""
    model = robot.model
    lines = [f"model {robot.name} ({robot.source})", f"  sha256 {robot.urdf_sha256}", "bodies:"]
    for index in range(1, model.njoints):
        inertia = model.inertias[index]
        lines.append(
            f"  {model.names[index]:<24} mass {inertia.mass:10.3f} kg   "
            f"inertia diag {np.array2string(np.diag(inertia.inertia), precision=3)} kg·m²"
        )
    lines.append(f"total mass {robot.total_mass:.3f} kg")
    lines.append(f"base link {robot.base_link} (free flyer)")
    lines.append(f"arm joints ({robot.n}): {', '.join(robot.joint_names)}")
    lines.append(f"controlled frame {robot.frame_name}, {robot.task} task")
    state = robot.state(np.zeros(robot.n))
    lines.append("GJM J* at θ = 0:")
    lines.append(_format_matrix(state.gjm))
    lines.append("reduced inertia H* at θ = 0 [kg·m²]:")
    lines.append(_format_matrix(state.reduced_inertia))
    return "\n".join(lines)


def _info(arguments: argparse.Namespace) -> int:
    robot = load_robot(arguments.model, frame=arguments.frame)
    print(describe(robot))
    return 0


def _play(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import export_html, load_run, play
    from gjmctl.viz.playback import check_address

    if arguments.html is None:  # a bad host or port is told at once, before anything starts
        check_address(arguments.host, arguments.port)
    run = load_run(arguments.run)
    if not run.complete:
        print(f"gjmctl: note: INCOMPLETE run: {run.meta.get('status')}", file=sys.stderr)
    if arguments.html is not None:
        print(export_html(run, arguments.html))
        return 0
    playback = play(run, host=arguments.host, port=arguments.port)
    print(playback.url, flush=True)
    try:
        playback.wait()
    except KeyboardInterrupt:
        playback.close()
    return 0


def _add_play_command(commands: argparse._SubParsersAction) -> None:
    play = commands.add_parser(
        "play", help="play a run record in meshcat (browser), or export it as HTML"
    )
    play.add_argument("run", help="run record (.npz)")
    play.add_argument("--host", default="127.0.0.1", help="interface to serve on (127.0.0.1)")
    play.add_argument(
        "--port", type=_port, help="HTTP port, 1-65535 (default: first free from 7000)"
    )
    play.add_argument("--html", metavar="FILE", help="write a self-contained HTML page and exit")
    play.set_defaults(handler=_play)


def _port(text: str) -> int:
    """A TCP port number, 1–65535 (argparse type)."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port; valid ports: 1-65535")
    return port


def _positive(text: str) -> int:
    """A whole number ≥ 1 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number, at least 1")
    return value


def _plot(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import load_run, plot_motion, plot_run

    runs = [load_run(path) for path in arguments.runs]
    if arguments.motion:
        if len(runs) != 1:
            raise GjmctlError(f"--motion draws one run, got {len(runs)}")
        plot_motion(runs[0], arguments.output)
    else:
        plot_run(runs, arguments.output, labels=arguments.label)
    print(arguments.output)
    return 0


def _add_plot_command(commands: argparse._SubParsersAction) -> None:
    plot = commands.add_parser("plot", help="plot run records (time histories or top view)")
    plot.add_argument("runs", nargs="+", help="run records (.npz); several overlay")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf or .svg)")
    plot.add_argument(
        "--motion",
        action="store_true",
        help="motion figure of one run (3-D for a spatial task, else seen from above)",
    )
    plot.add_argument("--label", action="append", help="legend name of each run, in order (repeat)")
    plot.set_defaults(handler=_plot)


def _run(arguments: argparse.Namespace) -> int:
    from tqdm import tqdm

    from gjmctl.exceptions import DivergenceError
    from gjmctl.files import check_output
    from gjmctl.record import summarize
    from gjmctl.sim import build, load_scenario, run

    scenario = load_scenario(arguments.scenario)
    # A default name from the scenario is a plain file name in the working folder.
    output = arguments.output
    if output is None:
        output = plain_file_name(scenario.name, ".npz")
    check_output(output, "run record")  # before the (slow) build: refused outputs exit 2
    setup = build(scenario)
    steps = round(setup.duration / setup.period)
    with tqdm(total=steps, desc=scenario.name, unit="step", disable=arguments.quiet) as bar:
        try:
            record = run(setup, output, progress=lambda step, _: bar.update(1))
        except DivergenceError as exc:
            bar.close()
            kept = exc.record.save_error or f"partial record kept in {exc.record.path}"
            _say(f"gjmctl: error: {exc}; {kept}")
            return RUN_FAILED
        except KeyboardInterrupt as interrupt:
            bar.close()
            record = getattr(interrupt, "record", None)
            if record is None:
                raise
            kept = record.save_error or f"partial record kept in {record.path}"
            _say(f"gjmctl: {record.meta['status']}; {kept}")
            return INTERRUPTED
    summary = summarize(record)
    print(f"{scenario.name}: {record.meta['status']}, record {output}")
    print("\n".join(summary.lines()))
    return 0


def _say(line: str) -> None:
    """One line on stderr (never an exception: stderr may be closed too)."""
    with contextlib.suppress(OSError, ValueError):
        print(one_line(line), file=sys.stderr, flush=True)


def _scenarios(arguments: argparse.Namespace) -> int:
    from gjmctl.sim import bundled_scenarios, load_scenario

    for name in bundled_scenarios():
        print(f"{name:<28} {load_scenario(name).description or ''}")
    return 0


def _add_run_commands(commands: argparse._SubParsersAction) -> None:
    run = commands.add_parser("run", help="run a scenario and save its record")
    run.add_argument("scenario", help="bundled scenario name (see `gjmctl scenarios`) or TOML path")
    run.add_argument("-o", "--output", help="run record to write (default SCENARIO.npz)")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=_run)
    listing = commands.add_parser("scenarios", help="list the bundled scenarios")
    listing.set_defaults(handler=_scenarios)


def _sweep(arguments: argparse.Namespace) -> int:
    from gjmctl.sweep import sweep

    sets: dict[str, str] = {}
    for item in arguments.set:
        field, equals, values = item.partition("=")
        if not equals or not field.strip():
            raise GjmctlError(f"--set {item!r}: expected FIELD=VALUES, e.g. controller.kL=1e4,5e4")
        if field.strip() in sets:
            raise GjmctlError(f"--set {field.strip()} is given twice; put all its values in one")
        sets[field.strip()] = values
    try:
        table = sweep(
            arguments.scenario,
            sets,
            arguments.output,
            workers=arguments.workers,
            scheduler=arguments.scheduler,
            progress=not arguments.quiet,
        )
    except KeyboardInterrupt:
        _say(
            f"gjmctl: interrupted; the finished points are kept in {arguments.output}: "
            "run the same command again to resume"
        )
        return INTERRUPTED
    failed = [row for row in table if row["status"] != "done"]
    print(
        f"{table.points} points: {len(table) - len(failed)} done, {len(failed)} failed; "
        f"table {table.directory / 'results.csv'}"
    )
    for row in failed[:5]:
        print(f"  failed {row['id']}: {row['message']}")
    if len(failed) > 5:
        print(f"  ... and {len(failed) - 5} more (see the table)")
    return 0


def _sweep_plot(arguments: argparse.Namespace) -> int:
    from gjmctl.viz import plot_sweep

    plot_sweep(arguments.sweep_dir, arguments.x, arguments.y, arguments.output)
    print(arguments.output)
    return 0


def _add_sweep_command(commands: argparse._SubParsersAction) -> None:
    sweep = commands.add_parser(
        "sweep", help="run a scenario over a grid of field values on Dask process workers"
    )
    sweep.add_argument("scenario", help="bundled scenario name or TOML file")
    sweep.add_argument(
        "--set",
        action="append",
        required=True,
        metavar="FIELD=VALUES",
        help="section.key=1e4,5e4 or =[0,0,0],[0.1,0,0] or =random:N:seed=S (repeat: grid)",
    )
    sweep.add_argument(
        "--workers", type=_positive, help="local process workers (default: the CPUs)"
    )
    sweep.add_argument("--scheduler", metavar="ADDRESS", help="use this Dask scheduler instead")
    sweep.add_argument("-o", "--output", required=True, metavar="SWEEP_DIR", help="sweep folder")
    sweep.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(handler=_sweep)
    plot = commands.add_parser("sweep-plot", help="plot a sweep metric against a swept field")
    plot.add_argument("sweep_dir", help="a folder written by gjmctl sweep")
    plot.add_argument("--x", required=True, help="a swept field, e.g. controller.kL")
    plot.add_argument("--y", required=True, help="a metric, e.g. settling_time")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf or .svg)")
    plot.set_defaults(handler=_sweep_plot)


def _design(arguments: argparse.Namespace) -> int:
    from gjmctl.design.dispersed_command import run_dispersed_design
    from gjmctl.exceptions import DivergenceError

    try:
        run_dispersed_design(arguments)  # gjmctl design, and the answer for --dispersion N
    except DivergenceError as exc:  # every run of the scenario diverged, even scaled down
        _say(f"gjmctl: error: {exc}")
        return RUN_FAILED
    return 0


def _add_design_command(commands: argparse._SubParsersAction) -> None:
    from gjmctl.design.dispersed_command import add_design_arguments

    design = commands.add_parser(
        "design", help="choose T and the gains from mu along a scenario's motion"
    )
    add_design_arguments(design)  # gjmctl.design.command's, and --dispersion N
    design.set_defaults(handler=_design)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``gjmctl: error: ...``, status 2), as every other mistake."""

    def error(self, message: str) -> NoReturn:
        """Print the mistake as one line and exit with status 2."""
        hint = f" (see {self.prog} --help)"
        self.exit(USER_ERROR, f"gjmctl: error: {one_line(message)}{hint}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``gjmctl``."""
    parser = _Parser(
        prog="gjmctl", description="Transpose-GJM control of free-floating space robots."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="describe a robot model")
    info.add_argument(
        "model", help="bundled model name (sixdof, planar3, planar3_arm) or URDF path"
    )
    info.add_argument("--frame", help="controlled frame (default: the model's)")
    info.set_defaults(handler=_info)
    _add_run_commands(commands)
    _add_play_command(commands)
    _add_plot_command(commands)
    _add_sweep_command(commands)
    _add_design_command(commands)
    return parser


@contextlib.contextmanager
def _one_line_warnings() -> Iterator[None]:
    """Print each warning as ``gjmctl: warning: ...`` on one line, while the command runs."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        _say(f"gjmctl: warning: {one_line(str(message))}")

    shown = warnings.showwarning
    warnings.showwarning = show
    try:
        yield
    finally:
        warnings.showwarning = shown


def _quiet_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null so the exit flush raises nothing."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (module docstring)."""
    try:
        with _one_line_warnings():
            try:
                arguments = build_parser().parse_args(argv)
            except SystemExit as exc:  # after --help, or a bad argument: already printed
                return exc.code if isinstance(exc.code, int) else USER_ERROR
            status = arguments.handler(arguments)
            sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
            return status
    except RecordWriteError as exc:
        _say(f"gjmctl: error: {exc}")
        return RUN_FAILED
    except GjmctlError as exc:
        _say(f"gjmctl: error: {exc}")
        return USER_ERROR
    except KeyboardInterrupt:
        _say("gjmctl: interrupted")
        return INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
