"""Addition scenarios and the paper's qualitative claims (docs/model.md, "Addition scenarios";
docs/validation_targets.md section 5, claim 6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.model.packing import DeLarrard, YuStandish
from susp_cli.model.scenarios import addition_phi, path_summary, predict_addition, predict_flow_curve
from susp_cli.model.wyart_cates import WyartCates

MODEL = WyartCates(YuStandish(0.64), YuStandish(0.58))


def _brute_force_phi(scenario, path, p0, alpha):
    """Volumes of a unit of the initial suspension after adding particles of the other species."""
    solids0, liquid0 = p0, 1.0 - p0
    # alpha = small/(solids): solve for the added volume v
    if path == "constant-phi":
        return p0
    if scenario == "fines":
        v = alpha * solids0 / (1 - alpha)          # small added to solids0 of large
    else:
        v = (1 - alpha) * solids0 / alpha          # large added to solids0 of small
    if path == "fixed-liquid":
        return (solids0 + v) / (solids0 + v + liquid0)
    return (solids0 + v) / 1.0                     # replace-liquid: total volume stays 1


@pytest.mark.parametrize("scenario", ["fines", "coarse"])
@pytest.mark.parametrize("path", ["fixed-liquid", "replace-liquid", "constant-phi"])
def test_addition_phi_matches_volume_bookkeeping(scenario, path):
    for p0 in (0.2, 0.5, 0.57):
        for a in np.linspace(0.05, 0.95, 19):
            expect = _brute_force_phi(scenario, path, p0, a)
            got = float(addition_phi(scenario, path, p0, a))
            if expect > 1:
                assert np.isnan(got)
            else:
                assert got == pytest.approx(expect, rel=1e-12)


def test_addition_phi_formulas_of_model_md():
    a = np.linspace(0, 1, 11)
    np.testing.assert_allclose(addition_phi("fines", "fixed-liquid", 0.5, a), 0.5 / (0.5 + (1 - a) * 0.5))
    np.testing.assert_allclose(addition_phi("coarse", "fixed-liquid", 0.5, a), 0.5 / (0.5 + a * 0.5))
    # the path starts at the initial suspension
    assert float(addition_phi("fines", "fixed-liquid", 0.4, 0.0)) == 0.4
    assert float(addition_phi("coarse", "fixed-liquid", 0.4, 1.0)) == 0.4


def _fines(p0, stress, n=4001, model=MODEL):
    ds = predict_addition(model, "fines", 4.0, [p0], [stress], n_alpha=n)
    return ds["alpha"].values, ds["eta_r"].values[0, 0]


def test_adding_fines_from_057_lowers_eta_by_more_than_ten_then_rises():
    alpha, eta = _fines(0.57, np.inf)
    assert eta[0] == pytest.approx((1 - 0.57 / 0.58) ** -2)
    k = int(np.argmin(eta))
    assert 0 < k < len(eta) - 1
    assert eta[0] / eta[k] > 10
    # after the minimum it rises (to jamming) as more fines are added
    after = eta[k:]
    assert np.all(np.diff(after[np.isfinite(after)]) > 0)
    assert np.isposinf(eta[-1])
    # before the minimum it falls monotonically
    assert np.all(np.diff(eta[: k + 1]) < 0)


@pytest.mark.parametrize("stress", [0.0, 0.1, 1.0, np.inf])
@given(p0=st.floats(0.05, 0.63), delta=st.floats(1.0, 20.0))
@settings(max_examples=40, deadline=None)
def test_adding_coarse_to_fines_only_raises_eta(stress, p0, delta):
    for model in (MODEL, WyartCates(DeLarrard(0.64), DeLarrard(0.58))):
        ds = predict_addition(model, "coarse", delta, [p0], [stress], n_alpha=401)
        eta = ds["eta_r"].values[0, 0][::-1]  # along the path: alpha from 1 downward
        finite = np.isfinite(eta)
        assert np.all(np.diff(eta[finite]) >= -1e-12 * eta[finite][1:])
        if (~finite).any():  # once jammed it stays jammed
            assert np.all(~finite[np.argmax(~finite):])


def _reduction_width(p0, stress):
    alpha, eta = _fines(p0, stress, n=20001)
    return np.ptp(alpha[eta < eta[0]])


@pytest.mark.parametrize("p0", [0.5, 0.55, 0.57])
def test_intermediate_stress_widens_the_reduction_range(p0):
    at_inf = _reduction_width(p0, np.inf)
    at_zero = _reduction_width(p0, 0.0)
    for s in (0.25, 0.5):  # large particles frictional (f ~ 0.8), small ones mostly not (f < 0.15)
        w = _reduction_width(p0, s)
        assert w > at_inf + 0.002 and w > at_zero + 0.002


def test_replace_liquid_marks_unreachable_as_jammed():
    ds = predict_addition(MODEL, "fines", 4.0, [0.5], [np.inf], n_alpha=11, path="replace-liquid")
    phi = ds["phi"].values[0, 0]
    beyond = ds["alpha"].values > 0.5
    assert np.all(np.isnan(phi[beyond])) and np.all(ds["jammed"].values[0, 0][beyond] == 1)
    assert np.all(np.isposinf(ds["eta_r"].values[0, 0][beyond]))


def test_constant_phi_path_is_the_fixed_phi_cut():
    ds = predict_addition(MODEL, "fines", 4.0, [0.55], [100.0], n_alpha=21, path="constant-phi")
    direct = MODEL.evaluate(4.0, ds["alpha"].values, 0.55, 100.0).eta_r
    np.testing.assert_allclose(ds["eta_r"].values[0, 0], direct)


def test_datasets_carry_units_and_names():
    ds = predict_addition(MODEL, "coarse", 4.0, [0.5, 0.55], [0.0, np.inf], n_alpha=5)
    fc = predict_flow_curve(MODEL, 4.0, [0.25], [0.55], [0.0, 1.0, np.inf])
    for d in (ds, fc):
        for name in list(d.data_vars) + list(d.coords):
            assert "units" in d[name].attrs and "long_name" in d[name].attrs, name
        assert "packing_model" in d.attrs and "stress_unit" in d.attrs
    assert ds.attrs["path"] == "fixed-liquid" and ds.attrs["scenario"] == "coarse"
    assert fc["eta_r"].dims == ("alpha", "phi", "stress")


def test_path_summary():
    ds = predict_addition(MODEL, "fines", 4.0, [0.57], [np.inf], n_alpha=2001)
    (row,) = path_summary(ds)
    eta = ds["eta_r"].values[0, 0]
    assert row["eta_start"] == eta[0] and row["eta_min"] == np.nanmin(eta[np.isfinite(eta)])
    assert row["reduction"] > 10
    lo, hi = row["alpha_flow"]
    assert lo == 0 and np.isposinf(eta[ds["alpha"].values > hi]).all()


@pytest.mark.parametrize("scenario", ["fines", "coarse"])
@pytest.mark.parametrize("path", ["constant-phi", "fixed-liquid", "replace-liquid"])
def test_a_monodisperse_path_has_its_lowest_eta_r_at_its_start_not_where_round_off_puts_it(scenario, path):
    """At delta 1 both species are one suspension: along constant-phi eta_r is flat (to 1e-14,
    Yu-Standish's round-off), so the lowest point is the start with no reduction, where the table
    used to report a minimum at alpha 0.34 for fines. The other paths only raise phi."""
    ds = predict_addition(MODEL, scenario, 1.0, [0.5], [0.0, 1.0, np.inf], path=path)
    start = 0.0 if scenario == "fines" else 1.0
    for row in path_summary(ds):
        assert row["alpha_min"] == start and row["phi_min"] == 0.5 and row["reduction"] == 1.0, row
