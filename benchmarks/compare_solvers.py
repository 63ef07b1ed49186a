"""Track solvers compared on the default diverging run: Exudyn-integrated modes against FOH and SOH.

Usage: python benchmarks/compare_solvers.py [--modes 100] [--time-step S] [--record-every N]  (three full runs, a
few minutes on 2 cores at the default step, 2e-4 s)

Prints the wall time and Newton iterations per implicit contact solve of each run, and the RMS difference of every
wheel's vertical and lateral force from the Exudyn-integrated run, over the whole run and per panel (issue 5: the
solvers must agree within 2 % RMS, the paper's Fig. 11). Runs are compared sample by sample: all three record at
the same times.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from models.run import run
from models.scenario import Scenario

SOLVERS = ("exudyn", "foh", "soh")
QUANTITIES = ("vertical_force", "lateral_force")
#: Stations of the leading wheelset bounding the panels [m] (switch toe to the heel region, closure, crossing).
PANELS = {"switch": (0.0, 10.0), "closure": (17.4, 42.0), "crossing": (42.0, 50.5)}


def relative_rms(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """RMS of a - b over time relative to the RMS of b, per wheel (n_ws, 2) [-]."""
    return np.sqrt(np.mean((a - b) ** 2, axis=0)) / np.sqrt(np.mean(b**2, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--modes", type=int, default=100)
    parser.add_argument("--time-step", type=float, default=None, help="step of all three runs [s] (default 2e-4)")
    parser.add_argument("--record-every", type=int, default=None,
                        help="record every n-th step (default: 5 at 2e-4 s, the same times at other steps)")
    args = parser.parse_args()
    step = args.time_step if args.time_step is not None else Scenario().step
    every = args.record_every if args.record_every is not None else max(1, round(5 * Scenario().step / step))
    results = {}
    for solver in SOLVERS:
        t0 = time.perf_counter()
        results[solver] = run(Scenario(n_modes=args.modes, solver=solver, time_step=step, record_every=every))
        stats = json.loads(results[solver].statistics)
        print(f"{solver}: {results[solver].status}, {time.perf_counter() - t0:.0f} s, Newton iterations per solve "
              f"{stats.get('newton_iterations_per_solve', '-')}, FASTSIM calls per creep solve "
              f"{stats.get('fastsim_iterations_per_creep_solve', '-')}", flush=True)
    ref = results["exudyn"]
    n = min(r.time.size for r in results.values())
    x = ref.position[:n, 0]
    for solver in SOLVERS[1:]:
        for name in QUANTITIES:
            a, b = getattr(results[solver], name)[:n], getattr(ref, name)[:n]
            rms = np.round(100 * relative_rms(a, b).ravel(), 2)
            print(f"{solver} vs exudyn, {name}: RMS difference per wheel {rms} %, "
                  f"peak {np.abs(a).max() / 1e3:.1f} vs {np.abs(b).max() / 1e3:.1f} kN")
            for panel, (lo, hi) in PANELS.items():
                sel = (x >= lo) & (x < hi)
                print(f"    {panel}: {np.round(100 * relative_rms(a[sel], b[sel]).ravel(), 2)} %")


if __name__ == "__main__":
    main()
