"""Modal model of the turnout against the paper (Table 1, Figs. 9-10) and modal-analysis invariants."""
import time

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from turnout_fe.modal import DampingBands, build_modal_model, compute_modes, lowest_eigenpairs


def test_modes_mass_orthonormal(modes_500):
    X = modes_500.shapes
    gram = X.T @ (modes_500.model.mass @ X)
    assert np.abs(gram - np.eye(X.shape[1])).max() < 1e-8
    # and K-orthogonal with the eigenvalues on the diagonal
    kgram = X.T @ (modes_500.model.stiffness @ X)
    np.testing.assert_allclose(np.diag(kgram), modes_500.omega**2, rtol=1e-8)


#: Kassa & Nielsen (2009), Table 1: maximum eigenfrequency [Hz] included with the lowest n modes, and the bound of
#: each comparison: 1.5 times the deviation measured with the ballast as a foundation per unit length of sleeper
#: (76.3, 106.7, 118.3, 204.0, 260.1 Hz: -13.7, -11.0, -17.1, -3.5, -12.4 %). Regression guards, not validation:
#: the paper's model has another (unpublished) mesh and support distribution.
TABLE_1 = [(10, 88.4, 0.21), (50, 119.9, 0.17), (100, 142.7, 0.26), (250, 211.5, 0.053), (500, 296.8, 0.19)]


@pytest.mark.parametrize("n, f_paper, bound", TABLE_1)
def test_eigenfrequencies_against_paper_table_1(modes_500, n, f_paper, bound):
    assert modes_500.frequencies_hz[n - 1] == pytest.approx(f_paper, rel=bound)


def test_lowest_modes_lateral_and_first_vertical_near_100_hz(modes_500):
    frac = modes_500.mode_direction_fractions()
    f = modes_500.frequencies_hz
    # Paper Fig. 9: modes 1, 2, 3, 5, 11 lateral-dominated at 75.6 ... 88.8 Hz.
    assert np.all(frac[:11, 1] > frac[:11, 2])
    assert 70.0 < f[0] and f[10] < 92.0
    # Paper Fig. 10: first vertical-dominated mode 101.8 Hz. Regression guard: measured 105.4 Hz (+3.5 %), bound
    # 1.5 times that
    first_vertical = int(np.argmax(frac[:, 2] > frac[:, 1]))
    assert f[first_vertical] == pytest.approx(101.8, rel=0.053)


def test_windowed_lanczos_equals_single_run(default_model):
    K, M = default_model.stiffness, default_model.mass
    lam_w, _ = lowest_eigenpairs(K, M, 60, window=25)
    lam_1 = np.sort(sla.eigsh(K.tocsc(), k=60, M=M.tocsc(), sigma=0.0, return_eigenvectors=False))
    np.testing.assert_allclose(lam_w, lam_1, rtol=1e-10)


def test_damping_bands():
    bands = DampingBands()
    # Paper Section 2.1: 0.5 below 400 Hz, 0.1 in 400-700, 0.2 in 700-850, 0.01 in 850-1100 Hz.
    np.testing.assert_array_equal(bands(np.array([100.0, 399.9, 400.0, 650.0, 800.0, 900.0, 1500.0])),
                                  [0.5, 0.5, 0.1, 0.1, 0.2, 0.01, 0.01])
    with pytest.raises(ValueError, match="zeta"):
        DampingBands(zeta=(0.5, 1.0, 0.2, 0.01))
    with pytest.raises(ValueError):
        DampingBands(upper_hz=(400.0, 300.0, 850.0, 1100.0))


def test_foss_form_of_modal_model(modes_500):
    foss = modes_500.truncated(10).foss()
    lam = foss.eigenvalues
    w, z = modes_500.omega[:10], modes_500.zeta[:10]
    np.testing.assert_allclose(lam, -z * w + 1j * w * np.sqrt(1 - z**2), rtol=1e-12)


def test_truncation(modes_500):
    sub = modes_500.truncated(max_frequency_hz=150.0)
    assert sub.frequencies_hz[-1] <= 150.0 < modes_500.frequencies_hz[sub.n_modes]
    with pytest.raises(ValueError, match="n_modes"):
        modes_500.truncated(501)
    with pytest.raises(ValueError, match="compute more"):
        modes_500.truncated(max_frequency_hz=5000.0)


def test_more_modes_than_dofs_raises(default_model):
    with pytest.raises(ValueError, match="smaller than the number of dofs"):
        compute_modes(default_model, default_model.n_dofs + 1)


def test_cache_hit_is_fast_and_identical(tmp_path):
    first = build_modal_model(40, cache_dir=tmp_path)
    t0 = time.perf_counter()
    again = build_modal_model(30, cache_dir=tmp_path)  # served by truncating the 40-mode file
    elapsed = time.perf_counter() - t0
    assert elapsed < 5.0
    np.testing.assert_array_equal(again.omega, first.omega[:30])
    np.testing.assert_array_equal(again.shapes, first.shapes[:, :30])
    assert len(list(tmp_path.glob("modes_*.npz"))) == 1
