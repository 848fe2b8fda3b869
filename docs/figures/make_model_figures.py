"""Regenerate the model figures of README.md (docs/figures/predict_*.png, fit_example.png; run from the repository root).

    python docs/figures/make_model_figures.py

Each figure is what `susp predict ... --plot` / `susp fit ... --plot` draws,
re-drawn here from the command's own NetCDF output at a lower resolution
(100 dpi instead of 200) to keep the repository small.

fit_example.png is `susp fit` on a *synthetic* results file, not on
simulations: eta_r = (1 - phi/phi_J)^-2 with 8 % noise per realization (two
realizations), for known phi_J(alpha) = the Yu-Standish value lowered by a
bump, so that the fitted points and the dashed Yu-Standish curves differ.
"""

import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from susp_cli.cli import main
from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU
from susp_cli.model.packing import YuStandish
from susp_cli.ownership import figure_metadata
from susp_cli.plotting.model import addition_figure
from susp_cli.plotting.results import jamming_points, yu_standish_from_endpoints
from susp_cli.schema import empty_results

HERE = Path(__file__).resolve().parent
DPI = 100


def synthetic_results(path: Path, seed: int = 1, noise: float = 0.08) -> None:
    rng = np.random.default_rng(seed)
    deltas, alphas = [2.0, 4.0], np.round(np.linspace(0, 1, 11), 3)
    phis = np.round(np.arange(0.505, 0.80, 0.02), 3)
    ds = empty_results(deltas, alphas, phis, [0.01, 100.0], 2)
    for i, d in enumerate(deltas):
        for j, a in enumerate(alphas):
            for k, (pure, dip) in enumerate(((0.64, 0.025), (0.58, 0.035))):
                pj = float(YuStandish(pure).phi_j(d, a)) - dip * np.sin(np.pi * a) ** 2 * (d / 4)
                flowing = phis < pj
                with np.errstate(divide="ignore"):
                    clean = np.where(flowing, (1 - phis / pj) ** -2, np.inf)
                for r in range(2):
                    ds["eta_r"].values[i, j, :, k, r] = np.where(
                        flowing, clean * (1 + noise * rng.standard_normal(len(phis))), np.inf)
                    ds["eta_r_sem"].values[i, j, :, k, r] = np.where(flowing, noise * clean, np.nan)
                    ds["status"].values[i, j, :, k, r] = np.where(flowing, "ok", "jammed")
    ds.attrs["note"] = "synthetic data for the documentation, not simulation results"
    ds.to_netcdf(path)


def run(argv):
    try:
        main([str(a) for a in argv])
    except SystemExit as exc:
        if exc.code:
            raise


def save(fig, name):
    fig.savefig(HERE / name, dpi=DPI, bbox_inches="tight", pil_kwargs={"optimize": True},
                metadata=figure_metadata("png"))  # susp's mark: the CLI may replace the file


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        p0 = ["--phi-init", 0.45, "--phi-init", 0.50, "--phi-init", 0.55, "--phi-init", 0.57]
        run(["predict", "fines", "--delta", 4, *p0, "--stress", "inf", "--stress", 0.25,
             "--output", tmp / "fines.nc"])
        save(addition_figure(xr.load_dataset(tmp / "fines.nc")), "predict_fines.png")
        run(["predict", "coarse", "--delta", 4, *p0, "--stress", "inf", "--output", tmp / "coarse.nc"])
        save(addition_figure(xr.load_dataset(tmp / "coarse.nc")), "predict_coarse.png")
        synthetic_results(tmp / "results.nc")
        run(["fit", tmp / "results.nc", "--output", tmp / "jamming.nc"])
        jam = xr.load_dataset(tmp / "jamming.nc")
        ys = yu_standish_from_endpoints(jam, "1991", fallback=(DEFAULT_PHI_J0, DEFAULT_PHI_JMU))
        save(jamming_points(jam, ys=ys, ys_label="Yu-Standish (1991)"), "fit_example.png")
