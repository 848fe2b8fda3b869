"""One atomic writer (susp_cli.atomic) for every file susp writes.

A writer that fails half-way leaves the old file as it was and no temporary
file behind, whichever of the project's writers it is; and no module writes a
file any other way (a source check, so that a new writer cannot bypass it).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from susp_cli.atomic import TMP_PREFIX, atomic_path, atomic_paths, atomic_write_text, default_file_mode

REPO = Path(__file__).resolve().parent.parent


class Boom(Exception):
    pass


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(TMP_PREFIX) or p.name.endswith(".tmp"))


def test_success_replaces_the_file_with_the_usual_mode(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert (target.stat().st_mode & 0o777) == default_file_mode()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("fault", [Boom, KeyboardInterrupt], ids=["error", "interrupt"])
def test_a_failure_mid_write_leaves_the_old_file_and_no_temporary(tmp_path, fault):
    """An error or an interrupt (Ctrl-C) while the new content is half written."""
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(fault):
        with atomic_path(target) as tmp:
            assert tmp.parent == tmp_path and tmp.name.startswith(TMP_PREFIX)
            tmp.write_text("half of the new")
            raise fault
    assert target.read_text() == "old"
    assert leftovers(tmp_path) == []


def test_several_files_all_or_nothing(tmp_path):
    a, b = tmp_path / "a.nc", tmp_path / "sub" / "b.png"
    a.write_text("old a")
    with pytest.raises(Boom):
        with atomic_paths([a, b]) as (ta, tb):
            ta.write_text("new a")  # the first one is complete...
            raise Boom              # ... the second fails: neither target changes
    assert a.read_text() == "old a" and not b.exists()
    assert leftovers(tmp_path) == [] and leftovers(tmp_path / "sub") == []
    with atomic_paths([a, b]) as (ta, tb):
        ta.write_text("new a")
        tb.write_text("new b")
    assert a.read_text() == "new a" and b.read_text() == "new b"
    with pytest.raises(ValueError):
        with atomic_paths([a, tmp_path / "a.nc"]):
            pass


def _dataset(value: float) -> xr.Dataset:
    return xr.Dataset({"v": (("x",), np.full(3, value), {"units": "1", "long_name": "v"})},
                      coords={"x": np.arange(3.0)})


def _half_written_netcdf(monkeypatch):
    """Make every NetCDF write put a few bytes in its file, then fail."""
    def broken(self, path=None, *a, **k):
        Path(path).write_bytes(b"CDF\x01 half")
        raise Boom("disk gone")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)


def test_netcdf_writer_failing_mid_write_keeps_the_old_dataset(tmp_path, monkeypatch):
    from susp_cli.io.netcdf import write_netcdf

    target = tmp_path / "results.nc"
    write_netcdf(_dataset(1.0), target)
    _half_written_netcdf(monkeypatch)
    with pytest.raises(Boom):
        write_netcdf(_dataset(2.0), target)
    monkeypatch.undo()
    with xr.open_dataset(target) as ds:
        assert float(ds["v"][0]) == 1.0
    assert leftovers(tmp_path) == []


def test_model_outputs_failing_mid_write_keep_both_old_files(tmp_path, monkeypatch):
    """`susp fit`/`susp predict` write a NetCDF and a figure together: all or nothing."""
    import matplotlib.pyplot as plt

    from susp_cli.model.io import figure_writer, netcdf_writer, write_all_atomic

    nc, png = tmp_path / "p.nc", tmp_path / "p.png"
    nc.write_text("old nc")
    png.write_text("old png")
    fig = plt.figure()
    _half_written_netcdf(monkeypatch)
    with pytest.raises(Boom):
        write_all_atomic({png: figure_writer(fig, png), nc: netcdf_writer(_dataset(1.0))})
    plt.close(fig)
    assert nc.read_text() == "old nc" and png.read_text() == "old png"
    assert leftovers(tmp_path) == []


def test_figure_save_failing_mid_write_keeps_the_old_figure(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    from susp_cli.plotting.common import save

    target = tmp_path / "fig.png"
    target.write_bytes(b"old png")
    fig = plt.figure()

    def broken(self, fname, *a, **k):
        Path(fname).write_bytes(b"\x89PNG half")
        raise Boom

    monkeypatch.setattr(Figure, "savefig", broken)
    with pytest.raises(Boom):
        save(fig, target)
    plt.close(fig)
    assert target.read_bytes() == b"old png"
    assert leftovers(tmp_path) == []


def test_snapshot_trim_failing_mid_write_keeps_the_old_snapshots(tmp_path, monkeypatch):
    from susp_cli import jobrun
    from susp_cli.io import xyz

    path = tmp_path / "job.xyz"
    pos = np.array([[1.0, 1.0, 1.0], [3.0, 3.0, 3.0]])
    for strain in (0.0, 0.5, 1.0):
        xyz.write_extxyz(path, pos, np.array([1.0, 1.0]), 10.0, strain, 0.0, np.array([0, 0]), append=True)
    old = path.read_bytes()
    calls = []

    def broken(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise Boom
        return real(*a, **k)

    real = xyz.write_extxyz
    monkeypatch.setattr(xyz, "write_extxyz", broken)
    with pytest.raises(Boom):
        jobrun._trim_snapshots(path, 0.6)
    assert path.read_bytes() == old
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    jobrun._trim_snapshots(path, 0.6)
    assert [f["strain"] for f in xyz.read_extxyz(path)] == [0.0, 0.5]


def test_checkpoint_failing_mid_write_keeps_the_old_checkpoint(tmp_path, monkeypatch):
    from susp_cli import jobrun
    from susp_cli.sim.engine import initial_state
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=1.5, alpha=0.5, phi=0.3, stress=1.0, n_particles=48, strain=0.2, transient_strain=0.05, seed=1)
    st = initial_state(p)
    ck = tmp_path / "job.ckpt"
    jobrun.save_checkpoint(ck, p, st)
    old = ck.read_bytes()

    def broken(fh, **d):
        fh.write(b"PK half")
        raise Boom

    monkeypatch.setattr(jobrun.np, "savez", broken)
    st.strain = 0.1
    with pytest.raises(Boom):
        jobrun.save_checkpoint(ck, p, st)
    monkeypatch.undo()
    assert ck.read_bytes() == old
    assert jobrun.load_checkpoint(ck, p) is not None
    assert leftovers(tmp_path) == []


# Writing a file other than through susp_cli.atomic: renames into place, temporary
# files, direct NetCDF/figure/NumPy writes.  Allowed: the writer itself, the NetCDF
# writer (which writes the temporary path it is given), the lock (a record rewritten
# in place under flock, not a result) and the moving aside of a corrupt job file.
BYPASS = re.compile(r"os\.replace\(|os\.rename\(|mkstemp\(|NamedTemporaryFile\(|\.to_netcdf\(")
ALLOWED = {
    "susp_cli/atomic.py": None,
    "susp_cli/io/netcdf.py": r"\.to_netcdf\(",
    "susp_cli/sweep/storage.py": r"os\.replace\(paths\.output, paths\.output\.with_name",  # corrupt -> .corrupt
}


def test_every_writer_goes_through_the_atomic_helper():
    offenders = []
    for path in sorted((REPO / "susp_cli").rglob("*.py")) + sorted((REPO / "benchmarks").glob("*.py")):
        rel = path.relative_to(REPO).as_posix()
        if rel in ALLOWED and ALLOWED[rel] is None:
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if BYPASS.search(line) and not (rel in ALLOWED and re.search(ALLOWED[rel], line)):
                offenders.append(f"{rel}:{k}: {line.strip()}")
    assert not offenders, "write through susp_cli.atomic instead:\n" + "\n".join(offenders)


def test_no_temporary_is_left_where_a_writer_runs(tmp_path):
    """The leftover pattern the campaign runner cleans is the writer's prefix."""
    from susp_cli.sweep.storage import remove_stale_temporaries

    (tmp_path / f"{TMP_PREFIX}results.nc.abc").write_text("killed writer")
    (tmp_path / "results.nc").write_text("kept")
    assert remove_stale_temporaries(tmp_path) == 1
    assert sorted(os.listdir(tmp_path)) == ["results.nc"]
