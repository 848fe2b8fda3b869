"""One table of observables (susp_cli.sim.observables) from which every other place is built.

* every entry of the table is in the job files (``ts_<name>`` for a sampled one,
  the summary scalars with their ``_sem``) and in results.nc, with its units;
* adding an entry to the table, or removing one, and nothing else, changes the
  engine's samples, the summary, the job file and results.nc alike (run in a
  fresh interpreter whose table is edited before anything else is imported);
* the sample columns and the accumulator layout are those of the checkpoints
  already written (so they continue bit for bit).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from susp_cli import schema
from susp_cli.sim import engine, observables
from susp_cli.sim.observables import OBSERVABLES, sample_fields, summary_vars

REPO = Path(__file__).resolve().parent.parent

SPEC = textwrap.dedent("""\
    name: obs
    system: {n_particles: 48, kn: 1000}
    grid: {delta: [1.5], alpha: [0.5], phi: [0.3], stress: [1, 100], realizations: 1}
    run: {strain: 0.12, transient_strain: 0.04, seed: 2}
    """)

# The sample columns of every checkpoint and job file written so far: a new
# sampled observable goes after them (or old checkpoints are refused, see jobrun).
LEGACY_SAMPLE_FIELDS = (
    "strain", "time", "shear_rate", "eta_r", "eta_r_hydro", "eta_r_contact",
    "eta_r_hydro_SS", "eta_r_hydro_LS", "eta_r_hydro_LL",
    "eta_r_contact_SS", "eta_r_contact_LS", "eta_r_contact_LL", "eta_r_contact_driven",
    "sigma_xx", "sigma_xy", "sigma_xz", "sigma_yy", "sigma_yz", "sigma_zz",
    "N1", "N2", "pressure", "contacts_per_particle", "frictional_fraction",
    "contacts_SS", "contacts_LS", "contacts_LL",
    "max_overlap", "mean_max_overlap", "kn", "n_steps",
)


# added with polydisperse runs, after the legacy columns: bidisperse checkpoints of before continue
PSD_SAMPLE_FIELDS = tuple(f"{pre}_{k}" for pre in ("eta_r_hydro", "eta_r_contact", "contacts")
                          for k in ("FF", "FM", "FC", "MM", "MC", "CC"))


def test_the_derived_lists_are_the_tables():
    assert engine.SAMPLE_FIELDS == sample_fields() == LEGACY_SAMPLE_FIELDS + PSD_SAMPLE_FIELDS
    assert observables.PSD_ONLY_FIELDS == PSD_SAMPLE_FIELDS
    assert schema.SUMMARY_VARS == summary_vars()
    names = [o.name for o in OBSERVABLES]
    assert len(names) == len(set(names))
    for o in OBSERVABLES:
        assert o.sample is not None or o.in_summary, o.name  # every entry is output somewhere
        assert o.units and o.long_name, o.name
        assert o.sem in (None, "strain", "time") and (o.steady is not None or o.sem is None), o.name
        assert isinstance(o.steady, str) is False or o.steady in ("strain", "time"), o.name
        if isinstance(o.steady, str):
            assert o.sample is not None, o.name  # a mean of its samples
    # the accumulator layout of the engine, as checkpoints of runs in flight hold it
    assert (engine.A_TIME, engine.A_STRAIN, engine.A_NCON, engine.A_NFRIC, engine.A_OVSUM, engine.A_OVMAX,
            engine.A_STEPS, engine.N_ACC, engine.N_OBS) == (0, 1, 21, 27, 33, 34, 35, 36, 19)


def test_every_entry_is_in_the_job_file_and_results_nc_with_its_units(tmp_path):
    from susp_cli.jobrun import run_job
    from susp_cli.spec import parse_spec
    from susp_cli.sweep.grid import expand
    from susp_cli.sweep.storage import CampaignDir, combine

    spec = parse_spec(yaml.safe_load(SPEC))
    jobs = expand(spec)
    camp = CampaignDir(tmp_path / "camp")
    camp.create()
    run_job(jobs[0].params, camp.paths(jobs[0].job_id).output)
    combine(spec, SPEC, jobs, camp)
    with xr.open_dataset(camp.paths(jobs[0].job_id).output) as job, xr.open_dataset(camp.results) as res:
        for o in OBSERVABLES:
            if o.sample is not None:
                ts = job[f"ts_{o.name}"]
                assert ts.dims == ("sample",) and ts.size > 5, o.name
                assert ts.attrs["units"] == schema.cf_units(o.units)["units"], o.name
                assert schema.display_units(ts.attrs) == schema.display_units(schema.cf_units(o.units))
            names = ([o.name] if o.in_summary else []) + ([f"{o.name}_sem"] if o.sem else [])
            for name in names:
                want = schema.var_attrs(o.units, schema.SUMMARY_VARS[name][1])
                assert job[name].dims == () and job[name].attrs == want, name
                in_res = want if name not in schema.F0_UNIT_VARS else {  # NaN at the limits: it says so
                    **want, "long_name": schema.limit_nan_note(want["long_name"], name)}
                assert res[name].dims == schema.DIMS and res[name].attrs == in_res, name
                point = res[name].sel(**jobs[0].point).values
                assert point == job[name].values or (np.isnan(point) and np.isnan(job[name].values)), name
        # nothing in the files that the table does not declare
        summary = {v for v in job.data_vars if job[v].dims == () and v != "status"}
        assert summary == set(schema.SUMMARY_VARS)
        assert {v[3:] for v in job.variables if v.startswith("ts_")} == set(sample_fields())
        assert set(res.data_vars) == set(schema.SUMMARY_VARS) | set(schema.RESULT_STRINGS) | set(schema.RATIO_VARS)
        # the stresses per imposed stress: every summary stress, nothing else
        assert {"N1_over_stress", "N2_over_stress_sem", "pressure_over_stress"} <= set(schema.RATIO_VARS)


EDITED_TABLE = textwrap.dedent("""\
    import json, sys
    from pathlib import Path

    import numpy as np

    # edit the table first, as a developer edits susp_cli/sim/observables.py: one entry
    # added (the particle shear stress, a time mean with its standard error), one removed (N2)
    from susp_cli.sim import observables as o
    o.OBSERVABLES.append(o.Observable(
        "sigma_xy_particles", "sigma0", "particle shear stress sigma_xy, steady-state mean",
        sample=lambda v: v.per_time("sigma")[1], steady="time", sem="time"))
    o.OBSERVABLES[:] = [e for e in o.OBSERVABLES if e.name != "N2"]

    import xarray as xr
    import yaml
    from susp_cli import schema
    from susp_cli.jobrun import run_job
    from susp_cli.sim import engine
    from susp_cli.spec import parse_spec
    from susp_cli.sweep.grid import expand
    from susp_cli.sweep.storage import CampaignDir, combine

    spec_text, out = sys.argv[1], Path(sys.argv[2])
    spec = parse_spec(yaml.safe_load(spec_text))
    jobs = expand(spec)
    camp = CampaignDir(out)
    camp.create()
    run_job(jobs[0].params, camp.paths(jobs[0].job_id).output)
    combine(spec, spec_text, jobs, camp)
    job = xr.open_dataset(camp.paths(jobs[0].job_id).output)
    res = xr.open_dataset(camp.results)
    # the same mean computed here from the job file's own series
    strain = job["ts_strain"].values
    dt = np.diff(np.concatenate([[0.0], job["ts_time"].values]))
    sel = np.concatenate([[0.0], strain[:-1]]) >= jobs[0].params.transient_strain - 1e-9  # samples that start past it
    mean = float(np.sum(job["ts_sigma_xy"].values[sel] * dt[sel]) / dt[sel].sum())
    print(json.dumps({
        "sample_fields": list(engine.SAMPLE_FIELDS),
        "summary_vars": list(schema.SUMMARY_VARS),
        "job_vars": sorted(job.variables),
        "results_vars": sorted(res.data_vars),
        "job_attrs": {k: job[k].attrs for k in ("sigma_xy_particles", "sigma_xy_particles_sem",
                                                "ts_sigma_xy_particles")},
        "results_attrs": {k: res[k].attrs for k in ("sigma_xy_particles", "sigma_xy_particles_sem")},
        "value": float(job["sigma_xy_particles"]), "expected": mean,
        "in_results": float(res["sigma_xy_particles"].sel(**jobs[0].point)),
        "sem": float(job["sigma_xy_particles_sem"]),
    }))
    """)


def test_adding_or_removing_a_table_entry_changes_every_place(tmp_path):
    script = tmp_path / "edited.py"
    script.write_text(EDITED_TABLE)
    r = subprocess.run([sys.executable, str(script), SPEC, str(tmp_path / "camp")], capture_output=True,
                       text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert r.returncode == 0, r.stderr[-3000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    # added: a column of the samples, a time series, a summary value with its error, a results variable
    assert got["sample_fields"] == ([f for f in LEGACY_SAMPLE_FIELDS if f != "N2"] + list(PSD_SAMPLE_FIELDS)
                                    + ["sigma_xy_particles"])
    assert "sigma_xy_particles" in got["summary_vars"] and "sigma_xy_particles_sem" in got["summary_vars"]
    for name in ("sigma_xy_particles", "sigma_xy_particles_sem", "ts_sigma_xy_particles"):
        assert name in got["job_vars"], name
    for name in ("sigma_xy_particles", "sigma_xy_particles_sem"):
        assert name in got["results_vars"], name
        for attrs in (got["job_attrs"][name], got["results_attrs"][name]):
            assert attrs["units"] == "1" and attrs["unit_definition"] == "sigma0 = F0/(6 pi a_S^2)"
    assert got["job_attrs"]["ts_sigma_xy_particles"]["long_name"].startswith("time series: ")
    assert got["value"] == pytest.approx(got["expected"], rel=1e-12) and got["in_results"] == got["value"]
    assert got["sem"] > 0
    # removed: nowhere
    for name in ("N2", "N2_sem", "ts_N2"):
        assert name not in got["sample_fields"] + got["summary_vars"] + got["job_vars"] + got["results_vars"]


def test_a_checkpoint_of_another_sample_layout_is_not_continued(tmp_path):
    """A checkpoint whose sample columns differ (written by a version with another table)
    is refused rather than misread; one without the record (written before it) is read."""
    from susp_cli import jobrun
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=1.5, alpha=0.5, phi=0.3, stress=1.0, n_particles=48, strain=0.2, transient_strain=0.05, seed=1)
    st = engine.initial_state(p)
    st.samples = np.zeros((2, len(engine.SAMPLE_FIELDS)))
    ck = tmp_path / "a.ckpt"
    jobrun.save_checkpoint(ck, p, st)
    assert jobrun.inspect_checkpoint(ck, p)[0] is not None
    with np.load(ck) as z:
        d = {k: z[k] for k in z.files}
    legacy = {k: v for k, v in d.items() if k != "sample_fields"}
    np.savez(tmp_path / "legacy.npz", **legacy)
    assert jobrun.inspect_checkpoint(tmp_path / "legacy.npz", p)[0] is not None
    d["sample_fields"] = np.array(list(engine.SAMPLE_FIELDS[:-1]) + ["something_else"])
    np.savez(tmp_path / "other.npz", **d)
    state, why = jobrun.inspect_checkpoint(tmp_path / "other.npz", p)
    assert state is None and "other time-series columns" in why


def test_a_bidisperse_checkpoint_of_before_the_psd_columns_continues(tmp_path):
    """A bidisperse checkpoint with the columns of before polydisperse runs gets
    the PSD-only columns as NaN (what a bidisperse run writes there) and keeps its
    samples; a polydisperse run's checkpoint must have them."""
    from susp_cli import jobrun
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=1.5, alpha=0.5, phi=0.3, stress=1.0, n_particles=48, strain=0.2, transient_strain=0.05, seed=1)
    st = engine.initial_state(p)
    rng = np.random.default_rng(0)
    st.samples = rng.random((3, len(engine.SAMPLE_FIELDS)))
    old_cols = [engine.SAMPLE_FIELDS.index(f) for f in LEGACY_SAMPLE_FIELDS]
    ck = tmp_path / "a.ckpt"
    jobrun.save_checkpoint(ck, p, st)
    with np.load(ck) as z:
        d = {k: z[k] for k in z.files}
    d["samples"] = st.samples[:, old_cols]
    d["sample_fields"] = np.array(LEGACY_SAMPLE_FIELDS)
    np.savez(tmp_path / "old.npz", **d)
    got, why = jobrun.inspect_checkpoint(tmp_path / "old.npz", p)
    assert got is not None, why
    np.testing.assert_array_equal(got.samples[:, old_cols], st.samples[:, old_cols])
    new_cols = [engine.SAMPLE_FIELDS.index(f) for f in PSD_SAMPLE_FIELDS]
    assert np.isnan(got.samples[:, new_cols]).all()
    del d["sample_fields"]  # and before the columns were stored at all
    np.savez(tmp_path / "older.npz", **d)
    assert jobrun.inspect_checkpoint(tmp_path / "older.npz", p)[0] is not None


def test_an_ab2_checkpoint_of_before_keeps_its_last_step(tmp_path):
    """AB2 keeps the last step's observables in the checkpoint: one of before
    (SS, LS, LL in three entries per block) continues with them at FF, FC, CC,
    so that its next step extrapolates from the same values."""
    from susp_cli import jobrun
    from susp_cli.sim.engine import O_CON, O_HYD, O_LFDEM, O_SIG, Simulation
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=1.5, alpha=0.5, phi=0.3, stress=1.0, n_particles=48, strain=0.03, transient_strain=0.0,
                  seed=1, integrator="ab2", output_interval=0.01)
    st = Simulation(p).run()
    assert st.ab_obs.size == engine.N_OBS and np.any(st.ab_obs[O_HYD] != 0)
    ck = tmp_path / "a.ckpt"
    jobrun.save_checkpoint(ck, p, st)
    with np.load(ck) as z:
        d = {k: z[k] for k in z.files}
    keep = [engine.SAMPLE_FIELDS.index(f) for f in LEGACY_SAMPLE_FIELDS]
    d["samples"] = st.samples[:, keep]
    d["sample_fields"] = np.array(LEGACY_SAMPLE_FIELDS)
    idx = [0, 2, 5]
    d["ab_obs"] = np.concatenate([st.ab_obs[O_SIG], st.ab_obs[O_HYD][idx], st.ab_obs[O_CON][idx],
                                  np.atleast_1d(st.ab_obs[O_LFDEM])])
    np.savez(tmp_path / "old.npz", **d)
    got, why = jobrun.inspect_checkpoint(tmp_path / "old.npz", p)
    assert got is not None, why
    np.testing.assert_array_equal(got.ab_obs, st.ab_obs)
    np.testing.assert_array_equal(got.samples[:, keep], st.samples[:, keep])


def test_sample_integrals_divide_like_the_engine():
    acc = np.zeros(engine.N_ACC)
    layout = observables.accumulator_layout()
    acc[layout["time"]] = 2.0
    acc[layout["strain"]] = 0.0  # a sample without strain: per-strain values are NaN, eta_r inf
    acc[layout["hydro"]] = [1.0, 0.0, 2.0, 0.0, 0.0, 3.0]  # SS, LS, LL at FF, FC, CC

    class S:
        strain, time, kn = 1.0, 2.0, 10.0

    row = observables.sample_row(observables.SampleIntegrals(acc, layout, S, 1.0, 48))
    assert np.isinf(row["eta_r"]) and np.isnan(row["eta_r_hydro"]) and np.isnan(row["eta_r_hydro_SS"])
    assert set(row) == set(engine.SAMPLE_FIELDS)


def test_the_steady_state_starts_with_the_first_sample_after_the_transient():
    """A sample ends at the first step past its boundary, a little beyond it: the
    one that ends at the transient (strain 0.04 + a step) is transient, not steady.
    It used to be averaged in, and it is the sample right after the last stiffness
    change (kn is steered until the transient's end), where the stress can
    overshoot: 5 % of eta_r in a shipped claim5 job."""
    from susp_cli.sim.engine import SimState, summarize
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=1.5, alpha=0.5, phi=0.3, stress=2.0, n_particles=48, strain=0.08, transient_strain=0.04,
                  seed=1, output_interval=0.01)
    col = engine.SAMPLE_FIELDS.index
    ends = 0.01 * np.arange(1, 9) + 3e-5  # each sample overshoots its boundary by a step
    dt = np.full(8, 0.01)
    dt[3] = 0.5  # the sample from 0.03 to 0.04: slow, as right after a kn step
    S = np.ones((8, len(engine.SAMPLE_FIELDS)))
    S[:, col("strain")] = ends
    S[:, col("time")] = np.cumsum(dt)
    dg = np.diff(np.r_[0.0, ends])
    S[:, col("eta_r")] = p.stress * dt / dg
    st = SimState(pos=np.zeros((48, 3)), radius=np.ones(48), species=np.zeros(48), L=10.0, strain=ends[-1],
                  samples=S, status="ok")
    summ = summarize(p, st)
    assert summ["eta_r"] == pytest.approx(p.stress * dt[4:].sum() / dg[4:].sum(), rel=1e-12)
    assert summ["eta_r_std"] == pytest.approx(np.std(S[4:, col("eta_r")]), rel=1e-12)
    np.testing.assert_array_equal(observables.steady_samples(ends, 0.04), [False] * 4 + [True] * 4)
    # a transient of 0 keeps every sample
    assert observables.steady_samples(ends, 0.0).all()


def test_eta_r_std_says_it_is_the_spread_of_the_samples():
    """eta_r_std is np.std of the steady-state samples ts_eta_r, each a mean over one
    output_interval of strain (0.01): far narrower than the spread of the per-step values
    that LF_DEM writes, which its long name ('the instantaneous eta_r') promised."""
    units, long_name = summary_vars()["eta_r_std"]
    assert "instantaneous eta_r in" not in long_name
    assert "samples" in long_name and "output_interval" in long_name


def test_steady_halves_splits_the_steady_state_and_weights_by_strain():
    """The two halves of the steady state (samples starting at or past the transient,
    split halfway to the end): a constant series gives the same value twice, a
    linear drift the means of its two halves, and a sample's weight is its strain."""
    from susp_cli.sim.observables import steady_halves

    strain_end = np.round(np.arange(0.05, 6.0001, 0.05), 10)
    assert steady_halves(strain_end, np.full(strain_end.size, 7.0), 2.0) == (7.0, 7.0)
    start = np.concatenate([[0.0], strain_end[:-1]])
    drift = 100.0 - 10.0 * start  # falls by 10 per unit strain
    first, second = steady_halves(strain_end, drift, 2.0)
    assert first == pytest.approx(100 - 10 * np.mean(start[(start >= 2) & (start < 4)]), rel=1e-12)
    assert second == pytest.approx(100 - 10 * np.mean(start[start >= 4]), rel=1e-12)
    assert first - second == pytest.approx(20.0, rel=1e-9)
    # unequal samples: the long one counts by its strain, not once
    ends = np.array([1.0, 2.0, 3.0, 3.5, 4.0, 6.0])
    vals = np.array([0.0, 0.0, 1.0, 2.0, 3.0, 10.0])
    first, second = steady_halves(ends, vals, 2.0)
    assert first == pytest.approx((1.0 * 1 + 2.0 * 0.5 + 3.0 * 0.5) / 2.0)  # samples starting at 2, 3, 3.5
    assert second == 10.0  # the sample from 4 to 6


def test_a_job_file_reports_its_stationarity_and_the_layering_of_each_species(tmp_path):
    """eta_r_late_over_early is steady_halves' ratio of the job's own series, and each
    layer_order_* is structure.layering of that species' final centres (brute force over
    the harmonics here), so `susp show` and results.nc carry what docs/validation.md checks."""
    from susp_cli.jobrun import run_job
    from susp_cli.spec import parse_spec
    from susp_cli.sweep.grid import expand

    spec = parse_spec(yaml.safe_load(SPEC))
    job = expand(spec)[0]
    out = tmp_path / "job.nc"
    run_job(job.params, out)
    with xr.open_dataset(out) as ds:
        early, late = observables.steady_halves(ds["ts_strain"].values, ds["ts_eta_r"].values,
                                                job.params.transient_strain)
        assert float(ds["eta_r_late_over_early"]) == pytest.approx(late / early, rel=1e-12)
        L, pos, rad, sp = float(ds.attrs["box_length"]), ds["final_pos"].values, ds["radius"].values, ds["species"].values
        for name, k in (("large", 1), ("small", 0)):
            sel = sp == k
            a = rad[sel].min()
            for ax, axis in (("y", 1), ("z", 2)):
                m = np.arange(1, int(L / a) + 1)
                brute = max(abs(np.mean(np.exp(2j * np.pi * mm * pos[sel, axis] / L))) ** 2 for mm in m)
                assert float(ds[f"layer_order_{ax}_{name}"]) == pytest.approx(brute, rel=1e-9), (ax, name)
