"""Campaigns over particle size distributions (issue 13): ``system.psd`` in a spec.

* the spec: PSDs read and checked at load time (a CSV relative to the spec's
  folder, log-normal, normal), grid.delta/alpha neither needed nor allowed,
  every bad input one path-named line;
* the jobs: psd x phi x stress x realization, distinct ids, each PSD job's id
  apart from its equivalent bidisperse twin's (the PSD is part of the identity),
  bidisperse ids as before;
* a tiny campaign of the real engine through ``susp run`` (and a rerun that
  computes nothing), ``susp show``, ``susp fit`` and ``susp plot``, checked
  against the job files; the results and jamming files are CF-valid.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from cli_helpers import run
from susp_cli.errors import InputError
from susp_cli.model.psd import lognormal_psd, read_psd_csv
from susp_cli.schema import PSD_DIMS, PSD_VARS
from susp_cli.sim.params import params_from_json
from susp_cli.sim.polydisperse import psd_state_point, psd_summary
from susp_cli.spec import load_spec, parse_spec
from susp_cli.sweep.grid import expand, job_id, realization_seed

REPO = Path(__file__).resolve().parent.parent
PSD_CSV = REPO / "configs" / "psd" / "limestone.csv"

BASE = {"name": "p",
        "system": {"n_particles": 200,
                   "psd": [{"name": "ln020", "lognormal": [10, 0.2], "n_classes": 20},
                           {"name": "ln035", "lognormal": [10, 0.35], "n_classes": 20}]},
        "grid": {"phi": [0.40, 0.45], "stress": [0, math.inf], "realizations": 2},
        "run": {"strain": 0.05, "transient_strain": 0.01}}


def edited(**paths):
    """BASE with ``{"system.psd.0.lognormal": value}``-style edits (value None deletes the key)."""
    d = copy.deepcopy(BASE)
    for path, value in paths.items():
        *keys, last = path.split(".")
        node = d
        for k in keys:
            node = node[int(k)] if k.isdigit() else node[k]
        if value is None:
            del node[last]
        else:
            node[last] = value
    return d


# ----------------------------------------------------------------------------- the spec


def test_a_psd_spec_resolves_each_distribution_to_its_equivalent_mixture():
    spec = parse_spec(BASE)
    assert spec.is_psd and spec.grid.delta is None and spec.grid.alpha is None
    names = [pt.name for pt in spec.psd_points]
    assert names == ["ln020", "ln035"]
    for pt, sigma in zip(spec.psd_points, (0.2, 0.35)):
        want = psd_state_point(lognormal_psd(10, sigma, n_classes=20))
        assert pt.fields["delta"] == want["delta"] and pt.fields["alpha"] == want["alpha"]
        assert pt.fields["psd"].radius == want["psd"].radius and pt.fields["psd"].name == pt.name
    # a broader PSD has a larger equivalent size ratio
    assert spec.psd_points[1].fields["delta"] > spec.psd_points[0].fields["delta"] > 1


def test_a_psd_file_is_read_relative_to_the_spec_folder(tmp_path, monkeypatch):
    folder = tmp_path / "specs"
    (folder / "data").mkdir(parents=True)
    (folder / "data" / "lime.csv").write_text(PSD_CSV.read_text())
    (folder / "s.yaml").write_text(textwrap.dedent("""\
        name: f
        system: {n_particles: 4000, psd: [{name: lime, file: data/lime.csv}]}
        grid: {phi: [0.5], stress: [1]}
        """))
    monkeypatch.chdir(tmp_path)  # elsewhere: the path is the spec's folder's, not the current one's
    spec, _ = load_spec(folder / "s.yaml")
    (pt,) = spec.psd_points
    assert pt.fields["delta"] == psd_state_point(read_psd_csv(str(PSD_CSV)))["delta"]


def test_a_bidisperse_spec_serialises_as_before():
    spec = parse_spec({"name": "b", "grid": {"delta": [4], "alpha": [0.5], "phi": [0.55], "stress": [1]},
                       "system": {"n_particles": 700}})
    data = json.loads(spec.model_dump_json())
    assert "psd" not in data["system"] and data["grid"]["delta"] == [4.0]
    assert not spec.is_psd and spec.psd_points == []


@pytest.mark.parametrize("data,message", [
    (edited(**{"grid.delta": [4]}), "grid.delta: not with system.psd"),
    (edited(**{"grid.alpha": 0.5}), "grid.alpha: not with system.psd"),
    (edited(**{"system.n_particles_by_delta": {4: 900}}), "system.n_particles_by_delta: not with system.psd"),
    (edited(**{"system.psd.0.file": "x.csv"}), "system.psd[0]: give exactly one of file, lognormal, normal "
                                               "(got file, lognormal)"),
    (edited(**{"system.psd.1.lognormal": None}), "system.psd[1]: give exactly one of file, lognormal, normal "
                                                 "(got none)"),
    (edited(**{"system.psd.0.lognormal": [10]}), "system.psd[0].lognormal = [10]: must be a list of two finite"),
    (edited(**{"system.psd.0.lognormal": [10, 0]}), "system.psd[0].lognormal SIGMA_LN = 0.0: must be in (0, 3]"),
    (edited(**{"system.psd.0.lognormal": [10, 3]}), "system.psd[0] (ln020): its equivalent bidisperse mixture"),
    (edited(**{"system.psd.0.normal": [10, 20], "system.psd.0.lognormal": None}),
     "system.psd[0].normal SD = 20.0: must be in (0, MEAN = 10]"),
    (edited(**{"system.psd.0.n_classes": 500}), "system.psd[0].n_classes = 500: must be an integer in [2, 200]"),
    (edited(**{"system.psd.0.size_unit": "inch"}), "system.psd[0].size_unit = inch: unknown length unit"),
    (edited(**{"system.psd.1.name": "ln020"}), "system.psd[1].name = 'ln020': duplicate name"),
    (edited(**{"system.psd.0.name": "a b"}), "system.psd[0].name = 'a b': must start with a letter or digit"),
    (edited(**{"system.psd.0.name": None}), "system.psd[0].name: missing"),
    (edited(**{"system.psd.0.d50": 3}), "system.psd[0].d50: unknown key; allowed keys: name, file, lognormal"),
    (edited(**{"system.psd": []}), "system.psd: must not be empty"),
    (edited(**{"system.psd.0.file": "nope.csv", "system.psd.0.lognormal": None}),
     "system.psd[0].file = nope.csv: file not found"),
    (edited(**{"system.n_particles": 20}), "system.n_particles = 20: L = "),
])
def test_bad_psd_specs_name_the_yaml_path_in_one_line(data, message):
    with pytest.raises(InputError) as exc:
        parse_spec(data)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_the_box_check_uses_each_realizations_draw():
    # an N that fits realization 0's draw but not a later one's (the largest radius drawn
    # differs by seed): the spec is refused, naming that realization
    from susp_cli.sim.composition import psd_box_too_small

    pp = parse_spec(BASE).psd_points[1].fields["psd"]
    seeds = [realization_seed(1, r) for r in range(8)]
    for n in range(20, 200):
        fits = [psd_box_too_small(n, pp.radius, pp.volume_fraction, 0.45, s) is None for s in seeds]
        if fits[0] and not all(fits):
            break
    else:
        pytest.fail("no N separates the seeds' draws")
    bad = fits.index(False)
    one = {"system.n_particles": n, "grid.phi": [0.45], "system.psd": [BASE["system"]["psd"][1]]}
    parse_spec(edited(**one, **{"grid.realizations": bad}))  # the first `bad` realizations fit
    with pytest.raises(InputError, match=rf"system.n_particles = {n}: .*realization {bad}\)"):
        parse_spec(edited(**one, **{"grid.realizations": bad + 1}))


# ----------------------------------------------------------------------------- the jobs


def test_a_psd_spec_gives_psd_x_phi_x_stress_x_realization_jobs_with_distinct_ids():
    spec = parse_spec(BASE)
    jobs = expand(spec)
    assert len(jobs) == 2 * 2 * 2 * 2 and len({j.job_id for j in jobs}) == len(jobs)
    assert {tuple(j.point) for j in jobs} == {("psd", "phi", "stress", "realization")}
    assert {(j.psd, j.phi, j.stress, j.realization) for j in jobs} == {
        (p, f, s, r) for p in ("ln020", "ln035") for f in (0.4, 0.45) for s in (0.0, math.inf) for r in (0, 1)}
    for j in jobs:
        assert j.params.psd is not None and j.params.psd.name == j.psd
        assert j.params.n_particles == 200 and j.params.seed == realization_seed(1, j.realization)
        assert job_id(j.params) == j.job_id
        # the PSD is part of the identity: its equivalent bidisperse twin is another job
        twin = j.params.model_copy(update={"psd": None})
        assert job_id(twin) != j.job_id
    # the same PSD in another campaign (other phi) shares the jobs it has in common
    other = expand(parse_spec(edited(**{"grid.phi": [0.45, 0.5]})))
    assert {j.job_id for j in jobs if j.phi == 0.45} == {j.job_id for j in other if j.phi == 0.45}


# contact_strain_forcing: contact is the physics of e9d4889 (the parameter's neutral value, left out of ids)
BIDISPERSE = {"name": "b", "system": {"n_particles": 700, "contact_strain_forcing": "contact"},
              "grid": {"delta": [2, 4], "alpha": [0, 0.5], "phi": [0.55], "stress": [0, 10, math.inf],
                       "realizations": 2}}
# computed by the code before campaigns over PSDs (commit e9d4889): the ids; the spec_json of results.nc
# (with the key contact_strain_forcing added since)
BIDISPERSE_IDS_SHA256 = "7a391090b666077271c4283c4bfe01cecad340189cdf526e854a35c19e175400"
BIDISPERSE_JSON_START = ('{"name":"b","system":{"n_particles":700,"mu":1.0,"kn":null,"kt_ratio":0.5,'
                         '"target_overlap":0.03,"lub_max_gap":0.5,"lub_regularization":0.001,'
                         '"contact_lever":"contact_point","contact_strain_forcing":"contact","n_particles_by_delta":{}},'
                         '"grid":{"delta":[2.0,4.0],'
                         '"alpha":[0.0,0.5],"phi":[0.55],"stress":[0.0,10.0,Infinity],"realizations":2},')


def test_bidisperse_job_ids_and_spec_json_are_unchanged():
    spec = parse_spec(BIDISPERSE)
    ids = [j.job_id for j in expand(spec)]
    assert ids[:2] == ["92b2e00e7b2d8b25", "2a23e66ffde2b07c"] and ids[-1] == "64d856c54cfde362"
    assert hashlib.sha256(" ".join(ids).encode()).hexdigest() == BIDISPERSE_IDS_SHA256
    assert spec.model_dump_json().startswith(BIDISPERSE_JSON_START)
    assert all(j.psd is None and set(j.point) == {"delta", "alpha", "phi", "stress", "realization"}
               for j in expand(spec))


# ----------------------------------------------------------------------------- a tiny campaign, end to end

TINY = textwrap.dedent("""\
    name: tiny-psd
    system:
      n_particles: 150
      psd:
        - {name: ln020, lognormal: [10, 0.2], n_classes: 20}
        - {name: ln035, lognormal: [10, 0.35], n_classes: 20}
    grid: {phi: [0.4, 0.45], stress: [0, .inf], realizations: 1}
    run: {strain: 0.05, transient_strain: 0.01, checkpoint_interval: 0.05}
    execution: {workers: 1, threads_per_worker: 1}
    """)


def susp(*args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "susp_cli.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=600)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("psdcamp")
    (d / "tiny.yaml").write_text(TINY)
    r = susp("run", "tiny.yaml", "--output", "out", cwd=d)
    assert r.returncode == 0, r.stdout + r.stderr
    return d


def load(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def job_files(d: Path) -> dict[tuple, xr.Dataset]:
    """(psd, phi, stress) -> job file, from the files' own parameters."""
    out = {}
    for p in sorted((d / "out" / "jobs").glob("*.nc")):
        ds = load(p)
        params = params_from_json(ds.attrs["params_json"])
        out[(params.psd.name, params.phi, params.stress)] = ds
    return out


def test_results_of_a_psd_campaign_are_over_psd_phi_stress_realization(campaign):
    res = load(campaign / "out" / "results.nc")
    jobs = job_files(campaign)
    assert len(jobs) == 8
    assert tuple(res["eta_r"].dims) == PSD_DIMS
    assert list(res["psd"].values) == ["ln020", "ln035"] and "delta" not in res.dims and "alpha" not in res.dims
    assert list(res["status"].values.ravel()) == ["ok"] * 8
    for (name, phi, stress), job in jobs.items():
        point = res.sel(psd=name, phi=phi, stress=stress, realization=0)
        assert float(point["eta_r"]) == float(job["eta_r"])
        assert float(point["radius_moment_3"]) == float(job["radius_moment_3"])
        assert job.attrs["psd_name"] == name
        params = params_from_json(job.attrs["params_json"])
        assert float(res["delta"].sel(psd=name)) == params.delta
        assert float(res["alpha"].sel(psd=name)) == params.alpha
        assert float(res["psd_a_s"].sel(psd=name)) == pytest.approx(float(job.attrs["psd_a_s"]), rel=1e-12)
        assert str(point["job_id"].values) == job_id(params)
    assert res["psd_a_s"].attrs["units"] == "um"
    for k, sigma in enumerate((0.2, 0.35)):
        want = psd_summary(lognormal_psd(10, sigma, n_classes=20))
        for v in PSD_VARS:
            assert float(res[v].values[k]) == pytest.approx(want[v], rel=1e-12), v


def test_a_rerun_computes_nothing(campaign):
    before = {p.name: p.stat().st_mtime_ns for p in (campaign / "out" / "jobs").glob("*.nc")}
    r = susp("run", "tiny.yaml", "--output", "out", cwd=campaign)
    assert r.returncode == 0, r.stderr
    assert "all 8 jobs are done" in r.stdout
    assert {p.name: p.stat().st_mtime_ns for p in (campaign / "out" / "jobs").glob("*.nc")} == before
    dry = susp("run", "tiny.yaml", "--output", "out", "--dry-run", cwd=campaign)
    assert dry.returncode == 0 and "ln035" in dry.stdout and "to run: 0" in dry.stdout


def test_show_tabulates_each_psd(campaign, capsys, monkeypatch):
    monkeypatch.chdir(campaign)
    code, out, err = run(["show", "out/results.nc"], capsys)
    assert code == 0, err
    jobs = job_files(campaign)
    for (name, phi, stress), job in jobs.items():
        assert f"{float(job['eta_r']):.4g}" in out
    rows = [line for line in out.splitlines() if line.strip("│ ").startswith(("ln020", "ln035"))]
    assert len(rows) == 2 + 2 * 2  # the PSD table, then one row per (psd, phi)


def test_fit_gives_the_jamming_points_per_psd(campaign, capsys, monkeypatch):
    monkeypatch.chdir(campaign)
    code, out, err = run(["fit", "out/results.nc", "--output", "jam.nc"], capsys)
    assert code == 0, err
    jam = load(campaign / "jam.nc")
    assert tuple(jam["phi_j0"].dims) == ("psd",) and list(jam["psd"].values) == ["ln020", "ln035"]
    jobs = job_files(campaign)
    res = load(campaign / "out" / "results.nc")
    for name in ("ln020", "ln035"):
        assert float(jam["delta"].sel(psd=name)) == float(res["delta"].sel(psd=name))
        for var, stress in (("phi_j0", 0.0), ("phi_jmu", math.inf)):
            # two flowing points: the line eta_r^-1/2 = a + b phi through both, phi_J where it is 0
            (p1, y1), (p2, y2) = [(phi, float(jobs[(name, phi, stress)]["eta_r"]) ** -0.5) for phi in (0.4, 0.45)]
            want = p1 - y1 * (p2 - p1) / (y2 - y1)
            assert float(jam[var].sel(psd=name)) == pytest.approx(want, rel=1e-9), (name, var)
    code, _, err = run(["fit", "out/results.nc", "--plot", "j.png"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--plot: not for out/results.nc, a campaign over PSDs" in err
    assert not (campaign / "j.png").exists()
    code, _, err = run(["predict", "coarse", "--delta", "2", "--packing", "fitted", "--jamming", "jam.nc"], capsys)
    assert code == 2 and "--jamming = jam.nc: holds jamming points per psd" in err


@pytest.mark.parametrize("argv", [
    ["--kind", "flow-curve", "--phi", "0.45"],
    ["--kind", "flow-curve", "--per", "phi", "--psd", "ln035"],
    ["--kind", "eta-phi", "--stress", "inf"],
])
def test_plot_draws_a_psd_campaign(campaign, capsys, monkeypatch, argv):
    monkeypatch.chdir(campaign)
    target = campaign / f"fig_{abs(hash(tuple(argv)))}.png"
    code, out, err = run(["plot", "out/results.nc", *argv, "--plot", str(target)], capsys)
    assert code == 0, err
    assert target.stat().st_size > 1000


def test_plot_curves_are_the_job_values(campaign):
    from susp_cli.commands.plot import make_figure

    jobs = job_files(campaign)
    fig = make_figure(str(campaign / "out" / "results.nc"), "eta-phi", stress=0.0)
    (ax,) = fig.axes
    lines = {c.get_label(): c.lines[0] for c in ax.containers}  # the error-bar series
    assert set(lines) == {"PSD ln020", "PSD ln035"}
    for name in ("ln020", "ln035"):
        x, y = lines[f"PSD {name}"].get_data()
        assert list(x) == [0.4, 0.45]
        assert list(y) == [float(jobs[(name, phi, 0.0)]["eta_r"]) for phi in (0.4, 0.45)]


@pytest.mark.parametrize("argv,message", [
    (["--kind", "eta-alpha", "--stress", "0"], "--kind eta-alpha: not for out/results.nc, a campaign over PSDs"),
    (["--kind", "contacts"], "--kind contacts: not for out/results.nc, a campaign over PSDs"),
    (["--kind", "flow-curve", "--per", "alpha"], "--per = alpha: must be psd or phi"),
    (["--kind", "flow-curve", "--per", "phi"], "--psd: required for a flow curve per phi"),
    (["--kind", "flow-curve", "--per", "phi", "--psd", "nope"], "--psd = nope: not in the dataset"),
    (["--kind", "flow-curve", "--delta", "2"], "--delta: not used by --kind flow-curve"),
])
def test_plot_refuses_what_a_psd_file_cannot_show_in_one_line(campaign, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(campaign)
    code, _, err = run(["plot", "out/results.nc", *argv, "--plot", "x.png"], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not (campaign / "x.png").exists()


def test_psd_results_and_jamming_files_are_cf(campaign, capsys, monkeypatch):
    from test_cf import assert_cf

    monkeypatch.chdir(campaign)
    code, _, err = run(["fit", "out/results.nc", "--output", "jam_cf.nc"], capsys)
    assert code == 0, err
    assert_cf(campaign / "out" / "results.nc")
    assert_cf(campaign / "jam_cf.nc")
