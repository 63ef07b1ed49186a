"""The static correction in motion: runs through the switch and crossing panels with few modes and the correction.

Before the residual flexibility was coupled between the points of a wheelset and entered the look-up position,
`Scenario(solver="foh", n_modes=100, start_x=-4, end_x=16, static_correction=True)` hit 24 MN at X = 11.39 m and
derailed at X = 11.52 m (issue 19). References: the static wheel load (from the vehicle's masses) for the bounds
on the peaks, and the 500-mode run with the correction, whose modes hold more of the route's static rail
flexibility, for the convergence.
"""
import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from models.run import run  # noqa: E402
from models.scenario import Scenario  # noqa: E402
from models.vehicle import primary_static_force  # noqa: E402

#: Bogie-centre stations [m]: the leading wheel from the blade's flank contact to its full section (where the
#: uncoupled correction failed), and across the wing-rail-to-nose transfer.
PANELS = {"switch": (8.0, 13.0), "crossing": (45.0, 49.0)}


def _run(panel, n_modes):
    x0, x1 = PANELS[panel]
    return run(Scenario(solver="foh", n_modes=n_modes, start_x=x0, end_x=x1, static_correction=True))


def _peaks(result):
    v = result.vertical_force[1:, 0]  # leading wheelset, after the first sample
    return float(np.nanmax(v)), float(np.nanmin(v)), float(np.nanmax(np.abs(result.lateral_force[1:, 0])))


@pytest.mark.slow
def test_switch_panel_with_100_modes_and_the_correction_matches_500_modes():
    v = Scenario().vehicle
    static = primary_static_force(v) + v.wheelset_mass * v.gravity / 2
    few, ref = _run("switch", 100), _run("switch", 500)
    assert few.complete and ref.complete, (few.message, ref.message)
    v_max, v_min, l_max = _peaks(few)
    r_max, r_min, r_lat = _peaks(ref)
    # no wheel unloads and no impact (bounds: 1.5 and 0.5 times the static load; the failure gave 24 MN and 0 N)
    assert v_max < 1.5 * static and v_min > 0.5 * static, (v_max, v_min)
    # measured on 2026-12-21: 106.6 / 89.6 / 18.4 kN with 100 modes against 109.7 / 88.7 / 24.3 kN with 500
    # (2000 modes: 107.0 / 88.4 / 24.8); regression bounds 1.5 times the measured differences. The lateral peak
    # has not converged at 100 modes (24 % low).
    assert v_max == pytest.approx(r_max, rel=0.045) and v_min == pytest.approx(r_min, rel=0.016), (v_max, r_max)
    assert l_max == pytest.approx(r_lat, rel=0.37), (l_max, r_lat)


@pytest.mark.slow
def test_crossing_panel_with_the_correction_completes():
    """Through the nose transfer the correction completes but has not converged at 100 modes (measured: 212 kN
    and an unloaded wheel, against 176 kN and 38 kN with 500): its truncated modes respond without their mass,
    which the crossing impact excites (README, known limitations). This guards the run, not its accuracy."""
    few = _run("crossing", 100)
    assert few.complete, few.message
    assert np.isfinite(few.vertical_force).any() and np.nanmax(few.vertical_force) < 5e5


#: Relative bounds on (largest vertical, smallest vertical, largest |lateral|) force of the default run against the
#: corrected one: 1.5 times the differences measured on 2026-12-21 (switch 104.8 / 89.9 / 23.3 kN against
#: 107.0 / 88.4 / 24.8 kN; crossing 169.8 / 42.8 / 47.8 kN against 170.1 / 40.6 / 47.5 kN), regression guards.
DEFAULT_AGAINST_CORRECTED = {"switch": (0.032, 0.027, 0.092), "crossing": (0.0035, 0.084, 0.0097)}


@pytest.mark.slow
@pytest.mark.parametrize("panel", ["switch", "crossing"])
def test_default_modes_need_no_static_correction(panel):
    """The default scenario's 2000 modes hold 94 % of the route's vertical and 92 % of its lateral static rail
    flexibility; adding the rest at the contact points must leave the panel's forces nearly where they are (the
    reference is the corrected run: the full FE model's static flexibility under the wheels)."""
    x0, x1 = PANELS[panel]
    default = Scenario(start_x=x0, end_x=x1)
    assert default.n_modes == 2000 and not default.static_correction and default.track_solver == "foh"
    plain, corrected = run(default), run(default.replace(static_correction=True))
    assert plain.complete and corrected.complete, (plain.message, corrected.message)
    for got, ref, rel in zip(_peaks(plain), _peaks(corrected), DEFAULT_AGAINST_CORRECTED[panel]):
        assert got == pytest.approx(ref, rel=rel), (got, ref)
