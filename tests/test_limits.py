"""The two rate-independent limits, stress 0 (frictionless) and stress inf
(fully frictional), simulated exactly (docs/physics.md, "The two rate-independent limits").

In both limits there is no critical load: the imposed stress is the force
unit and eta_r depends on the stress only through the stiffness ratio
sigma/k_n.  So a finite-stress run with the same sigma/k_n must approach
the limit as the critical load becomes irrelevant (stress -> 0: every
contact force far below F0; stress -> inf: F0 negligible against every
contact force), and an all-large suspension (alpha 0) must be the all-small
one (alpha 1) scaled by delta at the same stress, hence the same eta_r.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, summarize
from susp_cli.sim.params import LIMIT_STRESS, SimParams
from susp_cli.sim.solver import double_precision_backend

BASE = dict(delta=2.0, alpha=0.5, phi=0.55, n_particles=60, seed=3, transient_strain=0.1,
            output_interval=0.01)


@functools.lru_cache(maxsize=None)
def _run_cached(items):
    p = SimParams(**dict(items))
    sim = Simulation(p)
    state = sim.run()
    return p, state, summarize(p, state)


def _run(**kw):
    return _run_cached(tuple(sorted({**BASE, **kw}.items())))


def _contacts_seen(state) -> float:
    col = SAMPLE_FIELDS.index
    return float(sum(state.samples[:, col(f"contacts_{c}")].sum() for c in ("SS", "LS", "LL")))


@pytest.mark.parametrize("stress, fraction", [(0.0, 0.0), (math.inf, 1.0)])
def test_limit_frictional_fraction_is_exact(stress, fraction):
    """No contact is frictional at stress 0, every contact is at stress inf,
    over every sample with contacts, and step by step the tangential force
    vanishes (stress 0) or sits within the Coulomb bound mu F_n (stress inf)."""
    p = SimParams(**{**BASE, "stress": stress, "strain": 0.3})
    sim = Simulation(p)
    n_contacts = 0
    ft_max = 0.0
    for _ in range(400):
        sim.step()
        touching = sim._gap < 0
        n_contacts += int(touching.sum())
        assert np.all(sim._fric[touching] == (1 if stress else 0))
        ftn = np.linalg.norm(sim._ft[touching], axis=1)
        ft_max = max(ft_max, float(ftn.max(initial=0.0)))
        # Coulomb with F0 = 0 at stress inf (and nothing tangential at 0)
        assert np.all(ftn <= p.mu * sim._fn[touching] * (1 + 1e-12) + 1e-300)
        if stress == 0:
            assert np.all(ftn == 0.0)
    assert n_contacts > 100  # a dense suspension: the test saw contacts
    if stress:
        assert ft_max > 0.0  # and friction acted
    state = Simulation(p).run()
    col = SAMPLE_FIELDS.index
    ff = state.samples[:, col("frictional_fraction")]
    assert np.isfinite(ff).sum() > 10
    assert np.all(ff[np.isfinite(ff)] == fraction)
    assert summarize(p, state)["frictional_fraction"] == fraction


def test_limits_force_scale_and_critical_load():
    """The engine imposes LIMIT_STRESS in both limits, with F0 = inf (stress 0)
    or 0 (stress inf); a finite stress keeps F0 = 1 and its own value."""
    s0, sinf, s5 = (SimParams(stress=s) for s in (0.0, math.inf, 5.0))
    assert (s0.limit, sinf.limit, s5.limit) == ("frictionless", "frictional", None)
    assert s0.stress_sim == sinf.stress_sim == LIMIT_STRESS and s5.stress_sim == 5.0
    assert math.isinf(s0.critical_load) and sinf.critical_load == 0.0 and s5.critical_load == 1.0
    with pytest.raises(ValueError):
        SimParams(stress=float("nan"))
    with pytest.raises(ValueError):
        SimParams(stress=-1.0)


@pytest.mark.parametrize("limit, finite", [(0.0, 1e-3), (math.inf, 1e4)])
def test_finite_stress_approaches_its_limit(limit, finite):
    """eta_r at stress 1e-3 and 1e4 (the critical load model's own limits)
    equals eta_r at stress 0 and inf within the errors, at the same
    stiffness ratio sigma/k_n (k_n = 100 x stress), from the same packing.
    The frictional limit is far from the frictionless one, so the check
    tells them apart."""
    kn_ratio = 100.0
    strain = 1.0
    _, st_lim, lim = _run(stress=limit, kn=kn_ratio * LIMIT_STRESS, strain=strain, phi=0.5)
    _, st_fin, fin = _run(stress=finite, kn=kn_ratio * finite, strain=strain, phi=0.5)
    assert _contacts_seen(st_lim) > 0 and _contacts_seen(st_fin) > 0
    err = math.hypot(lim["eta_r_sem"], fin["eta_r_sem"])
    assert abs(lim["eta_r"] - fin["eta_r"]) <= 2.0 * err + 1e-6 * lim["eta_r"]
    assert lim["stress_over_kn"] == pytest.approx(fin["stress_over_kn"], rel=1e-12)
    # the other limit is clearly different (friction raises eta_r)
    other = math.inf if limit == 0.0 else 0.0
    _, _, oth = _run(stress=other, kn=kn_ratio * LIMIT_STRESS, strain=strain, phi=0.5)
    lo, hi = (lim, oth) if limit == 0.0 else (oth, lim)
    assert hi["eta_r"] - lo["eta_r"] > 2.0 * math.hypot(hi["eta_r_sem"], lo["eta_r_sem"])


def test_automatic_stiffness_at_a_small_stress_is_the_frictionless_limit():
    """The public path (automatic k_n) at stress 1e-3, where every contact force is far below
    F0, is the frictionless limit run in other units: the same stiffness ratio sigma/k_n, so the
    same trajectory, eta_r and split into hydrodynamic and contact parts, not just an eta_r
    within the errors.  A stiffness floor in F0 units (k_n >= 10 whatever the stress) made such
    a run 100 times stiffer than the limit, its overlaps ~0 and its contact share of eta_r 4-6
    times the limit's, a jump in every decomposed observable between stress 0.1 and 0."""
    kw = dict(delta=2.0, alpha=0.5, phi=0.5, n_particles=60, seed=3, strain=0.2, transient_strain=0.1,
              output_interval=0.01, target_overlap=0.03)
    solver = double_precision_backend()
    res = {}
    for stress in (0.0, 1e-3):
        p = SimParams(stress=stress, **kw)
        st = Simulation(p, solver=solver).run()
        res[stress] = (st, summarize(p, st))
    (st0, lim), (st1, fin) = res[0.0], res[1e-3]
    assert _contacts_seen(st0) > 0 and fin["frictional_fraction"] == 0.0
    assert fin["stress_over_kn"] == pytest.approx(lim["stress_over_kn"], rel=1e-9)
    for key in ("eta_r", "eta_r_hydro", "eta_r_contact", "mean_max_overlap", "contacts_per_particle"):
        assert fin[key] == pytest.approx(lim[key], rel=1e-6, abs=1e-9), key
    np.testing.assert_allclose(st1.pos, st0.pos, atol=1e-8)


@pytest.mark.parametrize("stress", [0.0, math.inf])
def test_limits_are_size_invariant(stress):
    """alpha 0 (all spheres of radius delta) and alpha 1 (all of radius 1)
    give the same eta_r in both limits: without F0 there is no force scale
    but the imposed stress, so the all-large suspension is the all-small one
    scaled by delta (same packing scaled, same stiffness k_n in stress units,
    same overlap fraction, same shear rate).  Automatic k_n, the public path."""
    kw = dict(delta=4.0, phi=0.55, n_particles=40, seed=5, strain=0.12, transient_strain=0.02,
              stress=stress, target_overlap=0.03)
    big = SimParams(alpha=0.0, **kw)
    small = SimParams(alpha=1.0, **kw)
    # an identity to round-off: double-precision solves (float32 ones differ by ~1e-6)
    solver = double_precision_backend()
    sb, ss = Simulation(big, solver=solver), Simulation(small, solver=solver)
    np.testing.assert_allclose(sb.s.pos / 4.0, ss.s.pos, atol=1e-12)
    for _ in range(40):
        sb.step()
        ss.step()
        assert sb.last_shear_rate == pytest.approx(ss.last_shear_rate, rel=1e-7)
    st_b, st_s = sb.run(), ss.run()
    assert _contacts_seen(st_b) > 0
    rb, rs = summarize(big, st_b), summarize(small, st_s)
    assert rb["eta_r"] == pytest.approx(rs["eta_r"], rel=1e-6)
    assert rb["frictional_fraction"] == rs["frictional_fraction"]
    assert rb["mean_max_overlap"] == pytest.approx(rs["mean_max_overlap"], rel=1e-6)


def test_limit_job_file_records_its_force_scale(tmp_path):
    """`susp simulate --stress inf` runs the frictional limit and its job file
    says which force scale was used (no F0: the imposed stress)."""
    import xarray as xr

    from susp_cli.cli import main

    out = tmp_path / "inf.nc"
    rc = main(["simulate", "--delta", "2", "--alpha", "0.5", "--phi", "0.45", "--stress", "inf",
               "--n-particles", "40", "--strain", "0.1", "--transient-strain", "0.02", "--output", str(out)])
    assert rc in (0, None)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["limit"] == "frictional"
        assert "no F0" in ds.attrs["force_scale"] or "has no F0" in ds.attrs["force_scale"]
        assert float(ds["stress_over_kn"]) == pytest.approx(LIMIT_STRESS / (6 * math.pi * float(ds["kn"])))
        assert math.isinf(SimParams.model_validate_json(ds.attrs["params_json"]).stress)


def _run_cli(argv):
    from susp_cli.cli import main

    rc = main([str(a) for a in argv])
    assert rc in (0, None)


def test_a_limit_job_file_gives_its_units_per_imposed_stress(tmp_path):
    """At stress 0 and inf there is no F0: the engine's force unit is 6 pi a_S^2 sigma,
    so rates are in sigma/eta0 (the rate is then 1/eta_r), stresses in sigma, times in
    eta0/sigma, k_n in 6 pi sigma; a finite-stress job keeps its F0-based units."""
    import xarray as xr

    from susp_cli.schema import UNIT_DEFINITIONS, upgrade_dataset

    common = ["--delta", 2, "--alpha", 0.5, "--phi", 0.45, "--n-particles", 40, "--strain", 0.1,
              "--transient-strain", 0.02]
    want_limit = {"shear_rate": "sigma/eta0", "N1": "sigma", "N1_sem": "sigma", "pressure": "sigma",
                  "ts_N1": "sigma", "ts_shear_rate": "sigma/eta0", "ts_time": "eta0/sigma", "kn": "6 pi sigma"}
    want_finite = {"shear_rate": "F0/(6 pi eta0 a_S^2)", "N1": "sigma0", "ts_time": "6 pi eta0 a_S^2/F0",
                   "kn": "F0/a_S^2"}
    for stress, want in (("inf", want_limit), ("0", want_limit), ("10", want_finite)):
        out = tmp_path / f"s{stress}.nc"
        _run_cli(["simulate", *common, "--stress", stress, "--output", out])
        with xr.open_dataset(out) as ds:
            for name, unit in want.items():
                assert ds[name].attrs["unit_definition"] == UNIT_DEFINITIONS[unit], (stress, name)
            if stress != "10":  # the rate in sigma/eta0 is 1/eta_r
                assert float(ds["shear_rate"]) * float(ds["eta_r"]) == pytest.approx(1.0, rel=1e-9)
                # a file written before the labels: read as today's
                old = ds.copy()
                for name, unit in want_finite.items():
                    old[name].attrs["unit_definition"] = UNIT_DEFINITIONS[unit]
                up = upgrade_dataset(old)
                for name, unit in want.items():
                    assert up[name].attrs["unit_definition"] == UNIT_DEFINITIONS[unit], name
                assert old["N1"].attrs["unit_definition"] == UNIT_DEFINITIONS["sigma0"]  # the input is not changed


def test_a_results_grid_holds_no_f0_unit_at_the_limits(tmp_path):
    """results.nc has one unit per variable over the stress axis: the F0-unit variables
    are NaN at stress 0 and inf, and N1, N2 and pressure per imposed stress are there at
    every stress (the job's value over the stress; at a limit, the job's value)."""
    import xarray as xr

    spec = tmp_path / "lim.yaml"
    spec.write_text("name: lim\nsystem: {n_particles: 40}\n"
                    "grid: {delta: [2], alpha: [0.5], phi: [0.45], stress: [0, 10, .inf]}\n"
                    "run: {strain: 0.1, transient_strain: 0.02, seed: 3}\n")
    from susp_cli.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["run", str(spec), "-o", str(tmp_path / "out"), "--workers", "1"])
    assert exc.value.code == 0
    from susp_cli.schema import F0_UNIT_VARS

    with xr.open_dataset(tmp_path / "out" / "results.nc") as ds:
        jobs = {float(s): xr.open_dataset(tmp_path / "out" / "jobs" / f"{ds['job_id'].sel(stress=s).item()}.nc")
                for s in ds["stress"].values}
        for s, job in jobs.items():
            pt = dict(stress=s, delta=2.0, alpha=0.5, phi=0.45, realization=0)
            limit = s == 0 or math.isinf(s)
            for name in F0_UNIT_VARS:
                got = float(ds[name].sel(**pt))
                assert (math.isnan(got) if limit else got == float(job[name])), (s, name)
            for name in ("N1", "N2", "pressure"):
                ratio = float(ds[f"{name}_over_stress"].sel(**pt))
                assert ratio == pytest.approx(float(job[name]) / (1.0 if limit else s), rel=1e-12), (s, name)
            assert float(ds["eta_r"].sel(**pt)) == float(job["eta_r"])
            job.close()
        assert "NaN at stress 0 and inf" in ds["N1"].attrs["long_name"]
