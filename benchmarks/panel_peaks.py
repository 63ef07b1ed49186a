"""Force peaks of runs per turnout panel, for comparing results files (e.g. the default run before and after a change).

Usage: python benchmarks/panel_peaks.py RESULTS.npz [RESULTS.npz ...]

For each file: its status and solve time, and per panel (switch, closure, crossing: ``TurnoutLayout.panel``) the
leading wheelset's largest and smallest vertical wheel–rail force and largest |lateral| force [kN] over both
wheels, and the modes' captured share of the route's static rail flexibility when the run was modal.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from models.results import SimulationResult
from studies.convergence import PANELS, panel_mask


def panel_peaks(result: SimulationResult) -> dict[str, tuple[float, float, float]]:
    """(max vertical, min vertical, max |lateral|) [N] of the leading wheelset in each panel (NaN where the run
    does not reach it)."""
    x = result.position[:, 0]
    out = {}
    for panel in PANELS:
        sel = panel_mask(x, panel)
        v, lat = result.vertical_force[sel, 0], result.lateral_force[sel, 0]
        out[panel] = ((float(np.nanmax(v)), float(np.nanmin(v)), float(np.nanmax(np.abs(lat)))) if v.size
                      else (np.nan,) * 3)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+")
    args = parser.parse_args(argv)
    for path in args.results:
        r = SimulationResult.load(path)
        peaks = " | ".join(f"{p}: " + " / ".join(f"{f / 1e3:.1f}" for f in v) for p, v in panel_peaks(r).items())
        stats = json.loads(r.statistics)
        shares = ""
        if "captured_vertical_flexibility" in stats:
            shares = (f" | {stats['track_modes']} modes, captured {100 * stats['captured_vertical_flexibility']:.1f} %"
                      f" vertically, {100 * stats['captured_lateral_flexibility']:.1f} % laterally")
        print(f"{path}: {r.status}, {r.wall_time_s:.0f} s | max V / min V / max |L| [kN] {peaks}{shares}")


if __name__ == "__main__":
    main()
