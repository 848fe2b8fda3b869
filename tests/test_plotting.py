"""Figures over synthetic results / jamming datasets, and the snapshot picture.

The checks read the returned Figure's artists: the error bars must equal the
standard error over realizations computed here independently, every jammed
(selected) point must appear as one marker, missing points must be gaps.
"""

import math

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection
from matplotlib.container import ErrorbarContainer

from susp_cli.errors import InputError
from susp_cli.plotting.results import (JAMMED_GID, STRESS_LABEL, contact_contributions, eta_alpha,
                                       flow_curves, jamming_points, save,
                                       yu_standish_from_endpoints)
from susp_cli.plotting.snapshot import LARGE_COLOR, SMALL_COLOR, classify_large, plot_snapshot
from susp_cli.schema import empty_jamming, empty_results

ALPHA = [0.0, 0.25, 0.5, 1.0]
PHI = [0.55, 0.6]
STRESS = [1.0, 10.0, 100.0]


def make_results(n_real=3, seed=0):
    """delta 4; jammed: (alpha 0, phi 0.6) at every stress in every realization,
    (alpha 1, phi 0.6, stress 100) in one realization only; all missing:
    (alpha 0.5, phi 0.55, stress 1); one failed realization at
    (alpha 0.25, phi 0.55, stress 100)."""
    rng = np.random.default_rng(seed)
    ds = empty_results([4.0], ALPHA, PHI, STRESS, n_real)
    a = ds["alpha"].values[None, :, None, None, None]
    p = ds["phi"].values[None, None, :, None, None]
    s = ds["stress"].values[None, None, None, :, None]
    base = (1 - p / (0.7 - 0.1 * np.abs(a - 0.3))) ** -2 * (1 + 0.3 * np.log10(s))
    eta = base * (1 + 0.1 * rng.standard_normal(ds["eta_r"].shape))
    status = np.full(eta.shape, "ok", dtype=object)
    ia = {v: k for k, v in enumerate(ALPHA)}
    ip = {v: k for k, v in enumerate(PHI)}
    ist = {v: k for k, v in enumerate(STRESS)}
    status[0, ia[0.0], ip[0.6], :, :] = "jammed"
    status[0, ia[1.0], ip[0.6], ist[100.0], 0] = "jammed"
    status[0, ia[0.5], ip[0.55], ist[1.0], :] = "missing"
    status[0, ia[0.25], ip[0.55], ist[100.0], min(1, n_real - 1)] = "failed"
    eta = np.where(status == "jammed", np.inf, np.where(status == "ok", eta, np.nan))
    ds["eta_r"][:] = eta
    ds["status"][:] = status
    ds["eta_r_sem"][:] = 0.03 * eta
    w = {"LL": (1 - a) ** 2, "LS": 2 * a * (1 - a), "SS": a ** 2}
    frac = 0.6 + 0.1 * rng.random(eta.shape)
    for pair, wt in w.items():
        with np.errstate(invalid="ignore"):  # jammed: inf * 0 for an absent pair class
            ds[f"eta_r_contact_{pair}"][:] = np.where(status == "jammed", np.inf, eta * frac * wt)
    ds["eta_r_contact"][:] = ds["eta_r_contact_LL"] + ds["eta_r_contact_LS"] + ds["eta_r_contact_SS"]
    return ds


def sem_reference(ds, var="eta_r", over=None):
    """mean and error bar over realizations of the flowing ones, by plain numpy: the larger of
    the spread's s.e.m. and the runs' own errors pooled (sqrt(sum sem^2) / n)."""
    def sem_of(name):
        key = "eta_r_sem" if name == "eta_r" else f"{name}_sem"
        return ds[key].values if key in ds else np.full(ds[name].shape, np.nan)

    with np.errstate(invalid="ignore"):  # jammed: inf / inf
        if over is None:
            v, own = ds[var].values, sem_of(var)
        else:
            v = ds[var].values / ds[over].values
            own = np.abs(v) * np.sqrt(np.nan_to_num(sem_of(var) / ds[var].values) ** 2
                                      + np.nan_to_num(sem_of(over) / ds[over].values) ** 2)
    ok = (ds["status"].values == "ok") & np.isfinite(v)
    out_m, out_e = [], []
    for row, e, okr in zip(v.reshape(-1, v.shape[-1]), own.reshape(-1, own.shape[-1]), ok.reshape(-1, ok.shape[-1])):
        x, ex = row[okr], e[okr]
        out_m.append(x.mean() if len(x) else np.nan)
        pooled = np.sqrt(np.nansum(ex ** 2)) / len(x) if len(x) else np.nan
        out_e.append(max(x.std(ddof=1) / np.sqrt(len(x)), pooled) if len(x) > 1 else np.nan)
    return np.array(out_m).reshape(v.shape[:-1]), np.array(out_e).reshape(v.shape[:-1])


def errorbars(ax):
    """{label: (x, y, yerr)} of every error-bar series on ax (yerr NaN at gaps)."""
    out = {}
    for c in ax.containers:
        if not isinstance(c, ErrorbarContainer):
            continue
        x, y = (np.asarray(v, dtype=float) for v in c.lines[0].get_data())
        segs = c.lines[2][0].get_segments()
        # one vertical segment per point; an empty one where the point is NaN
        yerr = np.array([(sg[1, 1] - sg[0, 1]) / 2 if np.size(sg) == 4 else np.nan for sg in segs])
        out[c.get_label()] = (x, y, yerr)
    return out


def jammed_x(ax):
    xs = [np.asarray(line.get_xdata(), dtype=float) for line in ax.lines if line.get_gid() == JAMMED_GID]
    return np.sort(np.concatenate(xs)) if xs else np.array([])


def test_flow_curves_errorbars_are_realization_sem_and_jammed_are_marked():
    ds = make_results()
    fig = flow_curves(ds, delta=4, phi=0.6, per="alpha")
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_xlabel() == STRESS_LABEL and "sigma_0 = F_0/6" in STRESS_LABEL

    sub = ds.sel(delta=4.0, phi=0.6)
    mean_ref, err_ref = sem_reference(sub.transpose("alpha", "stress", "realization"))
    bars = errorbars(ax)
    jammed = (sub["status"] == "jammed").any("realization").transpose("alpha", "stress").values
    for k, a in enumerate(ALPHA):
        label = f"$\\alpha = {a:g}$"
        if jammed[k].all():
            assert label not in bars  # nothing finite to draw: only markers
            continue
        x, y, yerr = bars[label]
        np.testing.assert_array_equal(x, STRESS)
        np.testing.assert_allclose(y, np.where(jammed[k], np.nan, mean_ref[k]), rtol=1e-12)
        np.testing.assert_allclose(yerr[~jammed[k]], err_ref[k][~jammed[k]], rtol=1e-12)
    # one marker per jammed (alpha, stress): 3 for alpha 0, 1 for alpha 1 (one of three realizations)
    assert int(jammed.sum()) == 4
    assert len(jammed_x(ax)) == 4
    np.testing.assert_array_equal(jammed_x(ax), sorted([1.0, 10.0, 100.0, 100.0]))
    # two series jammed at stress 100: stacked, both visible
    ys = [y for ln in ax.lines if ln.get_gid() == JAMMED_GID
          for x, y in zip(ln.get_xdata(), ln.get_ydata()) if x == 100.0]
    assert len(set(ys)) == 2
    assert "jammed" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_the_legend_lists_the_series_in_their_order_also_when_one_only_jammed():
    # alpha 0.5 at phi 0.6 jammed at every stress too: its entry is a plain line, which
    # matplotlib would list before the error-bar series; the legend keeps alpha 0, 0.25, 0.5, 1
    ds = make_results()
    at = dict(delta=4.0, alpha=0.5, phi=0.6)
    ds["status"].loc[at] = "jammed"
    ds["eta_r"].loc[at] = np.inf
    ax = flow_curves(ds, delta=4, phi=0.6, per="alpha").axes[0]
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    series = [t for t in texts if t.startswith("$\\alpha")]
    assert series == [f"$\\alpha = {a:g}$" for a in ALPHA]


def test_missing_and_failed_points():
    ds = make_results()
    ax = flow_curves(ds, delta=4, phi=0.55, per="alpha").axes[0]
    bars = errorbars(ax)
    # all realizations missing at (alpha 0.5, stress 1): a gap, no marker
    x, y, _ = bars["$\\alpha = 0.5$"]
    assert np.isnan(y[0]) and np.isfinite(y[1:]).all()
    assert len(jammed_x(ax)) == 0
    # one failed realization of three at (alpha 0.25, stress 100): the other two make the point
    x, y, yerr = bars["$\\alpha = 0.25$"]
    vals = ds["eta_r"].sel(delta=4, phi=0.55, alpha=0.25, stress=100).values
    kept = vals[ds["status"].sel(delta=4, phi=0.55, alpha=0.25, stress=100).values == "ok"]
    assert len(kept) == 2
    assert y[-1] == pytest.approx(kept.mean())
    assert yerr[-1] == pytest.approx(kept.std(ddof=1) / np.sqrt(2))


def test_single_realization_falls_back_to_the_job_error():
    ds = make_results(n_real=1)
    ax = flow_curves(ds, delta=4, alpha=0.25, per="phi").axes[0]
    x, y, yerr = errorbars(ax)["$\\phi = 0.6$"]
    ref = ds.sel(delta=4, alpha=0.25, phi=0.6).isel(realization=0)
    np.testing.assert_allclose(y, ref["eta_r"].values)
    np.testing.assert_allclose(yerr, ref["eta_r_sem"].values)


def test_flow_curves_per_delta_at_fixed_alpha_and_phi():
    """Fig. 2c: one line per delta at fixed (alpha, phi), each the realization
    statistics of that delta's points."""
    import xarray as xr

    a, b = make_results(seed=1), make_results(seed=2)
    ds = xr.concat([a, b.assign_coords(delta=[2.0])], dim="delta").sortby("delta")
    ax = flow_curves(ds, alpha=0.25, phi=0.55, per="delta").axes[0]
    bars = errorbars(ax)
    assert set(bars) == {"$\\Delta = 2$", "$\\Delta = 4$"}
    for d, src in ((2.0, b), (4.0, a)):
        sub = src.sel(delta=4.0, alpha=0.25, phi=0.55)
        mean_ref, err_ref = sem_reference(sub.expand_dims(alpha=[0.25]).transpose("alpha", "stress", "realization"))
        x, y, yerr = bars[f"$\\Delta = {d:g}$"]
        np.testing.assert_array_equal(x, STRESS)
        np.testing.assert_allclose(y, mean_ref[0], rtol=1e-12)
        np.testing.assert_allclose(yerr, err_ref[0], rtol=1e-12)
    with pytest.raises(InputError, match="--per = stress"):
        flow_curves(ds, alpha=0.25, phi=0.55, per="stress")


def test_a_curve_joins_its_jobs_across_points_no_grid_runs_and_keeps_real_gaps():
    """A spec with a list of grids gives each alpha its own phi: results.nc spans
    the union, and a curve over phi is drawn through its own jobs only (no
    breaks at another alpha's phi), while a job that is missing stays a gap."""
    from susp_cli.plotting.results import eta_phi
    from susp_cli.schema import NOT_IN_GRID

    phis = [0.50, 0.52, 0.54, 0.56, 0.58, 0.60]
    ds = empty_results([4.0], [0.25, 0.5], phis, [10.0], 2)
    eta = np.empty(ds["eta_r"].shape)
    eta[...] = (1 - np.asarray(phis)[None, None, :, None, None] / 0.7) ** -2
    status = np.full(eta.shape, "ok", dtype=object)
    status[:, 0, 1::2] = NOT_IN_GRID    # alpha 0.25 runs phi 0.50, 0.54, 0.58
    status[:, 1, 0::2] = NOT_IN_GRID    # alpha 0.5 runs phi 0.52, 0.56, 0.60
    status[:, 1, 3] = "missing"         # ... and its phi 0.56 has not run
    ds["eta_r"][:] = np.where(status == "ok", eta, np.nan)
    ds["eta_r_sem"][:] = 0.01 * ds["eta_r"]
    ds["status"][:] = status
    bars = errorbars(eta_phi(ds, delta=4, stress=10.0).axes[0])
    x, y, _ = bars["$\\alpha = 0.25$"]
    np.testing.assert_allclose(x, [0.50, 0.54, 0.58])
    assert np.isfinite(y).all()             # one unbroken line
    x, y, _ = bars["$\\alpha = 0.5$"]
    np.testing.assert_allclose(x, [0.52, 0.56, 0.60])
    assert np.isnan(y[1]) and np.isfinite(y[[0, 2]]).all()   # the missing job is a gap


def test_eta_alpha_per_phi_and_per_stress():
    ds = make_results()
    ax = eta_alpha(ds, delta=4, stress=100, per="phi").axes[0]
    assert ax.get_yscale() == "log" and ax.get_xscale() == "linear"
    # jammed at stress 100: (alpha 0, phi 0.6) and (alpha 1, phi 0.6)
    np.testing.assert_array_equal(jammed_x(ax), [0.0, 1.0])
    sub = ds.sel(delta=4.0, stress=100.0).transpose("phi", "alpha", "realization")
    mean_ref, err_ref = sem_reference(sub)
    x, y, yerr = errorbars(ax)["$\\phi = 0.55$"]
    np.testing.assert_array_equal(x, ALPHA)
    np.testing.assert_allclose(y, mean_ref[0])
    np.testing.assert_allclose(yerr, err_ref[0])

    ax = eta_alpha(ds, delta=4, phi=0.6, per="stress").axes[0]
    # alpha 0 jammed at all three stresses, alpha 1 at stress 100
    np.testing.assert_array_equal(jammed_x(ax), [0.0, 0.0, 0.0, 1.0])
    assert set(errorbars(ax)) == {f"$\\sigma/\\sigma_0 = {s:g}$" for s in STRESS}


def test_contact_shares_are_realization_means_of_the_ratios():
    ds = make_results()
    ax = contact_contributions(ds, delta=4, phi=0.6, stress=100).axes[0]
    sub = ds.sel(delta=4.0, phi=0.6, stress=100.0).transpose("alpha", "realization")
    bars = errorbars(ax)
    total = np.zeros(len(ALPHA))
    for pair in ("LL", "LS", "SS"):
        mean_ref, err_ref = sem_reference(sub, f"eta_r_contact_{pair}", over="eta_r")
        x, y, yerr = bars[f"$\\eta_r^{{\\rm {pair}}}/\\eta_r$"]
        flowing = np.isfinite(y)
        np.testing.assert_array_equal(flowing, [False, True, True, False])  # alpha 0 and 1 jammed here
        np.testing.assert_allclose(y[flowing], mean_ref[flowing])
        np.testing.assert_allclose(yerr[flowing], err_ref[flowing])
        total += np.nan_to_num(y)
    # the pair shares add up to the all-contacts share
    _, y_all, _ = bars["all contacts"]
    np.testing.assert_allclose(total[1:3], y_all[1:3], rtol=1e-12)
    # LS vanishes without one of the species: (alpha 0.25, 0.5) finite here; at phi 0.55 alpha 0, 1 flow
    ax55 = contact_contributions(ds, delta=4, phi=0.55, stress=10).axes[0]
    _, y_ls, _ = errorbars(ax55)["$\\eta_r^{\\rm LS}/\\eta_r$"]
    assert y_ls[0] == 0 and y_ls[-1] == 0 and (y_ls[1:3] > 0).all()
    # the jammed flag is eta_r's: one marker per jammed alpha, not one per pair
    np.testing.assert_array_equal(jammed_x(ax), [0.0, 1.0])
    assert ax.get_ylim()[0] == 0


def make_jamming():
    jam = empty_jamming([2.0, 4.0], [0.0, 0.25, 0.5, 0.75, 1.0])
    a = jam["alpha"].values
    for k, d in enumerate(jam["delta"].values):
        jam["phi_j0"][k] = 0.64 + 0.02 * d * a * (1 - a)
        jam["phi_jmu"][k] = 0.58 + 0.015 * d * a * (1 - a)
        jam["phi_j0_err"][k] = 0.002 * (1 + a)
        jam["phi_jmu_err"][k] = 0.004
    jam["phi_jmu"][1, 2] = np.nan  # a failed fit
    return jam


def test_jamming_points_errorbars_gaps_and_model_curves():
    jam = make_jamming()
    calls = []

    def ys(delta, alpha):
        calls.append(delta)
        return 0.6 + 0.01 * delta + 0 * alpha, 0.55 + 0.01 * delta + 0 * alpha

    fig = jamming_points(jam, ys=ys)
    ax0, ax1 = fig.axes
    assert sorted(calls) == [2.0, 4.0]
    b0, b1 = errorbars(ax0), errorbars(ax1)
    x, y, yerr = b0["$\\Delta = 4$"]
    np.testing.assert_allclose(y, jam["phi_j0"].sel(delta=4).values)
    np.testing.assert_allclose(yerr, jam["phi_j0_err"].sel(delta=4).values)
    x, y, yerr = b1["$\\Delta = 4$"]
    np.testing.assert_array_equal(x, [0.0, 0.25, 0.75, 1.0])  # the failed fit is left out
    models = [ln for ln in ax1.lines if ln.get_gid() == "model"]
    assert len(models) == 2
    assert {round(float(ln.get_ydata()[0]), 12) for ln in models} == {0.57, 0.59}
    assert all(ln.get_linestyle() == "--" for ln in models)


def test_jamming_points_draw_pooled_pure_ends_once_and_join_only_fitted_mixtures():
    """At an exact limit `susp fit` pools the pure ends over every delta (attribute
    phi_j*_monodisperse): the figure draws that one fit once, a delta with no mixture
    fitted gets no line of its own (two ends joined straight would read as a measured
    phi_J(alpha)) but still its legend entry, and a panel whose model took its pure
    values from elsewhere says so."""
    from susp_cli.plotting.results import POOLED_GID

    jam = make_jamming()
    a = jam["alpha"].values
    for var in ("phi_j0", "phi_jmu"):
        for d in (2.0, 4.0):
            jam[var].loc[dict(delta=d, alpha=0.0)] = jam[var].loc[dict(delta=d, alpha=1.0)] = 0.65
    jam.attrs["phi_j0_monodisperse"] = "pooled"
    jam["phi_j0"].loc[dict(delta=2.0)] = np.where((a > 0) & (a < 1), np.nan, 0.65)  # delta 2: ends only
    jam["phi_jmu"].loc[dict(alpha=[0.0, 1.0])] = np.nan  # no pure end on the frictional branch

    def ys(delta, alpha):
        return 0.65 + 0 * alpha, 0.58 + 0 * alpha

    fig = jamming_points(jam, ys=ys)
    ax0, ax1 = fig.axes
    b0 = errorbars(ax0)
    assert "$\\Delta = 2$" not in b0  # nothing of delta 2's own on the frictionless panel
    x, _, _ = b0["$\\Delta = 4$"]
    np.testing.assert_array_equal(x, a)  # delta 4's line runs through its mixtures to the ends
    pooled = [c for c in ax0.containers if isinstance(c, ErrorbarContainer) and c.lines[0].get_gid() == POOLED_GID]
    assert len(pooled) == 1
    np.testing.assert_array_equal(pooled[0].lines[0].get_xdata(), [0.0, 1.0])
    assert not [c for c in ax1.containers if isinstance(c, ErrorbarContainer) and c.lines[0].get_gid() == POOLED_GID]
    # the legend names both deltas, the pooled ends, and which panel's model has unfitted ends
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "$\\Delta = 2$" in labels and "$\\Delta = 4$" in labels
    assert any("pooled" in lab for lab in labels)
    assert [lab for lab in labels if "not fitted" in lab] == ["(b) model's pure ends: $\\phi_J^\\mu$ = 0.58, not fitted"]
    # delta 2 on the frictional panel has mixtures: its line is drawn there
    assert errorbars(ax1)["$\\Delta = 2$"][0].size == 3
    # per-delta pure ends (a finite-stress branch, nothing pooled) with no mixture: markers, no line
    own = make_jamming()
    own["phi_j0"].loc[dict(delta=2.0, alpha=[0.25, 0.5, 0.75])] = np.nan
    line = {c.get_label(): c.lines[0] for c in jamming_points(own, ys=ys).axes[0].containers
            if isinstance(c, ErrorbarContainer)}
    assert line["$\\Delta = 2$"].get_linestyle() == "None" and line["$\\Delta = 4$"].get_linestyle() == "-"


def test_default_yu_standish_uses_the_fitted_pure_values():
    jam = make_jamming()
    ys = yu_standish_from_endpoints(jam)
    alpha = np.array([0.0, 0.3, 1.0])
    j0, jmu = ys(4.0, alpha)
    assert j0[0] == pytest.approx(jam["phi_j0"].sel(delta=4, alpha=0).item())
    assert j0[-1] == pytest.approx(jam["phi_j0"].sel(delta=4, alpha=1).item())
    assert jmu[0] == pytest.approx(jam["phi_jmu"].sel(delta=4, alpha=0).item())
    assert j0[1] > max(j0[0], j0[-1])  # the mixture packs denser
    ax0 = jamming_points(jam, delta=4).axes[0]
    models = [ln for ln in ax0.lines if ln.get_gid() == "model"]
    assert len(models) == 1
    assert float(models[0].get_ydata()[0]) == pytest.approx(jam["phi_j0"].sel(delta=4, alpha=0).item())


def test_jamming_with_results_overlays_the_sampled_points():
    jam = make_jamming()
    ds = make_results()
    fig = jamming_points(jam, results=ds, delta=4)
    ax0, ax1 = fig.axes

    def count(ax, gid):
        return sum(len(ln.get_xdata()) for ln in ax.lines if ln.get_gid() == gid)

    # lowest stress (1): jammed only (alpha 0, phi 0.6); highest (100): also (alpha 1, phi 0.6)
    assert count(ax0, "sampled-jammed") == 1 and count(ax1, "sampled-jammed") == 2
    # (alpha 0.5, phi 0.55) is missing at stress 1: neither flowing nor jammed
    assert count(ax0, "sampled-flowing") == len(ALPHA) * len(PHI) - 1 - 1


@pytest.mark.parametrize("call, match", [
    (lambda ds: flow_curves(ds, delta=4, phi=0.57), r"--phi = 0.57: not in the dataset \(available: 0.55, 0.6\)"),
    (lambda ds: flow_curves(ds, delta=4), r"--phi: required .*available: 0.55, 0.6"),
    (lambda ds: flow_curves(ds, delta=3, phi=0.6), r"--delta = 3: .*available: 4\)"),
    (lambda ds: flow_curves(ds, phi=0.6, per="stress"), r"--per = stress: must be alpha, phi or delta"),
    (lambda ds: eta_alpha(ds, phi=0.6, stress=5), r"--stress = 5: .*available: 1, 10, 100"),
    (lambda ds: contact_contributions(ds, phi=0.6), r"--stress: required"),
    (lambda ds: contact_contributions(ds.drop_vars("eta_r_contact_LS"), phi=0.6, stress=1),
     "eta_r_contact_LS"),
])
def test_selection_errors_name_the_option_and_the_values(call, match):
    with pytest.raises(InputError, match=match):
        call(make_results())


def test_all_missing_selection_is_an_error():
    ds = make_results()
    ds["status"][:] = "missing"
    ds["eta_r"][:] = np.nan
    with pytest.raises(InputError, match="no finished state points"):
        flow_curves(ds, phi=0.6)


def test_save_writes_a_png_and_refuses_unknown_formats(tmp_path):
    import matplotlib.image as mpimg

    fig = flow_curves(make_results(), phi=0.6)
    out = tmp_path / "fc.png"
    save(fig, out)
    img = mpimg.imread(out)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300
    with pytest.raises(InputError, match="unknown image format 'xyz'"):
        save(fig, tmp_path / "fc.xyz")
    with pytest.raises(InputError, match="does not exist"):
        save(fig, tmp_path / "nope" / "fc.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fc.png"]  # no temporary left behind


# ---------------------------------------------------------------------------
# snapshot
# ---------------------------------------------------------------------------


def _discs(fig):
    (coll,) = [c for c in fig.axes[0].collections if isinstance(c, EllipseCollection)]
    return coll, coll.get_offsets(), np.asarray(coll.get_widths()) / 2  # radii in data units


def test_snapshot_discs_have_true_size_and_species_colours(tmp_path):
    L = 20.0
    pos = np.array([[10.0, 10.0, 10.0], [5.0, 5.0, 10.0], [15.0, 15.0, 3.0]])
    radius = np.array([4.0, 1.0, 1.0])
    fig = plot_snapshot(pos, radius, L, tmp_path / "s.png", title="t", shade=False)
    assert (tmp_path / "s.png").stat().st_size > 0
    coll, offsets, r = _discs(fig)
    assert len(offsets) == 3
    # EllipseCollection keeps widths in data units (units="xy"): true radii
    np.testing.assert_allclose(sorted(r), [1.0, 1.0, 4.0])
    faces = coll.get_facecolors()
    from matplotlib.colors import to_rgba

    big = np.argmax(r)
    np.testing.assert_allclose(faces[big], to_rgba(LARGE_COLOR))
    assert all(np.allclose(faces[k], to_rgba(SMALL_COLOR)) for k in range(3) if k != big)
    # depth order: the particle at z = 3 (farthest from a viewer on +z) is drawn first
    np.testing.assert_allclose(offsets[0], [15.0, 15.0])
    assert fig.axes[0].get_aspect() == 1.0

    # depth shading: the nearest disc keeps its colour, farther ones are blended toward white
    faces = _discs(plot_snapshot(pos, radius, L))[0].get_facecolors()
    small = to_rgba(SMALL_COLOR)
    np.testing.assert_allclose(faces[-1], small)            # z = 10, nearest small one, drawn last
    np.testing.assert_allclose(faces[0][:3], np.array(small[:3]) + 0.4 * (1 - np.array(small[:3])))


def test_snapshot_periodic_and_lees_edwards_images():
    L, off = 20.0, 3.0
    # near the left edge: one x image; near the bottom edge: an image above, shifted by +offset
    pos = np.array([[0.5, 10.0, 10.0], [8.0, 0.5, 10.0]])
    fig = plot_snapshot(pos, np.array([1.0, 1.0]), L, le_offset=off)
    _, offsets, _ = _discs(fig)
    got = {tuple(np.round(o, 9)) for o in offsets}
    assert got == {(0.5, 10.0), (20.5, 10.0), (8.0, 0.5), (11.0, 20.5)}
    # a particle above the box (y = L + 1) is the image of one at y = 1, x - offset
    fig = plot_snapshot(np.array([[12.0, 21.0, 5.0]]), np.array([1.0]), L, le_offset=off)
    _, offsets, _ = _discs(fig)
    assert (9.0, 1.0) in {tuple(np.round(o, 9)) for o in offsets}


def test_snapshot_slab_shows_the_part_of_each_sphere_inside_it():
    L = 30.0
    z0 = 15.0
    pos = np.array([[5.0, 5.0, z0 + 1.0],    # centre inside the slab: full disc
                    [15.0, 15.0, z0 + 2.5],  # 0.5 outside the face: sqrt(1 - 0.25)
                    [25.0, 25.0, z0 + 3.5],  # does not reach the slab
                    [10.0, 20.0, z0 - 5.0]])  # large, 3 outside the face: sqrt(16 - 9)
    radius = np.array([1.0, 1.0, 1.0, 4.0])
    fig = plot_snapshot(pos, radius, L, slab=4.0)
    _, offsets, r = _discs(fig)
    got = {tuple(np.round(o, 9)): rr for o, rr in zip(offsets, r)}
    assert set(got) == {(5.0, 5.0), (15.0, 15.0), (10.0, 20.0)}
    assert got[(5.0, 5.0)] == pytest.approx(1.0)
    assert got[(15.0, 15.0)] == pytest.approx(np.sqrt(0.75))
    assert got[(10.0, 20.0)] == pytest.approx(np.sqrt(7.0))
    # slab = 0 is the plane section: radius sqrt(a^2 - dz^2)
    _, _, r0 = _discs(plot_snapshot(pos[:1], radius[:1], L, slab=0.0))
    assert len(r0) == 0  # a sphere that only touches the plane leaves no disc
    _, _, r1 = _discs(plot_snapshot(np.array([[5.0, 5.0, z0 + 0.6]]), radius[:1], L, slab=0.0))
    assert r1[0] == pytest.approx(0.8)


def test_classify_large_and_snapshot_input_errors():
    np.testing.assert_array_equal(classify_large(np.array([1.0, 4.0, 1.0])), [False, True, False])
    assert not classify_large(np.ones(3)).any()          # alpha = 1: radius a_S
    assert classify_large(np.full(3, 4.0)).all()         # alpha = 0: only large ones
    np.testing.assert_array_equal(classify_large(np.ones(2), species=[1, 0]), [True, False])
    with pytest.raises(InputError, match="pos"):
        plot_snapshot(np.zeros((2, 2)), np.ones(2), 10.0)
    with pytest.raises(InputError, match="slab"):
        plot_snapshot(np.zeros((2, 3)), np.ones(2), 10.0, slab=-1.0)
    with pytest.raises(InputError, match="L = "):
        plot_snapshot(np.zeros((2, 3)), np.ones(2), 0.0)


def test_error_bar_legend_says_how_many_runs_are_behind_the_points():
    def legend_texts(fig):
        return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]

    ds = make_results(n_real=3)
    # phi 0.55, stress 100 has one failed realization at alpha 0.25: 2 or 3 runs per point
    mixed = " ".join(legend_texts(eta_alpha(ds, delta=4, phi=0.55, per="stress")))
    assert "2-3" in mixed and "realizations" in mixed
    full = " ".join(legend_texts(eta_alpha(ds, delta=4, stress=10.0, per="phi")))
    assert "3 realizations" in full
    ds1 = make_results(n_real=3)
    ds1["status"][..., 1:] = "missing"
    one = " ".join(legend_texts(flow_curves(ds1, delta=4, phi=0.55)))
    assert "1 run" in one and "realizations" not in one


def test_flow_curve_draws_the_exact_limits_as_plateaus_at_the_axis_ends():
    """stress 0 and inf are not placed on the log axis: each series gets a
    horizontal plateau at eta_r(0) left of the finite stresses and at
    eta_r(inf) right of them, ticks labelled 0 and inf, and the finite curve
    itself has only the finite stresses."""
    import math

    from susp_cli.plotting.results import _limit_positions

    stress = [0.0, 1.0, 10.0, math.inf]
    ds = empty_results([4.0], [0.25, 0.75], [0.55], stress, 2)
    eta = np.array([5.0, 6.0, 20.0, 30.0])[None, None, None, :, None] * np.array([1.0, 1.5])[None, :, None, None, None]
    ds["eta_r"][:] = np.broadcast_to(eta, ds["eta_r"].shape)
    ds["eta_r_sem"][:] = 0.1
    ds["status"][:] = "ok"
    fig = flow_curves(ds, delta=4.0, phi=0.55)
    ax = fig.axes[0]
    pos = _limit_positions(np.asarray(stress))
    assert pos[0.0] < 1.0 and pos[math.inf] > 10.0
    conts = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    curves = [c for c in conts if len(c.lines[0].get_xdata()) > 1]
    assert all(np.all(np.isfinite(c.lines[0].get_xdata())) and set(c.lines[0].get_xdata()) == {1.0, 10.0}
               for c in curves)
    plateaus = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1]]
    found = {(round(float(np.sqrt(np.prod(ln.get_xdata()))), 9), float(ln.get_ydata()[0])) for ln in plateaus}
    for k, a in enumerate([1.0, 1.5]):
        assert (round(pos[0.0], 9), 5.0 * a) in found
        assert (round(pos[math.inf], 9), 30.0 * a) in found
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert "$0$" in labels and r"$\infty$" in labels


@pytest.mark.parametrize("stress", [[1.0, 10.0, 100.0], [0.0, math.inf], [0.0, 1.0, math.inf]],
                         ids=["finite", "limits", "both"])
def test_a_flow_curve_where_every_point_jammed_is_drawn_not_a_traceback(stress):
    """A phi where every run jammed (the pure ends at phi 0.6 of configs/claim5.yaml) has only
    jammed markers: the log axis had no data range and kept the linear default (-0.055, 0.055),
    and the head-room for the markers took a power of a negative number ("Axis limits cannot be
    NaN or Inf", a traceback).  Now the figure is drawn, the markers on a finite log axis."""
    ds = empty_results([4.0], [0.0, 0.5, 1.0], [0.6], stress, 2)
    ds["eta_r"][:] = math.inf
    ds["status"][:] = "jammed"
    ax = flow_curves(ds, delta=4.0, phi=0.6).axes[0]
    lo, hi = ax.get_ylim()
    assert ax.get_yscale() == "log" and 0 < lo < hi < math.inf
    assert len(jammed_x(ax)) == 3 * len(stress)
