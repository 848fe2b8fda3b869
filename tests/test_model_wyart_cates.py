"""Wyart-Cates extended to two sizes: limits, invariants and the sigma0(alpha) rule."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.model.packing import YuStandish
from susp_cli.model.wyart_cates import WyartCates, eta_r, frictional_fraction, phi_m, sigma0_eff

MODEL = WyartCates(YuStandish(0.64), YuStandish(0.58))


def test_sigma0_eff_endpoints():
    # pure small particles: the unit itself; pure large: delta^2 lower (sigma0 ~ 1/a^2)
    assert float(sigma0_eff(4.0, 1.0)) == 1.0
    assert float(sigma0_eff(4.0, 0.0)) == pytest.approx(1 / 16)
    assert float(sigma0_eff(1.0, 0.3)) == 1.0
    a = np.linspace(0, 1, 11)
    np.testing.assert_allclose(sigma0_eff(3.0, a), 1 / (a + 3 * (1 - a)) ** 2)
    assert np.all(np.diff(sigma0_eff(3.0, a)) > 0)


def test_frictional_fraction_limits_are_exact():
    with np.errstate(all="raise"):  # the limits must not rely on warnings being ignored by the caller
        f = frictional_fraction(np.array([0.0, np.inf]), 0.3)
    assert f[0] == 0.0 and f[1] == 1.0
    assert float(frictional_fraction(0.3, 0.3)) == pytest.approx(math.exp(-1))
    s = np.logspace(-2, 4, 50)  # (below ~1e-3 exp(-0.2/s) underflows to 0)
    assert np.all(np.diff(frictional_fraction(s, 0.2)) > 0)


def test_the_limits_hold_where_the_onset_itself_is_zero_or_infinite():
    """A size ratio of 1e300 puts the mixture's onset at 0 (sigma0_eff = 1/(delta(1-alpha))^2
    underflows): no overflow, f still 0 at stress 0 and 1 at inf, and eta_r a number."""
    with np.errstate(all="raise"):
        s0 = sigma0_eff(np.array([1e300, 1e200, 1e100]), 0.5)
        f = frictional_fraction(np.array([0.0, 1.0, np.inf]), np.array([0.0, 0.0, np.inf]))
    assert np.all(np.isfinite(s0)) and s0[0] == 0.0 and s0[2] == pytest.approx(4e-200)
    assert f.tolist() == [0.0, 1.0, 1.0]
    eta = MODEL.evaluate(1e300, 0.5, 0.5, np.array([0.0, 1.0, np.inf])).eta_r
    assert np.all(np.isfinite(eta)) and np.all(eta > 1)


def test_phi_m_limits():
    assert float(phi_m(0.7, 0.6, 0.0)) == 0.7
    assert float(phi_m(0.7, 0.6, 1.0)) == 0.6
    st_ = MODEL.evaluate(4.0, 0.3, 0.5, np.array([0.0, np.inf]))
    assert st_.phi_m[0] == st_.phi_j0[0]
    assert st_.phi_m[1] == st_.phi_jmu[1]


def test_eta_r_values_and_jamming():
    assert float(eta_r(0.0, 0.6)) == 1.0
    assert float(eta_r(0.3, 0.6)) == pytest.approx(4.0)
    assert np.isposinf(eta_r(0.6, 0.6)) and np.isposinf(eta_r(0.7, 0.6))
    assert np.isnan(eta_r(np.nan, 0.6))
    phi = np.linspace(0, 0.5999, 500)
    e = eta_r(phi, 0.6)
    assert np.all(np.diff(e) > 0) and e[-1] > 1e6


def test_evaluate_broadcasts_and_flags_jammed():
    s = MODEL.evaluate(4.0, np.linspace(0, 1, 3)[:, None, None], np.array([0.5, 0.7])[None, :, None],
                       np.array([0.0, 1.0, np.inf])[None, None, :])
    assert s.eta_r.shape == (3, 2, 3)
    np.testing.assert_array_equal(s.jammed, s.phi_m <= np.array([0.5, 0.7])[None, :, None])
    assert np.all(np.isposinf(s.eta_r[s.jammed])) and np.all(np.isfinite(s.eta_r[~s.jammed]))


@given(delta=st.floats(1.0, 20.0), alpha=st.floats(0.0, 1.0), phi=st.floats(0.05, 0.9))
@settings(max_examples=100, deadline=None)
def test_shear_thickening_is_monotone_in_stress(delta, alpha, phi):
    # phi_J^mu <= phi_J^0 (equal pure values 0.58 <= 0.64 at every delta, alpha): eta_r never falls with stress
    stress = np.r_[0.0, np.logspace(-3, 3, 60), np.inf]
    e = MODEL.evaluate(delta, alpha, phi, stress).eta_r
    finite = np.isfinite(e)
    assert np.all(np.diff(e[finite]) >= -1e-9 * e[finite][1:])
    # once jammed, it stays jammed at higher stress
    if (~finite).any():
        assert np.all(~finite[np.argmax(~finite):])


def test_size_invariance_at_the_limits():
    # alpha = 0 and 1 are monodisperse: identical rheology at stress 0 and inf, not in between
    e = MODEL.evaluate(4.0, np.array([0.0, 1.0]), 0.55, np.array([[0.0], [np.inf], [0.3]])).eta_r
    assert e[0, 0] == pytest.approx(e[0, 1]) and e[1, 0] == pytest.approx(e[1, 1])
    # large particles thicken at lower stress, so at intermediate stress alpha = 0 is more viscous
    assert e[2, 0] > 2 * e[2, 1]


def test_large_particles_thicken_delta_squared_earlier():
    delta = 4.0
    s = np.logspace(-3, 3, 2001)
    half = []
    for a in (0.0, 1.0):
        e = MODEL.evaluate(delta, a, 0.5, s).eta_r
        lo, hi = e[0], e[-1]
        half.append(s[np.argmin(np.abs(e - 0.5 * (lo + hi)))])
    assert half[1] / half[0] == pytest.approx(delta**2, rel=0.02)
