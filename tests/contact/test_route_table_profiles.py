"""Route contact tables of wheel and rail profiles read from files (issue 13, item 1).

Built for a few stations on a coarse y grid (about 1.5 s a build): the plain track in front of the switch
(X = -5 m), the switch panel 3 m behind the toe and the crossing 1 m behind the nose tip.
"""
from pathlib import Path

import numpy as np
import pytest

from contact.io import read_simpack_profile, read_text_profile
from contact.profiles import rail_60e1, s1002_wheel
from contact.route_tables import route_tables
from contact.turnout_sections import TurnoutSections
from turnout_fe.layout import TurnoutLayout

DATA = Path(__file__).resolve().parents[1] / "data" / "profiles"

LAYOUT = TurnoutLayout()
STATIONS = np.array([-5.0, LAYOUT.x_toe + 3.0, LAYOUT.x_nose_tip + 1.0])
Y_GRID = np.linspace(-0.01, 0.01, 21)
FIELDS = ("y_contact", "z_contact", "y_wheel", "contact_angle", "gap", "gap_nominal")


def _tables(**kwargs):
    kwargs.setdefault("stations", STATIONS)
    kwargs.setdefault("y_grid", Y_GRID)
    kwargs.setdefault("use_cache", False)
    return route_tables("diverging", **kwargs)


def _write(path, profile, dy=0.0):
    """`profile` shifted by dy [m] as a y-z text file in mm, at full double precision."""
    np.savetxt(path, np.column_stack([profile.y + dy, profile.z]) * 1e3, fmt="%.17g")
    return path


@pytest.fixture(scope="module")
def builtin():
    return _tables()


def _max_differences(a, b):
    assert np.array_equal(a.present, b.present)
    p = a.present
    out = {f: float(np.max(np.abs(getattr(a, f) - getattr(b, f))[p])) for f in FIELDS}
    out["roll"] = float(np.nanmax(np.abs(a.roll - b.roll)))
    out["z"] = float(np.nanmax(np.abs(a.z - b.z)))
    return out


def test_manchester_benchmark_s1002_file_gives_the_builtin_tables(builtin):
    """The benchmark's S1002 (an independent sampling of EN 13715, within 0.5 um of ours) gives the same points.

    Measured differences (3 stations x 21 y, every tabulated point): contact position 12 um laterally and 33 um
    vertically, wheel coordinate 10 um, contact angle 2.7 mrad, rigid gap 26 nm, nominal gap 0.31 um, wheelset
    roll 2.8e-9 rad and height 2.2 nm. The points slide along the nearly flat tread under sub-micrometre profile
    differences, hence the tens of um; the gaps, which the forces depend on, agree to 0.3 um. Bounds: 1.5 x those.
    """
    tables = _tables(wheel_profile=read_simpack_profile(DATA / "MBench_S1002_v3.prw"))
    d = _max_differences(builtin, tables)
    bounds = {"y_contact": 1.8e-5, "z_contact": 5e-5, "y_wheel": 1.5e-5, "contact_angle": 4e-3, "gap": 4e-8,
              "gap_nominal": 4.6e-7, "roll": 4.2e-9, "z": 3.3e-9}
    assert all(d[name] < bound for name, bound in bounds.items()), d


def test_builtin_profiles_written_to_files_give_identical_tables(builtin, tmp_path):
    """S1002 and the upright 60E1 written as y-z text and read back: the tables agree to 1e-9 m and 1e-9 rad
    (measured with the wheel alone: 3e-15 m, 2e-13 rad; the text holds 17 digits, so only the mm-to-m rounding
    differs)."""
    wheel = read_text_profile(_write(tmp_path / "s1002.txt", s1002_wheel()), "wheel")
    rail = read_text_profile(_write(tmp_path / "60e1.txt", rail_60e1(0.0)), "rail")
    tables = _tables(wheel_profile=wheel, sections=TurnoutSections(rail_profile=rail))
    d = _max_differences(builtin, tables)
    assert max(d.values()) < 1e-9, d


def test_a_wheel_with_its_flange_moved_away_takes_flange_contact_later(tmp_path):
    """S1002 shifted 1 mm towards its flange back (so the flange is 1 mm further from the rail's gauge face): on
    plain track the first rigid flange contact (contact angle > 1 rad, touching) moves out by that 1 mm on both
    wheels. Reference: the geometry change, the flangeway clearance grows by the shift. Measured: 6.4 mm to
    7.4 mm on a 0.2 mm grid."""
    y = np.round(np.arange(-0.012, 0.01201, 0.0002), 12)
    shifted = read_text_profile(_write(tmp_path / "shifted.txt", s1002_wheel(), dy=-0.001), "wheel")

    def flange_onset(tables):
        touch = tables.present & (tables.gap < 1e-7) & (tables.contact_angle > 1.0)
        rows = [np.flatnonzero(touch[0, :, k].any(axis=-1)) for k in range(2)]
        return tables.y[rows[0]].min(), -tables.y[rows[1]].max()  # left wheel at +y, right wheel at -y

    new = flange_onset(_tables(wheel_profile=shifted, stations=STATIONS[:1], y_grid=y))
    old = flange_onset(_tables(stations=STATIONS[:1], y_grid=y))
    np.testing.assert_allclose(np.subtract(new, old), 0.001, atol=0.0002 + 1e-12)


def test_cache_key_follows_the_profile_content_not_the_file_name(tmp_path):
    """The same points under another file name reuse the cached tables; a changed point builds new ones."""
    cache = tmp_path / "cache"
    kwargs = dict(stations=STATIONS[:1], y_grid=np.linspace(-0.004, 0.004, 5), use_cache=True, cache_dir=cache)
    wheel = s1002_wheel()
    first = read_text_profile(_write(tmp_path / "a.txt", wheel), "wheel")
    renamed = read_text_profile(_write(tmp_path / "b.txt", wheel), "wheel")
    assert first.name != renamed.name
    _tables(wheel_profile=first, **kwargs)
    assert len(list(cache.glob("contact_*.npz"))) == 1
    _tables(wheel_profile=renamed, **kwargs)
    assert len(list(cache.glob("contact_*.npz"))) == 1
    _write(tmp_path / "b.txt", wheel.translated(dz=-1e-6))  # the same file name, every point 1 um lower
    _tables(wheel_profile=read_text_profile(tmp_path / "b.txt", "wheel"), **kwargs)
    assert len(list(cache.glob("contact_*.npz"))) == 2
