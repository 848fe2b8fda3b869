"""The monodisperse jamming points (0.64 frictionless, 0.58 frictional) have one home,
``susp_cli.model.packing``: `susp predict` uses them as its defaults, and both jamming
figures (`susp fit --plot`, `susp plot --kind jamming`) fall back to them for a campaign
that fitted no pure species."""

import numpy as np
import pytest
import xarray as xr

from cli_helpers import run
from susp_cli.commands.plot import make_figure
from susp_cli.plotting.results import yu_standish_from_endpoints
from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU
from susp_cli.schema import empty_jamming


def mixtures_only():
    """Fitted jamming points of mixtures only (no alpha = 0 or 1): the pure values must come from defaults."""
    jam = empty_jamming([4.0], [0.25, 0.5, 0.75])
    jam["phi_j0"][:] = 0.66
    jam["phi_jmu"][:] = 0.61
    jam["phi_j0_err"][:] = 0.002
    jam["phi_jmu_err"][:] = 0.003
    return jam


def test_jamming_figures_fall_back_to_the_packing_defaults(tmp_path):
    path = tmp_path / "jamming.nc"
    mixtures_only().to_netcdf(path)
    fig = make_figure(str(path), "jamming")
    for ax, want in zip(fig.axes, (DEFAULT_PHI_J0, DEFAULT_PHI_JMU)):
        (model,) = [ln for ln in ax.lines if ln.get_gid() == "model"]
        x, y = np.asarray(model.get_xdata()), np.asarray(model.get_ydata())
        # the pure species (alpha = 0 and 1) of the Yu-Standish curve are the defaults
        assert x[0] == 0.0 and x[-1] == 1.0
        assert y[0] == pytest.approx(want) and y[-1] == pytest.approx(want)
    # `susp fit --plot` draws the same figure from the same curves, with the same fallback
    ys = yu_standish_from_endpoints(mixtures_only(), "1991", fallback=(DEFAULT_PHI_J0, DEFAULT_PHI_JMU))
    for phi_j, want in zip(ys(4.0, np.array([0.0, 1.0])), (DEFAULT_PHI_J0, DEFAULT_PHI_JMU)):
        assert phi_j[0] == pytest.approx(want) and phi_j[-1] == pytest.approx(want)


def test_predict_defaults_are_the_packing_defaults(tmp_path, capsys):
    out = tmp_path / "fc.nc"
    code, _, err = run(["predict", "flow-curve", "--alpha", "0", "--phi", "0.5", "--stress", "0",
                        "--stress", "inf", "--output", str(out)], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["pure_phi_j0"] == DEFAULT_PHI_J0 and ds.attrs["pure_phi_jmu"] == DEFAULT_PHI_JMU
        eta = ds["eta_r"].sel(alpha=0.0, phi=0.5).values
    # monodisperse (alpha = 0): eta_r = (1 - phi/phi_J)^-2 on each branch
    np.testing.assert_allclose(eta, [(1 - 0.5 / DEFAULT_PHI_J0) ** -2, (1 - 0.5 / DEFAULT_PHI_JMU) ** -2])
