"""Physical units on `susp predict` and `susp plot`: --sigma0-pa [Pa] and --eta0-pa-s [Pa s]
add sigma = stress sigma0, eta = eta_r eta0 and the shear rate sigma/eta to the tables, the
stored dataset (UDUNITS units) and the figure axes; the dimensionless results stay as they are."""

import math

import numpy as np
import pytest
import xarray as xr

from cli_helpers import run
from susp_cli.commands.plot import make_figure
from susp_cli.commands.predict import build_model
from susp_cli.plotting.model import addition_figure, flow_curve_figure
from susp_cli.model.scenarios import predict_addition, predict_flow_curve
from susp_cli.units import PhysicalUnits, add_physical_variables
from test_plotting import errorbars, make_results

SIGMA0, ETA0 = 2.5, 1.0e-3  # Pa, Pa s
FLOW = ["predict", "flow-curve", "--alpha", "0", "--alpha", "0.5", "--phi", "0.55", "--phi", "0.6",
        "--stress", "0", "--stress", "1", "--stress", "10", "--stress", "inf"]


@pytest.fixture(scope="module")
def predicted(tmp_path_factory):
    """The same flow curves without and with both units, as written by the CLI."""
    d = tmp_path_factory.mktemp("units")
    out = {}
    for name, extra in (("plain", []), ("si", ["--sigma0-pa", str(SIGMA0), "--eta0-pa-s", str(ETA0)])):
        from susp_cli.cli import main

        with pytest.raises(SystemExit) as exc:
            main(FLOW + extra + ["-o", str(d / f"{name}.nc")])
            raise SystemExit(0)
        assert exc.value.code == 0
        with xr.open_dataset(d / f"{name}.nc") as ds:
            out[name] = ds.load()
    return out


def test_conversion_values_and_units(predicted):
    plain, si = predicted["plain"], predicted["si"]
    # the dimensionless results are untouched, and without the options nothing is added
    for v in plain.data_vars:
        xr.testing.assert_identical(plain[v], si[v])
    assert not [v for v in plain.variables if v.endswith(("_pa", "_pa_s", "_per_s"))]
    stress = si["stress"].values
    np.testing.assert_allclose(si["stress_pa"].values, stress * SIGMA0)
    np.testing.assert_allclose(si["sigma0_eff_pa"].values, si["sigma0_eff"].values * SIGMA0)
    np.testing.assert_allclose(si["eta_pa_s"].values, si["eta_r"].values * ETA0)
    assert si["stress_pa"].dims == ("stress",) and si["eta_pa_s"].dims == si["eta_r"].dims
    # shear rate = sigma/eta [1/s]; 0 where jammed (phi 0.6 > phi_J^mu = 0.58 at alpha 0, stress inf)
    eta = si["eta_r"].values * ETA0
    jammed = si["jammed"].values.astype(bool)
    assert jammed.any() and (~jammed).any()
    with np.errstate(invalid="ignore"):
        want = np.where(jammed, 0.0, stress * SIGMA0 / eta)
    np.testing.assert_allclose(si["shear_rate_per_s"].values, want)
    assert si["shear_rate_per_s"].sel(alpha=0.0, phi=0.55, stress=10.0) == pytest.approx(
        10 * SIGMA0 / (float(si["eta_r"].sel(alpha=0.0, phi=0.55, stress=10.0)) * ETA0))
    for name, unit in (("stress_pa", "Pa"), ("sigma0_eff_pa", "Pa"), ("eta_pa_s", "Pa s"),
                       ("shear_rate_per_s", "s-1")):
        assert si[name].attrs["units"] == unit and si[name].attrs["long_name"]
    assert si.attrs["sigma0_pa"] == SIGMA0 and si.attrs["eta0_pa_s"] == ETA0


def test_units_are_udunits():
    cf_units = pytest.importorskip("cf_units")
    for unit, si in (("Pa", "kg m-1 s-2"), ("Pa s", "kg m-1 s-1"), ("s-1", "Hz")):
        assert cf_units.Unit(unit).is_convertible(cf_units.Unit(si))
        assert cf_units.Unit(unit).convert(1.0, cf_units.Unit(si)) == pytest.approx(1.0)


def test_one_unit_alone_adds_only_its_variables():
    model = build_model("yu-standish", 0.64, 0.58)
    ds = predict_addition(model, "fines", 4.0, [0.5], [1.0, math.inf], n_alpha=11)
    only_eta = add_physical_variables(ds, PhysicalUnits(eta0_pa_s=ETA0))
    assert "eta_pa_s" in only_eta and "stress_pa" not in only_eta and "shear_rate_per_s" not in only_eta
    only_sigma = add_physical_variables(ds, PhysicalUnits(sigma0_pa=SIGMA0))
    assert "stress_pa" in only_sigma and "eta_pa_s" not in only_sigma and "shear_rate_per_s" not in only_sigma
    assert "eta0_pa_s" not in only_sigma.attrs


def test_tables_report_pa_and_pa_s(tmp_path, capsys):
    code, out, err = run(FLOW + ["--sigma0-pa", str(SIGMA0), "--eta0-pa-s", str(ETA0)], capsys)
    assert code == 0, err
    text = " ".join(out.split())
    assert "stress [Pa]" in text and "eta [Pa s]" in text and "shear rate [1/s]" in text
    # alpha 0, phi 0.55 at stress inf: eta_r = (1 - 0.55/0.58)^-2, eta in Pa s, rate inf
    eta_r = (1 - 0.55 / 0.58) ** -2
    assert f"{eta_r:.4g}, {eta_r * ETA0:.4g}, inf" in text
    code, out, err = run(["predict", "fines", "--phi-init", "0.5", "--stress", "10", "--sigma0-pa", str(SIGMA0),
                          "--eta0-pa-s", str(ETA0)], capsys)
    assert code == 0, err
    text = " ".join(out.split())
    assert "stress = 10 (25 Pa)" in text and "[Pa s]" in text
    code, out, _ = run(FLOW, capsys)
    assert "[Pa" not in out  # dimensionless by default


def test_predict_figures_draw_pa_and_pa_s(predicted):
    si = predicted["si"]
    units = PhysicalUnits(SIGMA0, ETA0)
    fig = flow_curve_figure(si, units=units)
    ax = fig.axes[-1]
    assert "[Pa]" in ax.get_xlabel() and "2.5" in ax.get_xlabel()
    assert "[Pa s]" in ax.get_ylabel() and "0.001" in ax.get_ylabel()
    finite = np.isfinite(si["stress"].values) & (si["stress"].values > 0)
    # the flow curves (marked points), not the limit lines (axhline) or the onset triangles
    curves = [ln for ln in ax.lines if ln.get_marker() == "o" and len(ln.get_xdata()) == finite.sum()]
    assert curves
    for ln in curves:
        np.testing.assert_allclose(ln.get_xdata(), si["stress_pa"].values[finite])
    want = si["eta_pa_s"].sel(alpha=0.0, phi=0.55).values[finite]
    assert any(np.allclose(ln.get_ydata(), want) for ln in curves)
    plain = flow_curve_figure(predicted["plain"]).axes[-1]
    assert "Pa" not in plain.get_xlabel() + plain.get_ylabel()

    model = build_model("yu-standish", 0.64, 0.58)
    add = predict_addition(model, "fines", 4.0, [0.5], [10.0], n_alpha=21)
    fig = addition_figure(add, units=units)
    eta_axes = [a for a in fig.axes if "[Pa s]" in a.get_ylabel()]
    assert len(eta_axes) == 2
    assert any("(25 Pa)" in a.get_title(loc="left") for a in fig.axes)
    ys = np.concatenate([ln.get_ydata() for ln in eta_axes[0].lines])
    np.testing.assert_allclose(np.nanmax(ys[np.isfinite(ys)]) / ETA0,
                               np.nanmax(np.where(add["jammed"].values, np.nan, add["eta_r"].values)))


@pytest.fixture(scope="module")
def results_nc(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "results.nc"
    make_results().to_netcdf(path)
    return str(path)


def test_plot_axes_in_pa_and_pa_s(results_nc):
    plain = errorbars(make_figure(results_nc, "flow-curve", phi=0.55).axes[0])
    fig = make_figure(results_nc, "flow-curve", phi=0.55, sigma0_pa=SIGMA0, eta0_pa_s=ETA0)
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith(r"shear stress $\sigma$ [Pa]") and "2.5" in ax.get_xlabel()
    assert ax.get_ylabel().startswith(r"viscosity $\eta$ [Pa s]")
    si = errorbars(ax)
    assert si.keys() == plain.keys()
    for label, (x, y, yerr) in plain.items():
        x2, y2, yerr2 = si[label]
        np.testing.assert_allclose(x2, x * SIGMA0)
        np.testing.assert_allclose(y2, y * ETA0)
        np.testing.assert_allclose(yerr2, yerr * ETA0)
    # eta against alpha per stress: each stress also in Pa, the viscosity axis in Pa s only with eta0
    ax = make_figure(results_nc, "eta-alpha", phi=0.55, per="stress", sigma0_pa=SIGMA0).axes[0]
    assert set(errorbars(ax)) == {r"$\sigma/\sigma_0 = 1$ (2.5 Pa)", r"$\sigma/\sigma_0 = 10$ (25 Pa)",
                                  r"$\sigma/\sigma_0 = 100$ (250 Pa)"}
    assert "Pa" not in ax.get_ylabel()
    ax = make_figure(results_nc, "eta-alpha", stress=100, sigma0_pa=SIGMA0, eta0_pa_s=ETA0).axes[0]
    assert "(250 Pa)" in ax.get_title() and "[Pa s]" in ax.get_ylabel()


def test_plot_cli_with_units_writes_the_figure(results_nc, tmp_path, capsys):
    png = tmp_path / "fc.png"
    code, out, err = run(["plot", results_nc, "--kind", "flow-curve", "--phi", "0.55", "--sigma0-pa", "2.5",
                          "--eta0-pa-s", "1e-3", "--plot", str(png)], capsys)
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BAD = [("--sigma0-pa", "0"), ("--sigma0-pa", "-1"), ("--sigma0-pa", "inf"), ("--sigma0-pa", "nan"),
       ("--eta0-pa-s", "0"), ("--eta0-pa-s", "-0.001"), ("--eta0-pa-s", "inf")]


@pytest.mark.parametrize("option, value", BAD)
@pytest.mark.parametrize("command", ["predict", "plot"])
def test_bad_units_one_line_exit_2_nothing_written(tmp_path, capsys, results_nc, command, option, value):
    if command == "predict":
        argv = FLOW + ["-o", str(tmp_path / "o.nc"), "--plot", str(tmp_path / "o.png")]
    else:
        argv = ["plot", results_nc, "--kind", "flow-curve", "--phi", "0.55", "--plot", str(tmp_path / "o.png")]
    code, out, err = run(argv + [option, value], capsys)
    assert code == 2
    assert err.startswith(f"Error: {option} = {float(value)}: must be in (0, inf)") and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind, extra", [("jamming", []), ("contacts", ["--phi", "0.55", "--stress", "100"])])
def test_plot_refuses_units_where_no_stress_or_viscosity_is_drawn(tmp_path, capsys, results_nc, kind, extra):
    import test_plotting

    src = results_nc
    if kind == "jamming":
        src = str(tmp_path / "jamming.nc")
        test_plotting.make_jamming().to_netcdf(src)
    code, _, err = run(["plot", src, "--kind", kind, *extra, "--eta0-pa-s", "1e-3",
                        "--plot", str(tmp_path / "x.png")], capsys)
    assert code == 2 and err.startswith(f"Error: --eta0-pa-s: not used by --kind {kind}")
    assert not (tmp_path / "x.png").exists()
