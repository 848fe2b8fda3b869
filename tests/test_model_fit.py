"""Jamming-point fits recover known phi_J from synthetic results datasets."""

import numpy as np
import xarray as xr
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.errors import InputError
from susp_cli.model.fit import MISFIT_NOTE, fit_branch, fit_jamming, realization_mean, wls_line
from susp_cli.schema import empty_results

DELTAS = (2.0, 4.0)
ALPHAS = (0.0, 0.25, 0.5, 0.75, 1.0)
STRESSES = (0.01, 1.0, 100.0)
PHIS = np.round(np.arange(0.40, 0.80, 0.02), 4)


def true_phi_j(branch, delta, alpha):
    """A smooth non-monotonic phi_J(alpha), larger at larger delta (like the paper's Fig. 2)."""
    base = 0.70 if branch == "0" else 0.62
    return base + 0.012 * delta * np.sin(np.pi * alpha) * (1 - 0.4 * alpha)


def synthetic(seed, noise=0.03, realizations=3, phis=PHIS, stresses=STRESSES):
    """eta_r = (1 - phi/phi_J)^-2 (1 + noise xi); jammed (inf, status 'jammed') at phi >= phi_J.

    The lowest stress carries phi_J^0, the highest phi_J^mu, the middle one a value in between.
    """
    rng = np.random.default_rng(seed)
    ds = empty_results(DELTAS, ALPHAS, phis, stresses, realizations)
    shape = ds["eta_r"].shape
    eta = np.empty(shape)
    sem = np.empty(shape)
    status = np.empty(shape, dtype=object)
    phi = ds["phi"].values
    for i, d in enumerate(ds["delta"].values):
        for j, a in enumerate(ds["alpha"].values):
            pj0, pjmu = true_phi_j("0", d, a), true_phi_j("mu", d, a)
            for k in range(len(ds["stress"])):
                w = k / (len(ds["stress"]) - 1)
                pj = (1 - w) * pj0 + w * pjmu
                with np.errstate(divide="ignore"):
                    clean = np.where(phi < pj, (1 - phi / pj) ** -2, np.inf)
                for r in range(realizations):
                    xi = rng.standard_normal(len(phi))
                    eta[i, j, :, k, r] = np.where(phi < pj, clean * (1 + noise * xi), np.inf)
                    sem[i, j, :, k, r] = np.where(phi < pj, noise * clean, np.nan)
                    status[i, j, :, k, r] = np.where(phi < pj, "ok", "jammed")
    ds["eta_r"].values[:] = eta
    ds["eta_r_sem"].values[:] = sem
    ds["status"].values[:] = status
    return ds


def test_wls_line_exact_and_covariance():
    x = np.linspace(0, 1, 7)
    coef, cov = wls_line(x, 2 - 3 * x, sigma=np.full(7, 0.1))
    np.testing.assert_allclose(coef, [2, -3], atol=1e-12)
    # brute force: cov = (A^T W A)^-1
    A = np.stack([np.ones(7), x], 1)
    np.testing.assert_allclose(cov, np.linalg.inv(A.T @ A / 0.01), rtol=1e-12)


def test_noise_free_recovers_exactly():
    ds = synthetic(0, noise=1e-12)
    jam, _ = fit_jamming(ds)
    for d in DELTAS:
        for a in ALPHAS:
            p = jam.sel(delta=d, alpha=a)
            assert float(p["phi_j0"]) == pytest.approx(true_phi_j("0", d, a), abs=1e-9)
            assert float(p["phi_jmu"]) == pytest.approx(true_phi_j("mu", d, a), abs=1e-9)
            n_flow = int(np.sum(PHIS < true_phi_j("0", d, a)))
            assert int(p["phi_j0_npoints"]) == n_flow
            assert str(p["phi_j0_note"].values) == "ok"
    assert jam.attrs["low_stress"] == 0.01 and jam.attrs["high_stress"] == 100.0
    np.testing.assert_array_equal(jam["phi_jmu_stress"].values, 100.0)


def test_noisy_recovery_is_within_the_reported_error():
    """Over many seeds the errors (fit - truth)/err behave like unit normals."""
    z = []
    for seed in range(6):
        jam, _ = fit_jamming(synthetic(seed, noise=0.03))
        for d in DELTAS:
            for a in ALPHAS:
                for branch, var in (("0", "phi_j0"), ("mu", "phi_jmu")):
                    p = jam.sel(delta=d, alpha=a)
                    err = float(p[var + "_err"])
                    assert 0 < err < 0.01
                    z.append((float(p[var]) - true_phi_j(branch, d, a)) / err)
    z = np.array(z)  # 120 fits
    assert np.all(np.abs(z) < 5)
    assert abs(z.mean()) < 4 / np.sqrt(len(z))  # unbiased to 4 standard errors of the mean
    assert 0.6 < z.std() < 1.5                   # the error bars are neither far too small nor too large


def test_more_noise_gives_larger_errors():
    e_small = fit_jamming(synthetic(1, noise=0.01))[0]["phi_j0_err"].values
    e_large = fit_jamming(synthetic(1, noise=0.05))[0]["phi_j0_err"].values
    assert np.all(e_large > e_small)


def test_branch_selection():
    ds = synthetic(2, noise=1e-12)
    jam, _ = fit_jamming(ds, low_stress=1.0, high_stress=1.0)
    mid = 0.5 * (true_phi_j("0", 4.0, 0.5) + true_phi_j("mu", 4.0, 0.5))
    assert float(jam["phi_j0"].sel(delta=4.0, alpha=0.5)) == pytest.approx(mid, abs=1e-9)
    assert float(jam["phi_jmu"].sel(delta=4.0, alpha=0.5)) == pytest.approx(mid, abs=1e-9)
    with pytest.raises(InputError, match=r"--low-stress = 3: not a stress in the results file \(has 0.01, 1, 100\)"):
        fit_jamming(ds, low_stress=3.0)


def test_jammed_points_bound_phi_j_from_above():
    phi = np.array([0.50, 0.54, 0.58, 0.62, 0.64])
    # flowing points follow phi_J = 0.66, but 0.64 jammed: the fit is clipped and flagged
    eta = (1 - phi / 0.66) ** -2
    eta[-1] = np.inf
    bf = fit_branch(phi, eta)
    assert bf.phi_j == 0.64 and bf.jammed_bound == 0.64
    assert "clipped" in bf.note
    assert bf.npoints == 4
    # consistent data: no clipping
    eta2 = (1 - phi / 0.63) ** -2
    eta2[phi >= 0.63] = np.inf
    bf2 = fit_branch(phi, eta2)
    assert bf2.phi_j == pytest.approx(0.63) and bf2.note == "ok" and bf2.jammed_bound == 0.64


def test_densest_fits_only_the_points_nearest_jamming():
    """``densest=K`` fits the K flowing points of largest phi: where the far points
    follow another law the full fit is pulled off and the window is not; a jammed
    point is not a flowing one (the window does not count it) but still bounds phi_J."""
    phi = np.array([0.40, 0.45, 0.50, 0.55, 0.58, 0.60, 0.62, 0.64])
    eta = (1 - phi / 0.63) ** -2
    eta[:3] *= 1.6  # far from jamming the law fails (here: eta_r too large)
    eta[-1] = np.inf
    near = fit_branch(phi, eta, densest=3)
    assert near.phi_j == pytest.approx(0.63, abs=1e-12) and near.npoints == 3 and near.jammed_bound == 0.64
    full = fit_branch(phi, eta)
    assert full.npoints == 7 and abs(full.phi_j - 0.63) > 5e-3
    # a window as wide as the flowing points (or wider) is the full fit
    for k in (7, 20):
        assert fit_branch(phi, eta, densest=k).phi_j == full.phi_j
    # the window is by phi, not by order in the arrays
    order = np.random.default_rng(0).permutation(len(phi))
    assert fit_branch(phi[order], eta[order], densest=3).phi_j == pytest.approx(0.63, abs=1e-12)


def test_fit_jamming_densest_is_recorded_and_refuses_fewer_than_two():
    ds = synthetic(4, noise=1e-12)
    jam, fits = fit_jamming(ds, densest=3)
    assert jam.attrs["fit_points"] == "the 3 densest flowing phi"
    assert fit_jamming(ds)[0].attrs["fit_points"] == "all flowing phi"
    # noise-free data on the law: the window recovers the same phi_J through fewer points
    for (branch, d, a), bf in fits.items():
        if d == 4.0 and a == 0.5:
            assert bf.npoints == 3
            assert bf.phi_j == pytest.approx(true_phi_j(branch, d, a), abs=2e-3)
    with pytest.raises(ValueError, match="densest = 1"):
        fit_jamming(ds, densest=1)


def test_fewer_than_two_flowing_points_is_nan_with_reason():
    ds = synthetic(3, noise=1e-12)
    # leave only one flowing phi at (delta 2, alpha 0) on the high-stress branch
    sub = ds["eta_r"].sel(delta=2.0, alpha=0.0, stress=100.0)
    flowing = np.isfinite(sub.values[:, 0])
    keep = np.nonzero(flowing)[0][-1]
    vals = ds["eta_r"].values
    i, j, k = 0, 0, 2
    for m in np.nonzero(flowing)[0]:
        if m != keep:
            vals[i, j, m, k, :] = np.nan
            ds["status"].values[i, j, m, k, :] = "failed"
    jam, _ = fit_jamming(ds)
    p = jam.sel(delta=2.0, alpha=0.0)
    assert np.isnan(float(p["phi_jmu"])) and np.isnan(float(p["phi_jmu_err"]))
    assert int(p["phi_jmu_npoints"]) == 1
    assert "fewer than two flowing points (1)" in str(p["phi_jmu_note"].values)
    # the other branch and the other compositions are unaffected
    assert np.isfinite(float(p["phi_j0"]))
    assert np.isfinite(jam["phi_jmu"].values).sum() == len(DELTAS) * len(ALPHAS) - 1


def test_nothing_fittable_is_an_input_error():
    ds = empty_results(DELTAS, ALPHAS, PHIS, STRESSES, 1)
    with pytest.raises(InputError, match="nothing to fit"):
        fit_jamming(ds, source="empty.nc")


def test_dataset_lacking_eta_r_is_an_input_error():
    ds = synthetic(0).drop_vars("eta_r")
    with pytest.raises(InputError, match="lacks variables eta_r"):
        fit_jamming(ds, source="bad.nc")


def test_realization_mean_jammed_and_failed():
    ds = synthetic(4, noise=0.02, realizations=3)
    # one realization of one flowing point jams: the mean is inf (a jammed point); a failed one is skipped
    sel = dict(delta=0, alpha=2, stress=0)
    ds["eta_r"].values[0, 2, 0, 0, 1] = 1e9
    ds["status"].values[0, 2, 0, 0, 1] = "jammed"
    ds["eta_r"].values[0, 2, 1, 0, 2] = 123.0
    ds["status"].values[0, 2, 1, 0, 2] = "failed"
    mean, sem = realization_mean(ds)
    m = mean.isel(**sel).values
    assert np.isposinf(m[0])
    assert m[1] == pytest.approx(ds["eta_r"].values[0, 2, 1, 0, :2].mean())
    assert np.isfinite(sem.isel(**sel).values[1])


def test_output_schema_and_units():
    jam, _ = fit_jamming(synthetic(5))
    for name in list(jam.data_vars) + list(jam.coords):
        assert "units" in jam[name].attrs and "long_name" in jam[name].attrs, name
    assert jam.attrs["schema"] == "susp-jamming-1"


def test_partly_frictional_low_branch_is_flagged():
    """A low-stress branch with many frictional contacts does not stand for stress -> 0: the fit
    is kept but its note says so; the mean frictional fraction of the points used is stored."""
    ds = synthetic(3, noise=1e-12)
    ff = np.zeros(ds["eta_r"].shape)
    ia = list(ds["alpha"].values).index(0.0)
    ff[:, ia, :, 0, :] = 0.2          # alpha 0 at the lowest stress: 20 % frictional
    ff[:, :, :, -1, :] = 0.97         # the frictional branch
    ds["frictional_fraction"].values[:] = np.where(np.isfinite(ds["eta_r"].values), ff, np.nan)
    jam, _ = fit_jamming(ds)
    for d in DELTAS:
        p0 = jam.sel(delta=d, alpha=0.0)
        assert "20 % of contacts frictional at stress 0.01" in str(p0["phi_j0_note"].values)
        assert np.isfinite(float(p0["phi_j0"]))
        assert float(p0["phi_j0_frictional_fraction"]) == pytest.approx(0.2)
        p = jam.sel(delta=d, alpha=0.5)
        assert str(p["phi_j0_note"].values) == "ok" and float(p["phi_j0_frictional_fraction"]) == 0.0
        assert str(p["phi_jmu_note"].values) == "ok"  # a frictional high branch is what it should be
        assert float(p["phi_jmu_frictional_fraction"]) == pytest.approx(0.97)


def test_fit_uses_the_exact_limits_by_default_and_says_so():
    """A results file with stress 0 and inf fits phi_J^0 on stress 0 and
    phi_J^mu on stress inf, and jamming.nc records that these are the exact
    limits; a file with only finite stresses says they stand in for them."""
    import math

    from susp_cli.model.fit import fit_jamming
    from susp_cli.schema import empty_results

    phi = [0.45, 0.5, 0.55]
    ds = empty_results([2.0], [0.5], phi, [0.0, 10.0, math.inf], 1)
    p = np.asarray(phi)
    for s, pj in ((0.0, 0.66), (10.0, 0.62), (math.inf, 0.60)):
        ds["eta_r"].loc[dict(stress=s)] = ((1 - p / pj) ** -2)[None, None, :, None]
        ds["eta_r_sem"].loc[dict(stress=s)] = 0.01 * ((1 - p / pj) ** -2)[None, None, :, None]
    ds["status"][:] = "ok"
    jam, _ = fit_jamming(ds)
    assert float(jam["phi_j0"].squeeze()) == pytest.approx(0.66, rel=1e-6)
    assert float(jam["phi_jmu"].squeeze()) == pytest.approx(0.60, rel=1e-6)
    assert jam.attrs["low_stress"] == 0.0 and math.isinf(jam.attrs["high_stress"])
    assert jam.attrs["low_branch"].startswith("exact frictionless limit")
    assert jam.attrs["high_branch"].startswith("exact frictional limit")
    finite, _ = fit_jamming(ds.sel(stress=[10.0]))
    assert "standing in for" in finite.attrs["low_branch"]


def test_a_file_of_one_exact_limit_fits_only_its_own_branch(tmp_path, capsys):
    """A campaign run only at stress 0 (or only at inf) has no frictional (frictionless)
    branch: that branch is NaN, with the reason in its note, in jamming.nc's attributes
    and in `susp fit`'s caption, not the other limit's phi_J written twice; naming that
    stress for the other branch is refused (exit 2, one line naming the option)."""
    import math

    from cli_helpers import run

    phi = [0.45, 0.5, 0.55]
    ds = empty_results([2.0], [0.5], phi, [0.0, math.inf], 1)
    p = np.asarray(phi)
    for s, pj in ((0.0, 0.66), (math.inf, 0.60)):
        ds["eta_r"].loc[dict(stress=s)] = ((1 - p / pj) ** -2)[None, None, :, None]
        ds["eta_r_sem"].loc[dict(stress=s)] = 0.01 * ((1 - p / pj) ** -2)[None, None, :, None]
    ds["status"][:] = "ok"
    for only, fitted, pj, absent in ((0.0, "phi_j0", 0.66, "phi_jmu"), (math.inf, "phi_jmu", 0.60, "phi_j0")):
        jam, fits = fit_jamming(ds.sel(stress=[only]), source="one.nc")
        assert float(jam[fitted].squeeze()) == pytest.approx(pj, rel=1e-6)
        assert np.isnan(float(jam[absent].squeeze())) and int(jam[absent + "_npoints"].squeeze()) == 0
        assert str(jam[absent + "_note"].values.squeeze()).startswith("not fitted: one.nc has no stress")
        attr = "high_branch" if absent == "phi_jmu" else "low_branch"
        assert jam.attrs[attr].startswith("not fitted")
        assert np.isnan(fits[("mu" if absent == "phi_jmu" else "0", 2.0, 0.5)].phi_j)
    path = tmp_path / "results.nc"
    ds.sel(stress=[0.0]).to_netcdf(path)
    code, out, err = run(["fit", str(path)], capsys)
    assert code == 0, err
    assert "phi_J^mu not fitted" in " ".join(out.split())
    code, _, err = run(["fit", str(path), "--high-stress", "0"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--high-stress = 0" in err


def _limits_dataset(pure_at, realizations=2, seed=0):
    """eta_r = (1 - phi/phi_J)^-2 (1 + 5 % noise) at stress 0 and inf over delta 2, 3, 4 and
    alpha 0, 0.5, 1; the pure ends (phi_J 0.64 / 0.57) run only at the deltas in ``pure_at``
    (elsewhere status not_in_grid, as in a spec with a list of grids)."""
    import math

    from susp_cli.schema import NOT_IN_GRID

    rng = np.random.default_rng(seed)
    phi = np.array([0.50, 0.53, 0.55, 0.57, 0.60, 0.62])
    ds = empty_results([2.0, 3.0, 4.0], [0.0, 0.5, 1.0], phi, [0.0, math.inf], realizations)
    status = np.full(ds["status"].shape, NOT_IN_GRID, dtype=object)
    eta = np.full(ds["eta_r"].shape, np.nan)
    for i, d in enumerate(ds["delta"].values):
        for j, a in enumerate(ds["alpha"].values):
            if a in (0.0, 1.0) and d not in pure_at:
                continue
            for k, pj in enumerate((0.64, 0.57) if a in (0.0, 1.0) else (0.70, 0.63)):
                for r in range(realizations):
                    flows = phi < pj
                    with np.errstate(divide="ignore"):
                        clean = np.where(flows, (1 - phi / pj) ** -2, np.inf)
                    eta[i, j, :, k, r] = np.where(flows, clean * (1 + 0.05 * rng.standard_normal(phi.size)), np.inf)
                    status[i, j, :, k, r] = np.where(flows, "ok", "jammed")
    ds["eta_r"].values[:] = eta
    ds["eta_r_sem"].values[:] = 0.05 * np.abs(eta)
    ds["status"].values[:] = status
    return ds


def test_pure_ends_pool_over_deltas_at_the_exact_limits():
    """At stress 0 and inf alpha 0 and 1 are one suspension at every delta: run at
    delta 2 only, they give the same fitted phi_J at delta 3 and 4, equal to a fit to
    all their runs together, and a mixture is untouched by the pooling."""
    from susp_cli.model.fit import pooled_monodisperse

    ds = _limits_dataset(pure_at=(2.0,))
    jam, _ = fit_jamming(ds)
    for var, truth in (("phi_j0", 0.64), ("phi_jmu", 0.57)):
        vals = jam[var].sel(alpha=[0.0, 1.0]).values
        assert np.all(np.isfinite(vals)), var
        np.testing.assert_allclose(vals, vals[0, 0], rtol=0, atol=0)  # one fit for every delta and both ends
        assert vals[0, 0] == pytest.approx(truth, abs=0.01)
        assert "pooled" in jam.attrs[f"{var}_monodisperse"]
    # brute force: realization r has one seed, so alpha 0 and 1 at delta 2 are one packing
    # (copies: one sample, their mean with their mean own error); the pooled fit is the
    # fit to the 2 realizations' samples
    for k, (var, s) in enumerate((("phi_j0", 0.0), ("phi_jmu", np.inf))):
        eta = ds["eta_r"].sel(delta=2.0, alpha=[0.0, 1.0], stress=s).transpose("phi", "realization", "alpha")
        runs = eta.values.mean(axis=2)
        own_r = (0.05 * np.abs(eta.values)).mean(axis=2)
        jammed = np.isinf(runs).any(axis=1)
        mean = np.where(jammed, np.inf, runs.mean(axis=1))
        with np.errstate(invalid="ignore"):
            spread = runs.std(axis=1, ddof=1) / np.sqrt(2.0)
        own = np.sqrt((own_r ** 2).sum(axis=1)) / 2.0
        sem = np.where(jammed, np.nan, np.fmax(spread, own))
        assert float(jam[var].sel(delta=4.0, alpha=1.0)) == pytest.approx(fit_branch(ds["phi"].values, mean, sem).phi_j,
                                                                           rel=1e-12)
        pooled = pooled_monodisperse(ds, s)
        assert pooled[2] == 2
    # the mixture keeps its own fit, per delta
    own = fit_jamming(ds.sel(alpha=[0.5]))[0]
    np.testing.assert_array_equal(jam["phi_j0"].sel(alpha=0.5).values, own["phi_j0"].sel(alpha=0.5).values)


def test_pure_end_copies_of_one_packing_count_once():
    """A campaign's realization r has one seed at every (delta, alpha): at an exact limit
    its pure ends at every delta and at alpha 0 and 1, with the same N, start from one
    packing scaled and run one trajectory.  Pooled, such copies are one sample: run at
    three deltas (six copies per realization), the pooled mean and error bar are those
    of one copy per realization, not sqrt(6) times smaller; runs of another N are other
    packings and count as samples of their own."""
    from susp_cli.model.fit import pooled_monodisperse

    one = _limits_dataset(pure_at=(2.0,))
    ends = [0.0, 1.0]
    # every pure end an exact copy of (delta 2, alpha 0), realization by realization
    many = _limits_dataset(pure_at=(2.0, 3.0, 4.0))
    src = one.sel(delta=2.0, alpha=0.0)
    for var in ("eta_r", "eta_r_sem", "status"):
        for d in many["delta"].values:
            for a in ends:
                many[var].loc[dict(delta=d, alpha=a)] = src[var].values
    single = one.copy(deep=True)
    single["status"].loc[dict(alpha=1.0)] = "not_in_grid"
    for s in (0.0, np.inf):
        m_many, e_many, n_many = pooled_monodisperse(many, s)
        m_one, e_one, n_one = pooled_monodisperse(single, s)
        np.testing.assert_allclose(m_many, m_one, rtol=1e-12)
        np.testing.assert_allclose(e_many, e_one, rtol=1e-12)
        assert n_many == n_one == 2
    # N recorded, and different at delta 4: those runs are other packings
    many["n_particles"] = xr.full_like(many["eta_r"], 1000.0)
    many["n_particles"].loc[dict(delta=4.0)] = 2000.0
    assert pooled_monodisperse(many, 0.0)[2] == 4


def test_pure_ends_are_not_pooled_at_a_finite_stress():
    """At a finite stress sigma0 sets a scale that differs between the all-large and
    the all-small suspension, so there each (delta, alpha) keeps its own fit."""
    from susp_cli.model.fit import pooled_monodisperse

    ds = _limits_dataset(pure_at=(2.0, 3.0, 4.0))
    finite = ds.assign_coords(stress=[0.01, 1000.0])
    assert pooled_monodisperse(finite, 0.01) is None
    jam, _ = fit_jamming(finite)
    assert "phi_j0_monodisperse" not in jam.attrs
    assert float(jam["phi_j0"].sel(delta=2.0, alpha=1.0)) != float(jam["phi_j0"].sel(delta=3.0, alpha=1.0))


def _delta_method_err(a, b, cov):
    grad = np.array([-1.0 / b, a / b**2])
    return float(np.sqrt(grad @ cov @ grad))


def _line_fits(phi, eta, sem):
    """(a, b) and both covariances of eta^-1/2 = a + b phi from scipy's curve_fit: with the
    errors taken as absolute, and scaled by the reduced chi-square."""
    from scipy.optimize import curve_fit

    y, sy = eta**-0.5, 0.5 * eta**-1.5 * sem
    line = lambda x, a, b: a + b * x  # noqa: E731
    (a, b), absolute = curve_fit(line, phi, y, p0=(1.0, -1.0), sigma=sy, absolute_sigma=True)
    _, scaled = curve_fit(line, phi, y, p0=(1.0, -1.0), sigma=sy, absolute_sigma=False)
    chi2_red = float(np.sum(((y - a - b * phi) / sy) ** 2)) / (len(phi) - 2)
    return a, b, absolute, scaled, chi2_red


def test_a_misfit_beyond_the_errors_scales_the_error_by_the_reduced_chi_square():
    """Points that bend off the line eta_r^-1/2 = a + b phi by far more than their errors
    (here eta_r = (1 - phi/0.66)^-2.5, 0.5 % errors): phi_J's error is the one of scipy's
    curve_fit with the covariance scaled by the misfit, not the far smaller one its errors
    alone give, and the note says so.  On the law itself the error is the errors' own."""
    phi = np.array([0.50, 0.53, 0.56, 0.59, 0.62])
    eta = (1 - phi / 0.66) ** -2.5
    sem = 0.005 * eta
    bf = fit_branch(phi, eta, sem)
    a, b, absolute, scaled, chi2_red = _line_fits(phi, eta, sem)
    assert chi2_red > 10
    assert bf.phi_j == pytest.approx(-a / b, rel=1e-9)
    assert bf.chi2_red == pytest.approx(chi2_red, rel=1e-6)
    assert bf.err == pytest.approx(_delta_method_err(a, b, scaled), rel=1e-6)
    assert bf.err == pytest.approx(np.sqrt(chi2_red) * _delta_method_err(a, b, absolute), rel=1e-6)
    assert MISFIT_NOTE in bf.note and "points off the line beyond their errors" in bf.note
    # the law with its errors: nothing to scale, nothing to say
    on = (1 - phi / 0.66) ** -2.0
    bf_on = fit_branch(phi, on, 0.005 * on)
    a, b, absolute, _, chi2_on = _line_fits(phi, on, 0.005 * on)
    assert chi2_on < 1e-12 and bf_on.note == "ok"
    assert bf_on.err == pytest.approx(_delta_method_err(a, b, absolute), rel=1e-6)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 7), seed=st.integers(0, 10**6), noise=st.floats(0.001, 0.2))
def test_the_error_is_never_below_what_the_errors_alone_give(n, seed, noise):
    """Any weighted fit of three or more points: the error is the absolute-sigma one where the
    points scatter less than their errors (chi2/dof <= 1), and the misfit-scaled one
    otherwise: never smaller than either of the two that apply."""
    rng = np.random.default_rng(seed)
    phi = np.sort(rng.uniform(0.40, 0.62, n))
    if np.min(np.diff(phi)) < 1e-3:
        return
    clean = (1 - phi / 0.66) ** -2
    sem = noise * clean * rng.uniform(0.5, 2.0, n)
    eta = clean * (1 + noise * rng.standard_normal(n))
    if np.any(eta <= 0):
        return
    bf = fit_branch(phi, eta, sem)
    if not np.isfinite(bf.phi_j) or bf.phi_j <= phi.max():
        return
    a, b, absolute, scaled, chi2_red = _line_fits(phi, eta, sem)
    assert bf.chi2_red == pytest.approx(chi2_red, rel=1e-6)
    want = _delta_method_err(a, b, scaled if chi2_red > 1 else absolute)
    assert bf.err == pytest.approx(want, rel=1e-5)
    assert bf.err >= _delta_method_err(a, b, absolute) * (1 - 1e-6)


def test_the_reduced_chi_square_is_written_beside_each_fit():
    ds = synthetic(3, noise=0.03)
    jam, fits = fit_jamming(ds)
    for var, branch in (("phi_j0", "0"), ("phi_jmu", "mu")):
        assert jam[var + "_chi2_red"].attrs["units"] == "1"
        for d in DELTAS:
            for a in ALPHAS:
                got = float(jam[var + "_chi2_red"].sel(delta=d, alpha=a))
                assert got == pytest.approx(fits[(branch, d, a)].chi2_red, rel=1e-12)
                assert np.isfinite(got) and got > 0
    # two points: no degree of freedom left, NaN
    two = fit_branch(np.array([0.5, 0.55]), np.array([10.0, 20.0]), np.array([0.5, 1.0]))
    assert np.isfinite(two.phi_j) and np.isnan(two.chi2_red)
