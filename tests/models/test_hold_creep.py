"""Creep forces against a hold track's velocity compliance (models.wheel_rail, FOH with 500 modes at h = 2e-4 s).

References: Newton's law for the bogie in steady curving (the lateral contact forces carry the centrifugal force
m v^2 / R of the 40 t carried, the 760 m curve of the closure panel); and, on tangent track, the rigid-track run,
whose creep forces do not interact with any rail motion. With 500 modes the rails' light high modes couple every
creep force to the rail velocity at the contact points with a loop gain of about 7 per step; solved point by point
without the spin part, this gave a lateral force pair of +-2.7 kN on tangent track and lateral forces that summed to
18.3 kN instead of 14.6 kN in the closure panel.
"""
import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from models.run import run  # noqa: E402
from models.scenario import Scenario  # noqa: E402

CENTRIFUGAL = 40e3 * (60 / 3.6) ** 2 / 760.0  # [N] the carried 40 t on the 760 m curve at 60 km/h


def _late_mean(result, quantity, after):
    x = result.position.mean(axis=1)
    return getattr(result, quantity)[x > after].mean(axis=0)


@pytest.mark.slow  # a long run (1–3 min on 2 cores): with the physics runs in .ci/run
def test_tangent_track_lateral_forces_match_the_rigid_track_with_500_modes():
    runs = {track: run(Scenario(track=track, n_modes=500 if track == "modal" else None, solver=solver,
                                start_x=-4.6, end_x=-2.6, record_every=10))
            for track, solver in (("rigid", "exudyn"), ("modal", "foh"))}
    for r in runs.values():
        assert r.complete, r.message
    rigid = _late_mean(runs["rigid"], "lateral_force", -3.8)
    modal = _late_mean(runs["modal"], "lateral_force", -3.8)
    assert np.abs(rigid).max() < 1.0e3  # the spin creep's lateral share on 1:40 rails, about 0.5 kN
    np.testing.assert_allclose(modal, rigid, atol=0.3e3)


@pytest.mark.slow  # a long run (1–3 min on 2 cores): with the physics runs in .ci/run
def test_steady_curving_forces_balance_the_centrifugal_force_with_500_modes():
    r = run(Scenario(n_modes=500, solver="foh", start_x=24.0, end_x=32.0, record_every=5))
    assert r.complete, r.message
    total = _late_mean(r, "lateral_force", 28.0).sum()
    assert total == pytest.approx(CENTRIFUGAL, rel=0.02)
