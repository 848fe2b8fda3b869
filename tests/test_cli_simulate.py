"""``susp simulate`` as a user runs it: outputs, summary line, snapshots, errors."""

import pytest
import xarray as xr

from cli_helpers import run

SMALL = ["simulate", "--delta", "1.4", "--alpha", "0.5", "--phi", "0.5", "--stress", "10", "--n-particles", "60",
         "--strain", "0.06", "--transient-strain", "0.02", "--kn", "2000", "--seed", "2"]


def test_simulate_writes_dataset_snapshots_and_summary(tmp_path, capsys):
    out = tmp_path / "job.nc"
    code, stdout, _ = run(SMALL + ["--output", str(out), "--snapshot-interval", "0.02",
                                   "--plot", str(tmp_path / "snap.png")], capsys)
    assert code == 0
    assert "eta_r = " in stdout and "status ok" in stdout
    ds = xr.open_dataset(out)
    assert str(ds["status"].values) == "ok"
    assert float(ds["eta_r"]) > 1.0
    assert ds.attrs["params_json"]
    ds.close()
    ase_io = pytest.importorskip("ase.io")
    frames = ase_io.read(str(tmp_path / "job.xyz"), index=":")
    assert len(frames) >= 3  # strain 0, 0.02, 0.04, ...
    assert frames[-1].info["strain"] > frames[0].info["strain"]
    assert (tmp_path / "snap.png").stat().st_size > 1000


@pytest.mark.parametrize("bad, needle", [
    (["--phi", "1.2"], "--phi = 1.2"),
    (["--alpha", "-0.1"], "--alpha = -0.1"),
    (["--delta", "0.5"], "--delta = 0.5"),
    (["--stress", "-3"], "--stress = -3"),
    (["--n-particles", "20", "--delta", "4"], "box too small"),
    (["--n-particles", "20", "--delta", "4"], "use n_particles >= "),
])
def test_bad_input_one_line_exit_2_no_file(tmp_path, capsys, bad, needle):
    out = tmp_path / "job.nc"
    code, _, err = run(SMALL + bad + ["--output", str(out)], capsys)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert not out.exists()
