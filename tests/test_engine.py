"""Short stress-controlled simulations: invariants of the time loop.

Small systems and short strains keep this file within a minute or two; the
physics checks against LF_DEM live in benchmarks/ and docs/validation.md.
"""

import math

import numpy as np
import pytest

from susp_cli.jobrun import run_job
from susp_cli.sim.solver import double_precision_backend
from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, summarize
from susp_cli.sim.params import SimParams

COL = SAMPLE_FIELDS.index


def small(**kw):
    base = dict(delta=1.4, alpha=0.5, phi=0.5, stress=10.0, n_particles=60, strain=0.12,
                transient_strain=0.04, seed=3, kn=2000.0, output_interval=0.01, checkpoint_interval=0.05)
    base.update(kw)
    return SimParams(**base)


def test_imposed_stress_met_every_step_and_contributions_sum():
    p = small(stress=50.0, phi=0.55)
    sim = Simulation(p)
    for _ in range(150):
        sim.step()
        assert sim.last_shear_rate > 0
        assert sim.last_sigma_xy == pytest.approx(p.stress, rel=1e-9)
    st = sim.run()
    S = st.samples
    total = 1.0 + S[:, COL("eta_r_hydro")] + S[:, COL("eta_r_contact")]
    np.testing.assert_allclose(total, S[:, COL("eta_r")], rtol=1e-9)
    by_class = sum(S[:, COL(f"eta_r_{k}_{c}")] for k in ("hydro", "contact") for c in ("SS", "LS", "LL"))
    np.testing.assert_allclose(1.0 + by_class, S[:, COL("eta_r")], rtol=1e-9)
    summ = summarize(p, st)
    parts = summ["eta_r_solvent"] + summ["eta_r_hydro"] + summ["eta_r_contact"]
    assert parts == pytest.approx(summ["eta_r"], rel=1e-9)
    assert summ["eta_r_contact_LL"] + summ["eta_r_contact_LS"] + summ["eta_r_contact_SS"] == pytest.approx(
        summ["eta_r_contact"], rel=1e-9)
    # each sample's eta_r is stress * time / strain of the sample
    dt = np.diff(np.r_[0.0, S[:, COL("time")]])
    dg = np.diff(np.r_[0.0, S[:, COL("strain")]])
    np.testing.assert_allclose(S[:, COL("eta_r")], p.stress * dt / dg, rtol=1e-12)


def test_same_seed_same_trajectory_bit_for_bit():
    p = small()
    a = Simulation(p).run()
    b = Simulation(p).run()
    assert np.array_equal(a.pos, b.pos)
    assert np.array_equal(a.samples, b.samples, equal_nan=True)
    c = Simulation(small(seed=4)).run()
    assert not np.array_equal(a.pos[: len(c.pos)], c.pos)


def test_size_ratio_one_rheology_independent_of_alpha():
    """At delta = 1 the species are labels only: same trajectory, same eta_r."""
    res = {}
    for alpha in (0.0, 0.3, 1.0):
        p = small(delta=1.0, alpha=alpha, phi=0.5, n_particles=40, stress=20.0)
        st = Simulation(p).run()
        res[alpha] = summarize(p, st)
    ref = res[0.0]["eta_r"]
    for alpha, s in res.items():
        # the labels only change the order in which the per-class stresses are
        # summed: round-off, which the chaotic dynamics amplify to ~1e-8 over
        # the run; a label that changed the physics would move eta_r by percents
        assert s["eta_r"] == pytest.approx(ref, rel=1e-6), alpha
    # the class split does follow the labels
    assert res[0.0]["eta_r_hydro_SS"] == pytest.approx(0.0, abs=1e-12)
    assert res[1.0]["eta_r_hydro_LL"] == pytest.approx(0.0, abs=1e-12)
    assert res[0.3]["eta_r_hydro_LS"] > 0


def _killed_then_resumed(p: SimParams, tmp_path, kill_at: int = 2) -> list[tuple]:
    """Run ``p`` to the end, and again killed right after its ``kill_at``-th
    checkpoint, then resumed from it: the resumed run must equal the full
    one bit for bit.  Returns (step, strain, strain of the last sample) of
    each checkpoint the killed run saved."""
    from susp_cli import jobrun

    full = run_job(p, tmp_path / "full.nc")

    class Killed(Exception):
        pass

    saved = []
    real_save = jobrun.save_checkpoint

    def save_then_die(path, params, state):
        real_save(path, params, state)
        saved.append((state.step, state.strain, float(state.samples[-1, COL("strain")])))
        if len(saved) == kill_at:
            raise Killed

    ck = tmp_path / "job.ckpt"
    jobrun.save_checkpoint = save_then_die
    try:
        with pytest.raises(Killed):
            run_job(p, tmp_path / "resumed.nc", checkpoint=ck)
    finally:
        jobrun.save_checkpoint = real_save
    assert ck.exists() and not (tmp_path / "resumed.nc").exists()
    resumed = run_job(p, tmp_path / "resumed.nc", checkpoint=ck)
    assert not ck.exists()
    for name in ("ts_eta_r", "ts_strain", "ts_time", "ts_eta_r_contact", "final_pos"):
        assert np.array_equal(full[name].values, resumed[name].values, equal_nan=True), name
    assert float(full["eta_r"]) == float(resumed["eta_r"])
    return saved


def test_checkpoint_resume_equals_uninterrupted(tmp_path):
    _killed_then_resumed(small(strain=0.15, checkpoint_interval=0.05), tmp_path)


def test_step_checkpoints_of_a_slow_run_resume_bit_for_bit(tmp_path):
    """A run whose strain checkpoints are far apart (a creeping one) is also
    checkpointed ``checkpoint_steps`` after the last checkpoint, inside a sample
    if that is where it falls (a creeping run's sample can span 1e5 steps): the
    open sample's integrals go with it.  Killed after such a checkpoint, it resumes
    there and ends bit for bit as the uninterrupted run, and the job id does not
    depend on it."""
    from susp_cli.sweep.grid import job_id

    probe = run_job(small(strain=0.1, checkpoint_interval=10.0), tmp_path / "probe.nc")
    every = max(1, int(probe["n_steps"]) // 4)
    p = small(strain=0.1, checkpoint_interval=10.0, checkpoint_steps=every)
    assert job_id(p) == job_id(small(strain=0.1, checkpoint_interval=10.0))
    saved = _killed_then_resumed(p, tmp_path)
    # both by steps (no strain checkpoint before 10), exactly every `every` steps; at
    # least one inside a sample (after the last closed sample's strain)
    assert [step for step, _, _ in saved] == [every, 2 * every]
    assert all(strain < 0.1 for _, strain, _ in saved)
    assert any(last_sample < strain for _, strain, last_sample in saved)


def test_checkpoint_of_other_params_is_not_used(tmp_path):
    p = small(strain=0.1, checkpoint_interval=0.05)
    ck = tmp_path / "job.ckpt"
    from susp_cli.jobrun import save_checkpoint
    from susp_cli.sim.engine import initial_state

    other = small(strain=0.1, seed=99)
    st = initial_state(other)
    st.strain = 0.05
    save_checkpoint(ck, other, st)
    ds = run_job(p, tmp_path / "a.nc", checkpoint=ck)
    ref = run_job(p, tmp_path / "b.nc")
    assert np.array_equal(ds["ts_eta_r"].values, ref["ts_eta_r"].values)


def test_shear_thickening_and_frictional_contacts():
    """Above the critical load contacts turn frictional and eta_r rises."""
    lo = small(delta=1.4, phi=0.55, n_particles=64, stress=0.1, kn=None, strain=0.3, transient_strain=0.15)
    hi = small(delta=1.4, phi=0.55, n_particles=64, stress=100.0, kn=None, strain=0.3, transient_strain=0.15)
    s_lo = summarize(lo, Simulation(lo).run())
    s_hi = summarize(hi, Simulation(hi).run())
    assert s_lo["frictional_fraction"] < 0.05
    assert s_hi["frictional_fraction"] > 0.5
    assert s_hi["eta_r"] > 3.0 * s_lo["eta_r"]


def test_dense_frictional_suspension_is_reported_jammed():
    p = SimParams(delta=1.4, alpha=0.5, phi=0.62, stress=100.0, n_particles=64, strain=2.0,
                  transient_strain=0.5, seed=1, disp_max=5e-3, jam_eta_r=2e3)
    sim = Simulation(p)
    st = sim.run()
    assert st.status == "jammed"
    assert st.strain < 1.0
    summary = summarize(p, st)
    assert math.isinf(summary["eta_r"])
    # no steady flow: its shear rate is 0, as eta_r = stress / shear_rate says (not the
    # flow of its last samples, which at a jam early in the run is the start-up's)
    assert summary["shear_rate"] == 0.0
    # the jam test's own numbers: over its window the solvent alone would have sheared
    # jam_eta_r x jam_strain_window, the suspension crept less than the window
    assert 2e3 <= summary["eta_r_creep"] and f"eta_r {summary['eta_r_creep']:.3g} " in sim.jam_reason
    # a flowing run has no creep viscosity
    q = p.model_copy(update=dict(phi=0.4, strain=0.3, transient_strain=0.1))
    flowing = Simulation(q).run()
    assert flowing.status == "ok" and math.isnan(summarize(q, flowing)["eta_r_creep"])


def test_job_dataset_schema(tmp_path):
    from susp_cli.schema import SUMMARY_VARS

    ds = run_job(small(), tmp_path / "j.nc")
    import xarray as xr

    back = xr.open_dataset(tmp_path / "j.nc")
    for name in SUMMARY_VARS:
        assert name in back and "units" in back[name].attrs, name
    assert str(back["status"].values) == "ok"
    assert back["ts_eta_r"].sizes["sample"] == ds["ts_eta_r"].sizes["sample"] > 5
    assert float(back["alpha_realized"]) > 0
    # N and the large spheres as the box holds them (the packing's species_counts)
    from susp_cli.sim.composition import species_counts

    p = small()
    assert float(back["n_particles"]) == p.n_particles
    assert float(back["n_large"]) == species_counts(p.n_particles, p.alpha, p.delta)[1] > 0
    back.close()


def test_blocking_standard_error_of_correlated_series():
    """Blocking recovers the true standard error of the mean of an AR(1) series (correlation
    time 20 samples) within 25 % on average over seeds, where the naive i.i.d. estimate is
    ~6x too small; and it is the largest level, so it is never below the first one."""
    from susp_cli.sim.engine import blocking_sem

    rho, m = 0.95, 2000
    true = math.sqrt((1 + rho) / (1 - rho)) / math.sqrt(m)  # unit-variance AR(1)
    ratios, naive = [], []
    for seed in range(12):
        rng = np.random.default_rng(seed)
        e = rng.normal(size=m) * math.sqrt(1 - rho ** 2)
        x = np.empty(m)
        x[0] = rng.normal()
        for k in range(1, m):
            x[k] = rho * x[k - 1] + e[k]
        sem = blocking_sem(x, np.ones(m))
        ratios.append(sem / true)
        naive.append(x.std(ddof=1) / math.sqrt(m) / true)
        assert sem >= x.std(ddof=1) / math.sqrt(m) * (1 - 1e-12)
    assert abs(np.mean(ratios) - 1.0) < 0.25
    assert np.mean(naive) < 0.25


def test_blocking_standard_error_weights_and_small_inputs():
    from susp_cli.sim.engine import blocking_sem

    rng = np.random.default_rng(1)
    vals = rng.normal(size=8)
    w = rng.uniform(0.5, 2.0, 8)
    # levels with >= 3 blocks: sizes 1 and 2; the answer is the larger weighted estimate
    lv1 = np.std(vals, ddof=1) / math.sqrt(8)
    m2 = [(vals[k:k + 2] * w[k:k + 2]).sum() / w[k:k + 2].sum() for k in range(0, 8, 2)]
    lv2 = np.std(m2, ddof=1) / 2.0
    assert blocking_sem(vals, w) == pytest.approx(max(lv1, lv2))
    assert math.isnan(blocking_sem(vals[:2], w[:2]))
    # two halves with equal means but scatter inside: not zero (the 2-block estimate would be)
    halves = np.r_[[1.0, 3.0] * 10, [3.0, 1.0] * 10]
    assert blocking_sem(halves, np.ones(40)) > 0.1


def test_job_files_are_readable_like_plain_files(tmp_path):
    """Atomic writes go through mkstemp (mode 0600); outputs must get the usual mode."""
    import os
    import stat

    old = os.umask(0o022)
    try:
        run_job(small(strain=0.03, transient_strain=0.01), tmp_path / "j.nc")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "j.nc").stat().st_mode) == 0o644
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp-")]


def test_all_large_system_is_the_all_small_one_scaled_by_delta():
    """alpha = 0 at delta 4 is a monodisperse suspension of radius 4 a_S.

    Scaling every length by 4 at fixed forces (the CLM's F0 does not scale)
    maps it onto the all-small system (alpha = 1) at 16 x the stress in
    sigma0 units, with contact stiffness 16 x (force = k_n abar h).  eta_r and
    the strain per step must be the same step by step; the step size follows
    the smallest radius present, so the all-large run takes no more steps per
    unit strain than the all-small one.
    """
    big = SimParams(delta=4.0, alpha=0.0, phi=0.55, stress=2.0, n_particles=40, strain=0.05,
                    transient_strain=0.0, seed=5, kn=200.0, output_interval=0.01)
    small_p = big.model_copy(update=dict(alpha=1.0, stress=32.0, kn=3200.0))
    # round-off-level identity: a double-precision solver (float32 solves differ by ~1e-6)
    solver = double_precision_backend()
    sim_big = Simulation(big, solver=solver)
    sb = sim_big.s
    assert np.all(sb.radius == 4.0) and np.all(sb.species == 1)
    from susp_cli.sim.engine import SimState
    ss = SimState(pos=sb.pos / 4.0, radius=sb.radius / 4.0, species=np.zeros_like(sb.species),
                  L=sb.L / 4.0, kn=3200.0)
    sim_small = Simulation(small_p, state=ss, solver=solver)
    for _ in range(60):
        g0_b, g0_s = sim_big.s.strain, sim_small.s.strain
        sim_big.step()
        sim_small.step()
        assert sim_big.last_eta_r == pytest.approx(sim_small.last_eta_r, rel=1e-6)
        assert sim_big.s.strain - g0_b == pytest.approx(sim_small.s.strain - g0_s, rel=1e-6)
        assert sim_big.last_shear_rate * 16.0 == pytest.approx(sim_small.last_shear_rate, rel=1e-6)
    np.testing.assert_allclose(sim_big.s.pos / 4.0, sim_small.s.pos, rtol=0, atol=1e-8)


def test_mean_largest_overlap_is_a_time_mean():
    """mean_max_overlap of a sample is the time mean of the per-step largest
    overlap |h|/abar (as its unit table says), not a mean over steps, which
    over-weights the short steps of fast events."""
    p = small(stress=50.0, phi=0.55, strain=0.05, output_interval=1.0, transient_strain=0.0)
    rec = []

    class Recording(Simulation):
        def step(self):
            super().step()
            s = self.s
            touching = self._gap < 0
            abar = 0.5 * (s.radius[s.pi] + s.radius[s.pj])
            ov = float(np.max(-self._gap[touching] / abar[touching], initial=0.0))
            rec.append((ov, self.last_dt))

    st = Recording(p).run()
    ov, dt = np.array(rec).T
    assert len(st.samples) == 1 and (ov > 0).sum() > 10 and dt.std() > 0.05 * dt.mean()
    got = st.samples[0, COL("mean_max_overlap")]
    assert got == pytest.approx(np.sum(ov * dt) / np.sum(dt), rel=1e-10)
    assert abs(got - ov.mean()) > 1e-6 * got  # and the two weightings do differ here


def test_a_refreshed_jammed_job_file_keeps_its_creep_viscosity(tmp_path):
    """refresh_summary (susp run --resummarize) recomputes a job file's summary from its
    series and final values; eta_r_creep is a final value of a jammed run, not in the
    series, and was rewritten as NaN."""
    import xarray as xr

    from susp_cli.jobrun import job_dataset, refresh_summary, write_dataset
    from susp_cli.sim.engine import SimState

    p = small()
    S = np.ones((2, len(SAMPLE_FIELDS)))
    S[:, COL("strain")] = [0.01, 0.02]
    S[:, COL("time")] = [0.001, 0.002]
    st = SimState(pos=np.zeros((60, 3)), radius=np.ones(60), species=np.zeros(60), L=10.0, strain=0.021,
                  step=30000, samples=S, status="jammed", jam_creep_eta_r=2.5e6)
    path = tmp_path / "jammed.nc"
    write_dataset(job_dataset(p, st, "test"), path)
    assert refresh_summary(path) == {}
    with xr.open_dataset(path) as ds:
        assert float(ds["eta_r_creep"]) == 2.5e6 and math.isinf(float(ds["eta_r"]))


@pytest.mark.parametrize("after_steps", [None, 30])
def test_stiffness_is_steered_after_some_steps_even_before_a_quarter_of_the_transient(monkeypatch, after_steps):
    """The automatic k_n is steered from a quarter of the transient strain, or
    from KN_STEER_AFTER_STEPS steps on if that comes first (a creeping run near
    jamming would otherwise keep its start-up stiffness for 1e5 steps and more).
    Before either, every sample runs at the start-up k_n; after, each sample
    multiplies it by sqrt(mean_max_overlap / target) clipped to [0.8, 1.5]."""
    from susp_cli.sim import engine

    if after_steps is not None:
        monkeypatch.setattr(engine, "KN_STEER_AFTER_STEPS", after_steps)
    p = small(stress=50.0, phi=0.55, strain=0.3, transient_strain=0.28, output_interval=0.005, kn=None)
    quarter = 0.25 * p.transient_strain
    st = Simulation(p).run()
    strain, kn, ov = (st.samples[:, COL(k)] for k in ("strain", "kn", "mean_max_overlap"))
    steps = np.cumsum(st.samples[:, COL("n_steps")])
    kn0 = engine.initial_kn(p)
    assert kn[0] == kn0
    early = strain < quarter
    assert early.sum() >= 5 and ov[early].max() > 0
    steered = [i for i in range(len(kn) - 1) if (strain[i] >= quarter or steps[i] >= engine.KN_STEER_AFTER_STEPS)
               and strain[i] < p.transient_strain]
    for i in range(len(kn) - 1):
        if i in steered:
            want = max(0.5 * kn0, kn[i] * min(1.5, max(0.8, math.sqrt(ov[i] / p.target_overlap))))
            assert kn[i + 1] == pytest.approx(want, rel=1e-12), i
        else:
            assert kn[i + 1] == kn[i], i
    if after_steps is None:
        assert (kn[early] == kn0).all()  # 50,000 steps are far off: the strain clock decides
    else:
        assert (kn[early] != kn0).any()  # steered before the quarter, by the step clock


def test_a_run_that_jams_while_its_stiffness_is_steered_records_the_stiffness_it_used(monkeypatch):
    """The stiffness steered at each sample's close is the next sample's: a run that
    jams during the transient keeps the k_n its last steps ran at (it was steered
    once more at the close of its last sample, after the end, and the job file
    recorded that never-used value); its summary's kn and stress_over_kn are those
    of its last sample."""
    from susp_cli.sim import engine

    monkeypatch.setattr(engine, "KN_STEER_AFTER_STEPS", 1)  # the step clock from the start
    p = small(stress=50.0, phi=0.55, strain=2.0, transient_strain=1.0, output_interval=0.002, kn=None,
              target_overlap=1e-4, jam_eta_r=10.5)  # overlaps far above target: k_n rises every sample
    st = Simulation(p).run()
    assert st.status == "jammed"
    kn_rows = st.samples[:, COL("kn")]
    assert len(kn_rows) >= 3 and kn_rows[-1] > kn_rows[0]  # it was steered while it ran
    assert st.kn == kn_rows[-1]
    out = summarize(p, st)
    assert out["kn"] == kn_rows[-1]
    assert out["stress_over_kn"] == pytest.approx(p.stress_sim / (6 * math.pi * kn_rows[-1]), rel=1e-12)
    # a job file written before (its state's kn steered after the end) reads the used one too
    import dataclasses

    stale = dataclasses.replace(st, kn=1.5 * st.kn)
    assert summarize(p, stale)["kn"] == kn_rows[-1]
