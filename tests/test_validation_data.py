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
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from susp_cli.plotting.results import realization_stats
from susp_cli.schema import check_results

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"
RESULTS = DATA / "validation" / "results.nc"
JAMMING = DATA / "validation" / "jamming.nc"
DELTA2_RESULTS = DATA / "validation_delta2" / "results.nc"
DELTA2_JAMMING = DATA / "validation_delta2" / "jamming.nc"
REFERENCE = sorted((DATA / "reference").glob("*.nc"))

# LF_DEM's public reference point (shared/design/VALIDATION.md section 3).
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
    return sub[free[0]].values, realization_stats(sub, var, over=over)


def _need(ok: np.ndarray, what: str) -> None:
    if not np.all(ok):
        pytest.skip(f"not measured yet: {what}")


# ----------------------------------------------------------------- LF_DEM comparison


def test_reference_runs_match_lfdem():
    """Mean eta_r at LF_DEM's reference point within 20 % of 96 and within twice the
    combined standard errors; most of it carried by frictional contacts; peak overlaps
    of LF_DEM's size."""
    if len(REFERENCE) < 2:
        pytest.skip("fewer than two reference runs under docs/data/reference/")
    eta, sem, contact, fric, peak = [], [], [], [], []
    for path in REFERENCE:
        with xr.open_dataset(path) as ds:
            params = json.loads(ds.attrs["params_json"])
            for key, value in LFDEM_POINT.items():
                assert params[key] == pytest.approx(value), (path.name, key)
            assert str(ds["status"].values) == "ok"
            assert float(ds["strain_reached"]) - params["transient_strain"] >= 5.0  # VALIDATION.md: >= 5 strain units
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
    np.testing.assert_allclose(parts[ok], results["eta_r"].values[ok], rtol=1e-6)
    pairs = sum(results[f"eta_r_contact_{p}"] for p in ("LL", "LS", "SS")).values
    np.testing.assert_allclose(pairs[ok], results["eta_r_contact"].values[ok], rtol=1e-6, atol=1e-9)


def _branches(ds: xr.Dataset) -> tuple[float, float]:
    s = np.asarray(ds["stress"].values, dtype=float)
    return float(s.min()), float(s.max())


def _measured(st: dict) -> np.ndarray:
    return (st["n"] > 0) & np.isfinite(st["mean"])


def test_shear_thickening(results):
    """Claim (VALIDATION.md 2): eta_r on the frictional branch (stress 100) is well above the
    nearly frictionless one (stress 0.1), at every (alpha, phi) where both flowed."""
    lo, hi = _branches(results)
    checked = 0
    for phi in results["phi"].values:
        for delta in results["delta"].values:
            alpha, st_lo = _curve(results, delta=delta, phi=phi, stress=lo)
            _, st_hi = _curve(results, delta=delta, phi=phi, stress=hi)
            both = _measured(st_lo) & _measured(st_hi)
            err = np.hypot(st_lo["err"], st_hi["err"])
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
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alpha, st = _curve(results, delta=delta, phi=phi, stress=hi)
            m = _measured(st)
            if m.sum() < 3 or not (m[alpha <= 0.1].any() and m[alpha >= 0.75].any()):
                continue  # needs points on both sides of the middle
            a, eta, err = alpha[m], st["mean"][m], st["err"][m]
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
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alpha, st = _curve(results, delta=delta, phi=phi, stress=hi)
            i0, i1 = int(np.argmin(alpha)), int(np.argmax(alpha))
            if alpha[i0] != 0.0 or alpha[i1] != 1.0 or not (_measured(st)[i0] and _measured(st)[i1]):
                continue
            diff = abs(st["mean"][i0] - st["mean"][i1])
            assert diff <= 2.0 * np.hypot(st["err"][i0], st["err"][i1]), (delta, phi)
            checked += 1
    if not checked:
        pytest.skip("not measured yet: alpha 0 and alpha 1 at stress 100 (configs/validation.yaml)")


def test_large_particles_thicken_first(results):
    """Claim 2: at low stress (<= 5) eta_r is higher for alpha -> 0 than for alpha -> 1 (the
    pure limits, which agree at stress 100): the large particles' onset stress is delta^2
    lower, so at the same stress they are frictional and the small ones are not."""
    lo, _ = _branches(results)
    checked = 0
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alpha, st = _curve(results, delta=delta, phi=phi, stress=lo)
            m = _measured(st)
            small = np.nonzero(m & (alpha == 0.0))[0]
            one = np.nonzero(m & (alpha == 1.0))[0]
            if not (small.size and one.size):
                continue
            j = one[0]
            for i in small:
                assert st["mean"][i] - st["mean"][j] > 2.0 * np.hypot(st["err"][i], st["err"][j]), (delta, phi, alpha[i])
                checked += 1
    if not checked:
        pytest.skip("not measured yet: alpha 0 and alpha 1 at the lowest stress (configs/validation.yaml)")


def test_contact_shares_by_pair_class(results):
    """Claim 4 at stress 100: no LS contacts at alpha 0 and 1 (one species); LS carries the
    largest share at an intermediate alpha, where it dominates; LL leads SS at the smallest
    alpha measured, SS leads LL at alpha >= 0.75."""
    _, hi = _branches(results)
    checked = 0
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alpha, st = _curve(results, delta=delta, phi=phi, stress=hi)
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
    """(jamming.nc, results.nc) pairs shipped: the delta 4 campaign's and the delta 2 block's."""
    pairs = [(_j, _r) for _j, _r in ((JAMMING, RESULTS), (DELTA2_JAMMING, DELTA2_RESULTS)) if _j.exists()]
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
    for delta in results["delta"].values:
        for phi in results["phi"].values:
            alpha, st = _curve(results, delta=delta, phi=phi, stress=hi)
            m = _measured(st)
            mix = np.nonzero(m & (alpha > 0.0) & (alpha < 1.0))[0]
            one = np.nonzero(m & (alpha == 1.0))[0]
            if not (mix.size and one.size):
                continue
            k = mix[int(np.argmin(st["mean"][mix]))]
            j = one[0]
            assert st["mean"][j] - st["mean"][k] > 2.0 * np.hypot(st["err"][j], st["err"][k]), (delta, phi)
            checked += 1
    if not checked:
        pytest.skip("not measured yet: a mixture and alpha 1 at stress 100")

