"""Packing models: the checks of docs/model.md ("Packing models"), invariants, the registry and the fitted model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from susp_cli.errors import InputError
from susp_cli.model.packing import (
    YS_CONSTANTS,
    DeLarrard,
    FittedPacking,
    LinearMixturePacking,
    PackingModel,
    YuStandish,
    get_packing,
    linear_mixture_phi_j,
    make_packing,
    packing_names,
    register_packing,
)
from susp_cli.schema import empty_jamming

ALL_CONSTANTS = sorted(YS_CONSTANTS)


def _peak(model, delta):
    res = minimize_scalar(lambda a: -model.phi_j(delta, a), bounds=(0.0, 1.0), method="bounded",
                          options={"xatol": 1e-9})
    return -res.fun, res.x


# --- interaction functions ---------------------------------------------------------------------

@pytest.mark.parametrize("model", [YuStandish(constants="1991"), YuStandish(constants="1996"), DeLarrard()])
def test_interaction_limits(model):
    f, g = model.interaction(np.array([0.0, 1.0]))
    np.testing.assert_allclose(f, [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(g, [1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("model", [YuStandish(constants="1991"), YuStandish(constants="1996"), DeLarrard()])
def test_interaction_in_unit_interval_and_decreasing(model):
    r = np.linspace(0, 1, 2001)
    f, g = model.interaction(r)
    for h in (f, g):
        assert np.all((h >= -1e-12) & (h <= 1 + 1e-12))
        assert np.all(np.diff(h) <= 1e-12)


# --- the checks of docs/model.md ----------------------------------------------------------------------------

@pytest.mark.parametrize("constants", ALL_CONSTANTS)
@pytest.mark.parametrize("pure", [(0.64, 0.64), (0.58, 0.58), (0.60, 0.66)])
def test_delta_one_gives_linear_mix_and_pure_value(constants, pure):
    m = YuStandish(*pure, constants=constants)
    alpha = np.linspace(0, 1, 101)
    got = m.phi_j(1.0, alpha)
    # equal sizes: specific volumes mix linearly; equal pure values give the pure value everywhere
    np.testing.assert_allclose(got, 1.0 / ((1 - alpha) / pure[0] + alpha / pure[1]), rtol=1e-12)
    if pure[0] == pure[1]:
        np.testing.assert_allclose(got, pure[0], rtol=1e-12)


@pytest.mark.parametrize("cls,kw", [(YuStandish, {"constants": "1991"}), (YuStandish, {"constants": "1996"}),
                                    (DeLarrard, {})])
@given(delta=st.floats(1.0, 1e4), phi_l=st.floats(0.3, 0.8), phi_s=st.floats(0.3, 0.8))
@settings(max_examples=60, deadline=None)
def test_endpoints_give_pure_species(cls, kw, delta, phi_l, phi_s):
    m = cls(phi_l, phi_s, **kw)
    np.testing.assert_allclose(m.phi_j(delta, [0.0, 1.0]), [phi_l, phi_s], rtol=1e-12)


@pytest.mark.parametrize("constants", ALL_CONSTANTS)
@pytest.mark.parametrize("p", [0.58, 0.64])
def test_furnas_limit(constants, p):
    peak, at = _peak(YuStandish(p, constants=constants), 1e9)
    assert peak == pytest.approx(p * (2 - p), abs=1e-6)
    assert at == pytest.approx((1 - p) / (2 - p), abs=1e-5)


def test_furnas_numbers_of_model_md():
    peak, at = _peak(YuStandish(0.64), 1e9)
    assert round(peak, 4) == 0.8704
    assert round(at, 4) == 0.2647


@pytest.mark.parametrize("constants", ALL_CONSTANTS)
def test_delta4_peak(constants):
    peak, at = _peak(YuStandish(0.64, constants=constants), 4.0)
    assert peak == pytest.approx(0.766, abs=0.0015)
    assert at == pytest.approx(0.235, abs=0.01)


def test_1991_and_1996_constants_agree():
    alpha = np.linspace(0, 1, 1001)
    worst = 0.0
    for delta in (1.0, 1.5, 2, 3, 4, 6, 12, 20, 100):
        for p in (0.58, 0.64):
            d = np.abs(YuStandish(p, constants="1991").phi_j(delta, alpha)
                       - YuStandish(p, constants="1996").phi_j(delta, alpha))
            worst = max(worst, d.max())
    # the design notes said "to about 0.001 in phi"; the largest difference (delta 3-4) is 0.0022
    # (docs/model.md, "Where the code differs from the design notes")
    assert 0 < worst < 0.0025


# --- invariants ---------------------------------------------------------------------------------

@pytest.mark.parametrize("cls", [YuStandish, DeLarrard])
@given(delta=st.floats(1.0, 1e3), p=st.floats(0.3, 0.8), alpha=st.floats(0.0, 1.0))
@settings(max_examples=100, deadline=None)
def test_mixing_never_loosens_and_never_beats_furnas(cls, delta, p, alpha):
    phi = float(cls(p).phi_j(delta, alpha))
    assert p - 1e-12 <= phi <= p * (2 - p) + 1e-12


@pytest.mark.parametrize("cls", [YuStandish, DeLarrard])
def test_larger_size_ratio_packs_denser(cls):
    alpha = np.linspace(0, 1, 201)
    deltas = np.array([1.0, 1.2, 1.5, 2, 3, 4, 6, 12, 50])
    phi = cls(0.64).phi_j(deltas[:, None], alpha[None, :])
    assert np.all(np.diff(phi, axis=0) >= -1e-12)


def test_linear_mixture_is_max_of_two_branches_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(200):
        pl, ps, a, f, g = rng.uniform(0.3, 0.8), rng.uniform(0.3, 0.8), rng.uniform(), rng.uniform(), rng.uniform()
        vl, vs = 1 / pl, 1 / ps
        v1 = vl * (1 - a) + vs * (1 - f) * a
        v2 = (vl - (vl - 1) * g) * (1 - a) + vs * a
        assert linear_mixture_phi_j(pl, ps, a, f, g) == pytest.approx(1 / max(v1, v2), rel=1e-14)


def test_broadcasting_over_delta_and_alpha():
    m = YuStandish(0.64)
    delta = np.array([2.0, 4.0])[:, None]
    alpha = np.linspace(0, 1, 5)[None, :]
    out = m.phi_j(delta, alpha)
    assert out.shape == (2, 5)
    assert out[1, 2] == pytest.approx(float(m.phi_j(4.0, 0.5)))


# --- registry -----------------------------------------------------------------------------------

def test_registry_has_builtins_and_rejects_unknown():
    assert {"yu-standish", "de-larrard", "fitted"} <= set(packing_names())
    with pytest.raises(InputError, match=r"--packing = nope: must be one of .*yu-standish"):
        get_packing("nope")


def test_user_can_register_a_model():
    @register_packing("test-additive")
    class Additive(LinearMixturePacking):
        def interaction(self, r):
            return np.zeros_like(r), np.zeros_like(r)  # no interaction: specific volumes just add

    try:
        m = make_packing("test-additive", "mu", 0.6)
        assert isinstance(m, PackingModel)
        np.testing.assert_allclose(m.phi_j(10.0, np.linspace(0, 1, 7)), 0.6)
    finally:
        from susp_cli.model import packing

        packing._REGISTRY.pop("test-additive")


def test_bad_constant_set_and_pure_values():
    with pytest.raises(InputError, match="--ys-constants = 2000"):
        YuStandish(0.64, constants="2000")
    with pytest.raises(InputError, match=r"phi_L = 1.2: must be in \(0, 1\)"):
        YuStandish(1.2)


# --- fitted ---------------------------------------------------------------------------------------

def _jamming(alpha, j0, jmu, delta=(4.0,)):
    ds = empty_jamming(delta, alpha)
    ds["phi_j0"].values[:] = j0
    ds["phi_jmu"].values[:] = jmu
    return ds


def test_fitted_reproduces_knots_and_is_smooth_between():
    alpha = np.linspace(0, 1, 9)
    truth = YuStandish(0.64).phi_j(4.0, alpha)
    ds = _jamming(alpha, truth, truth - 0.06)
    m0 = FittedPacking.for_branch("0", 0.0, jamming=ds)
    mmu = FittedPacking.for_branch("mu", 0.0, jamming=ds)
    np.testing.assert_allclose(m0.phi_j(4.0, alpha), truth, rtol=1e-12)
    np.testing.assert_allclose(mmu.phi_j(4.0, alpha), truth - 0.06, rtol=1e-12)
    fine = np.linspace(0, 1, 801)
    y = m0.phi_j(4.0, fine)
    # PCHIP: no overshoot beyond neighbouring knots, so values stay within the knot range
    assert y.min() >= truth.min() - 1e-12 and y.max() <= truth.max() + 1e-12
    # and it follows the model it was sampled from to within the sampling error
    assert np.max(np.abs(y - YuStandish(0.64).phi_j(4.0, fine))) < 0.02


def test_fitted_skips_nan_knots_and_refuses_outside_range():
    alpha = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    j0 = np.array([np.nan, 0.72, 0.74, 0.71, np.nan])
    m = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0), source="jam.nc")
    assert m.alpha_range(4.0) == (0.25, 0.75)
    assert not m.mirrored
    assert float(m.phi_j(4.0, 0.5)) == pytest.approx(0.74)
    with pytest.raises(InputError, match=r"alpha = 0.1: outside the fitted range \[0.25, 0.75\].*jam.nc"):
        m.phi_j(4.0, [0.1, 0.5])
    with pytest.raises(InputError, match=r"--delta = 2: not in jam.nc .*4"):
        m.phi_j(2.0, 0.5)


def test_fitted_refuses_to_interpolate_over_a_failed_fit_its_bound_contradicts():
    """A composition whose every phi jammed has no fit, only a bound (phi_j0_bound, as
    `susp fit` writes it): the curve through its neighbours must not pass above it.  Where
    it does, predictions between those neighbours are refused; elsewhere they stand, and a
    bound the curve respects changes nothing."""
    alpha = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    j0 = np.array([0.64, 0.72, np.nan, 0.71, 0.64])
    ds = _jamming(alpha, j0, j0)
    bound = np.array([np.inf, np.inf, 0.60, np.inf, np.inf])  # alpha 0.5: jammed from phi 0.60 on
    ds["phi_j0_bound"] = (("delta", "alpha"), bound[None, :])
    m = FittedPacking.for_branch("0", 0.0, jamming=ds, source="jam.nc")
    with pytest.raises(InputError, match=r"^alpha = 0.4: phi_j0 at delta = 4 is not known between the fitted "
                                         r"alphas 0.25 and 0.75 in jam.nc: the fit at alpha 0.5 failed with phi 0.6 "
                                         r"already jammed"):
        m.phi_j(4.0, [0.1, 0.4])
    assert float(m.phi_j(4.0, 0.25)) == pytest.approx(0.72) and float(m.phi_j(4.0, 0.9)) < 0.71
    # the bound above the curve: no contradiction, the same values as without it
    ds["phi_j0_bound"].values[0, 2] = 0.75
    m2 = FittedPacking.for_branch("0", 0.0, jamming=ds)
    plain = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0))
    fine = np.linspace(0, 1, 41)
    np.testing.assert_array_equal(m2.phi_j(4.0, fine), plain.phi_j(4.0, fine))


def test_fitted_with_one_alpha_answers_there_only():
    alpha = np.array([0.25, 0.5, 0.75])
    j0 = np.array([np.nan, 0.70, np.nan])
    m = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0), source="jam.nc")
    assert float(m.phi_j(4.0, 0.5)) == 0.70
    with pytest.raises(InputError, match=r"phi_j0 at delta = 4: only alpha 0.5 is fitted; cannot interpolate"):
        m.phi_j(4.0, 0.4)


def test_fitted_pure_ends_are_one_monodisperse_packing():
    """A missing alpha = 0 (or 1) takes the other end's value: the same packing, scaled."""
    alpha = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    j0 = np.array([np.nan, 0.72, 0.74, 0.71, 0.66])
    m = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0), source="jam.nc")
    assert m.alpha_range(4.0) == (0.0, 1.0)
    assert m.mirrored == {4.0: "alpha 0 from alpha 1"}
    assert float(m.phi_j(4.0, 0.0)) == pytest.approx(0.66) and float(m.phi_j(4.0, 1.0)) == pytest.approx(0.66)
    assert "alpha 0 from alpha 1" in m.describe()
    j0 = np.array([0.63, 0.72, 0.74, np.nan, np.nan])
    m = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0))
    assert m.mirrored == {4.0: "alpha 1 from alpha 0"} and float(m.phi_j(4.0, 1.0)) == pytest.approx(0.63)
    # both ends fitted: kept as they are, nothing mirrored
    j0 = np.array([0.63, 0.72, 0.74, 0.71, 0.66])
    m = FittedPacking.for_branch("0", 0.0, jamming=_jamming(alpha, j0, j0))
    assert not m.mirrored and float(m.phi_j(4.0, 0.0)) == pytest.approx(0.63)


def test_a_mirrored_end_says_when_it_is_an_approximation():
    """At a finite stress (0.1, 100) the all-large suspension is at delta^2 times the stress
    of the all-small one in its own units: the mirrored end is then an approximation, and
    the model says so; at the exact limits (or where the file does not say) it is exact."""
    alpha = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    j0 = np.array([np.nan, 0.72, 0.74, 0.71, 0.66])
    for low, high, approx in ((0.1, 100.0, True), (0.0, np.inf, False), (None, None, False)):
        ds = _jamming(alpha, j0, j0)
        if low is not None:
            ds = ds.assign_attrs(low_stress=low, high_stress=high)
        for branch, stress in (("0", low), ("mu", high)):
            m = FittedPacking.for_branch(branch, 0.0, jamming=ds, source="jam.nc")
            assert m.mirrored == {4.0: "alpha 0 from alpha 1"}
            text = m.describe()
            assert ("an approximation at this branch's stress" in text) == approx, text
            if approx:
                assert f"delta^2 x {stress:g}" in text


def test_fitted_needs_the_variables():
    ds = _jamming([0.0, 1.0], [0.64, 0.64], [0.58, 0.58]).drop_vars("phi_jmu")
    with pytest.raises(InputError, match="lacks variable phi_jmu"):
        FittedPacking.for_branch("mu", 0.0, jamming=ds)
