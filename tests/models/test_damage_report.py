"""Per-patch quantities every run records for the damage report: the Hertz semi-axes.

The run is a short one on rigid track over the first metres of the switch panel (about 10 s), where the leading
wheelset meets the blade at X = 3.8 m.
"""
import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from models.results import UNITS, SimulationResult  # noqa: E402
from models.run import run  # noqa: E402
from models.scenario import Scenario  # noqa: E402

@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """4 m of the bogie centre, 0.5 to 4.5 m: trailing wheelset from the front panel, leading one onto the blade."""
    result = run(Scenario(track="rigid", start_x=0.5, end_x=4.5))
    assert result.complete, result.message
    return result, result.save(tmp_path_factory.mktemp("damage") / "results.npz")


def test_semi_axes_are_recorded_where_the_normal_force_is(short_run):
    result, path = short_run
    loaded = SimulationResult.load(path)
    N = loaded.normal_force
    for name in ("semi_axis_a", "semi_axis_b"):
        value = getattr(loaded, name)
        np.testing.assert_array_equal(value, getattr(result, name))
        assert UNITS[name] == "m"
        assert np.all(value[N > 0] > 0.0)
        np.testing.assert_array_equal(value[N == 0], 0.0)  # a tabulated point without load: the ellipse shrinks to 0
        assert np.all(np.isnan(value[np.isnan(N)]))  # no point in the slot
    assert (N == 0).any() and (N > 0).any()


def _older_file(path, target, drop):
    """A copy of the results file `path` without the fields `drop`, as an older version wrote it."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k not in drop}
    np.savez_compressed(target, **arrays)
    return target


def test_older_files_load_without_the_semi_axes_and_incomplete_files_name_what_they_lack(short_run, tmp_path):
    _, path = short_run
    old = _older_file(path, tmp_path / "old.npz", ("semi_axis_a", "semi_axis_b"))
    assert SimulationResult.load(old).semi_axis_a is None  # what needs them says so (models.damage_report)
    with pytest.raises(ValueError, match="lacks the fields xi"):
        SimulationResult.load(_older_file(path, tmp_path / "broken.npz", ("xi",)))
    garbage = tmp_path / "garbage.npz"
    garbage.write_text("not an archive\n")
    with pytest.raises(ValueError, match="not a turnout-sim results file"):
        SimulationResult.load(garbage)
