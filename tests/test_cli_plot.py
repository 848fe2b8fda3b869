"""``susp plot`` end to end on small NetCDF files: figures written, errors one line + exit 2."""

import numpy as np
import pytest

from susp_cli.cli import main
from susp_cli.commands.plot import dataset_kind, make_figure
from susp_cli.plotting.results import JAMMED_GID

from test_plotting import make_jamming, make_results


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("plotdata")
    make_results().to_netcdf(d / "results.nc")
    make_jamming().to_netcdf(d / "jamming.nc")
    bare = make_jamming()
    bare.attrs.pop("schema")
    bare.to_netcdf(d / "bare_jamming.nc")
    return d


def run(argv, capsys):
    code = 0
    try:
        main(argv)
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("args", [
    ["results.nc", "--kind", "flow-curve", "--delta", "4", "--phi", "0.6"],
    ["results.nc", "--kind", "flow-curve", "--alpha", "0.25", "--per", "phi"],
    ["results.nc", "--kind", "flow-curve", "--alpha", "0.25", "--phi", "0.55", "--per", "delta"],
    ["results.nc", "--kind", "eta-alpha", "--stress", "100"],
    ["results.nc", "--kind", "eta-alpha", "--phi", "0.55", "--per", "stress"],
    ["results.nc", "--kind", "contacts", "--phi", "0.6", "--stress", "100"],
    ["jamming.nc", "--kind", "jamming"],
    ["bare_jamming.nc", "--kind", "jamming", "--delta", "4", "--results", "results.nc", "--ys-constants", "1996"],
])
def test_each_kind_writes_a_figure(files, tmp_path, capsys, args):
    out = tmp_path / "fig.png"
    argv = [str(files / args[0])] + [str(files / a) if a.endswith(".nc") else a for a in args[1:]]
    code, stdout, stderr = run(["plot", *argv, "--output", str(out)], capsys)
    assert code == 0, stderr
    assert out.stat().st_size > 10_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out}" in stdout


def test_jammed_points_survive_the_netcdf_round_trip(files):
    fig = make_figure(str(files / "results.nc"), "eta-alpha", delta=4, phi=0.6, per="stress")
    xs = np.concatenate([ln.get_xdata() for ln in fig.axes[0].lines if ln.get_gid() == JAMMED_GID])
    np.testing.assert_array_equal(np.sort(xs), [0.0, 0.0, 0.0, 1.0])


def test_dataset_kind_from_schema_or_dims():
    import xarray as xr

    assert dataset_kind(make_results()) == "results"
    assert dataset_kind(make_jamming()) == "jamming"
    res = make_results()
    res.attrs.pop("schema")
    assert dataset_kind(res) == "results"
    jam = make_jamming()
    jam.attrs.pop("schema")
    assert dataset_kind(jam) == "jamming"
    assert dataset_kind(xr.Dataset({"x": ("t", [1.0])})) == "unknown"


@pytest.mark.parametrize("args, message", [
    (["missing.nc", "--kind", "jamming"], "Error: FILE = .*missing.nc: file not found"),
    (["results.nc", "--kind", "jamming"], "Error: FILE = .*: is a results dataset; --kind jamming needs a jamming"),
    (["jamming.nc", "--kind", "contacts"], "Error: FILE = .*: is a jamming dataset; --kind contacts needs a results"),
    (["results.nc", "--kind", "pie"], "Error: --kind = pie: must be one of flow-curve, eta-alpha, jamming, contacts"),
    (["results.nc", "--kind", "flow-curve", "--phi", "0.57"],
     r"Error: --phi = 0.57: not in the dataset \(available: 0.55, 0.6\)"),
    (["results.nc", "--kind", "flow-curve"], r"Error: --phi: required .*available: 0.55, 0.6\)"),
    (["results.nc", "--kind", "eta-alpha", "--stress", "100", "--alpha", "0.25"],
     r"Error: --alpha: not used by --kind eta-alpha --per phi"),
    (["results.nc", "--kind", "flow-curve", "--phi", "0.6", "--per", "stress"],
     "Error: --per = stress: must be alpha, phi or delta for --kind flow-curve"),
    (["results.nc", "--kind", "flow-curve", "--alpha", "0.25", "--phi", "0.6", "--delta", "4", "--per", "delta"],
     r"Error: --delta: not used by --kind flow-curve --per delta"),
    (["results.nc", "--kind", "contacts", "--phi", "0.6", "--stress", "3"],
     r"Error: --stress = 3: not in the dataset \(available: 1, 10, 100\)"),
    (["jamming.nc", "--kind", "jamming", "--delta", "3"], r"Error: --delta = 3: not in the dataset \(available: 2, 4\)"),
    (["jamming.nc", "--kind", "jamming", "--results", "jamming.nc"], "Error: --results = .*: is not a results dataset"),
    (["jamming.nc", "--kind", "jamming", "--ys-constants", "2001"], "Error: --ys-constants = 2001: must be one of"),
    (["results.nc", "--kind", "contacts", "--phi", "abc"], "Error: .*--phi"),
])
def test_bad_requests_exit_2_with_one_line(files, tmp_path, capsys, args, message):
    import re

    out = tmp_path / "fig.png"
    argv = [str(files / args[0])] + [str(files / a) if a.endswith(".nc") else a for a in args[1:]]
    code, stdout, stderr = run(["plot", *argv, "--output", str(out)], capsys)
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and re.match(message, lines[0]), stderr
    assert "Traceback" not in stderr
    assert not out.exists()


@pytest.mark.parametrize("output, message", [
    ("fig.txt", "--output = .*fig.txt: the file name must end in .png"),
    ("nodir/fig.png", "--output = .*: folder .* does not exist"),
])
def test_bad_output_path(files, tmp_path, capsys, output, message):
    import re

    code, _, stderr = run(["plot", str(files / "results.nc"), "--kind", "eta-alpha", "--stress", "100",
                           "--output", str(tmp_path / output)], capsys)
    assert code == 2 and re.match("Error: " + message, stderr.strip())
    assert list(tmp_path.iterdir()) == []
