"""`susp predict` and `susp fit` through the real entry point: outputs, round trip, and bad input."""

import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from susp_cli.cli import main
from susp_cli.errors import InputError
from susp_cli.model.io import write_all_atomic
from test_model_fit import ALPHAS, DELTAS, synthetic, true_phi_j  # tests/ is on sys.path under pytest


def run(argv, capsys):
    try:
        main([str(a) for a in argv])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def results_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "results.nc"
    synthetic(7, noise=0.02).to_netcdf(path)
    return path


# --- predict ------------------------------------------------------------------------------------

def test_predict_fines_as_in_the_issue(tmp_path, capsys):
    out, png = tmp_path / "fines.nc", tmp_path / "fines.png"
    code, stdout, err = run(["predict", "fines", "--delta", 4, "--phi-init", 0.50, "--phi-init", 0.57,
                             "--stress", "inf", "--output", out, "--plot", png], capsys)
    assert code == 0, err
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with xr.open_dataset(out) as ds:
        assert ds["eta_r"].dims == ("phi_init", "stress", "alpha")
        assert list(ds["phi_init"].values) == [0.5, 0.57] and np.isposinf(ds["stress"].values).all()
        for v in ds.data_vars:
            assert ds[v].attrs["units"] and ds[v].attrs["long_name"]
        assert ds.attrs["path"] == "fixed-liquid" and ds.attrs["packing"] == "yu-standish"
        assert ds.attrs["ys_constants"] == "1991" and "sigma0" in ds.attrs["stress_unit"]
        eta = ds["eta_r"].sel(phi_init=0.57).values[0]
        assert eta[0] / np.min(eta) > 10
    # the table shows the reduction and the jammed end
    assert "start/lowest" in stdout and "jammed" in stdout and "wrote" in stdout
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_a_path_jammed_everywhere_says_so_without_nan(capsys):
    """phi_init 0.7 is above every phi_J along the path: the summary row says jammed, '-' and
    nowhere, not a NaN where the lowest eta_r would be."""
    code, stdout, err = run(["predict", "fines", "--phi-init", 0.7, "--stress", 100], capsys)
    assert code == 0, err
    row = next(ln for ln in stdout.splitlines() if ln.strip("│ ").startswith("0.7 "))
    cells = [c.strip() for c in row.strip("│").split("│")]
    assert cells == ["0.7", "100", "jammed", "jammed", "-", "-", "-", "nowhere"], cells
    assert "nan" not in stdout.lower()


def test_predict_coarse_only_raises(tmp_path, capsys):
    out = tmp_path / "coarse.nc"
    code, stdout, err = run(["predict", "coarse", "--phi-init", 0.45, "--phi-init", 0.57, "--stress", 0,
                             "--stress", 1, "--stress", "inf", "--n-alpha", 101, "--output", out], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        eta = ds["eta_r"].values[..., ::-1]  # along the path
        for row in eta.reshape(-1, eta.shape[-1]):
            fin = row[np.isfinite(row)]
            assert np.all(np.diff(fin) >= 0)
    assert "1x" in stdout  # start/lowest = 1: no reduction


def test_predict_flow_curve(tmp_path, capsys):
    out, png = tmp_path / "fc.nc", tmp_path / "fc.png"
    code, stdout, err = run(["predict", "flow-curve", "--delta", 4, "--alpha", 0.25, "--alpha", 0.0, "--phi", 0.55,
                             "--stress-range", 0.01, 1000, "--n-stress", 30, "--stress", "inf",
                             "--output", out, "--plot", png], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        s = ds["stress"].values
        assert len(s) == 31 and np.isposinf(s[-1]) and s[0] == pytest.approx(0.01)
        eta = ds["eta_r"].sel(alpha=0.0, phi=0.55).values
        assert np.all(np.diff(eta) >= 0)
        assert eta[-1] == pytest.approx((1 - 0.55 / 0.58) ** -2)
    assert png.exists() and "sigma0_eff" in stdout


def test_predict_help_names_the_references(capsys):
    code, stdout, _ = run(["predict", "fines", "--help"], capsys)
    assert code == 0
    text = " ".join(stdout.split())
    assert "Mari et al. 2014" in text and "Singh et al. 2018" in text
    assert "frictionless" in text and "mu = 1" in text


def test_fit_then_predict_with_fitted_packing(tmp_path, results_file, capsys):
    jam, png = tmp_path / "jamming.nc", tmp_path / "fit.png"
    code, stdout, err = run(["fit", results_file, "--output", jam, "--plot", png], capsys)
    assert code == 0, err
    assert png.exists() and "phi_J^0" in stdout
    with xr.open_dataset(jam) as ds:
        for d in DELTAS:
            for a in ALPHAS:
                p = ds.sel(delta=d, alpha=a)
                assert abs(float(p["phi_j0"]) - true_phi_j("0", d, a)) < 5 * float(p["phi_j0_err"])
                assert abs(float(p["phi_jmu"]) - true_phi_j("mu", d, a)) < 5 * float(p["phi_jmu_err"])
        knots = ds["phi_jmu"].sel(delta=4.0).values
    out = tmp_path / "fitted.nc"
    code, _, err = run(["predict", "fines", "--packing", "fitted", "--jamming", jam, "--n-alpha", 5,
                        "--phi-init", 0.5, "--output", out], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        # at stress = inf phi_m is phi_J^mu, which the fitted model interpolates through the knots
        np.testing.assert_allclose(ds["phi_m"].values[0, 0], knots, rtol=1e-12)
        assert ds.attrs["packing"] == "fitted" and ds.attrs["jamming_file"] == str(jam)


def test_fit_densest_uses_that_many_points_per_branch(tmp_path, results_file, capsys):
    jam = tmp_path / "jamming.nc"
    code, stdout, err = run(["fit", results_file, "--densest", 3, "--output", jam], capsys)
    assert code == 0, err
    with xr.open_dataset(jam) as ds:
        assert ds.attrs["fit_points"] == "the 3 densest flowing phi"
        n = np.concatenate([ds["phi_j0_npoints"].values.ravel(), ds["phi_jmu_npoints"].values.ravel()])
        assert n.max() == 3 and n.min() >= 2


def test_show_of_a_jamming_file_is_fits_table_and_of_a_prediction_names_it(tmp_path, results_file, capsys):
    """`susp show jamming.nc` prints the table `susp fit` printed when it wrote the file
    (it said the file "lacks dimensions phi, stress"); a prediction is named as one."""
    jam = tmp_path / "jamming.nc"
    code, fitted, err = run(["fit", results_file, "--output", jam], capsys)
    assert code == 0, err
    code, shown, err = run(["show", jam], capsys)
    assert code == 0, err

    def rows(text):  # the table's body: everything but its title line and the output note
        return [line for line in text.splitlines() if line.startswith(("│", "┃", "delta "))]
    assert rows(shown) and rows(shown) == rows(fitted)
    pred = tmp_path / "fc.nc"
    assert run(["predict", "flow-curve", "--alpha", 0.5, "--phi", 0.5, "--output", pred], capsys)[0] == 0
    code, _, err = run(["show", pred], capsys)
    assert code == 2 and err.count("\n") == 1
    assert f"RESULTS = {pred}: a model prediction (susp predict)" in err and "susp plot" in err


def test_fit_gives_yu_standish_from_the_fitted_pure_ends(tmp_path, results_file, capsys):
    """jamming.nc and the table hold Yu-Standish from each delta's fitted alpha 0 and 1
    (the reference of Fig. 2), and the printed mean deviation over the mixtures is
    |fit - Yu-Standish| averaged by hand."""
    from susp_cli.model.packing import YuStandish

    jam = tmp_path / "jamming.nc"
    code, stdout, err = run(["fit", results_file, "--output", jam], capsys)
    assert code == 0, err
    with xr.open_dataset(jam) as ds:
        for d in DELTAS:
            for var in ("phi_j0", "phi_jmu"):
                ends = ds[var].sel(delta=d)
                ys = YuStandish(float(ends.sel(alpha=0.0)), float(ends.sel(alpha=1.0))).phi_j(d, np.asarray(ALPHAS))
                np.testing.assert_allclose(ds[f"{var}_yu_standish"].sel(delta=d).values, ys, rtol=1e-12)
                mix = [a for a in ALPHAS if 0 < a < 1]
                dev = np.mean(np.abs(ends.sel(alpha=mix).values - ds[f"{var}_yu_standish"].sel(delta=d, alpha=mix).values))
                branch = "0" if var == "phi_j0" else "mu"
                assert f"delta {d:g}, phi_J^{branch}: mean |fit - Yu-Standish| over {len(mix)} mixtures = {dev:.3f}" in stdout
            assert ds["phi_j0_yu_standish"].attrs["units"] == "1"


# --- bad input ----------------------------------------------------------------------------------

FINES = ["predict", "fines"]
FLOW = ["predict", "flow-curve", "--alpha", 0.5, "--phi", 0.5]

BAD = [
    (FINES + ["--phi-init", 1.2], "--phi-init = 1.2: must be in (0, 1)"),
    (FINES + ["--phi-init", 0], "--phi-init = 0.0: must be in (0, 1)"),
    (FLOW[:2] + ["--alpha", 1.5, "--phi", 0.5], "--alpha = 1.5: must be in [0, 1]"),
    (FLOW[:2] + ["--alpha", -0.1, "--phi", 0.5], "--alpha = -0.1: must be in [0, 1]"),
    (FLOW[:2] + ["--alpha", 0.5, "--phi", 1.0], "--phi = 1.0: must be in (0, 1)"),
    (FLOW[:2] + ["--phi", 0.5], "--alpha: required"),
    (FINES + ["--delta", 0.5], "--delta = 0.5: must be in [1, inf)"),
    (FINES + ["--delta", "inf"], "--delta = inf: must be in [1, inf)"),
    (FINES + ["--stress", -1], "--stress = -1.0: must be in [0, inf]"),
    (FLOW + ["--stress", "nan"], "--stress = nan: must be in [0, inf]"),
    (FINES + ["--packing", "nope"], "--packing = nope: must be one of de-larrard, fitted, yu-standish"),
    (FINES + ["--packing", "fitted"], "--jamming: required with --packing fitted"),
    (FINES + ["--packing", "fitted", "--jamming", "missing.nc"], "--jamming = missing.nc: file not found"),
    (FINES + ["--jamming", "x.nc"], "--jamming = x.nc: only used with --packing fitted"),
    (FINES + ["--ys-constants", "2000"], "--ys-constants = 2000: must be one of 1991, 1996"),
    (FINES + ["--packing", "de-larrard", "--ys-constants", "1996"], "--ys-constants = 1996: only used with"),
    (FINES + ["--path", "sideways"], "--path = sideways: must be one of fixed-liquid, replace-liquid, constant-phi"),
    (FINES + ["--n-alpha", 2], "--n-alpha = 2: must be in [3, 100001]"),
    (FINES + ["--phi-j0", 1.5], "--phi-j0 = 1.5: must be in (0, 1)"),
    (FINES + ["--phi-jmu", 0], "--phi-jmu = 0.0: must be in (0, 1)"),
    (FINES + ["--phi-j0", 0.5, "--phi-jmu", 0.6], "--phi-jmu = 0.6: must be in (0, --phi-j0 = 0.5]"),
    (FLOW + ["--phi-jmu", 0.65], "--phi-jmu = 0.65: must be in (0, --phi-j0 = 0.64]"),
    (FLOW + ["--stress-range", 10, 1], "--stress-range HI = 1.0: must be in (10, inf)"),
    (FLOW + ["--stress-range", 0, 1], "--stress-range LO = 0.0: must be in (0, inf)"),
    (FINES + ["--delta", "abc"], "Invalid value for '--delta'"),
    (FINES + ["--n-alpha", "2.5"], "Invalid value for '--n-alpha'"),
    (FINES + ["--nonsense", 1], "No such option: --nonsense"),
    (FINES + ["--plot", "fig.txt"], "--plot = fig.txt: the file name must end in .png or .pdf or .svg"),
]


@pytest.mark.parametrize("argv,message", BAD, ids=[" ".join(map(str, a[2:])) for a, _ in BAD])
def test_bad_predict_input(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    out, png = tmp_path / "o.nc", tmp_path / "o.png"
    extra = [] if "--plot" in argv else ["--plot", png]
    code, stdout, err = run(argv + ["--output", out] + extra, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert message in lines[0] and lines[0].startswith("Error: ")
    assert "Traceback" not in err + stdout
    assert list(tmp_path.iterdir()) == []  # no output, no partial or temporary file


def test_bad_output_folder(tmp_path, capsys):
    code, _, err = run(FINES + ["--output", tmp_path / "nowhere" / "o.nc"], capsys)
    assert code == 2 and "--output" in err and "does not exist" in err and len(err.strip().splitlines()) == 1


def test_fitted_file_not_covering_the_request(tmp_path, results_file, capsys):
    jam = tmp_path / "jam.nc"
    assert run(["fit", results_file, "--output", jam], capsys)[0] == 0
    code, _, err = run(FINES + ["--packing", "fitted", "--jamming", jam, "--delta", 3, "--output", tmp_path / "o.nc"],
                       capsys)
    assert code == 2 and "--delta = 3: not in" in err and "2, 4" in err
    assert not (tmp_path / "o.nc").exists()
    with xr.open_dataset(jam) as ds:
        part = ds.sel(alpha=[0.25, 0.5, 0.75]).load()
    for v in part.variables.values():
        v.encoding.pop("char_dim_name", None)  # the full file's string length; the subset's is shorter
    part.to_netcdf(tmp_path / "part.nc")
    code, _, err = run(FINES + ["--packing", "fitted", "--jamming", tmp_path / "part.nc", "--output",
                                tmp_path / "o.nc"], capsys)
    assert code == 2 and "alpha = 0: outside the fitted range [0.25, 0.75]" in err
    assert not (tmp_path / "o.nc").exists()


@pytest.mark.parametrize("case", ["missing", "not-netcdf", "no-eta", "bad-low-stress", "empty", "densest"])
def test_bad_fit_input(case, tmp_path, results_file, capsys):
    out, png = tmp_path / "jam.nc", tmp_path / "jam.png"
    src = tmp_path / "in.nc"
    extra = []
    if case == "missing":
        src = tmp_path / "missing.nc"
        message = f"RESULTS = {src}: file not found"
    elif case == "not-netcdf":
        src.write_text("not a netcdf file\n")
        message = "not a readable NetCDF file"
    elif case == "no-eta":
        synthetic(0).drop_vars("eta_r").to_netcdf(src)
        message = "lacks variables eta_r"
    elif case == "bad-low-stress":
        src = results_file
        extra = ["--low-stress", 3]
        message = "--low-stress = 3: not a stress in the results file (has 0.01, 1, 100)"
    elif case == "densest":
        src = results_file
        extra = ["--densest", 1]
        message = "--densest = 1: must be an integer >= 2"
    else:
        from susp_cli.schema import empty_results

        empty_results([4], [0.5], [0.5, 0.6], [1], 1).to_netcdf(src)
        message = "nothing to fit"
    before = set(tmp_path.iterdir())
    code, stdout, err = run(["fit", src, "--output", out, "--plot", png] + extra, capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and message in err and "Traceback" not in err + stdout
    assert set(tmp_path.iterdir()) == before


def test_atomic_write_leaves_nothing_when_a_writer_fails(tmp_path):
    def good(p):
        p.write_text("ok")

    def bad(p):
        raise InputError("disk full")

    with pytest.raises(InputError):
        write_all_atomic({tmp_path / "a.nc": good, tmp_path / "b.png": bad})
    assert list(tmp_path.iterdir()) == []


def test_console_entry_point_subprocess(tmp_path):
    """The installed entry point: a real process, one-line error and exit 2; success writes the file."""
    cmd = [sys.executable, "-c", "from susp_cli.cli import main; main()"]
    bad = subprocess.run(cmd + ["predict", "fines", "--phi-init", "1.2", "--output", str(tmp_path / "o.nc")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip() == "Error: --phi-init = 1.2: must be in (0, 1)"
    typo = subprocess.run(cmd + ["predict", "fines", "--delta", "four"], capture_output=True, text=True, timeout=120)
    assert typo.returncode == 2 and len(typo.stderr.strip().splitlines()) == 1 and "--delta" in typo.stderr
    good = subprocess.run(cmd + ["predict", "fines", "--n-alpha", "11", "--output", str(tmp_path / "o.nc")],
                          capture_output=True, text=True, timeout=120)
    assert good.returncode == 0, good.stderr
    with xr.open_dataset(tmp_path / "o.nc") as ds:
        assert math.isinf(float(ds["stress"].values[0]))
