"""`susp predict psd`: an exactly bidisperse PSD gives `susp predict flow-curve`; `--add` follows the paths."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from cli_helpers import run

VALIDATION = Path(__file__).resolve().parent.parent / "docs" / "data" / "validation"
STRESSES = ["--stress", "0", "--stress", "0.05", "--stress", "1", "--stress", "30", "--stress", "inf"]


@pytest.mark.parametrize("packing", ["yu-standish", "de-larrard"])
@pytest.mark.parametrize("delta, alpha", [(4.0, 0.25), (2.0, 0.6), (1.4, 0.1)])
def test_an_exactly_bidisperse_psd_is_the_bidisperse_prediction(tmp_path, capsys, packing, delta, alpha):
    csv = tmp_path / "bi.csv"
    csv.write_text(f"diameter_um,volume_fraction\n3,{alpha!r}\n{3 * delta!r},{1 - alpha!r}\n")
    out_psd, out_fc = tmp_path / "psd.nc", tmp_path / "fc.nc"
    phis = ["--phi", "0.5", "--phi", "0.6"]
    code, _, err = run(["predict", "psd", "--psd", str(csv), *phis, *STRESSES, "--packing", packing,
                        "-o", str(out_psd)], capsys)
    assert code == 0, err
    code, _, err = run(["predict", "flow-curve", "--delta", str(delta), "--alpha", str(alpha), *phis, *STRESSES,
                        "--packing", packing, "-o", str(out_fc)], capsys)
    assert code == 0, err
    with xr.open_dataset(out_psd) as a, xr.open_dataset(out_fc) as b:
        b = b.sel(alpha=alpha)
        for name in ("eta_r", "phi_m", "f"):
            np.testing.assert_allclose(a[name].values, b[name].values, rtol=1e-12, err_msg=name)
        for name in ("phi_j0", "phi_jmu", "sigma0_eff"):
            np.testing.assert_allclose(float(a[name]), b[name].values, rtol=1e-12, err_msg=name)
        assert float(a["delta_eq"]) == pytest.approx(delta, rel=1e-12)
        assert float(a["alpha_eq"]) == pytest.approx(alpha, rel=1e-12)
        assert float(a["a_s_eq"]) == pytest.approx(1.5) and a["a_s_eq"].attrs["units"] == "um"
        for k in range(4):
            assert float(a[f"number_moment_{k}_eq"]) == pytest.approx(float(a[f"number_moment_{k}"]), rel=1e-12)
        assert "a = 1.5 um" in a.attrs["stress_unit"]


def test_a_polydisperse_psd_packs_better_than_its_mean_size(tmp_path, capsys):
    out = tmp_path / "ln.nc"
    code, text, err = run(["predict", "psd", "--lognormal", "10", "0.6", "--phi", "0.6", "--stress", "inf",
                           "-o", str(out)], capsys)
    assert code == 0, err
    assert "equivalent bidisperse mixture" in text and "stress unit" in text
    with xr.open_dataset(out) as ds:
        assert 0.64 < float(ds["phi_j0"]) < 0.75 and 0.58 < float(ds["phi_jmu"]) < float(ds["phi_j0"])
        assert float(ds["delta_eq"]) > 1.5
        # the onset in the unit of a_S: (a_S/<a>_V)^2 < 1 since <a>_V > a_S
        assert float(ds["sigma0_eff"]) == pytest.approx((float(ds["a_s_eq"]) / float(ds["volume_mean_radius"])) ** 2)
        # the sizes a laser-diffraction report gives, for the user to check the input: log-normal values
        assert float(ds["d50"]) == pytest.approx(10.0, rel=2e-3) and ds["d50"].attrs["units"] == "um"
        assert float(ds["d90"]) / float(ds["d10"]) == pytest.approx(math.exp(2 * 1.2815516 * 0.6), rel=5e-3)
        assert float(ds["d43"]) == pytest.approx(2 * float(ds["volume_mean_radius"]), rel=1e-12)
        assert float(ds["d32"]) == pytest.approx(10.0 * math.exp(-0.18), rel=2e-3)
    assert f"Dv10 / Dv50 / Dv90 = {float(ds['d10']):.4g} / " in text


def test_fitted_packing_interpolates_and_flags_a_delta_outside(tmp_path, capsys):
    with xr.open_dataset(VALIDATION / "jamming.nc") as jam:
        deltas = jam["delta"].values
    out = tmp_path / "f.nc"
    far = tmp_path / "far.csv"
    far.write_text(f"radius_um,volume_fraction\n1,0.3\n{deltas.max() * 3},0.7\n")
    code, text, err = run(["predict", "psd", "--psd", str(far), "--phi", "0.5", "--stress", "inf", "--packing",
                           "fitted", "--jamming", str(VALIDATION / "jamming.nc"), "-o", str(out)], capsys)
    assert code == 0, err
    assert "outside the jamming file's deltas" in " ".join(text.split())
    with xr.open_dataset(out) as ds:
        assert ds.attrs["delta_outside_jamming_file"] == 1


def test_add_the_same_powder_changes_only_phi(tmp_path, capsys):
    """Adding more of the same powder: jamming points stay, phi follows the fines path formula."""
    csv = tmp_path / "a.csv"
    csv.write_text("diameter_um,volume_percent\n2,30\n5,40\n12,30\n")
    out, ref = tmp_path / "add.nc", tmp_path / "ref.nc"
    code, text, err = run(["predict", "psd", "--psd", str(csv), "--add", str(csv), "--phi-init", "0.5",
                           "--stress", "inf", "--n-add", "11", "-o", str(out)], capsys)
    assert code == 0, err
    assert "lowest eta_r" in text and "flows for x_add in" in text
    with xr.open_dataset(out) as ds:
        np.testing.assert_allclose(ds["phi_j0"].values, ds["phi_j0"].values[0], rtol=1e-13)
        x = ds["x_add"].values
        np.testing.assert_allclose(ds["phi"].sel(phi_init=0.5, stress=np.inf).values,
                                   0.5 / (0.5 + (1 - x) * 0.5), rtol=1e-13)
        phis = ds["phi"].values.ravel()[:-1]  # x_add = 1 is phi = 1
        eta = ds["eta_r"].values.ravel()[:-1]
    code, _, err = run(["predict", "psd", "--psd", str(csv), *sum((["--phi", repr(float(p))] for p in phis), []),
                        "--stress", "inf", "-o", str(ref)], capsys)
    assert code == 0, err
    with xr.open_dataset(ref) as r:
        np.testing.assert_allclose(r["eta_r"].sel(stress=np.inf).sel(phi=phis).values, eta, rtol=1e-12)


def test_adding_fines_to_a_coarse_powder_lowers_eta_r_first(tmp_path, capsys):
    coarse, fine = tmp_path / "c.csv", tmp_path / "f.csv"
    coarse.write_text("diameter_um,volume_fraction\n40,0.5\n50,0.5\n")
    fine.write_text("diameter_um,volume_fraction\n4,0.5\n5,0.5\n")
    out = tmp_path / "o.nc"
    code, text, err = run(["predict", "psd", "--psd", str(coarse), "--add", str(fine), "--phi-init", "0.55",
                           "-o", str(out)], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        eta = ds["eta_r"].sel(phi_init=0.55, stress=np.inf).values
        assert np.nanmin(eta) < eta[0] / 2  # the paper's fines effect, for powders
        assert ds.attrs["path"] == "fixed-liquid" and ds["delta_eq"].values[25] > 5
    code, text, err = run(["predict", "psd", "--psd", str(coarse), "--add", str(fine), "--phi-init", "0.55",
                           "--path", "replace-liquid", "-o", str(out)], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        assert np.isinf(ds["eta_r"].values[0, 0, -1]) and np.isnan(ds["phi"].values[0, 0, -1])  # past phi = 1


@pytest.mark.parametrize("add", [False, True])
def test_figures_and_physical_units_of_predict_psd(tmp_path, capsys, add):
    """--plot and --sigma0-pa/--eta0-pa-s work for a PSD's flow curves and for adding a
    powder (the addition once failed on its packing variables, which have no phi_init);
    the addition's figure is drawn over x_add, not over a species' alpha."""
    from PIL import Image

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("diameter_um,volume_percent\n8,30\n20,40\n50,30\n")
    b.write_text("diameter_um,volume_percent\n1,50\n3,50\n")
    out, png = tmp_path / "p.nc", tmp_path / "p.png"
    argv = ["predict", "psd", "--psd", str(a), "--stress", "1", "--stress", "inf", "--sigma0-pa", "5",
            "--eta0-pa-s", "0.001", "-o", str(out), "--plot", str(png)]
    argv += ["--add", str(b), "--phi-init", "0.5"] if add else ["--phi", "0.5"]
    code, _, err = run(argv, capsys)
    assert code == 0, err
    assert Image.open(png).info.get("Software", "").startswith("susp")
    with xr.open_dataset(out) as ds:
        assert ds["eta_pa_s"].attrs["units"] == "Pa s"
        np.testing.assert_allclose(ds["eta_pa_s"].values, ds["eta_r"].values * 0.001, rtol=1e-12)
        np.testing.assert_allclose(ds["stress_pa"].values, ds["stress"].values * 5.0, rtol=1e-12)
        if add:
            from susp_cli.plotting.model import addition_figure

            view = ds[["phi", "phi_m", "eta_r", "jammed", "phi_j0", "phi_jmu"]].rename(x_add="alpha").load()
            view.attrs.update(ds.attrs, scenario="psd", initial_powder="a", added_powder="b")
            fig = addition_figure(view)
            labels = {ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()}
            assert any("x_" in t for t in labels) and not any("small-particle" in t for t in labels)
            assert fig._suptitle.get_text().startswith("Adding b to a")


# --- by mass: what a formulator weighs ---------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(st.floats(1e-4, 1 - 1e-4), st.floats(0.1, 25.0), st.floats(0.5, 2.0))
def test_mass_and_volume_fractions_invert_each_other(w, rho_solid, rho_liquid):
    from susp_cli.model.psd import mass_fraction_of_phi, phi_of_mass_fraction

    phi = phi_of_mass_fraction(w, rho_solid, rho_liquid)
    assert 0 < phi < 1
    assert mass_fraction_of_phi(phi, rho_solid, rho_liquid) == pytest.approx(w, rel=1e-12)
    # denser solids take less volume for the same mass (where the densities differ by more
    # than round-off: at rho_solid = 0.5000000000000001, rho_liquid = 0.5 phi is w to the last bit)
    if abs(rho_solid / rho_liquid - 1) > 1e-9:
        assert (phi < w) == (rho_solid > rho_liquid)
    assert phi_of_mass_fraction(w, rho_liquid, rho_liquid) == pytest.approx(w, rel=1e-14)


def test_mass_fraction_gives_the_prediction_at_its_phi(tmp_path, capsys):
    by_mass, by_phi = tmp_path / "m.nc", tmp_path / "p.nc"
    # limestone in water: 75 wt% is phi = (0.75/2.71)/(0.75/2.71 + 0.25/1)
    phi = (0.75 / 2.71) / (0.75 / 2.71 + 0.25)
    code, text, err = run(["predict", "psd", "--lognormal", "20", "0.5", "--mass-fraction", "0.75",
                           "--densities", "2.71", "1.0", *STRESSES, "-o", str(by_mass)], capsys)
    assert code == 0, err
    assert "mass fraction" in text and f"{phi:.4g}" in text
    code, _, err = run(["predict", "psd", "--lognormal", "20", "0.5", "--phi", repr(phi), *STRESSES,
                        "-o", str(by_phi)], capsys)
    assert code == 0, err
    with xr.open_dataset(by_mass) as a, xr.open_dataset(by_phi) as b:
        np.testing.assert_allclose(a["phi"].values, [phi], rtol=1e-14)
        np.testing.assert_allclose(a["eta_r"].values, b["eta_r"].values, rtol=1e-12)
        np.testing.assert_allclose(a["mass_fraction"].values, [0.75], rtol=1e-12)
        assert a["mass_fraction"].attrs["units"] == "1" and "mass_fraction" not in b
        assert a.attrs["solid_to_liquid_density_ratio"] == pytest.approx(2.71)
