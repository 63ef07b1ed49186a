"""Simplified (GENSYS-like) track against the modal FE turnout: Kassa & Nielsen (2009), Section 7.2, Figs. 18–19.

The paper compares GENSYS, whose track is "a simple mass-spring-damper model with few dofs (seven dofs) that is
coupled to each wheelset", with DIFF3D on the modal FE turnout with 10 and with 500 modes, and states:

* Fig. 18: "In the closure panel, where the rail cross-sections and the track properties are relatively constant,
  good agreement between GENSYS and DIFF3D is obtained for both 10 and 500 modes. However, in the crossing panel,
  the maximum lateral contact force from GENSYS is about 50 % lower than the corresponding force when using 500
  modes in DIFF3D."
* Fig. 19: "Apart from some differences in the switch panel (at around 8–10 m) and in the crossing panel, the
  agreement [of the lateral wheelset displacement] between the two computer programs is good."

This study runs our simulator with ``track="simplified"`` (the seven-dof track of :mod:`models.simplified_track`
under each wheelset, integrated by Exudyn) and with the modal track (FOH) with 10 and 500 modes, and measures on the
outer wheel of the leading wheelset: the largest |lateral force| in the crossing panel (the ratio simplified /
500 modes; the paper's is about 0.5), the mean lateral force in the closure panel (agreement: within 10 %), and
the RMS difference of the lateral wheelset displacement per panel against 500 modes. If the simulator does not
build the simplified track yet, the study says so and compares the two modal runs only.

Run ``python -m studies.simplified_track [--quick] [--out DIR]``. The full study: three runs of 78 m
(-20 ... 58 m; the modal ones shared with :mod:`studies.convergence` in :mod:`studies.report`); ``--quick``: 10 and
50 modes over 8 m from the end of the closure into the crossing.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contact.route_tables import route_tables
from models.run import build_track
from models.scenario import Scenario
from studies.convergence import (PANELS, Curve, Runner, increasing_counts, markdown_table, panel_mask, panel_peak,
                                 paper_modal_scenario, plot_curves, print_study, run_sequentially, shade_panels,
                                 study_parser, write_csv)
from turnout_fe.layout import TurnoutLayout

SIMPLIFIED = "simplified"
#: Paper: maximum lateral force in the crossing panel, GENSYS / DIFF3D with 500 modes [-]; closure agreement [-].
PAPER_CROSSING_RATIO = 0.5
CLOSURE_TOLERANCE = 0.10


# ---- parameters -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimplifiedParams:
    """Parameters of the comparison.

    Parameters
    ----------
    modal_counts : tuple of int
        Mode counts of the modal reference runs, increasing (10, 500); the largest is the reference.
    start_x, end_x : float
        Stations of the bogie centre at the start and end [m].
    time_step : float
        Integration time step of the modal runs [s] (2e-4 s, as :mod:`studies.convergence`, whose runs they are).
    simplified_time_step : float or None
        Integration time step of the simplified-track run [s]; None: the simulator's default for that track
        (5e-5 s: explicit RK4 with the track's light lateral rail mass needs a quarter of the modal step).
    record_every : int
        Store every n-th step of the modal runs; the simplified run stores the same instants.
    """

    modal_counts: tuple = (10, 500)
    start_x: float = -20.0
    end_x: float = 58.0
    time_step: float = 2.0e-4
    simplified_time_step: float | None = None
    record_every: int = 5

    def __post_init__(self) -> None:
        if not increasing_counts(self.modal_counts, 1):
            raise ValueError(f"SimplifiedParams.modal_counts must be increasing positive integers, "
                             f"got {self.modal_counts!r}")
        self.simplified_scenario()  # validates the run parameters

    def modal_scenario(self, n_modes: int) -> Scenario:
        return paper_modal_scenario(self, int(n_modes), "foh")

    def simplified_scenario(self) -> Scenario:
        probe = Scenario(track=SIMPLIFIED, time_step=self.simplified_time_step)
        every = max(int(round(self.record_every * self.time_step / probe.step)), 1)
        return Scenario(track=SIMPLIFIED, solver="exudyn", start_x=self.start_x, end_x=self.end_x,
                        time_step=self.simplified_time_step, record_every=every)


QUICK = SimplifiedParams(modal_counts=(10, 100), start_x=35.0, end_x=48.0)  # the modal runs of convergence.QUICK


def simplified_unavailable(route: str = "diverging") -> str:
    """Why the simulator cannot build the simplified track ('' when it can)."""
    tables = route_tables(route)
    lines = tuple(dict.fromkeys(n for side in tables.slot_lines for n in side if n)) + tuple(
        n for n in tables.check_line if n)
    try:
        build_track(Scenario(track=SIMPLIFIED), TurnoutLayout(), lines)
    except ValueError as exc:
        return f"models.run.build_track: {exc}"
    return ""


def scenarios(params: SimplifiedParams, with_simplified: bool = True) -> dict[str, Scenario]:
    """The runs: the modal ones named as in :mod:`studies.convergence` (``"foh M=<count>"``), then the simplified."""
    named = {f"foh M={n}": params.modal_scenario(n) for n in params.modal_counts}
    if with_simplified:
        named[SIMPLIFIED] = params.simplified_scenario()
    return named


@dataclass(frozen=True, eq=False)
class SimplifiedResult:
    """The runs and their comparison.

    Attributes
    ----------
    labels : tuple of str
        Run labels: ``"simplified"`` (when available), then ``"M=<count>"`` for the modal runs.
    curves : dict[str, Curve]
    unavailable : str
        Why the simplified track could not be run ('' when it was).
    crossing_peak : ndarray (n_labels,)
        Largest |lateral force| on the outer wheel in the crossing panel [N].
    closure_mean : ndarray (n_labels,)
        Mean lateral force on the outer wheel in the closure panel [N].
    displacement_rms : ndarray (n_labels, n_panels)
        RMS difference of the lateral wheelset displacement against the reference (largest count) per panel of
        :data:`studies.convergence.PANELS`, at equal positions (linear interpolation) [m].
    params : SimplifiedParams
    """

    labels: tuple
    curves: dict
    unavailable: str
    crossing_peak: np.ndarray
    closure_mean: np.ndarray
    displacement_rms: np.ndarray
    params: SimplifiedParams

    @property
    def reference(self) -> str:
        return f"M={self.params.modal_counts[-1]}"

    def crossing_ratio(self, label: str) -> float:
        """Crossing-panel peak of `label` over the reference's [-]."""
        return float(self.crossing_peak[self.labels.index(label)] / self.crossing_peak[
            self.labels.index(self.reference)])

    def closure_difference(self, label: str, against: str) -> float:
        """|mean(label) - mean(against)| / |mean(against)| of the closure-panel lateral force [-]."""
        a, b = (self.closure_mean[self.labels.index(k)] for k in (label, against))
        return float(abs(a - b) / abs(b))


def _rms_difference(curve: Curve, ref: Curve, panel: str) -> float:
    sel = panel_mask(ref.position, panel)
    order = np.argsort(curve.position)
    if not np.any(sel) or curve.position.size < 2:
        return float("nan")
    y = np.interp(ref.position[sel], curve.position[order], curve.lateral_displacement[order],
                  left=np.nan, right=np.nan)
    d = y - ref.lateral_displacement[sel]
    return float(np.sqrt(np.mean(d[np.isfinite(d)] ** 2))) if np.any(np.isfinite(d)) else float("nan")


def run(params: SimplifiedParams = SimplifiedParams(), runner: Runner = run_sequentially) -> SimplifiedResult:
    """Run the simplified track (when available) and the modal references; compare per panel."""
    # ---- run ----------------------------------------------------------------------------------------------------
    unavailable = simplified_unavailable()
    results = runner(scenarios(params, with_simplified=not unavailable))
    curves = {f"M={n}": Curve.from_result(f"M={n}", results[f"foh M={n}"]) for n in params.modal_counts}
    if not unavailable:
        curves = {SIMPLIFIED: Curve.from_result(SIMPLIFIED, results[SIMPLIFIED]), **curves}
    labels = tuple(curves)

    # ---- check: crossing peak, closure mean, displacement ------------------------------------------------------
    crossing = np.array([panel_peak(c.position, c.lateral_force, "crossing") for c in curves.values()])
    closure = np.array([np.nanmean(c.lateral_force[panel_mask(c.position, "closure")])
                        if np.any(panel_mask(c.position, "closure")) else np.nan for c in curves.values()])
    ref = curves[f"M={params.modal_counts[-1]}"]
    rms = np.array([[_rms_difference(c, ref, p) for p in PANELS] for c in curves.values()])
    return SimplifiedResult(labels=labels, curves=curves, unavailable=unavailable, crossing_peak=crossing,
                            closure_mean=closure, displacement_rms=rms, params=params)


# ---- tables and figures -------------------------------------------------------------------------------------------
FIGURES = {
    "fig18_simplified_lateral_force.png": "Fig. 18: lateral force on the outer wheel with the simplified track (a), "
                                          "10 modes (b) and 500 modes (c): good agreement in the closure panel; in "
                                          "the crossing panel the simplified maximum about 50 % below 500 modes.",
    "fig19_simplified_displacement.png": "Fig. 19: lateral wheelset displacement, simplified track against 10 and "
                                         "500 modes: good agreement apart from the switch panel (8–10 m) and the "
                                         "crossing panel.",
}


def comparison_rows(result: SimplifiedResult) -> list[dict]:
    rows = []
    for i, label in enumerate(result.labels):
        row = {"track": label, "status": result.curves[label].status,
               "wall_time_s": round(result.curves[label].wall_time_s, 1),
               "crossing_max_lateral_kN": round(1e-3 * float(result.crossing_peak[i]), 2),
               "crossing_ratio_to_reference": round(result.crossing_ratio(label), 3),
               "closure_mean_lateral_kN": round(1e-3 * float(result.closure_mean[i]), 2),
               "closure_difference_to_reference_pct": round(100 * result.closure_difference(label, result.reference),
                                                            1)}
        for p, panel in enumerate(PANELS):
            row[f"displacement_rms_{panel}_mm"] = round(1e3 * float(result.displacement_rms[i, p]), 3)
        rows.append(row)
    return rows


def summary_markdown(result: SimplifiedResult) -> list[str]:
    lines = []
    if result.unavailable:
        lines += [f"**The simplified track could not be run**: {result.unavailable}. Only the modal runs are "
                  f"compared.", ""]
    lines += [f"Reference: the modal track with {result.params.modal_counts[-1]} modes (FOH); bogie from X = "
              f"{result.params.start_x} to {result.params.end_x} m. Lateral force on the outer wheel of the leading "
              f"wheelset; displacement RMS differences against the reference.", ""]
    lines += markdown_table(comparison_rows(result))
    if not result.unavailable:
        r = result.crossing_ratio(SIMPLIFIED)
        lines += ["", f"Crossing panel: the simplified track's maximum lateral force is {100 * (1 - r):.0f} % "
                      f"{'lower' if r < 1 else 'higher'} than with {result.params.modal_counts[-1]} modes (ratio "
                      f"{r:.2f}; paper: about {PAPER_CROSSING_RATIO:.1f})."]
        for label in result.labels[1:]:
            d = result.closure_difference(SIMPLIFIED, label)
            lines.append(f"Closure panel: mean lateral force, simplified against {label}: {100 * d:.1f} % "
                         f"({'within' if d < CLOSURE_TOLERANCE else 'outside'} {100 * CLOSURE_TOLERANCE:.0f} %).")
    return lines


def save_figures(result: SimplifiedResult, out: Path) -> list[Path]:
    """Fig. 18 (one axis per track model) and Fig. 19 (all displacements on one axis)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    layout = TurnoutLayout()
    order = [SIMPLIFIED, *[f"M={n}" for n in result.params.modal_counts]]
    x = np.concatenate([c.position for c in result.curves.values()])
    x_range = (float(np.nanmin(x)), float(np.nanmax(x)))
    fig = Figure(figsize=(12, 2.8 * len(order) + 0.6))
    FigureCanvasAgg(fig)
    for i, label in enumerate(order):
        ax = fig.add_subplot(len(order), 1, i + 1)
        title = f"({'abcdefg'[i]}) " + ("simplified track (7 dofs per wheelset)" if label == SIMPLIFIED
                                        else f"modal track, {label.removeprefix('M=')} modes")
        if label in result.curves:
            c = result.curves[label]
            ax.plot(c.position, 1e-3 * c.lateral_force, lw=0.8, color="k")
            shade_panels(ax, layout, x_range)
        else:
            ax.text(0.5, 0.5, f"not run: {result.unavailable}", transform=ax.transAxes, ha="center", va="center",
                    fontsize=9, wrap=True)
        ax.set_xlim(*x_range)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("lateral force [kN]")
        ax.grid(alpha=0.3)
    ax.set_xlabel("position of the leading wheelset, X [m]")
    fig.suptitle("Lateral contact force on the outer wheel of the leading wheelset", fontsize=11)
    fig.tight_layout()
    fig18 = out / "fig18_simplified_lateral_force.png"
    fig.savefig(fig18, dpi=110)

    curves = [(label, result.curves[label]) for label in result.labels]
    widths = [1.6 if label == SIMPLIFIED else 0.9 for label in result.labels]
    fig19 = plot_curves(curves, "lateral_displacement", -1e3, "lateral displacement [mm] (+ outwards)",
                        out / "fig19_simplified_displacement.png",
                        "Lateral displacement of the leading wheelset: simplified and modal track"
                        + ("" if not result.unavailable else " (simplified track not available)"), widths=widths)
    return [fig18, fig19]


def write_outputs(result: SimplifiedResult, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    csv_path = write_csv(comparison_rows(result), out / "simplified_track.csv")
    md = out / "simplified_track.md"
    md.write_text("\n".join(summary_markdown(result)) + "\n")
    return [csv_path, md, *save_figures(result, out)]


def main(argv: list[str] | None = None) -> int:
    args = study_parser("simplified_track", __doc__, "10 and 100 modes over 13 m into the crossing").parse_args(argv)
    t0 = time.perf_counter()
    result = run(QUICK if args.quick else SimplifiedParams())
    return print_study(len(result.curves), t0, summary_markdown(result), write_outputs(result, args.out))


if __name__ == "__main__":
    sys.exit(main())
