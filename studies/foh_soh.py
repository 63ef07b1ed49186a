"""FOH against SOH in the switch panel with 250 modes: Kassa & Nielsen (2009), Section 7.1, Fig. 11.

The paper integrates the modal track with the first- and the second-order-hold method (its Section 2.2) and states
for the diverging route with 250 modes:

* "Two-point contact situation, one on the stock rail and the other on the switch rail, is observed at a
  transition region in between 3.5 and 7.5 m, then after, the wheel is fully supported by the switch rail."
* "Very similar results were obtained for the FOH and SOH methods": in Fig. 11 the thick (SOH) and thin (FOH)
  lines of the lateral creep force and the normal force of both contact points overlap.

This study runs the bogie with both solvers, takes the outer (right) wheel of the leading wheelset, sums its
contact points per rail line (tread and flange zone of the stock rail ``main_right``; of the switch rail, the
blade, ``div_right``), and measures in the switch panel: the span of two-point contact (both rails carrying more
than 1 % of the static wheel load), the RMS difference SOH − FOH of each force at equal times, relative to the
force's RMS, and the Newton iterations of the implicit contact solve of each solver.

Run ``python -m studies.foh_soh [--quick] [--out DIR]``. The full study runs the whole route (-20 ... 58 m, as the
convergence sweep, so that :mod:`studies.report` shares the runs; about 2 min each); ``--quick`` runs 50 modes over
the first 10 m of the switch panel (about 30 s).
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.scenario import Scenario
from studies.convergence import (LEADING, OUTER, Runner, markdown_table, panel_mask, paper_modal_scenario, print_study,
                                 run_sequentially, static_wheel_load, study_parser, write_csv)

#: The two contact points of Fig. 11: the stock rail and the switch rail (blade) of the outer wheel.
RAIL_LINES = ("main_right", "div_right")
RAIL_NAMES = ("stock rail", "switch rail")
SOLVERS = ("foh", "soh")
#: Paper: the two-point contact region in the switch panel [m].
PAPER_TWO_POINT = (3.5, 7.5)


# ---- parameters -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FohSohParams:
    """Parameters of the FOH/SOH comparison.

    Parameters
    ----------
    n_modes : int
        Number of track modes M (250, as Fig. 11).
    start_x, end_x : float
        Stations of the bogie centre at the start and end [m].
    time_step : float
        Integration time step [s].
    record_every : int
        Store every n-th step.
    two_point_fraction : float
        A rail carries a contact point when its normal force exceeds this share of the static wheel load [-].
    """

    n_modes: int = 250
    start_x: float = -20.0
    end_x: float = 58.0
    time_step: float = 2.0e-4
    record_every: int = 5
    two_point_fraction: float = 0.01

    def __post_init__(self) -> None:
        if not (0 < self.two_point_fraction < 1):
            raise ValueError(f"FohSohParams.two_point_fraction must be in (0, 1), got {self.two_point_fraction!r}")
        self.scenario("foh")  # validates the run parameters

    def scenario(self, solver: str) -> Scenario:
        return paper_modal_scenario(self, self.n_modes, solver)


QUICK = FohSohParams(n_modes=100, start_x=-2.0, end_x=8.0)


def scenarios(params: FohSohParams) -> dict[str, Scenario]:
    """The two runs, named ``"<solver> M=<count>"`` as in :mod:`studies.convergence`."""
    return {f"{s} M={params.n_modes}": params.scenario(s) for s in SOLVERS}


@dataclass(frozen=True, eq=False)
class FohSohResult:
    """Contact forces of both solvers in the switch panel and their differences.

    Attributes
    ----------
    position : ndarray (n,)
        Station X of the leading wheelset [m], FOH run, samples in the switch panel.
    creep_force_y, normal_force : ndarray (2, n, 2)
        [solver (FOH, SOH), sample, rail line (stock, switch rail)]: lateral creep force and normal force [N]
        (sum of the line's tread and flange points; NaN where the line has no contact point).
    rms_difference : ndarray (2, 2)
        RMS of SOH − FOH at equal times [N]: [quantity (creep, normal), rail line].
    rms_level : ndarray (2, 2)
        RMS of the FOH force itself [N], same layout.
    position_difference : float
        Largest |X_SOH − X_FOH| of the leading wheelset at equal times [m] (the comparison is at equal times).
    two_point_span : ndarray (2, 2)
        [solver, (first, last)] position of two-point contact in the switch panel [m] (NaN: none).
    two_point_share : ndarray (2,)
        Share of the samples within the span that are two-point contact [-].
    blade_only_after : ndarray (2,)
        Share of the samples behind the span, to the end of the panel or run, carried by the switch rail alone.
    newton_iterations_per_solve : ndarray (2,)
        Mean Newton iterations of the implicit contact solve.
    contact_solves : ndarray (2,)
    wall_time_s : ndarray (2,)
    mean_wheelset_load : ndarray (2,)
        Mean vertical force on both wheels of the leading wheelset over the whole run [N].
    static_wheel_load : float
        [N]
    status : tuple of str
    params : FohSohParams
    """

    position: np.ndarray
    creep_force_y: np.ndarray
    normal_force: np.ndarray
    rms_difference: np.ndarray
    rms_level: np.ndarray
    position_difference: float
    two_point_span: np.ndarray
    two_point_share: np.ndarray
    blade_only_after: np.ndarray
    newton_iterations_per_solve: np.ndarray
    contact_solves: np.ndarray
    wall_time_s: np.ndarray
    mean_wheelset_load: np.ndarray
    static_wheel_load: float
    status: tuple
    params: FohSohParams

    @property
    def relative_rms_difference(self) -> np.ndarray:
        """RMS difference over the RMS level (2, 2) [-]."""
        return self.rms_difference / self.rms_level


def per_line(values: np.ndarray, slot_lines: np.ndarray) -> np.ndarray:
    """Sum (n, 2) over the outer wheel's slots of each of :data:`RAIL_LINES`; NaN where the line has no point."""
    right = slot_lines[OUTER]
    out = []
    for line in RAIL_LINES:
        v = values[:, LEADING, OUTER, right == line]
        absent = np.all(np.isnan(v), axis=-1)
        out.append(np.where(absent, np.nan, np.sum(np.where(np.isnan(v), 0.0, v), axis=-1)))
    return np.stack(out, axis=-1)


def _two_point(x: np.ndarray, fn: np.ndarray, threshold: float) -> tuple[np.ndarray, float, float]:
    both = np.all(fn > threshold, axis=1)
    if not np.any(both):
        return np.array([np.nan, np.nan]), float("nan"), float("nan")
    i0, i1 = np.flatnonzero(both)[[0, -1]]
    after = slice(i1 + 1, None)
    blade = (fn[after, 1] > threshold) & (fn[after, 0] <= threshold)
    return (np.array([x[i0], x[i1]]), float(both[i0:i1 + 1].mean()),
            float(blade.mean()) if blade.size else float("nan"))


def run(params: FohSohParams = FohSohParams(), runner: Runner = run_sequentially) -> FohSohResult:
    """Run both solvers and compare their contact forces in the switch panel."""
    # ---- run ----------------------------------------------------------------------------------------------------
    named = scenarios(params)
    results = runner(named)
    foh, soh = (results[k] for k in named)
    n = min(foh.time.size, soh.time.size)
    if not np.allclose(foh.time[:n], soh.time[:n]):
        raise ValueError("the FOH and SOH runs were recorded at different times")

    # ---- check: the switch panel, at equal times ----------------------------------------------------------------
    x = foh.position[:n, LEADING]
    sel = panel_mask(x, "switch")
    creep = np.stack([per_line(r.creep_force_y[:n], r.slot_lines)[sel] for r in (foh, soh)])
    normal = np.stack([per_line(r.normal_force[:n], r.slot_lines)[sel] for r in (foh, soh)])
    # a rail without a contact point carries no force: absent points count as 0 N in the differences
    forces = np.stack([creep, normal])  # (quantity, solver, sample, line)
    forces = np.where(np.isnan(forces), 0.0, forces)
    rms_diff = np.sqrt(np.mean((forces[:, 1] - forces[:, 0]) ** 2, axis=1))
    rms_level = np.sqrt(np.mean(forces[:, 0] ** 2, axis=1))
    threshold = params.two_point_fraction * static_wheel_load(params.scenario("foh"))
    spans, shares, after = zip(*(_two_point(x[sel], forces[1, i], threshold) for i in range(2)))
    stats = [json.loads(r.statistics) for r in (foh, soh)]
    return FohSohResult(
        position=x[sel], creep_force_y=creep, normal_force=normal, rms_difference=rms_diff, rms_level=rms_level,
        position_difference=float(np.abs(soh.position[:n, LEADING] - x).max()),
        two_point_span=np.array(spans), two_point_share=np.array(shares), blade_only_after=np.array(after),
        newton_iterations_per_solve=np.array([s.get("newton_iterations_per_solve", np.nan) for s in stats]),
        contact_solves=np.array([s.get("implicit_contact_solves", 0) for s in stats]),
        wall_time_s=np.array([foh.wall_time_s, soh.wall_time_s]),
        mean_wheelset_load=np.array([np.nanmean(r.vertical_force[:, LEADING].sum(axis=-1)) for r in (foh, soh)]),
        static_wheel_load=static_wheel_load(params.scenario("foh")),
        status=(foh.status, soh.status), params=params)


# ---- tables and figures -------------------------------------------------------------------------------------------
FIGURES = {"fig11_foh_soh.png": "Fig. 11: with 250 modes, two-point contact on the stock rail and the switch rail "
                                "between 3.5 and 7.5 m, then the switch rail alone; FOH and SOH overlap."}


def comparison_rows(result: FohSohResult) -> list[dict]:
    """RMS difference per force and contact point."""
    rows = []
    for q, quantity in enumerate(("lateral creep force", "normal force")):
        for k, name in enumerate(RAIL_NAMES):
            rows.append({"quantity": quantity, "contact point": f"{name} ({RAIL_LINES[k]})",
                         "rms_soh_minus_foh_kN": round(1e-3 * float(result.rms_difference[q, k]), 3),
                         "rms_foh_kN": round(1e-3 * float(result.rms_level[q, k]), 2),
                         "relative_pct": round(100 * float(result.relative_rms_difference[q, k]), 2)})
    return rows


def solver_rows(result: FohSohResult) -> list[dict]:
    """Per solver: two-point span, iterations, wall time, load balance."""
    rows = []
    for i, s in enumerate(SOLVERS):
        a, b = result.two_point_span[i]
        rows.append({"solver": s.upper(), "status": result.status[i],
                     "two_point_from_m": round(float(a), 2), "two_point_to_m": round(float(b), 2),
                     "two_point_share_pct": round(100 * float(result.two_point_share[i]), 1),
                     "switch_rail_alone_after_pct": round(100 * float(result.blade_only_after[i]), 1),
                     "newton_iterations_per_solve": round(float(result.newton_iterations_per_solve[i]), 3),
                     "contact_solves": int(result.contact_solves[i]),
                     "wall_time_s": round(float(result.wall_time_s[i]), 1),
                     "mean_wheelset_load_kN": round(1e-3 * float(result.mean_wheelset_load[i]), 2)})
    return rows


def summary_markdown(result: FohSohResult) -> list[str]:
    p = result.params
    lines = [f"{p.n_modes} modes, bogie from X = {p.start_x} to {p.end_x} m; outer wheel of the leading wheelset in "
             f"the switch panel ({result.position.size} samples, compared at equal times; the wheelset positions "
             f"differ by at most {1e3 * result.position_difference:.3f} mm).", ""]
    lines += markdown_table(solver_rows(result)) + [""] + markdown_table(comparison_rows(result))
    lines += ["", f"Paper: two-point contact between {PAPER_TWO_POINT[0]} and {PAPER_TWO_POINT[1]} m; measured "
                  f"(FOH): {result.two_point_span[0, 0]:.2f} to {result.two_point_span[0, 1]:.2f} m. Largest "
                  f"relative RMS difference SOH - FOH: {100 * np.nanmax(result.relative_rms_difference):.2f} %."]
    return lines


def save_figure(result: FohSohResult, out: Path) -> Path:
    """Fig. 11: (a) lateral creep force, (b) normal force; thick SOH, thin FOH; solid stock rail, dashed blade."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7.5))
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(2, 1, i + 1) for i in range(2)]
    x = result.position
    for ax, data, label in zip(axes, (result.creep_force_y, result.normal_force),
                               ("(a) lateral creep force [kN]", "(b) normal contact force [kN]")):
        for i, (s, lw, colour) in enumerate(zip(SOLVERS, (1.0, 3.2), ("k", "tab:orange"))):
            for k, (name, ls) in enumerate(zip(RAIL_NAMES, ("-", "--"))):
                ax.plot(x, 1e-3 * data[i, :, k], ls=ls, lw=lw, color=colour, alpha=1.0 if i == 0 else 0.55,
                        label=f"{s.upper()}, {name}", zorder=3 - i)
        ax.axvspan(*PAPER_TWO_POINT, color="tab:blue", alpha=0.07, lw=0, label="paper: two-point contact")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=5, loc="best")
    axes[-1].set_xlabel("position of the leading wheelset, X [m] (switch panel)")
    fig.suptitle(f"Outer wheel of the leading wheelset, {result.params.n_modes} modes: SOH (thick) and FOH (thin)",
                 fontsize=11)
    fig.tight_layout()
    path = out / "fig11_foh_soh.png"
    fig.savefig(path, dpi=110)
    return path


def write_outputs(result: FohSohResult, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_csv(comparison_rows(result), out / "foh_soh_rms.csv"),
             write_csv(solver_rows(result), out / "foh_soh_solvers.csv")]
    md = out / "foh_soh.md"
    md.write_text("\n".join(summary_markdown(result)) + "\n")
    return paths + [md, save_figure(result, out)]


def main(argv: list[str] | None = None) -> int:
    args = study_parser("foh_soh", __doc__, "100 modes over the first 10 m of the switch panel").parse_args(argv)
    t0 = time.perf_counter()
    result = run(QUICK if args.quick else FohSohParams())
    return print_study(2, t0, summary_markdown(result), write_outputs(result, args.out))


if __name__ == "__main__":
    sys.exit(main())
