"""The paper's claims against our numbers: the table of ``docs/experiments.md``, made from data.

Every row of the table "Claim by claim" in ``docs/experiments.md`` is one :class:`Claim`
of :data:`CLAIMS`: the figure, the paper's claim, our number (a Markdown template whose
fields are the claim's :attr:`Claim.values`), whether it is reproduced and why.
``tests/test_claims.py`` measures every value afresh from the bundled scenarios' runs and
compares it with the number here within the claim's stated tolerance, and compares the
docs' table with :func:`claims_table`, so a number in the docs cannot go stale. After a
change that moves a number, write the new value here and regenerate the table::

    python -m gjmctl.claims > table.md   # then paste it between the markers of the docs
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from dataclasses import dataclass, field

#: The lines around the generated table in ``docs/experiments.md``.
BEGIN = "<!-- claims: made by python -m gjmctl.claims; tests/test_claims.py keeps it current -->"
END = "<!-- end of claims -->"
#: The tolerance of a number the docs print to three significant figures, measured on
#: another machine: rounding (≤ 0.5 %) and the compiled plant's last bits.
PRINTED = 0.01


@dataclass(frozen=True)
class Claim:
    """One row: a claim of the paper (or of ours, beyond it) and the numbers that test it."""

    key: str
    """The name ``tests/test_claims.py`` measures it under."""
    figure: str
    """Where the paper makes it (``"Fig. 6"``), or the experiment of ours."""
    paper: str
    """The paper's claim, in Markdown (``"—"`` for a claim of ours)."""
    ours: str
    """Our number, a Markdown template: ``{name:.3g}`` fields of :attr:`values`."""
    values: Mapping[str, float]
    """The measured numbers, in the units ``ours`` prints them in."""
    reproduced: str
    """Reproduced or not, in a few words."""
    why: str
    """Why, and the scenario and test where it shows."""
    tolerance: Mapping[str, float] = field(default_factory=dict)
    """Relative tolerance of a value where not :data:`PRINTED` (its reason in :attr:`why`)."""

    def tolerance_of(self, name: str) -> float:
        """The relative tolerance of value ``name``."""
        return self.tolerance.get(name, PRINTED)

    def row(self) -> str:
        """The claim as one Markdown table row."""
        cells = (
            self.figure,
            self.paper,
            self.ours.format(**self.values),
            self.reproduced,
            self.why,
        )
        return "| " + " | ".join(cells) + " |"


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "fig3",
        "Fig. 3",
        "robot A brought to a stationary target 3.3 m and 1 rad away by law (18)",
        "‖e_L‖ {eL_40:.3g} mm, ‖e_A‖ {eA_40:.1e} at 40 s; peak wrist \\|τ\\| {wrist:.3g} N·m",
        {"eL_40": 1.39, "eA_40": 2.3e-5, "wrist": 13.8},
        "the motion yes; the wrist torques no (paper ±3 N·m)",
        "the saturated 30 N on this wrist's 0.5–0.75 m lever arms at t = 0; `sixdof_basic`, "
        "[3.1](#sixdof-basic)",
    ),
    Claim(
        "fig5_tracking",
        "Fig. 5",
        "Cases 2 and 3 track better than Case 1 while the desired velocity changes",
        "peak ‖e_L‖ over 0–10 s: {case1:#.3g} / {case2:#.3g} / {case3:#.3g} mm (Cases 1 / 2 / 3)",
        {"case1": 30.1, "case2": 15.0, "case3": 18.1},
        "yes",
        "`planar_case1`–`planar_case3`, `tests/test_planar_experiments.py`",
    ),
    Claim(
        "fig5_torque",
        "Fig. 5",
        "joint 1's input within its axis (ticks ±40 N·m)",
        "peak \\|τ₁\\| {peak:.3g} N·m at {time:.3g} s, above 40 N·m from {above:.3g} s; "
        "the three cases' peaks within {spread:.2g} %",
        {"peak": 57.7, "time": 8.07, "above": 1.39, "spread": 0.12},
        "**no**: 1.4× the axis",
        "the same peak for all three gains: the motion asks it (the decelerating disc), not "
        "the law; what sets it, the start pose, the path's direction and joint 1's mount "
        "offset, are our reading of the paper's figure; `planar_case1`",
        {"spread": 0.5},
    ),
    Claim(
        "fig6_size",
        "Fig. 6",
        "settling errors at 10–12 s on axes of ±1e-4 m (x), ±3e-4 m (y), ±2e-4 rad",
        "Case 1 peaks: ‖e_L‖ {norm:.3g} µm, x {x:.2g} µm, y {y:.3g} µm, yaw {yaw:.2g} µrad: "
        "{below_x:.3g}× / {below_y:.2g}× / {below_yaw:.3g}× below the axes",
        {
            "norm": 42.1,
            "x": 7.6,
            "y": 41.9,
            "yaw": 1.9,
            "below_x": 13.2,
            "below_y": 7.2,
            "below_yaw": 106,
        },
        "the size only against 1e-4 m (‖e_L‖ 2.4× below); the y and yaw axes **no**",
        "the minimum-jerk path ends exactly at 10.0 s; a path ending at 10.2 s gives the "
        "figure's size ([table](#robot-b))",
    ),
    Claim(
        "fig6_order",
        "Fig. 6",
        "Cases 2 and 3 settle slightly worse than Case 1 near the target",
        "peak ‖e_L‖ over 10–12 s: {case1:#.3g} / {case2:#.3g} / {case3:#.3g} µm",
        {"case1": 42.1, "case2": 20.2, "case3": 57.0},
        "Case 3 yes; Case 2 **no**",
        "the stiffer Case 2 halves the stiffness–damping lag, at every path end tried; "
        "strict xfail, `tests/test_planar_experiments.py`",
    ),
    Claim(
        "fig7",
        "Fig. 7",
        "law (38) better than Case 1 during the motion and at the target",
        "peak ‖e_L‖ 0–10 s {moving:.3g} mm against {case1_moving:.3g}; 10–12 s {target:.3g} µm "
        "against {case1_target:.3g} µm",
        {"moving": 11.7, "case1_moving": 30.1, "target": 41.1, "case1_target": 42.1},
        "during the motion yes; at the target by 2.4 % only",
        "(38) raises the gains while the desired speed is high, and is Case 1 once it is "
        "zero; `planar_tracking`",
    ),
    Claim(
        "fig8b",
        "Fig. 8(b), §two-rate",
        "rates vary inside T under held torque, so (38) cannot be sent to servos as it is",
        "inside-T variation {inside:.1e} rad/s; rate error vs the torque run {held:.1e} rad/s "
        "held over T, {two_rate:.1e} at T1 = T/10; peak tracking error {tracking:.4g} mm in all "
        "three runs",
        {"inside": 5.8e-4, "held": 3.0e-4, "two_rate": 3.0e-5, "tracking": 11.75},
        "yes (the rate error is O(T1)); tracking unchanged",
        "`gjmctl.dense`, `planar_tracking_velocity_once`, "
        "[figure](#inside-a-period), `tests/test_planar_experiments.py`",
    ),
    Claim(
        "fig10",
        "Fig. 10",
        "joint rates of the velocity-servo run within ~1e-5 rad/s of the torque run (axes ±5e-5)",
        "peak \\|Δθ̇\\| {joint1:.2e} / {joint2:.2e} / {joint3:.2e} rad/s (joints 1 / 2 / 3)",
        {"joint1": 3.02e-5, "joint2": 1.73e-5, "joint3": 2.52e-5},
        "yes",
        "`planar_tracking_velocity` against `planar_tracking`, [figure](#fig-10), "
        "`tests/test_paper_figures.py`",
    ),
    Claim(
        "fig13",
        "Fig. 13",
        "robot 1's det J changes sign because robot 3 breaks down",
        "no fault: det J⁰ never below {start:.4g}; robot 3 limp at 2.5 s: first sign change "
        "{first:.4g} s; inside 15 s the torques peak at {torque:.4g} N·m against the 1000 N·m "
        "effort limit; run on, the disc is lost (0.19 m at 25 s, 4.6 m by 60 s)",
        {"start": 3.408, "first": 10.53, "torque": 3566},
        "yes inside 15 s, with the limp model; not past it (see *Fault tolerance*)",
        "`coop_singular`, [cooperative](#cooperative), `tests/test_coop_fig13.py`, "
        "`tests/test_coop_fault_tolerance.py` (past 15 s)",
        {"first": 0.005},
    ),
    Claim(
        "fig14",
        "Fig. 14",
        "tracking (38) better than basic (18); joint torques within about ±100 N·m",
        "peak ‖e_L‖ during the motion {tracking:#.3g} mm against {basic:.3g} mm; peak \\|τ\\| "
        "{torque:.3g} N·m (38), {basic_torque:.3g} N·m (18)",
        {"tracking": 7.05, "basic": 26.4, "torque": 134, "basic_torque": 137},
        "tracking yes; torques 1.4× the paper's",
        "`coop_tracking`, `coop_basic`; [snapshots](#snapshots)",
    ),
    Claim(
        "fig16",
        "Fig. 16",
        "each robot's observer estimates its part of the object's wrench; tracking (38) "
        "better than basic (18) with velocity servos",
        "f̂ʰ within {observer:.3g} % of each task row's peak of the filtered true fʰ after 3 s; "
        "motion peak error {tracking:#.2g} mm (38) against {basic:.3g} mm (18)",
        {"observer": 1.03, "tracking": 7.1, "basic": 26.5},
        "yes",
        "`share_wrench`, [theory](theory.md#observed-wrench), `coop_velocity`, "
        "`coop_velocity_basic`, `tests/test_coop_velocity.py`",
    ),
    Claim(
        "singular_start",
        "§inverse-law (why the transpose)",
        "the inverse-GJM law loses control at a singular configuration, the transpose does not",
        "from a singular start: transpose peak \\|τ\\| {transpose:.4g} N·m, final ‖e_L‖ "
        "{final:.1e} m; inverse cut off at t = {stop:.2g} s, peak command ~{inverse:.1e} N·m; "
        "damped inverse peak ‖e_L‖ {damped:.3g} m against {transpose_error:.2g} m",
        {
            "transpose": 1024,
            "final": 1.3e-5,
            "stop": 0.02,
            "inverse": 3.9e13,
            "damped": 0.108,
            "transpose_error": 0.073,
        },
        "yes, at the start (mid-motion: the next row)",
        "the inverse's command is ‖a‖/σ_min with σ_min at rounding level (3e-17): its size is "
        "rounding-driven, only its order of magnitude is tested; `singularity_transpose`, "
        "`singularity_inverse`",
        {"final": 0.05, "inverse": 0.9},
    ),
    Claim(
        "singular_crossing",
        "§inverse-law (why the transpose)",
        "the same where det J* changes sign in mid-motion",
        "det J* changes sign at {crossing:.3g} s of the 10 s motion; transpose peak \\|τ\\| "
        "{transpose:.3g} N·m; inverse {inverse:.3g} N·m at {inverse_time:.3g} s",
        {"crossing": 5.87, "transpose": 591, "inverse": 2.29e6, "inverse_time": 5.82},
        "yes, in mid-motion",
        "`singularity_crossing`, `singularity_crossing_inverse`, "
        "[mid-motion](#mid-motion-singularity), `tests/test_singularity_crossing.py`",
        {"crossing": 0.002, "inverse_time": 0.002},
    ),
    Claim(
        "dispersion",
        "ours: dispersed inertias",
        "—",
        "`sixdof_dispersed` against the nominal run, 10 s: joints at most {joints:.2g} rad "
        "apart; the base {base_y:.3g} m apart (along y)",
        {"joints": 0.0064, "base_y": 0.0209},
        "—",
        "the base moves most: its mass and inertia are dispersed by 30 %; "
        "[dispersion](#dispersion)",
    ),
    Claim(
        "dispersion_seeds",
        "ours: dispersed inertias",
        "—",
        "seeds 1–20, 10 s each: joints at most {joints_low:.2g} to {joints_high:.3g} rad from "
        "the nominal run's, peak plant μ {mu_low:.4g} to {mu_high:.4g}",
        {"joints_low": 0.0046, "joints_high": 0.0257, "mu_low": 1.137, "mu_high": 1.547},
        "—",
        "[dispersion](#dispersion) (slow test)",
    ),
    Claim(
        "design_sixdof_basic",
        "ours: choosing T",
        "—",
        "`gjmctl design sixdof_basic`: μ < 2 for T < {whole:.4g} s (the whole run, peak μ "
        "{peak:.4g} at {peak_time:.3g} s); reading its first 1.5 s, {first:.4g} s",
        {"whole": 0.01597, "peak": 1.253, "peak_time": 2.21, "first": 0.01603},
        "—",
        "the first 1.5 s end before the peak of μ; [design](#design)",
        {"whole": 0.001, "first": 0.001},
    ),
)


def claims_table() -> str:
    """The Markdown table of :data:`CLAIMS` between its markers, as the docs hold it."""
    header = (
        "| figure | the paper's claim | our number | reproduced? | why / where |\n"
        "|---|---|---|---|---|\n"
    )
    return BEGIN + "\n" + header + "\n".join(claim.row() for claim in CLAIMS) + "\n" + END + "\n"


if __name__ == "__main__":
    sys.stdout.write(claims_table())
