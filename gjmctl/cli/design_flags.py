"""The arguments of ``gjmctl design`` and the checks of its numeric flags.

Each numeric flag has a :class:`~gjmctl.cli.common.Bounded` range, checked as the
command line is parsed and stated in its help: ``--margin`` in (0, 1], ``--delay`` 0 to
:data:`~gjmctl.sim.digital.MAX_DELAY` periods (as ``[digital] delay``), ``--duration``
finite and positive, ``--dispersion`` 1 to :data:`~gjmctl.design.dispersed.MAX_MODELS`
models (as a sweep's ``random:N``). Once the scenario is read, and before any model
loads, :func:`check_run_flags` holds ``--duration`` to 1 to
:data:`~gjmctl.sim.scenario_rules.MAX_STEPS` periods of the scenario (as ``[simulation]
duration``) and ``--delay`` to the periods of the run read; :func:`check_region_flags`
refuses the flags ``--delay-region`` does not use. The tuned design's flags
(:func:`add_tuning_arguments`, :mod:`gjmctl.cli.design_tuned`): ``--settle`` a time in
(0, 10⁶] s, ``--damping-ratio`` in (0, 1].
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from gjmctl.cli.common import Bounded
from gjmctl.cli.settings import add_set_argument
from gjmctl.exceptions import ScenarioError

if TYPE_CHECKING:
    from gjmctl.sim.spec import Scenario


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``gjmctl design``, ``--dispersion N`` and ``--delay-region`` among them.

    Their defaults and choices come from :mod:`gjmctl.design` (module doc of
    :mod:`gjmctl.cli.design`).
    """
    from gjmctl.design.bounds import DEFAULT_MARGIN
    from gjmctl.design.dispersed import MAX_MODELS
    from gjmctl.design.suggest import CHANGES
    from gjmctl.sim.digital import MAX_DELAY
    from gjmctl.sim.scenario_rules import MAX_MAGNITUDE, MAX_STEPS

    margin = Bounded("a design margin", 0.0, 1.0, open_low=True)
    delay = Bounded("a delay in periods", 0.0, MAX_DELAY)
    duration = Bounded("a run length in s", 0.0, MAX_MAGNITUDE, open_low=True)
    models = Bounded("a number of sampled models", 1, MAX_MODELS, whole=True)
    parser.add_argument("scenario", help="bundled scenario name or TOML file")
    add_set_argument(parser)
    parser.add_argument("-o", "--output", help="suggested scenario (default NAME_designed.toml)")
    parser.add_argument("--figure", metavar="FIG", help="design figure (.png, .pdf or .svg)")
    parser.add_argument(
        "--margin",
        type=margin,
        metavar="M",
        help=f"the suggestion's fraction of the boundary, {margin.range} (default "
        f"{DEFAULT_MARGIN:g})",
    )
    parser.add_argument(
        "--delay",
        type=delay,
        metavar="D",
        help=f"computation delay in periods T, {delay.range} (as [digital] delay) and at "
        "most the periods of the run read (default: the scenario's)",
    )
    parser.add_argument(
        "--duration",
        type=duration,
        metavar="S",
        help=f"length of the run read [s], {duration.range} making 1 to {MAX_STEPS} periods "
        "T (as [simulation] duration; default: the scenario's)",
    )
    parser.add_argument(
        "--change",
        choices=CHANGES,
        default=CHANGES[0],
        help="what the suggested scenario sets: the gains at T, or T (gains)",
    )
    parser.add_argument(
        "--delay-region",
        action="store_true",
        help="instead: the stable region over T and the delay, runs against the predicted "
        "boundary (with --figure; about a minute)",
    )
    parser.add_argument(
        "--dispersion",
        type=models,
        metavar="N",
        help=f"also answer for N models sampled from the scenario's [dispersion], "
        f"{models.range} (seeds seed .. seed+N-1; under a second a model), and write the "
        "suggestion for all of them",
    )
    parser.add_argument(
        "--dispersion-figure",
        metavar="FIG",
        help="with --dispersion: mu of every sampled model along the motion (.png, .pdf, .svg)",
    )
    parser.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress bar (--dispersion, --delay-region, --tune)",
    )
    add_tuning_arguments(parser)


#: ``--settle``: a settling time asked [s] (up to a run's longest, 10⁶ periods of 1 s).
SETTLING_TIME = Bounded("a settling time in s", 0.0, 1e6, open_low=True)
#: ``--damping-ratio``: the smallest damping ratio asked of every mode [-].
DAMPING_RATIO = Bounded("a damping ratio", 0.0, 1.0, open_low=True)
#: The flags that ask for the tuned design, and their ``argparse`` destinations.
TUNING_FLAGS = {
    "--tune": "tune",
    "--keep": "keep",
    "--settle": "settle",
    "--damping-ratio": "damping_ratio",
    "--choose-period": "choose_period",
    "--tradeoff": "tradeoff",
}


def add_tuning_arguments(parser: argparse.ArgumentParser) -> None:
    """``--tune`` and the constraints of the tuned design (module doc)."""
    from gjmctl.design.gain_blocks import BLOCKS
    from gjmctl.design.tradeoff import NEAR_FASTEST

    group = parser.add_argument_group(
        "tuned design (each gain block chosen for settling)",
        "each of these flags asks for the tuned design; T stays the scenario's unless "
        "--choose-period",
    )
    group.add_argument(
        "--tune",
        action="store_true",
        help="choose kL, kA, each axis of KL and KA (and a redundant arm's joint damping) "
        "for the fastest settling within the margin, the radius and the torque limits, "
        "instead of one scale of all gains",
    )
    group.add_argument(
        "--keep",
        metavar="BLOCKS",
        default="",
        help=f"keep these blocks as the scenario has them, e.g. KL,kL ({', '.join(BLOCKS)})",
    )
    group.add_argument(
        "--settle",
        metavar="S",
        type=SETTLING_TIME,
        help="the settling time asked [s]: the gains slowed down to settle just within it "
        f"(with --choose-period: the largest T that settles within it); {SETTLING_TIME.range}",
    )
    group.add_argument(
        "--damping-ratio",
        metavar="Z",
        type=DAMPING_RATIO,
        help=f"the smallest damping ratio of every mode of the frozen loops; {DAMPING_RATIO.range}",
    )
    group.add_argument(
        "--choose-period",
        action="store_true",
        help=f"also choose T on a grid of 1/4 to 4 times the scenario's: the "
        f"largest whose tuned gains settle within --settle, or within "
        f"{NEAR_FASTEST * 100:g} %% of the fastest (slow: five designs)",
    )
    group.add_argument(
        "--tradeoff",
        metavar="FIG",
        help="figure of the settling time against T, tuned and uniformly "
        "scaled gains (.png, .pdf or .svg; five designs)",
    )


def tuning_asked(arguments: argparse.Namespace) -> bool:
    """Whether any flag of the tuned design is given."""
    return any(
        getattr(arguments, name, None) not in (None, False, "") for name in TUNING_FLAGS.values()
    )


def check_run_flags(scenario: Scenario, delay: float | None, duration: float | None) -> None:
    """``--duration`` and ``--delay`` against the scenario read (before any model loads).

    The run read lasts 1 to :data:`~gjmctl.sim.scenario_rules.MAX_STEPS` periods T of the
    scenario, as ``[simulation] duration``; the delay is at most the periods of that run
    (a command delayed longer never acts within it).

    Raises:
        ScenarioError: Names the flag, its value and its valid range.
    """
    from gjmctl.sim.scenario_rules import MAX_STEPS

    period = scenario.simulation.period
    if duration is not None and not (
        round(duration / period) >= 1 and duration / period <= MAX_STEPS
    ):
        raise ScenarioError(
            f"--duration {duration:g} s is {duration / period:.3g} periods of T = {period:g} s; "
            f"valid: 1 to {MAX_STEPS} periods ({period:g} to {MAX_STEPS * period:g} s), as "
            "[simulation] duration"
        )
    periods = round((scenario.simulation.duration if duration is None else duration) / period)
    if delay is not None and delay > periods:
        raise ScenarioError(
            f"--delay {delay:g} is longer than the run read, {periods} periods of T = "
            f"{period:g} s; valid: 0 to {periods} periods (or a longer --duration)"
        )


def check_region_flags(arguments: argparse.Namespace) -> None:
    """Refuse the numeric flags ``--delay-region`` does not use (it runs its own grid).

    Raises:
        ScenarioError: Names the flags given.
    """
    given = [f"--{name}" for name in ("margin", "delay", "duration", "dispersion")]
    given = [flag for flag in given if getattr(arguments, flag[2:]) is not None]
    if given:
        raise ScenarioError(
            f"--delay-region runs its own grid of periods and delays (the scenario's gains, "
            f"4 s runs): {', '.join(given)} {'does' if len(given) == 1 else 'do'} not apply"
        )
