"""The documented top-level interface of ``contact`` (issue 3, "Interface"): the names, their signatures' defaults,
and one physical value each, from the references the module tests use in full.

References: C_H = 9.4e10 N/m^1.5 for wheel radius 0.46 m on rail head radius 0.3 m, E = 210 GPa, nu = 0.3 (the issue's
figure, checked in depth in test_hertz.py); Kalker's linear theory F_x = -G a b C11 xi at small creepage (Kalker 1990,
checked in test_fastsim.py); Kalker's table C11(a/b = 1, nu = 0.25) = 4.12 (Kalker 1990, Table E3).
"""
import inspect

import numpy as np
import pytest

import contact


def test_names_and_defaults():
    assert set(contact.__all__) <= set(dir(contact))
    defaults = {name: p.default for name, p in inspect.signature(contact.hertz).parameters.items()}
    assert defaults["E"] == 2.1e11 and defaults["nu"] == 0.3
    defaults = {name: p.default for name, p in inspect.signature(contact.fastsim).parameters.items()}
    assert (defaults["mu"], defaults["G"], defaults["nu"]) == (0.3, 8.0e10, 0.28)


def test_hertz_constant_of_the_issue():
    A, B = 0.5 / 0.46, 0.5 / 0.3  # half sums of the principal relative curvatures [1/m]
    assert contact.hertz(A, B, 1.0e5).C_H == pytest.approx(9.4e10, rel=0.01)


def test_fastsim_linear_limit_and_kalker_coefficients():
    C11 = contact.kalker_coefficients(1.0, 0.25)[0]
    assert C11 == pytest.approx(4.12, abs=0.01)
    a = b = 5e-3
    out = contact.fastsim(a, b, 1.0e5, 1e-6, 0.0, 0.0, nu=0.25)
    assert out.F_x == pytest.approx(-8.0e10 * a * b * C11 * 1e-6, rel=0.02)
    assert np.isfinite(out.M_z)
