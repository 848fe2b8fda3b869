"""The shipped validation data (docs/data/, docs/validation.md) still show what the report says.

These tests read the campaign's ``results.nc`` / ``jamming.nc`` and the LF_DEM
comparison runs under ``docs/data/reference/`` and check the paper's claims
that hold there, using the numbers in the files.  A claim whose state points
are not in the files yet (the campaign is resumable and was stopped part-way)
is skipped with the reason, so resuming the campaign turns the skips into
checks.  The only constants are the paper's and LF_DEM's reference values.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from susp_cli.plotting.results import curve_stats
from susp_cli.schema import check_results

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"
RESULTS = DATA / "validation" / "results.nc"
JAMMING = DATA / "validation" / "jamming.nc"
DELTA2_RESULTS = DATA / "validation_delta2" / "results.nc"
DELTA2_JAMMING = DATA / "validation_delta2" / "jamming.nc"
CLAIM5_RESULTS = DATA / "claim5" / "results.nc"  # configs/claim5.yaml (issue 10)
FIG2_RESULTS = DATA / "fig2_jamming" / "results.nc"  # configs/fig2_jamming.yaml (issue 10)
FIG2_JAMMING = DATA / "fig2_jamming" / "jamming.nc"
# LF_DEM's numerics (Euler, disp_max 1e-3, double precision) and today's defaults
# (Euler at disp_max 2e-3, single-precision PARDISO refined): the same point, three seeds each
REFERENCE_SETS = {"reference": {"disp_max": 1e-3}, "reference_default": {"disp_max": 2e-3}}

# LF_DEM's public reference point (docs/validation_targets.md section 3).
LFDEM_POINT = {"delta": 4.0, "alpha": 0.25, "phi": 0.55, "stress": 1885.0, "kn": 2e5, "n_particles": 500}
LFDEM_ETA_R, LFDEM_SEM = 96.0, 10.0
LFDEM_CONTACT_SHARE = 0.93
LFDEM_FRICTIONAL = 0.999
LFDEM_PEAK_OVERLAP = 0.15


def _open(path: Path) -> xr.Dataset:
    if not path.exists():
        pytest.skip(f"{path.relative_to(DATA.parents[1])} not shipped yet (run the campaign: docs/validation.md)")
    with xr.open_dataset(path) as ds:
        return ds.load()


@pytest.fixture(scope="module")
def results() -> xr.Dataset:
    ds = _open(RESULTS)
    check_results(ds, str(RESULTS))
    return ds


def _curve(ds: xr.Dataset, var: str = "eta_r", over: str | None = None, **sel) -> tuple[np.ndarray, dict]:
    """Realization statistics along the one grid dimension not fixed by ``sel``."""
    sub = ds.sel(**sel)
    free = [d for d in sub["eta_r"].dims if d != "realization"]
    assert len(free) == 1, free
    return sub[free[0]].values, curve_stats(sub, var, over=over)


def _alpha_curves(ds: xr.Dataset, stress: float):
    """(delta, phi, alpha, stats) of every eta_r(alpha) curve of ``ds`` at ``stress``."""
    for delta in ds["delta"].values:
        for phi in ds["phi"].values:
            alpha, st = _curve(ds, delta=delta, phi=phi, stress=stress)
            yield delta, phi, alpha, st


def _need(ok: np.ndarray, what: str) -> None:
    if not np.all(ok):
        pytest.skip(f"not measured yet: {what}")


# ----------------------------------------------------------------- LF_DEM comparison


@pytest.mark.parametrize("folder", sorted(REFERENCE_SETS))
def test_reference_runs_match_lfdem(folder):
    """Mean eta_r at LF_DEM's reference point within 20 % of 96 and within twice the
    combined standard errors; most of it carried by frictional contacts; peak overlaps
    of LF_DEM's size: with LF_DEM's numerics and with the (cheaper) default ones."""
    paths = sorted((DATA / folder).glob("*.nc"))
    if len(paths) < 2:
        pytest.skip(f"fewer than two reference runs under docs/data/{folder}/")
    eta, sem, contact, fric, peak = [], [], [], [], []
    for path in paths:
        with xr.open_dataset(path) as ds:
            params = json.loads(ds.attrs["params_json"])
            for key, value in {**LFDEM_POINT, **REFERENCE_SETS[folder]}.items():
                assert params[key] == pytest.approx(value), (path.name, key)
            assert str(ds["status"].values) == "ok"
            assert float(ds["strain_reached"]) - params["transient_strain"] >= 5.0  # docs/validation_targets.md section 3: >= 5 strain units
            eta.append(float(ds["eta_r"]))
            sem.append(float(ds["eta_r_sem"]))
            contact.append(float(ds["eta_r_contact"]) / float(ds["eta_r"]))
            fric.append(float(ds["frictional_fraction"]))
            peak.append(float(ds["max_overlap"]))
    mean = np.mean(eta)
    sem_mean = np.sqrt(np.sum(np.square(sem))) / len(sem)
    assert abs(mean - LFDEM_ETA_R) <= 0.2 * LFDEM_ETA_R
    assert abs(mean - LFDEM_ETA_R) <= 2.0 * np.hypot(sem_mean, LFDEM_SEM)
    assert np.all(np.abs(np.array(contact) - LFDEM_CONTACT_SHARE) < 0.10)
    assert np.all(np.array(fric) > LFDEM_FRICTIONAL - 0.005)
    assert np.all(np.array(peak) < LFDEM_PEAK_OVERLAP + 0.05)


# ----------------------------------------------------------------- the campaign


def test_results_grid_is_the_spec(results):
    """The shipped results.nc is the grid of configs/validation.yaml, status counts add up."""
    import yaml

    spec = yaml.safe_load((DATA.parents[1] / "configs" / "validation.yaml").read_text())
    for dim in ("delta", "alpha", "phi", "stress"):
        np.testing.assert_allclose(results[dim].values, sorted(spec["grid"][dim]))
    assert results.sizes["realization"] == spec["grid"]["realizations"]
    status = results["status"].values.astype(str)
    counts = {s: int((status == s).sum()) for s in ("ok", "jammed", "failed", "missing")}
    assert sum(counts.values()) == status.size
    assert counts["ok"] + counts["jammed"] >= 1
    # every finished point carries its contributions, which add up to eta_r
    ok = status == "ok"
    parts = (results["eta_r_solvent"] + results["eta_r_hydro"] + results["eta_r_contact"]).values
    # (sums of time integrals over ~1e5 steps: round-off reaches ~1e-6 in the longest runs)
    np.testing.assert_allclose(parts[ok], results["eta_r"].values[ok], rtol=1e-5)
    pairs = sum(results[f"eta_r_contact_{p}"] for p in ("LL", "LS", "SS")).values
    np.testing.assert_allclose(pairs[ok], results["eta_r_contact"].values[ok], rtol=1e-6, atol=1e-9)


def _branches(ds: xr.Dataset) -> tuple[float, float]:
    s = np.asarray(ds["stress"].values, dtype=float)
    return float(s.min()), float(s.max())


def _measured(st: dict) -> np.ndarray:
    return (st["n"] > 0) & np.isfinite(st["mean"])


def test_shear_thickening(results):
    """Claim (docs/validation_targets.md section 5, claim 2): eta_r on the frictional branch (stress 100) is well above the
    nearly frictionless one (stress 0.1), at every (alpha, phi) where both flowed."""
    lo, hi = _branches(results)
    checked = 0
    for phi in results["phi"].values:
        for delta in results["delta"].values:
            alpha, st_lo = _curve(results, delta=delta, phi=phi, stress=lo)
            _, st_hi = _curve(results, delta=delta, phi=phi, stress=hi)
            both = _measured(st_lo) & _measured(st_hi)
            err = np.hypot(st_lo["sem"], st_hi["sem"])
            for i in np.nonzero(both)[0]:
                assert st_hi["mean"][i] - st_lo["mean"][i] > 2.0 * err[i], (delta, alpha[i], phi)
                checked += 1
    if not checked:
        pytest.skip("not measured yet: no (alpha, phi) flowing on both branches")


def test_eta_r_minimum_at_intermediate_alpha(results):
    """Claim 1: at fixed phi and stress 100, eta_r(alpha) has its minimum at an intermediate
    alpha, below the measured end points on either side by more than the error bars."""
    _, hi = _branches(results)
    checked = 0
    for delta, phi, alpha, st in _alpha_curves(results, hi):
        m = _measured(st)
        if m.sum() < 3 or not (m[alpha <= 0.1].any() and m[alpha >= 0.75].any()):
            continue  # needs points on both sides of the middle
        a, eta, err = alpha[m], st["mean"][m], st["sem"][m]
        k = int(np.argmin(eta))
        assert 0 < k < len(a) - 1, (delta, phi, a[k])
        for end in (0, len(a) - 1):
            assert eta[end] - eta[k] > np.hypot(err[end], err[k]), (delta, phi, a[end], a[k])
        checked += 1
    if not checked:
        pytest.skip("not measured yet: eta_r(alpha) at stress 100 with alpha <= 0.1, an intermediate "
                    "alpha and alpha >= 0.75 (configs/validation_first.yaml + validation_second.yaml)")


def test_pure_species_agree_at_high_stress(results):
    """Claim 1: eta_r(alpha = 0) = eta_r(alpha = 1) at stress 100 (size invariance), within
    twice the combined error."""
    _, hi = _branches(results)
    checked = 0
    for delta, phi, alpha, st in _alpha_curves(results, hi):
        i0, i1 = int(np.argmin(alpha)), int(np.argmax(alpha))
        if alpha[i0] != 0.0 or alpha[i1] != 1.0 or not (_measured(st)[i0] and _measured(st)[i1]):
            continue
        diff = abs(st["mean"][i0] - st["mean"][i1])
        assert diff <= 2.0 * np.hypot(st["sem"][i0], st["sem"][i1]), (delta, phi)
        checked += 1
    if not checked:
        pytest.skip("not measured yet: alpha 0 and alpha 1 at stress 100 (configs/validation.yaml)")


def test_large_particles_thicken_first(results):
    """Claim 2: at low stress (<= 5) eta_r is higher for alpha -> 0 than for alpha -> 1 (the
    pure limits, which agree at stress 100): the large particles' onset stress is delta^2
    lower, so at the same stress they are frictional and the small ones are not."""
    lo, _ = _branches(results)
    checked = 0
    for delta, phi, alpha, st in _alpha_curves(results, lo):
        m = _measured(st)
        small = np.nonzero(m & (alpha == 0.0))[0]
        one = np.nonzero(m & (alpha == 1.0))[0]
        if not (small.size and one.size):
            continue
        j = one[0]
        for i in small:
            assert st["mean"][i] - st["mean"][j] > 2.0 * np.hypot(st["sem"][i], st["sem"][j]), (delta, phi, alpha[i])
            checked += 1
    if not checked:
        pytest.skip("not measured yet: alpha 0 and alpha 1 at the lowest stress (configs/validation.yaml)")


def test_contact_shares_by_pair_class(results):
    """Claim 4 at stress 100: no LS contacts at alpha 0 and 1 (one species); LS carries the
    largest share at an intermediate alpha, where it dominates; LL leads SS at the smallest
    alpha measured, SS leads LL at alpha >= 0.75."""
    _, hi = _branches(results)
    checked = 0
    for delta, phi, alpha, st in _alpha_curves(results, hi):
        share = {p: _curve(results, f"eta_r_contact_{p}", over="eta_r", delta=delta, phi=phi, stress=hi)[1]["mean"]
                 for p in ("LL", "LS", "SS")}
        m = _measured(st)
        pure = m & ((alpha == 0.0) | (alpha == 1.0))
        assert np.all(share["LS"][pure] == 0.0)
        assert np.all(share["SS"][m & (alpha == 0.0)] == 0.0)
        assert np.all(share["LL"][m & (alpha == 1.0)] == 0.0)
        mix = m & (alpha > 0.0) & (alpha < 1.0)
        if mix.sum() < 3:
            continue
        k = int(np.nanargmax(np.where(m, share["LS"], -np.inf)))
        assert 0.0 < alpha[k] < 1.0
        assert share["LS"][k] > max(share["LL"][k], share["SS"][k])
        first = np.nonzero(mix)[0][0]
        assert share["LL"][first] > share["SS"][first], alpha[first]
        for i in np.nonzero(mix & (alpha >= 0.75))[0]:
            assert share["SS"][i] > share["LL"][i], alpha[i]
        checked += 1
    if not checked:
        pytest.skip("not measured yet: three or more mixtures at stress 100")


@pytest.fixture(scope="module")
def jamming_sets() -> list[tuple[xr.Dataset, xr.Dataset]]:
    """(jamming.nc, results.nc) pairs shipped: the delta 4 campaign's, the delta 2 block's and
    Fig. 2's at N = 1000 (configs/fig2_jamming.yaml)."""
    pairs = [(_j, _r) for _j, _r in ((JAMMING, RESULTS), (DELTA2_JAMMING, DELTA2_RESULTS),
                                     (FIG2_JAMMING, FIG2_RESULTS)) if _j.exists()]
    if not pairs:
        pytest.skip("no jamming.nc shipped yet (susp fit needs two flowing phi per branch)")
    out = []
    for jpath, rpath in pairs:
        with xr.open_dataset(jpath) as jam, xr.open_dataset(rpath) as res:
            out.append((jam.load(), res.load()))
    return out


def test_fitted_jamming_points_are_ordered(jamming_sets):
    """Friction lowers the jamming point (phi_J^mu < phi_J^0), and each fitted phi_J lies above
    every phi that flowed on its branch and at or below the smallest one that jammed."""
    checked = 0
    for jam, res in jamming_sets:
        lo, hi = _branches(res)
        for delta in jam["delta"].values:
            for alpha in jam["alpha"].values:
                j0 = float(jam["phi_j0"].sel(delta=delta, alpha=alpha))
                jmu = float(jam["phi_jmu"].sel(delta=delta, alpha=alpha))
                if np.isfinite(j0) and np.isfinite(jmu):
                    assert jmu < j0, (delta, alpha)
                    checked += 1
                for phi_j, stress in ((j0, lo), (jmu, hi)):
                    if not np.isfinite(phi_j):
                        continue
                    phi, st = _curve(res, delta=delta, alpha=alpha, stress=stress)
                    assert np.all(phi[_measured(st)] < phi_j), (delta, alpha, stress)
                    assert np.all(phi[st["jammed"]] >= phi_j - 1e-12), (delta, alpha, stress)
    if not checked:
        pytest.skip("not measured yet: a composition with both jamming points fitted")


def test_mixtures_below_pure_small_at_high_stress(results):
    """Claim 1, the measured half: at stress 100 the lowest eta_r over the mixtures lies well
    below eta_r(alpha = 1) (the mixtures jam later than monodisperse spheres)."""
    _, hi = _branches(results)
    checked = 0
    for delta, phi, alpha, st in _alpha_curves(results, hi):
        m = _measured(st)
        mix = np.nonzero(m & (alpha > 0.0) & (alpha < 1.0))[0]
        one = np.nonzero(m & (alpha == 1.0))[0]
        if not (mix.size and one.size):
            continue
        k = mix[int(np.argmin(st["mean"][mix]))]
        j = one[0]
        assert st["mean"][j] - st["mean"][k] > 2.0 * np.hypot(st["sem"][j], st["sem"][k]), (delta, phi)
        checked += 1
    if not checked:
        pytest.skip("not measured yet: a mixture and alpha 1 at stress 100")



def test_thickening_onset_grows_with_alpha(results):
    """Claim 2: the onset stress (log-midpoint of the flow curve) grows with alpha: the
    small particles' critical stress is delta^2 times the large ones'.  Checked where
    three or more alphas have a full flow curve: the onset is lowest at the smallest alpha,
    highest at the largest, and rises with alpha in rank order (Kendall tau > 0.5)."""
    from scipy.stats import kendalltau

    from susp_cli.analysis import thickening_onset

    checked = 0
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alphas, onsets = [], []
            for a in results["alpha"].values:
                s, st = _curve(results, delta=delta, alpha=a, phi=phi)
                if np.all(_measured(st)):
                    alphas.append(float(a))
                    onsets.append(thickening_onset(s, st["mean"]))
            onsets = np.array(onsets)
            if np.isfinite(onsets).sum() < 3:
                continue
            a, o = np.array(alphas)[np.isfinite(onsets)], onsets[np.isfinite(onsets)]
            assert o[0] < o[-1] and o[0] == o.min() and o[-1] == o.max(), (delta, phi, dict(zip(a, o)))
            assert kendalltau(a, o).statistic > 0.5, (delta, phi, dict(zip(a, o)))
            checked += 1
    if not checked:
        pytest.skip("not measured yet: full flow curves (every stress) at three or more alphas")


def test_dense_pure_ends_jam_while_mixture_flows(results):
    """Claim 5: at the densest phi of the grid (>= 0.58), on the frictional branch, alpha 0
    and alpha 1 are jammed while an intermediate alpha flows."""
    _, hi = _branches(results)
    phi = float(results["phi"].values.max())
    if phi < 0.58:
        pytest.skip("the grid has no phi >= 0.58")
    checked = 0
    for delta in results["delta"].values:
        alpha, st = _curve(results, delta=delta, phi=phi, stress=hi)
        ends = [i for i in range(len(alpha)) if alpha[i] in (0.0, 1.0) and (st["jammed"][i] or _measured(st)[i])]
        mix = [i for i in range(len(alpha)) if 0.0 < alpha[i] < 1.0 and (st["jammed"][i] or _measured(st)[i])]
        if len(ends) < 2 or not mix:
            continue
        assert all(st["jammed"][i] for i in ends), (delta, phi, alpha[ends])
        assert any(_measured(st)[i] for i in mix), (delta, phi, alpha[mix])
        checked += 1
    if not checked:
        pytest.skip(f"not measured yet: alpha 0, 1 and a mixture at phi {phi:g}, stress {hi:g}")


def test_fitted_jamming_points_non_monotonic_in_alpha(jamming_sets):
    """Claim 3: at a delta with the pure species and two or more mixtures fitted, both
    jamming points rise above the pure value at some intermediate alpha, by more than
    twice the combined errors (the pure ends are one monodisperse packing: alpha 0 may
    be absent)."""
    from susp_cli.model.packing import FittedPacking

    checked = 0
    for jam, _ in jamming_sets:
        for branch in ("0", "mu"):
            var = f"phi_j{branch}"
            for delta in jam["delta"].values:
                alpha = jam["alpha"].values
                v = jam[var].sel(delta=delta).values
                e = jam[f"{var}_err"].sel(delta=delta).values
                mix = np.isfinite(v) & (alpha > 0) & (alpha < 1)
                pure = np.isfinite(v) & ((alpha == 0) | (alpha == 1))
                if mix.sum() < 2 or not pure.any():
                    continue
                for i in np.nonzero(pure)[0]:
                    z = (v[mix] - v[i]) / np.hypot(e[mix], e[i])
                    assert np.nanmax(z) > 2.0, (var, delta, alpha[i], dict(zip(alpha[mix], z)))
                fitted = FittedPacking.from_dataset(jam, var)
                assert fitted.alpha_range(float(delta)) == (0.0, 1.0)
                checked += 1
    if not checked:
        pytest.skip("not measured yet: jamming points at a pure end and two mixtures of one delta")


def test_model_with_fitted_jamming_points_fines_lower_eta_r():
    """Claim 6 with the campaign's own jamming points (--packing fitted): adding fines to the
    large particles lowers eta_r below its start on the frictional branch, and adding coarse
    particles to the fines never does."""
    from susp_cli.model.packing import FittedPacking
    from susp_cli.model.scenarios import predict_addition
    from susp_cli.model.wyart_cates import WyartCates

    jam = _open(JAMMING)
    try:
        frictionless = FittedPacking.from_dataset(jam, "phi_j0")
        frictional = FittedPacking.from_dataset(jam, "phi_jmu")
        for m in (frictionless, frictional):
            m.phi_j(4.0, np.array([0.0, 1.0]))
    except Exception as exc:  # noqa: BLE001 - an incomplete file is "not measured yet"
        pytest.skip(f"not measured yet: fitted jamming points over alpha 0..1 at delta 4 ({exc})")
    model = WyartCates(frictionless=frictionless, frictional=frictional)
    phi_start = float(frictional.phi_j(4.0, 0.0)) - 0.03
    fines = predict_addition(model, "fines", 4.0, [phi_start], [math.inf], n_alpha=201)
    eta = fines["eta_r"].squeeze().values
    assert np.isfinite(eta[0]) and np.nanmin(eta) < 0.5 * eta[0]
    coarse = predict_addition(model, "coarse", 4.0, [phi_start], [math.inf], n_alpha=201)
    eta_c = coarse["eta_r"].squeeze().values  # stored by ascending alpha: the path starts at alpha = 1
    assert np.isfinite(eta_c[-1])
    assert np.nanmin(np.where(np.isfinite(eta_c), eta_c, np.inf)) >= eta_c[-1] * (1 - 1e-9)


def test_block_specs_are_parts_of_the_campaign_spec():
    """Each configs/validation_<block>.yaml of the delta 4 campaign expands to jobs of
    configs/validation.yaml (same ids), so the blocks' job files are the campaign's."""
    from susp_cli.spec import load_spec
    from susp_cli.sweep.grid import expand

    configs = DATA.parents[1] / "configs"
    full = {j.job_id for j in expand(load_spec(configs / "validation.yaml")[0])}
    blocks = [p for p in sorted(configs.glob("validation_*.yaml")) if p.name != "validation_delta2.yaml"]
    assert len(blocks) >= 5
    for path in blocks:
        ids = {j.job_id for j in expand(load_spec(path)[0])}
        assert ids <= full, path.name


def test_make_validation_figures_may_replace_every_shipped_figure():
    """docs/make_validation_figures.sh remakes each figure of docs/validation.md in place;
    the CLI replaces only files that carry susp's mark (README, "Nothing lost"), so every
    shipped figure the script writes must carry it, or the script stops on a fresh clone."""
    import re

    from susp_cli.ownership import written_by_susp

    root = DATA.parents[1]
    script = (root / "docs" / "make_validation_figures.sh").read_text()
    folder = re.search(r"^F=(\S+)$", script, re.M).group(1)
    targets = re.findall(r"(?:-o|--output|--plot) \$F/(\S+\.png)", script)
    assert len(targets) >= 12
    for name in targets:
        path = root / folder / name
        assert not path.exists() or written_by_susp(path), f"{path}: not marked as susp's; remake it"
    for path in (root / "docs" / "figures").glob("*.png"):  # docs/figures/make_model_figures.py
        assert written_by_susp(path), path


# The spec that each shipped folder's job files were run from (README and
# docs/validation.md give the commands).
SPEC_OF_FOLDER = {"validation": "validation.yaml", "validation_delta2": "validation_delta2.yaml",
                  "claim5": "claim5.yaml", "fig2_jamming": "fig2_jamming.yaml", "fig2c": "fig2c.yaml",
                  "psd_check": "psd_check.yaml", "psd_check_twin": "psd_check_twin.yaml",
                  "fig2_finite_size": "fig2_finite_size.yaml", "fig2_quasimono": "fig2_quasimono.yaml"}


def test_every_shipped_job_file_is_a_job_of_its_folders_spec():
    """Each docs/data/<folder>/jobs/<id>.nc is a job of the spec that folder was run from
    (same id): from a fresh clone `susp run <spec> --output <folder>` resumes the campaign
    and --collect rebuilds results.nc from every shipped file.  A default changed since
    a job ran changes the ids its spec expands to unless the spec pins the old value, as
    configs/validation*.yaml pin the contact model of their pre-2026-12-21 runs."""
    from susp_cli.spec import load_spec
    from susp_cli.sweep.grid import expand

    configs = DATA.parents[1] / "configs"
    folders = sorted(d.parent.name for d in DATA.glob("*/jobs") if any(d.glob("*.nc")))
    assert {"validation", "validation_delta2", "claim5"} <= set(folders)
    for name in folders:
        assert name in SPEC_OF_FOLDER, f"docs/data/{name}: which spec ran it? add it to SPEC_OF_FOLDER"
        ids = {j.job_id for j in expand(load_spec(configs / SPEC_OF_FOLDER[name])[0])}
        files = {f.stem for f in (DATA / name / "jobs").glob("*.nc")}
        assert files <= ids, f"docs/data/{name}: {sorted(files - ids)[:3]} not jobs of {SPEC_OF_FOLDER[name]}"


# ----------------------------------------------------------------- claim 5 campaign


@pytest.fixture(scope="module")
def claim5() -> xr.Dataset:
    ds = _open(CLAIM5_RESULTS)
    check_results(ds, str(CLAIM5_RESULTS))
    return ds


def _claim5_cells(ds: xr.Dataset, pure: bool):
    """(phi, stress, alpha, statuses of the finished realizations) at delta 4, phi >= 0.58,
    on the frictional branch, for the pure ends (``pure``) or the mixtures."""
    for phi in ds["phi"].values[ds["phi"].values >= 0.58]:
        for stress in ds["stress"].values[ds["stress"].values >= 100]:
            for alpha in ds["alpha"].values:
                if (alpha in (0.0, 1.0)) != pure:
                    continue
                st = ds["status"].sel(delta=4.0, alpha=alpha, phi=phi, stress=stress).values.astype(str)
                done = st[np.isin(st, ["ok", "jammed"])]
                if done.size:
                    yield float(phi), float(stress), float(alpha), done


def test_claim5_pure_ends_jam(claim5):
    """Claim 5, first half (docs/validation.md, "Fig. 2 and claim 5 at N = 1000"): at delta 4, phi 0.58 and 0.60,
    stress 100 and the exact frictional limit, every finished run of a pure suspension
    (alpha 0 or 1) is jammed by the engine's test, having crept to a stop well short of
    the run's strain."""
    cells = list(_claim5_cells(claim5, pure=True))
    if not cells:
        pytest.skip("not measured yet: a pure end at phi >= 0.58 (configs/claim5.yaml)")
    for phi, stress, alpha, done in cells:
        cell = dict(delta=4.0, alpha=alpha, phi=phi, stress=stress)
        assert np.all(done == "jammed"), (phi, stress, alpha, done)
        reached = claim5["strain_reached"].sel(**cell).values
        assert np.nanmax(reached) < 1.0, (phi, stress, alpha, reached)  # of strain 6: it never flowed
        jammed = claim5["status"].sel(**cell).values.astype(str) == "jammed"
        assert np.all(np.isinf(claim5["eta_r"].sel(**cell).values[jammed])), (phi, stress, alpha)


def test_claim5_mixture_flows_where_ends_jam(claim5):
    """Claim 5, second half: at each (phi, stress) of the frictional branch where both pure
    ends jammed, every mixture (alpha 0.25, 0.4 and 0.5) flows in every finished realization:
    status ok (the run reached its strain) with a finite eta_r."""
    pure = {}
    for phi, stress, alpha, done in _claim5_cells(claim5, pure=True):
        pure.setdefault((phi, stress), set()).add(alpha)
    checked = 0
    for (phi, stress), ends in pure.items():
        if ends != {0.0, 1.0}:
            continue
        flowing = []  # one entry per mixture with finished runs: did every one flow?
        for p, s_, alpha, done in _claim5_cells(claim5, pure=False):
            if (p, s_) == (phi, stress):
                eta = claim5["eta_r"].sel(delta=4.0, alpha=alpha, phi=phi, stress=stress).values
                flowing.append(bool(np.all(done == "ok")) and bool(np.isfinite(eta).any()))
        if not flowing:
            continue
        assert all(flowing), (phi, stress, flowing)
        checked += 1
    if not checked:
        pytest.skip("not measured yet: both pure ends and a mixture at one (phi, stress) of configs/claim5.yaml")


def test_claim5_nothing_flows_at_phi_065(claim5):
    """Claim 5, last part: at phi >= 0.65 on the frictional branch (stress 100 and the exact
    frictional limit) nothing flows: every finished run there, the mixtures near the minimum
    of eta_r(alpha) included, is jammed by the engine's test well short of its strain."""
    dense = claim5["phi"].values[claim5["phi"].values >= 0.65 - 1e-9]
    if not dense.size:
        pytest.skip("not measured yet: phi >= 0.65 (configs/claim5.yaml)")
    sel = claim5.sel(phi=dense, stress=claim5["stress"].values[claim5["stress"].values >= 100])
    st = sel["status"].values.astype(str)
    done = np.isin(st, ["ok", "jammed"])
    if not done.any():
        pytest.skip("not measured yet: a finished run at phi >= 0.65 (configs/claim5.yaml)")
    assert np.all(st[done] == "jammed"), st
    assert np.all(np.isinf(sel["eta_r"].values[done]))
    assert np.nanmax(sel["strain_reached"].values[done]) < 1.0


def test_claim5_table_of_the_report_has_every_finished_run(claim5):
    """docs/validation.md's claim-5 table is docs/validation_numbers.py's, row for row: every
    finished run of docs/data/claim5 is in it with its status, strain, eta_r (or the creep
    eta_r of its jam test) and cost, so the report cannot fall behind the shipped job files."""
    rows = _validation_numbers().claim5_rows(claim5)
    assert len(rows) > 2  # header, rule, at least one run
    _assert_in_report(rows)
    # and the table of how far the runs' own errors cover the spread between realizations
    _assert_in_report(_validation_numbers().realization_spread_rows(claim5))


def test_claim5_verdict_rests_on_both_realizations(claim5):
    """The claims table says claim 5 holds at every (phi, stress) of configs/claim5.yaml with
    two realizations: every point of the spec (delta 4; alpha 0, 0.25, 0.4, 0.5, 1; phi
    0.58, 0.60; stress 100 and inf) has both finished (ok or jammed)."""
    st = claim5["status"].sel(delta=4.0, phi=[0.58, 0.6], stress=[100.0, np.inf]).values.astype(str)
    assert claim5.sizes["realization"] == 2 and claim5.sizes["alpha"] == 5
    assert np.isin(st, ["ok", "jammed"]).all(), st


def _validation_numbers():
    """docs/validation_numbers.py, the script that prints the report's numbers."""
    import sys

    sys.path.insert(0, str(DATA.parent))
    try:
        import validation_numbers
    finally:
        sys.path.remove(str(DATA.parent))
    return validation_numbers


def _assert_in_report(lines: list[str]) -> None:
    report = (DATA.parent / "validation.md").read_text().splitlines()
    missing = [r for r in lines if r not in report]
    assert not missing, "rerun python docs/validation_numbers.py and update docs/validation.md:\n" + "\n".join(missing)


# ----------------------------------------------------------------- Fig. 2 campaign


@pytest.fixture(scope="module")
def fig2() -> tuple[xr.Dataset, xr.Dataset]:
    """(jamming.nc, results.nc) of configs/fig2_jamming.yaml."""
    res = _open(FIG2_RESULTS)
    check_results(res, str(FIG2_RESULTS))
    return _open(FIG2_JAMMING), res


def test_fig2_jamming_points_are_the_fit_of_the_shipped_results(fig2):
    """docs/data/fig2_jamming/jamming.nc is what `susp fit` gives for the shipped results.nc
    today: refitting reproduces every jamming point, its error and the points it used, so
    the table and figure cannot lag the job files."""
    from susp_cli.model.fit import fit_jamming

    jam, res = fig2
    again, _ = fit_jamming(res, source=str(FIG2_RESULTS))
    for var in ("phi_j0", "phi_jmu"):
        for v in (var, f"{var}_err", f"{var}_npoints", f"{var}_stress"):
            np.testing.assert_allclose(again[v].values, jam[v].values, rtol=1e-12, equal_nan=True, err_msg=v)
    assert float(again.attrs["low_stress"]) == 0.0 and np.isinf(float(again.attrs["high_stress"]))


def test_fig2_table_and_claim3_verdicts_of_the_report(fig2):
    """docs/validation.md's Fig. 2 table and its per-delta verdict on "Yu-Standish is closer
    in the frictionless limit" are docs/validation_numbers.py's, line for line."""
    vn = _validation_numbers()
    jam, res = fig2
    rows = vn.fig2_rows(jam, res)
    assert len(rows) > 2  # header, rule, at least one fitted composition
    _assert_in_report(rows + vn.fig2_verdicts(jam))


def test_fig2_stationarity_and_layering_rows_of_the_report(fig2):
    """The report's table of eta_r over the two halves of each Fig. 2 run's steady state
    and the layering of its final configuration, with the per-branch summary lines and
    phi_J through each half alone, is the script's, line for line: a new run that drifts
    or layers changes it until the text is updated."""
    vn = _validation_numbers()
    rows, values = vn.stationarity_rows(FIG2_RESULTS.parent)
    assert len(rows) == len(values) > 0
    _assert_in_report(rows + vn.stationarity_verdicts(values))


def test_fig2_finite_size_rows_of_the_report(fig2):
    """The report's N = 1000 against N = 2000 table (configs/fig2_finite_size.yaml beside
    the Fig. 2 job of the same point and seed) is the script's, row for row, and holds
    both sizes."""
    vn = _validation_numbers()
    rows = vn.finite_size_rows()
    assert {r.split(" | ")[0] for r in rows[2:]} == {"| 1000", "| 2000"}
    _assert_in_report(rows)


def test_fig2_quasimono_lines_of_the_report(fig2):
    """The report's check of the pure frictionless value against the 50:50 a / 1.4 a
    mixture (configs/fig2_quasimono.yaml) is the script's, line for line; that mixture
    does not layer (its large spheres' order along y stays below the layered mark of the
    stationarity table), so its phi_J^0 is that of a disordered suspension."""
    vn = _validation_numbers()
    folder = DATA / "fig2_quasimono"
    if not (folder / "results.nc").exists():
        pytest.skip("configs/fig2_quasimono.yaml not run")
    rows, values = vn.stationarity_rows(folder)
    assert len(values) >= 3
    assert all(v["layer"] < vn.LAYERED_LIMIT for v in values), [v["layer"] for v in values]
    _assert_in_report(vn.quasimono_lines())


def test_fig2_fit_window_rows_of_the_report(fig2):
    """The report's "fit window" table (each Fig. 2 jamming point through all its flowing phi
    and through the three densest only, `susp fit --densest 3`) is the script's, row for row."""
    vn = _validation_numbers()
    _, res = fig2
    rows = vn.fig2_window_rows(res)
    assert len(rows) > 2
    _assert_in_report(rows)


def test_pure_ends_stayed_disordered_and_the_report_lists_them():
    """Monodisperse spheres can order under shear, which would make a pure end flow where
    a disordered one jams and bias the fitted pure jamming points: every shipped pure-end
    job's final configuration has a crystal-like share (susp_cli.sim.structure) below
    CRYSTAL_SHARE_LIMIT, and docs/validation.md's table of them is the script's, row for row."""
    vn = _validation_numbers()
    rows = vn.order_rows()
    assert len(rows) >= 20  # validation (N = 500) and claim5 (N = 1000) pure ends
    ordered = [line for line, share in rows if not share < vn.CRYSTAL_SHARE_LIMIT]
    assert not ordered, ordered
    _assert_in_report([line for line, _ in rows])
