"""A results file identifies the model that made it, gives the unit of every array, and exports per-wheel CSV.

References: the inputs themselves, taken independently of the results code (the design dataclass, the built-in
profiles hashed here with hashlib, the modes built here), and numpy's own CSV reader for the export.
"""
import dataclasses
import hashlib
import json

import numpy as np
import pytest

exudyn = pytest.importorskip("exudyn")

from contact.profiles import s1002_wheel  # noqa: E402
from models.results import UNITS, SimulationResult  # noqa: E402
from models.run import run  # noqa: E402
from models.scenario import Scenario  # noqa: E402
from turnout_fe.layout import TurnoutDesign  # noqa: E402
from turnout_fe.modal import build_modal_model  # noqa: E402


@pytest.fixture(scope="module")
def modal_result(tmp_path_factory):
    result = run(Scenario(solver="foh", n_modes=20, start_x=-2.0, end_x=-1.5))
    path = result.save(tmp_path_factory.mktemp("results") / "results.npz")
    return result, path


def test_file_records_the_model(modal_result):
    result, path = modal_result
    loaded = SimulationResult.load(path)
    prov = json.loads(loaded.provenance)
    assert prov["package_version"] not in ("", None)
    assert set(prov["git"]) == {"commit", "dirty"}
    design = json.loads(json.dumps(dataclasses.asdict(TurnoutDesign()), default=list))
    assert prov["turnout_design"] == design
    wheel = s1002_wheel()
    digest = hashlib.sha256(np.concatenate([wheel.y, wheel.z]).tobytes()).hexdigest()
    assert prov["contact_tables"]["wheel_profile"]["sha256"] == digest
    assert prov["contact_tables"]["route"] == "diverging"
    modes = build_modal_model(20)
    np.testing.assert_array_equal(loaded.mode_frequencies_hz, modes.frequencies_hz)
    assert prov["modes"]["count"] == 20
    # the shapes' digest, computed here with hashlib: the rebuilt modes are the run's own
    assert prov["modes"]["shapes_sha256"] == hashlib.sha256(np.ascontiguousarray(modes.shapes).tobytes()).hexdigest()
    assert prov["track_parameters"] == json.loads(json.dumps(dataclasses.asdict(modes.model.track), default=list))
    # the scenario is there too, so that the run can be made again from the file alone
    assert json.loads(loaded.parameters)["n_modes"] == 20


def test_file_holds_the_unit_of_every_array(modal_result):
    _, path = modal_result
    with np.load(path, allow_pickle=False) as data:
        units = json.loads(str(data["units"]))
        stored = set(data.files) - {"format", "units"}
    assert stored == set(units)
    assert units["vertical_force"] == "N" and units["time"] == "s" and units["mode_frequencies_hz"] == "Hz"
    assert all(units[k] == UNITS[k] for k in units)


def test_csv_export_per_wheel(modal_result, tmp_path):
    result, _ = modal_result
    paths = result.to_csv(tmp_path)
    assert sorted(p.name for p in paths) == ["wheelset0_left.csv", "wheelset0_right.csv", "wheelset1_left.csv",
                                             "wheelset1_right.csv"]
    for ws in range(2):
        for k, side in enumerate(("left", "right")):
            path = tmp_path / f"wheelset{ws}_{side}.csv"
            assert path.read_text().startswith("# turnout-sim results: status completed")
            table = np.genfromtxt(path, delimiter=",", names=True, skip_header=1)
            np.testing.assert_array_equal(table["time_s"], result.time)
            np.testing.assert_array_equal(table["position_m"], result.position[:, ws])
            np.testing.assert_array_equal(table["vertical_force_N"], result.vertical_force[:, ws, k])
            np.testing.assert_array_equal(table["lateral_force_N"], result.lateral_force[:, ws, k])
