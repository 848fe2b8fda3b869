"""Polydisperse suspensions: radii drawn from a PSD, the engine over any number
of sizes, and the stress split between three volume-equal size classes.

The physics kernels take any radius; what used to assume two sizes (the
species table of lubrication constants, the pair classes SS/LS/LL) is checked
here against brute force and against the bidisperse case it must reproduce.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.sim.polydisperse import draw_radii, number_fractions, size_classes

PAIRS = ("FF", "FM", "FC", "MM", "MC", "CC")


def _lognormal_params(n_classes=30, sigma=0.3):
    from susp_cli.model.psd import lognormal_psd
    from susp_cli.sim.polydisperse import psd_state_point

    return psd_state_point(lognormal_psd(10.0, sigma, n_classes=n_classes))


# ----------------------------------------------------------------------------- the draw


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.2, 20.0), min_size=3, max_size=12, unique=True),
       st.lists(st.floats(0.01, 1.0), min_size=12, max_size=12), st.integers(1, 3000), st.integers(0, 2**31))
def test_draw_counts_follow_the_number_distribution(radii, weights, n, seed):
    """Stratified draw: every class gets N n_i particles to within 2, and the
    species number the distinct radii drawn from the finest."""
    radius = np.array(sorted(radii))
    x = np.array(weights[:len(radius)])
    x /= x.sum()
    drawn, species = draw_radii(radius, x, n, seed)
    assert drawn.shape == (n,) and np.all(np.diff(drawn) >= 0)
    counts = np.array([np.sum(drawn == r) for r in radius])
    assert counts.sum() == n
    assert np.all(np.abs(counts - n * number_fractions(radius, x)) < 2.0)
    present = np.unique(drawn)
    np.testing.assert_array_equal(present[species], drawn)


def test_draw_is_reproducible_from_the_seed_and_moments_converge():
    p = _lognormal_params()["psd"]
    a1, s1 = draw_radii(p.radius, p.volume_fraction, 1000, 7)
    a2, _ = draw_radii(p.radius, p.volume_fraction, 1000, 7)
    a3, _ = draw_radii(p.radius, p.volume_fraction, 1000, 8)
    np.testing.assert_array_equal(a1, a2)
    assert not np.array_equal(a1, a3)
    nf = number_fractions(np.array(p.radius), np.array(p.volume_fraction))
    for k in (1, 2, 3):
        exact = float(np.sum(nf * np.array(p.radius) ** k))
        assert abs(np.mean(a1 ** k) / exact - 1.0) < 0.01


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.3, 10.0), min_size=5, max_size=400))
def test_size_classes_are_volume_thirds(radii):
    """Classes grow with the radius, equal radii share one, and each class's
    volume is within one radius's share of a third."""
    radii = np.array(radii)
    cls = size_classes(radii)
    order = np.argsort(radii, kind="stable")
    assert np.all(np.diff(cls[order]) >= 0)
    for r in np.unique(radii):
        assert len(set(cls[radii == r])) == 1
    vol = radii ** 3
    share = max(np.sum(vol[radii == r]) for r in np.unique(radii)) / vol.sum()
    for k in range(3):
        frac = vol[cls == k].sum() / vol.sum()
        assert frac <= 1.0 / 3.0 + share + 1e-12


# ----------------------------------------------------------------------------- the engine over K sizes


def test_assembly_with_many_sizes_matches_per_pair_constants():
    """The per-species table (K sizes) gives each pair the constants of its two radii
    (brute force: pair_constants(a_i, a_j) per pair)."""
    from susp_cli.sim.assembly import assemble, build_pattern, constants_table, pair_geometry
    from susp_cli.sim.lubrication import (contact_strain_scale, lub_coefficients, lub_length, pair_constants,
                                          pair_strain_forcing)
    from susp_cli.sim.neighbors import neighbor_pairs
    from susp_cli.sim.packing import random_packing_radii

    rng = np.random.default_rng(3)
    sizes = np.array([0.6, 1.0, 1.7, 2.5])
    radius = np.sort(rng.choice(sizes, 60))
    pk = random_packing_radii(radius, 0.45, 5)
    pos, L = pk["pos"], pk["L"]
    species = np.searchsorted(sizes, radius).astype(np.int64)
    pi, pj = neighbor_pairs(pos, radius, L, 0.0, 0.5, 0.2)
    m = len(pi)
    nvec, dist, gap, img = np.zeros((m, 3)), np.zeros(m), np.zeros(m), np.zeros(m, np.int64)
    pair_geometry(pos, radius, L, 0.0, pi, pj, nvec, dist, gap, img)
    indptr, indices, diag_ptr, pair_ptr = build_pattern(len(radius), pi, pj)
    data, b = np.zeros(len(indices)), np.zeros(6 * len(radius))
    lub, loglub, active = np.zeros(m), np.zeros(m), np.zeros(m, np.bool_)
    assemble(radius, species, pi, pj, nvec, gap, constants_table(*sizes), 0.5, 1e-3, diag_ptr, pair_ptr,
             data, b, lub, loglub, active, np.ones(m))
    ref = np.zeros(6 * len(radius))
    frc = np.empty(12)
    n_lub = 0
    for p in range(m):
        ai, aj = radius[pi[p]], radius[pj[p]]
        if gap[p] >= 0.5 * lub_length(ai, aj):
            continue
        n_lub += 1
        lc, llc = lub_coefficients(gap[p], ai, aj, 1e-3)
        pair_strain_forcing(nvec[p], lc, llc, pair_constants(ai, aj), frc)
        frc *= contact_strain_scale(gap[p], ai, aj)
        ref[6 * pi[p]:6 * pi[p] + 6] += frc[:6]
        ref[6 * pj[p]:6 * pj[p] + 6] += frc[6:]
    assert n_lub > 20 and len(set(zip(species[pi], species[pj]))) >= 6
    np.testing.assert_allclose(b, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def _bidisperse_state(**kw):
    from susp_cli.sim.engine import initial_state
    from susp_cli.sim.params import SimParams

    p = SimParams(delta=2.0, alpha=0.5, phi=0.5, n_particles=150, stress=50.0, strain=0.06,
                  transient_strain=0.0, output_interval=0.02, **kw)
    return p, initial_state(p)


def _run(p, state):
    from susp_cli.sim.engine import Simulation, summarize

    st_ = Simulation(p, state=state).run()
    return st_, summarize(p, st_)


def test_bidisperse_split_is_the_three_class_matrix_with_small_and_large_at_the_ends():
    """A bidisperse state booked as three classes (small = fine, large = coarse)
    gives FF, FC, CC equal to SS, LS, LL and no medium pairs; the same run with
    the species relabelled (one size as two species) is bit-for-bit the same.
    Fails if pair classes are not the pair of the two particles' classes."""
    from susp_cli.sim.engine import SimState

    p, s0 = _bidisperse_state()
    d = s0.to_dict()
    st_sl, sm_sl = _run(p, SimState.from_dict(dict(d)))
    d_fmc = dict(d, size_classes="FMC", size_class=2 * s0.species)
    # split the small species into two species of the same radius: a table of three species
    sp3 = s0.species.copy() * 2
    sp3[np.flatnonzero(s0.species == 0)[::2]] = 1
    d_fmc["species"] = sp3
    st_fmc, sm_fmc = _run(p, SimState.from_dict(d_fmc))
    np.testing.assert_array_equal(st_sl.pos, st_fmc.pos)
    assert sm_sl["eta_r"] == sm_fmc["eta_r"] and math.isfinite(sm_sl["eta_r"])
    for kind in ("contact", "hydro"):
        for bi, tri in (("SS", "FF"), ("LS", "FC"), ("LL", "CC")):
            assert sm_sl[f"eta_r_{kind}_{bi}"] == sm_fmc[f"eta_r_{kind}_{tri}"]
            assert math.isnan(sm_sl[f"eta_r_{kind}_{tri}"]) and math.isnan(sm_fmc[f"eta_r_{kind}_{bi}"])
        for tri in ("FM", "MM", "MC"):
            assert sm_fmc[f"eta_r_{kind}_{tri}"] == 0.0
    assert sm_sl["eta_r_contact_LS"] != 0.0 and sm_sl["eta_r_contact_SS"] != 0.0


def test_species_must_share_a_radius():
    p, s0 = _bidisperse_state()
    s0.radius[0] *= 1.1
    from susp_cli.sim.engine import Simulation

    with pytest.raises(ValueError, match="different radii"):
        Simulation(p, state=s0)


@pytest.fixture(scope="module")
def psd_run():
    from susp_cli.sim.engine import Simulation, summarize
    from susp_cli.sim.params import SimParams

    pt = _lognormal_params()
    p = SimParams(**pt, phi=0.5, n_particles=300, stress=100.0, strain=0.08, transient_strain=0.02,
                  output_interval=0.02)
    st_ = Simulation(p).run()
    return p, st_, summarize(p, st_)


def test_psd_run_split_sums_to_the_totals(psd_run):
    """The contribution matrix between size classes adds up to the contact and
    hydrodynamic parts, and solvent + hydro + contact to eta_r."""
    p, st_, sm = psd_run
    assert st_.size_classes == "FMC" and set(np.unique(st_.size_class)) == {0, 1, 2}
    for kind in ("contact", "hydro"):
        parts = [sm[f"eta_r_{kind}_{k}"] for k in PAIRS]
        assert all(math.isfinite(v) for v in parts)
        assert math.isclose(sum(parts), sm[f"eta_r_{kind}"], rel_tol=1e-10, abs_tol=1e-12)
        assert all(math.isnan(sm[f"eta_r_{kind}_{k}"]) for k in ("SS", "LS", "LL"))
    assert math.isclose(1.0 + sm["eta_r_hydro"] + sm["eta_r_contact"], sm["eta_r"], rel_tol=1e-9)
    assert sm["eta_r_hydro_MM"] > 0 and sm["eta_r_hydro_FC"] > 0


def test_psd_run_records_its_draw(psd_run, tmp_path):
    """Realised moments and size classes in the job file; the file's summary is
    reproduced from its time series; the run is reproducible from the seed."""
    import xarray as xr

    from susp_cli.jobrun import job_dataset, refresh_summary, write_dataset

    p, st_, sm = psd_run
    ds = job_dataset(p, st_, "test")
    assert ds.attrs["psd_name"].startswith("log-normal")
    for k in (1, 2, 3):
        assert float(ds[f"radius_moment_{k}"]) == pytest.approx(np.mean(st_.radius ** k), rel=1e-12)
    np.testing.assert_array_equal(ds["size_class"].values, st_.size_class)
    path = tmp_path / "job.nc"
    write_dataset(ds, path)
    assert refresh_summary(path) == {}
    with xr.open_dataset(path) as back:
        assert float(back["eta_r_contact_MC"]) == sm["eta_r_contact_MC"]
        assert "polydisperse" in back.attrs["title"]
    # a file of the build that titled every job bidisperse: the refresh corrects the title alone
    ds.attrs["title"] = "susp simulation job: stress-controlled LF-DEM of a bidisperse suspension"
    write_dataset(ds, path)
    assert refresh_summary(path) == {}
    with xr.open_dataset(path) as back:
        assert back.attrs["title"] == "susp simulation job: stress-controlled LF-DEM of a polydisperse suspension (a PSD)"
        assert "title corrected" in back.attrs["history"]


def test_psd_params_round_trip_and_bidisperse_ids_unchanged():
    from susp_cli.sim.params import SimParams, params_from_json
    from susp_cli.sweep.grid import job_id

    pt = _lognormal_params()
    p = SimParams(**pt)
    assert params_from_json(p.model_dump_json()) == p
    assert "psd" not in SimParams().model_dump_json()
    assert job_id(p) != job_id(SimParams(delta=p.delta, alpha=p.alpha))


def test_two_class_psd_is_a_bidisperse_suspension():
    from susp_cli.model.psd import PSD
    from susp_cli.sim.polydisperse import psd_state_point

    pt = psd_state_point(PSD.from_classes([1.0, 4.0], [0.25, 0.75]))
    assert pt == {"delta": 4.0, "alpha": 0.25}


# ----------------------------------------------------------------------------- the command


REPO = __import__("pathlib").Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("source", [["--lognormal", "10", "0.3", "--n-classes", "30"],
                                    ["--psd", str(REPO / "configs" / "psd" / "glass_beads.csv")]])
def test_simulate_psd_cli(tmp_path, capsys, source):
    """A log-normal and the shipped powder file, as a user runs them."""
    import xarray as xr

    from cli_helpers import run

    out = tmp_path / "psd.nc"
    rc, stdout, err = run(["simulate", *source, "--phi", "0.45",
                                 "--stress", "10", "--n-particles", "200", "--strain", "0.04",
                                 "--transient-strain", "0.01", "-o", str(out), "--plot", str(tmp_path / "s.png")],
                          capsys)
    assert rc == 0, err
    assert (tmp_path / "s.png").stat().st_size > 0
    with xr.open_dataset(out) as ds:
        pp = ds.attrs["params_json"]
        assert '"psd"' in pp and ds.attrs["psd_a_s"] > 0
        assert np.isfinite(float(ds["eta_r_contact_FF"])) and np.isnan(float(ds["eta_r_contact_SS"]))


@pytest.mark.parametrize("args, needle", [
    (["--lognormal", "10", "0.3", "--delta", "2"], "--delta"),
    (["--lognormal", "10", "0.3", "--n-particles", "20"], "--n-particles = 20: box too small"),
    (["--size-unit", "um"], "--size-unit"),
    (["--lognormal", "10", "0.3", "--normal", "10", "1"], "--normal"),
    (["--lognormal", "10", "0.3", "--n-classes", "1"], "--n-classes"),
])
def test_simulate_psd_bad_input(args, needle, tmp_path, capsys):
    from cli_helpers import run

    rc, out, err = run(["simulate", *args, "-o", str(tmp_path / "x.nc")], capsys)
    assert rc == 2, err
    assert err.startswith("Error:") and needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.nc").exists()
