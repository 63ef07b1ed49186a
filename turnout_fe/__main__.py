"""``python -m turnout_fe``: build the default turnout model, print its summary and eigenfrequencies, draw it."""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from turnout_fe.modal import build_modal_model
from turnout_fe.plotting import PAPER_TABLE_1, plot_eigenfrequencies, plot_mesh


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m turnout_fe", description=__doc__)
    parser.add_argument("--modes", type=int, default=500, help="number of eigenmodes M (default 500)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the text summary")
    parser.add_argument("--out", type=Path, default=Path("out/turnout_fe"),
                        help="folder for the PNGs (default out/turnout_fe)")
    parser.add_argument("--no-cache", action="store_true", help="neither read nor write the mode cache")
    args = parser.parse_args(argv)
    if args.modes < 1:
        parser.error(f"--modes must be >= 1, got {args.modes}")

    t0 = time.perf_counter()
    modal = build_modal_model(args.modes, use_cache=not args.no_cache)
    elapsed = time.perf_counter() - t0
    model = modal.model
    summary = model.summary()
    summary["n_modes"] = modal.n_modes
    summary["frequencies_hz"] = [round(float(f), 4) for f in modal.frequencies_hz]
    summary["wall_time_s"] = round(elapsed, 2)

    args.out.mkdir(parents=True, exist_ok=True)
    mesh_png = plot_mesh(model, args.out / "mesh.png")
    freq_png = plot_eigenfrequencies(modal, args.out / "eigenfrequencies.png")
    summary["figures"] = [str(mesh_png), str(freq_png)]

    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print("UIC60-760-1:15 turnout FE model (paper: N = 26 760, N_r = 17 814, 9 408 in the diverging route)")
    for key in ("n_nodes", "n_dofs_unconstrained", "n_dofs", "n_rail_dofs", "n_running_rail_dofs",
                "n_check_rail_dofs", "n_rail_dofs_diverging", "n_sleepers", "length_m"):
        print(f"  {key:24s} {summary[key]}")
    print(f"  modes: {modal.n_modes} in {elapsed:.1f} s (solve {modal.solve_time_s:.1f} s, 0 = from cache)")
    print("  mode   f [Hz]   paper Table 1 [Hz]")
    shown = sorted({1, 2, 3, 5, 10, 11, 50, 100, 250, 500, modal.n_modes} & set(range(1, modal.n_modes + 1)))
    for n in shown:
        ref = PAPER_TABLE_1.get(n)
        print(f"  {n:4d} {modal.frequencies_hz[n - 1]:8.1f}   {'' if ref is None else f'{ref:.1f}'}")
    print(f"  figures: {mesh_png}, {freq_png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
