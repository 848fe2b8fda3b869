"""susp_cli.analysis: the realization statistic (against a brute-force computation, and the
same numbers in show, plot and fit) and thickening_onset on curves whose onset is known."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import statistics

import xarray as xr

from susp_cli.analysis import realization_stats, thickening_onset


@settings(max_examples=60, deadline=None)
@given(lo=st.floats(1.0, 100.0), ratio=st.floats(1.5, 100.0), log_onset=st.floats(-0.8, 1.8))
def test_sigmoid_onset_recovered(lo, ratio, log_onset):
    """A sigmoid in log stress, symmetric about its onset: the log-midpoint is the onset,
    found to within the interpolation error of a fine grid."""
    stress = np.logspace(-2, 3, 51)
    x = np.log10(stress) - log_onset
    eta = lo * ratio ** (1.0 / (1.0 + np.exp(-4.0 * x)))
    # the curve's own end values are not quite the plateaus: the midpoint of the ends shifts
    # the crossing a little; compare with the exact crossing of that midpoint
    mid = 0.5 * (np.log10(eta[0]) + np.log10(eta[-1]))
    frac = (mid - math.log10(lo)) / math.log10(ratio)
    exact = log_onset + math.log(frac / (1.0 - frac)) / 4.0
    assert math.log10(thickening_onset(stress, eta)) == pytest.approx(exact, abs=0.02)


def test_onset_unordered_input_and_refusals():
    s = np.array([100.0, 0.1, 10.0, 1.0])
    eta = np.array([100.0, 10.0, 90.0, 20.0])
    # midpoint log10 eta = 1.5: between stress 1 (log eta 1.30) and 10 (1.95)
    expected = 10 ** (0 + (1.5 - math.log10(20.0)) / (math.log10(90.0) - math.log10(20.0)))
    assert thickening_onset(s, eta) == pytest.approx(expected)
    assert math.isnan(thickening_onset(s, [10.0, 100.0, 90.0, 20.0][::-1]))  # thins: no onset
    assert math.isnan(thickening_onset(s, [np.inf, 10.0, 90.0, 20.0]))  # jammed at the top
    assert math.isnan(thickening_onset(s[:2], eta[:2]))


# --- realization_stats --------------------------------------------------------------------------

STATUSES = ("ok", "jammed", "failed", "missing")


def brute_force(eta, status, own, values=None):
    """mean and s.e.m. per point (rows) over realizations (columns), one point at a time in
    plain Python: the rules of realization_stats written out."""
    values = eta if values is None else values
    means, sems, flags = [], [], []
    for e_row, s_row, o_row, v_row in zip(eta, status, own, values):
        jam = [s == "jammed" or (math.isinf(e) and s not in ("failed", "missing")) for e, s in zip(e_row, s_row)]
        flow = [(v, o) for v, o, s, j in zip(v_row, o_row, s_row, jam) if s == "ok" and not j and math.isfinite(v)]
        x = [v for v, _ in flow]
        own_known = [o for _, o in flow if math.isfinite(o)]
        n = len(x)
        flags.append(any(jam))
        if any(jam) or n == 0:
            means.append(math.nan)
            sems.append(math.nan)
            continue
        means.append(statistics.fmean(x))
        candidates = []
        if n >= 2:
            candidates.append(statistics.stdev(x) / math.sqrt(n))
        if own_known:
            candidates.append(math.sqrt(sum(o * o for o in own_known)) / n)
        sems.append(max(candidates) if candidates else math.nan)
    return np.array(means), np.array(sems), np.array(flags)


def as_dataset(eta, status, own, with_status=True):
    ds = xr.Dataset({"eta_r": (("point", "realization"), eta),
                     "eta_r_sem": (("point", "realization"), own)})
    if with_status:
        ds["status"] = (("point", "realization"), np.asarray(status, dtype=object))
    return ds


def infer_status(eta):
    return np.where(np.isinf(eta), "jammed", np.where(np.isfinite(eta), "ok", "missing"))


value = st.one_of(st.floats(0.5, 1e4), st.just(math.inf), st.just(math.nan))
own_err = st.one_of(st.floats(1e-3, 1e3), st.just(math.nan))


@settings(max_examples=150, deadline=None)
@given(data=st.data(), n_points=st.integers(1, 4), n_real=st.integers(1, 5), with_status=st.booleans())
def test_realization_stats_equals_brute_force(data, n_points, n_real, with_status):
    shape = (n_points, n_real)
    cells = st.lists(st.lists(value, min_size=n_real, max_size=n_real), min_size=n_points, max_size=n_points)
    eta = np.array(data.draw(cells), dtype=float).reshape(shape)
    own = np.array(data.draw(st.lists(st.lists(own_err, min_size=n_real, max_size=n_real),
                                      min_size=n_points, max_size=n_points)), dtype=float).reshape(shape)
    if with_status:
        status = np.array(data.draw(st.lists(st.lists(st.sampled_from(STATUSES), min_size=n_real,
                                                      max_size=n_real), min_size=n_points, max_size=n_points)),
                          dtype=object).reshape(shape)
    else:
        status = infer_status(eta)
    got = realization_stats(as_dataset(eta, status, own, with_status))
    mean, sem, jammed = brute_force(eta.tolist(), status.tolist(), own.tolist())
    np.testing.assert_allclose(got["mean"].values, mean, rtol=1e-10)
    np.testing.assert_allclose(got["sem"].values, sem, rtol=1e-10)
    np.testing.assert_array_equal(got["jammed"].values, jammed)
    for k, name in ((1, "jammed"), (2, "failed"), (3, "missing")):
        if name != "jammed":
            np.testing.assert_array_equal(got[f"n_{name}"].values, (status == name).sum(axis=1))
    assert (got["n_total"].values == n_real).all()


@settings(max_examples=60, deadline=None)
@given(data=st.data(), n_real=st.integers(1, 4))
def test_ratio_statistics_propagate_both_relative_errors(data, n_real):
    """var / over, realization by realization: each run's own error is the ratio times its two
    relative errors in quadrature (an unknown one counts as 0)."""
    row = st.lists(st.floats(0.5, 1e3), min_size=n_real, max_size=n_real)
    eta = np.array([data.draw(row)])
    part = eta * np.array([data.draw(st.lists(st.floats(0.01, 1.0), min_size=n_real, max_size=n_real))])
    s_eta = np.array([data.draw(st.lists(own_err, min_size=n_real, max_size=n_real))])
    s_part = np.array([data.draw(st.lists(own_err, min_size=n_real, max_size=n_real))])
    ds = as_dataset(eta, [["ok"] * n_real], s_eta)
    ds["c"] = (("point", "realization"), part)
    ds["c_sem"] = (("point", "realization"), s_part)
    ratio = part / eta
    own = ratio * np.sqrt(np.nan_to_num(s_part / part) ** 2 + np.nan_to_num(s_eta / eta) ** 2)
    own = np.where(np.isnan(s_part) & np.isnan(s_eta), 0.0, own)  # both unknown: 0, as documented
    mean, sem, _ = brute_force(eta.tolist(), [["ok"] * n_real], own.tolist(), ratio.tolist())
    got = realization_stats(ds, "c", over="eta_r")
    np.testing.assert_allclose(got["mean"].values, mean, rtol=1e-10)
    # equal ratios give a spread of round-off (1e-18 of a ratio 0.01): compare to the ratio's round-off
    np.testing.assert_allclose(got["sem"].values, sem, rtol=1e-10, atol=1e-13 * float(np.max(np.abs(mean))))


def test_statistics_without_status_infer_it_from_eta_r():
    eta = np.array([[np.inf, 10.0, 12.0], [10.0, 12.0, np.nan]])
    st_ = realization_stats(as_dataset(eta, None, np.full(eta.shape, np.nan), with_status=False))
    np.testing.assert_array_equal(st_["jammed"].values, [True, False])
    np.testing.assert_array_equal(st_["n"].values, [2, 2])
    np.testing.assert_array_equal(st_["n_missing"].values, [0, 1])
    assert np.isnan(st_["mean"].values[0]) and st_["mean"].values[1] == pytest.approx(11.0)


def test_error_never_below_the_runs_own_errors():
    """Two realizations that agree by chance must not give a vanishing error bar; two that
    disagree beyond their own errors give the spread's standard error."""
    own = np.array([[3.0, 4.0]])
    st_ = realization_stats(as_dataset(np.array([[50.0, 50.0 + 1e-9]]), [["ok", "ok"]], own))
    assert int(st_["n"][0]) == 2 and float(st_["sem"][0]) == pytest.approx(5.0 / 2.0)  # sqrt(3^2 + 4^2) / 2
    st_ = realization_stats(as_dataset(np.array([[40.0, 60.0]]), [["ok", "ok"]], own))
    assert float(st_["mean"][0]) == pytest.approx(50.0) and float(st_["sem"][0]) == pytest.approx(10.0)
    # one realization: its own error
    st_ = realization_stats(as_dataset(np.array([[40.0, np.nan]]), [["ok", "missing"]], own))
    assert float(st_["sem"][0]) == pytest.approx(3.0)


# --- one statistic in show, plot and fit -------------------------------------------------------


def mixed_results(path):
    """A results.nc whose points cover every case: all flowing, one of three jammed, one failed,
    only one realization run, own errors larger than the spread."""
    from susp_cli.schema import empty_results

    rng = np.random.default_rng(7)
    ds = empty_results([4.0], [0.0, 0.5, 1.0], [0.5, 0.55, 0.6], [1.0, 100.0], 3)
    eta = rng.uniform(5.0, 80.0, ds["eta_r"].shape)
    status = np.full(eta.shape, "ok", dtype=object)
    status[0, 1, 2, 1, 0] = "jammed"              # alpha 0.5, phi 0.6, stress 100: one of three
    status[0, 0, 2, :, :] = "jammed"              # alpha 0, phi 0.6: all
    status[0, 2, 1, 0, 1] = "failed"              # alpha 1, phi 0.55, stress 1: two flowed
    status[0, 1, 0, 0, 1:] = "missing"            # alpha 0.5, phi 0.5, stress 1: one run
    eta = np.where(status == "jammed", np.inf, np.where(status == "ok", eta, np.nan))
    own = np.where(status == "ok", rng.uniform(0.5, 30.0, eta.shape), np.nan)
    ds["eta_r"][:] = eta
    ds["eta_r_sem"][:] = own
    ds["status"][:] = status
    ds.to_netcdf(path)
    return eta, status, own


def show_cells(text):
    """{(alpha, phi): [cell per stress]} from the eta_r table that `susp show` prints."""
    rows = {}
    for line in text.splitlines():
        parts = [p.strip() for p in line.split("\u2502")]
        if len(parts) == 7 and parts[1] == "4":
            rows[(float(parts[2]), float(parts[3]))] = parts[4:6]
    return rows


def test_show_plot_and_fit_use_the_same_statistic(tmp_path, capsys):
    from susp_cli.commands.plot import make_figure
    from susp_cli.model.fit import realization_mean

    from test_plotting import errorbars, jammed_x

    path = tmp_path / "results.nc"
    eta, status, own = mixed_results(path)
    alphas, phis, stresses = [0.0, 0.5, 1.0], [0.5, 0.55, 0.6], [1.0, 100.0]
    flat = lambda a: a.reshape(-1, a.shape[-1]).tolist()  # noqa: E731
    mean, sem, jammed = (x.reshape(eta.shape[:-1]) for x in brute_force(flat(eta), flat(status), flat(own)))
    assert jammed.sum() == 3 and np.isfinite(mean).sum() == 15  # every case is there

    from cli_helpers import run

    code, out, _ = run(["show", str(path)], capsys)
    assert code == 0
    cells = show_cells(out)
    with xr.open_dataset(path) as ds:
        fit_mean, fit_sem = realization_mean(ds.load())
    for i, a in enumerate(alphas):
        for j, p in enumerate(phis):
            for k, s in enumerate(stresses):
                m, e, jam = mean[0, i, j, k], sem[0, i, j, k], jammed[0, i, j, k]
                shown = cells[(a, p)][k]
                fm = float(fit_mean.sel(delta=4.0, alpha=a, phi=p, stress=s))
                fe = float(fit_sem.sel(delta=4.0, alpha=a, phi=p, stress=s))
                if jam:
                    assert shown.startswith("jammed") and np.isposinf(fm)
                else:
                    assert shown.startswith(f"{m:.4g} ± {e:.2g}"), (a, p, s, shown)
                    assert fm == pytest.approx(m, rel=1e-12) and fe == pytest.approx(e, rel=1e-12)
    for j, p in enumerate(phis):
        ax = make_figure(str(path), "flow-curve", delta=4.0, phi=p, per="alpha").axes[0]
        bars = errorbars(ax)
        for i, a in enumerate(alphas):
            if jammed[0, i, j].all():
                continue
            x, y, yerr = bars[f"$\\alpha = {a:g}$"]
            np.testing.assert_array_equal(x, stresses)
            np.testing.assert_allclose(y, mean[0, i, j], rtol=1e-12)
            ok = ~jammed[0, i, j]
            np.testing.assert_allclose(yerr[ok], sem[0, i, j][ok], rtol=1e-12)
        expect = sorted(s for i in range(3) for k, s in enumerate(stresses) if jammed[0, i, j, k])
        np.testing.assert_array_equal(jammed_x(ax), expect)

