"""Every kind of NetCDF file susp writes passes the CF-1.8 checker with no error and no warning.

The checker is the IOOS compliance checker (``compliance-checker``, suite
``cf:1.8``; its UDUNITS comes with the ``cf-units`` wheel), run on files
written here: a job file of the real engine (``susp simulate`` / each job of
``susp run``), the campaign's ``results.nc`` (``combine``), ``jamming.nc``
(``susp fit``) and the three outputs of ``susp predict``.  Also: a file written
before the CF conventions, read and written again, comes out CF-valid with the
same names and values; and the conventions' details (units, coordinates,
types, strings, provenance) read back as the readers expect.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import inspect
import shutil
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from compliance_checker.runner import CheckSuite
from susp_cli import schema
from susp_cli.cli import main
from susp_cli.io.netcdf import write_netcdf
from susp_cli.jobrun import run_job
from susp_cli.spec import parse_spec
from susp_cli.sweep.grid import expand
from susp_cli.sweep.storage import CampaignDir, combine
from test_model_fit import synthetic

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"
SUITE = "cf:1.8"

_suite = None


@contextlib.contextmanager
def _memoized_dataset_queries():
    """The checker's dataset queries (``compliance_checker.cf.util``'s functions of ``nc``),
    each computed once per file for the duration of one run.

    The checker asks the same questions of every variable again and again: "which are the
    auxiliary coordinates?" walks every attribute of every variable through the netCDF C
    library, once per variable, so a job file of ~120 variables took ~45 s of which ~40 s were
    these repeats. The dataset is read-only during a run, so each answer is the same each time;
    a copy is handed out so that a caller that changes its list changes nothing else.
    ``test_memoizing_the_checker_changes_none_of_its_findings`` checks the findings are the same.
    """
    from compliance_checker.cf import util

    originals = {name: f for name, f in vars(util).items()
                 if inspect.isfunction(f) and f.__module__ == util.__name__
                 and next(iter(inspect.signature(f).parameters), None) == "nc"}
    cache: dict = {}

    def memo(name, f):
        @functools.wraps(f)
        def wrapper(nc, *args, **kwargs):
            key = (name, id(nc), args, tuple(sorted(kwargs.items())))
            try:
                hit = key in cache
            except TypeError:  # an argument that cannot be a key: ask the checker
                return f(nc, *args, **kwargs)
            if not hit:
                cache[key] = f(nc, *args, **kwargs)
            return copy.deepcopy(cache[key])
        return wrapper

    for name, f in originals.items():
        setattr(util, name, memo(name, f))
    try:
        yield
    finally:
        for name, f in originals.items():
            setattr(util, name, f)


def cf_problems(path: Path) -> dict[str, list[str]]:
    """The checker's failed checks of ``path``: {"errors": [...], "warnings": [...], "info": [...]}."""
    global _suite
    if _suite is None:
        _suite = CheckSuite()
        with warnings.catch_warnings():  # the IOOS SOS checkers, loaded too, announce their deprecation
            warnings.simplefilter("ignore", DeprecationWarning)
            _suite.load_all_available_checkers()
    ds = _suite.load_dataset(str(path))
    try:
        with _memoized_dataset_queries():
            groups, errors = _suite.run_all(ds, [SUITE], skip_checks=[])[SUITE]
    finally:
        ds.close()
    out = {3: [], 2: [], 1: []}

    def walk(results):
        for r in results:
            v = r.value
            ok = v[0] == v[1] if isinstance(v, tuple) else bool(v)
            if not ok:
                out[r.weight].extend(f"{r.name}: {m}" for m in r.msgs)
            walk(r.children)

    walk(groups)
    assert not errors, f"the checker itself failed on {path}: {errors}"
    return {"errors": out[3], "warnings": out[2], "info": out[1]}


def assert_cf(path: Path) -> None:
    p = cf_problems(path)
    assert p["errors"] == [] and p["warnings"] == [], f"{path.name}: " + "\n".join(p["errors"] + p["warnings"])


SPEC = textwrap.dedent("""\
    name: cf
    system: {n_particles: 48, kn: 1000}
    grid: {delta: [1.5], alpha: [0.5], phi: [0.3], stress: [1, 100], realizations: 1}
    run: {strain: 0.15, transient_strain: 0.05, seed: 3}
    """)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> CampaignDir:
    """A campaign folder with one job of the real engine done, one missing, and its results.nc."""
    spec = parse_spec(yaml.safe_load(SPEC))
    jobs = expand(spec)
    camp = CampaignDir(tmp_path_factory.mktemp("cf") / "camp")
    camp.create()
    run_job(jobs[0].params, camp.paths(jobs[0].job_id).output)
    combine(spec, SPEC, jobs, camp)
    return camp


@pytest.fixture(scope="module")
def job_file(campaign) -> Path:
    (path,) = sorted(campaign.jobs.glob("*.nc"))
    return path


@pytest.fixture(scope="module")
def model_files(tmp_path_factory) -> dict[str, Path]:
    """jamming.nc from `susp fit` and the three `susp predict` outputs."""
    d = tmp_path_factory.mktemp("model")
    results = d / "results.nc"
    write_netcdf(synthetic(3, noise=0.02), results)
    files = {"jamming": d / "jamming.nc", "fines": d / "fines.nc", "coarse": d / "coarse.nc",
             "flow_curve": d / "flow.nc", "psd": d / "psd.nc", "psd_add": d / "psd_add.nc"}
    psd_dir = Path(__file__).resolve().parents[1] / "configs" / "psd"
    argvs = [
        ["fit", results, "--output", files["jamming"]],
        ["predict", "fines", "--delta", 4, "--phi-init", 0.5, "--stress", 1, "--stress", "inf",
         "--output", files["fines"]],
        ["predict", "coarse", "--delta", 2, "--packing", "fitted", "--jamming", files["jamming"],
         "--output", files["coarse"]],
        ["predict", "flow-curve", "--delta", 4, "--alpha", 0.25, "--phi", 0.55, "--output", files["flow_curve"]],
        ["predict", "psd", "--psd", psd_dir / "limestone.csv", "--phi", 0.55, "--output", files["psd"]],
        ["predict", "psd", "--psd", psd_dir / "limestone.csv", "--add", psd_dir / "fine_filler.csv",
         "--packing", "fitted", "--jamming", files["jamming"], "--n-add", 11, "--output", files["psd_add"]],
    ]
    for argv in argvs:
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in argv])
            raise SystemExit(0)
        assert exc.value.code == 0, argv
    return files


def test_job_file_is_cf(job_file):
    assert_cf(job_file)


def test_results_file_is_cf(campaign):
    assert_cf(campaign.results)


@pytest.mark.parametrize("kind", ["jamming", "fines", "coarse", "flow_curve", "psd", "psd_add"])
def test_fit_and_predict_outputs_are_cf(model_files, kind):
    assert_cf(model_files[kind])


def test_memoizing_the_checker_changes_none_of_its_findings(tmp_path, monkeypatch):
    """The same errors, warnings and notes, with and without the memo, on a small file with
    faults of several kinds (unknown units, a dangling and a real auxiliary coordinate, a bad
    standard name, a time axis without a calendar, a dimension without a coordinate, a
    variable without units beside a flag, which only a per-variable answer tells apart)."""
    path = tmp_path / "faulty.nc"
    ds = xr.Dataset(
        {"eta_r": (("sample",), np.arange(4.0), {"units": "1 (eta/eta0)", "coordinates": "strain gone"}),
         "strain": (("sample",), np.linspace(0, 1, 4), {"units": "1", "standard_name": "no_such_name"}),
         "time": (("t",), np.arange(3.0), {"units": "days since 2000-01-01", "axis": "T"}),
         "x": (("x",), np.arange(2.0), {"units": "m", "axis": "X"}),
         "grid": (("t", "x"), np.zeros((3, 2)), {"units": "furlong"}),
         "pressure": (("sample",), np.ones(4)),  # no units: an error only for a geophysical variable
         "flag": (("sample",), np.zeros(4, "i1"), {"flag_values": np.array([0, 1], "i1"),
                                                    "flag_meanings": "flowing jammed"})},
        attrs={"Conventions": "CF-1.8"})
    ds.to_netcdf(path)
    memoized = cf_problems(path)
    monkeypatch.setattr(__import__(__name__), "_memoized_dataset_queries", contextlib.nullcontext)
    assert cf_problems(path) == memoized
    assert memoized["errors"] and memoized["warnings"], "the file's faults should be found (else this tests nothing)"


def test_a_file_from_before_the_conventions_is_cf_once_written_again(tmp_path):
    """Old files (units like '1 (eta/eta0)', int64, variable-length strings, _FillValue on
    coordinates) load as before and come out CF-valid, names and values unchanged."""
    # docs/data/validation/results.nc as shipped until 2026-12-24 (written 2026-12-14, before
    # the conventions; the shipped one has since been rebuilt by --resummarize)
    old = Path(__file__).resolve().parent / "data" / "results_before_conventions.nc"
    before = cf_problems(old)
    assert before["errors"], "the shipped file predates the conventions (else this test tests nothing)"
    with xr.open_dataset(old) as ds:
        ds = ds.load()
    out = tmp_path / "results.nc"
    write_netcdf(ds, out)
    assert_cf(out)
    with xr.open_dataset(out) as back:
        assert set(back.variables) == set(ds.variables) and dict(back.sizes) == dict(ds.sizes)
        for v in ds.variables:
            a, b = ds[v].values, back[v].values
            if a.dtype.kind in "OUS":
                assert list(a.astype(str).ravel()) == list(b.astype(str).ravel()), v
            else:
                np.testing.assert_array_equal(a, b, err_msg=v)


def test_an_old_job_file_still_refreshes_and_combines(tmp_path):
    """A job file written before the conventions (shipped LF_DEM comparison run) is read
    by the summary reader, and its refreshed copy is CF-valid."""
    from susp_cli.jobrun import refresh_summary
    from susp_cli.sweep.storage import read_job_summary

    path, plain = tmp_path / "ref.nc", tmp_path / "plain.nc"
    shutil.copy(DATA / "reference" / "ref_s1.nc", path)
    shutil.copy(path, plain)
    summary = read_job_summary(path)
    assert summary.status == "ok" and summary.values["eta_r"] > 1
    refresh_summary(plain)
    with xr.open_dataset(plain) as ds:
        expected = float(ds["eta_r"])
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds["eta_r"] = ds["eta_r"].copy(data=-1.0)  # so that refresh_summary has a value to correct
    ds.to_netcdf(path)  # as the old code wrote it
    changed = refresh_summary(path)
    assert "eta_r" in changed
    assert_cf(path)
    with xr.open_dataset(path) as back:
        assert float(back["eta_r"]) == expected and abs(expected / summary.values["eta_r"] - 1) < 0.05
        assert "ts_strain" in back.coords and "summary recomputed" in back.attrs["history"].splitlines()[0]


def test_job_file_details(job_file):
    with xr.open_dataset(job_file) as ds:
        for name, (units, long_name) in schema.SUMMARY_VARS.items():
            assert ds[name].attrs == schema.var_attrs(units, long_name), name
        assert ds["eta_r"].attrs["units"] == "1" and ds["eta_r"].attrs["unit_definition"] == "eta/eta0"
        assert ds["N1"].attrs["unit_definition"] == "sigma0 = F0/(6 pi a_S^2)"
        assert ds["wall_time"].attrs["units"] == "s"
        # the strain labels the time series
        assert "ts_strain" in ds.coords and ds["ts_eta_r"].coords["ts_strain"].size == ds.sizes["sample"]
        assert ds["sample"].dtype == np.int32
        assert isinstance(ds["status"].values.item(), str) and ds["status"].values.item() == "ok"
        assert ds.attrs["Conventions"] == "CF-1.8"
        for key in ("title", "institution", "source", "history", "references"):
            assert ds.attrs[key], key
        assert "Rheology of bidisperse non-Brownian suspensions" in ds.attrs["references"]
        assert ds.attrs["code_version"].startswith("0.1.0")
    import netCDF4

    with netCDF4.Dataset(job_file) as raw:
        assert raw["status"].dtype == np.dtype("S1")  # a fixed-length character array
        assert "_FillValue" not in raw["sample"].ncattrs()
        assert "_FillValue" not in raw["ts_strain"].ncattrs()


def test_results_file_details(campaign):
    import netCDF4

    with xr.open_dataset(campaign.results) as ds:
        assert ds["realization"].dtype == np.int32
        assert sorted(ds["status"].values.ravel().tolist()) == ["missing", "ok"]
        ok = ds["status"] == "ok"
        versions = ds["code_version"].values[ok.values]
        assert len(versions) == 1 and versions[0].startswith("0.1.0")
        assert ds["code_version"].values[~ok.values].tolist() == [""]  # no job file, no version
        assert ds["stress"].attrs["unit_definition"] == "sigma0 = F0/(6 pi a_S^2)"
        assert "combined 1 of 2 job files" in ds.attrs["history"]
    with netCDF4.Dataset(campaign.results) as raw:
        for d in schema.DIMS:
            assert "_FillValue" not in raw[d].ncattrs(), d
        for v in ("status", "job_id", "code_version"):
            assert raw[v].dtype == np.dtype("S1"), v


def test_code_version_names_the_commit_in_a_checkout():
    from susp_cli.provenance import code_version

    repo = Path(__file__).resolve().parents[1]
    v = code_version()
    assert v.startswith("0.1.0")
    if (repo / ".git").exists() and shutil.which("git"):
        assert "+g" in v  # the commit, and -dirty where the checkout is modified
