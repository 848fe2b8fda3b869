"""Print the numbers behind the claims table of docs/validation.md from the shipped data.

    python docs/validation_numbers.py

Reads docs/data/validation/{results,jamming}.nc,
docs/data/validation_delta2/{results,jamming}.nc, docs/data/claim5/results.nc and
docs/data/fig2_jamming/{results,jamming}.nc; every number in the table
comes from this output.  eta_r is given as mean +- error bar over the
realizations that ran (one realization: the job's block-averaged standard
error; more: the larger of the spread's standard error and the pooled own
errors, as in the figures).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import xarray as xr

from susp_cli.analysis import thickening_onset
from susp_cli.model.packing import YuStandish
from susp_cli.plotting.results import curve_stats

import os
DATA = Path(os.environ.get("SUSP_VALIDATION_DATA", Path(__file__).resolve().parent / "data"))


def fmt(m: float, e: float, jammed: bool = False, n: int = 0) -> str:
    if jammed:
        return "jammed"
    if not np.isfinite(m):
        return "-"
    digits = 2 if m < 10 else (1 if m < 100 else 0)
    tail = f" ({n} r)" if n > 1 else ""
    return f"{m:.{digits}f} +- {e:.{digits}f}{tail}"


def curve(ds: xr.Dataset, var: str = "eta_r", over: str | None = None, **sel) -> tuple[np.ndarray, dict]:
    sub = ds.sel(**sel)
    free = [d for d in sub["eta_r"].dims if d != "realization"]
    assert len(free) == 1, free
    return sub[free[0]].values, curve_stats(sub.transpose(free[0], "realization"), var, over=over)


def main() -> None:
    res = xr.open_dataset(DATA / "validation" / "results.nc").load()
    status = res["status"].values.astype(str)
    print(f"delta 4 campaign: {status.size} points: " + ", ".join(
        f"{s} {int((status == s).sum())}" for s in ("ok", "jammed", "failed", "missing")))
    delta = 4.0
    stresses = res["stress"].values
    lo, hi = float(stresses.min()), float(stresses.max())

    print("\n## cost of the finished jobs (wall time from the job files; 2 shared cores)")
    ok = res["status"].astype(str) == "ok"
    wall = res["wall_time"].where(ok).values.ravel()
    steps = (res["n_steps"] / res["strain_reached"]).where(ok).values.ravel()
    w, st_ = wall[np.isfinite(wall)], steps[np.isfinite(steps)]
    print(f"{len(w)} flowing jobs, {w.sum() / 3600:.1f} job-hours: wall per job min {w.min() / 60:.1f}, "
          f"median {np.median(w) / 60:.1f}, max {w.max() / 60:.1f} min; steps per unit strain "
          f"{st_.min():.0f} to {st_.max():.0f} (median {np.median(st_):.0f})")
    for a in res["alpha"].values:
        ww = res["wall_time"].where(ok).sel(alpha=a).values.ravel()
        ww = ww[np.isfinite(ww)]
        if len(ww):
            print(f"  alpha {a:g}: {len(ww)} jobs, median {np.median(ww) / 60:.1f} min, max {ww.max() / 60:.1f} min")

    print("\n## eta_r(alpha) per phi and stress (claims 1, 2)")
    for phi in res["phi"].values:
        for s in stresses:
            alpha, st = curve(res, delta=delta, phi=phi, stress=s)
            if not (st["n"] > 0).any() and not st["jammed"].any():
                continue
            cells = [f"{a:g}: {fmt(m, e, j, n)}" for a, m, e, j, n in
                     zip(alpha, st["mean"], st["sem"], st["jammed"], st["n"]) if n > 0 or j]
            print(f"phi {phi:g}, stress {s:g}: " + "; ".join(cells))

    print("\n## claim 1: minimum of eta_r(alpha) at stress", hi, "and the pure ends")
    for phi in res["phi"].values:
        alpha, st = curve(res, delta=delta, phi=phi, stress=hi)
        m = np.isfinite(st["mean"])
        if m.sum() >= 3:
            k = int(np.nanargmin(np.where(m, st["mean"], np.nan)))
            print(f"phi {phi:g}: lowest eta_r {fmt(st['mean'][k], st['sem'][k])} at alpha {alpha[k]:g}")
        i0, i1 = np.nonzero(alpha == 0.0)[0], np.nonzero(alpha == 1.0)[0]
        if i0.size and i1.size and m[i0[0]] and m[i1[0]]:
            a, b = i0[0], i1[0]
            z = (st["mean"][a] - st["mean"][b]) / math.hypot(st["sem"][a], st["sem"][b])
            print(f"phi {phi:g}: alpha 0 {fmt(st['mean'][a], st['sem'][a])} vs alpha 1 "
                  f"{fmt(st['mean'][b], st['sem'][b])}: difference {z:+.1f} combined errors")

    print("\n## claim 2: thickening onset (log-midpoint of the flow curve) per alpha")
    for phi in res["phi"].values:
        rows = []
        for a in res["alpha"].values:
            s, st = curve(res, delta=delta, alpha=a, phi=phi)
            if np.isfinite(st["mean"]).sum() >= 3:
                rows.append(f"{a:g}: {thickening_onset(s, st['mean']):.3g}")
        if rows:
            print(f"phi {phi:g}: onset stress [sigma0] by alpha: " + "; ".join(rows))

    print("\n## alpha 0 is alpha 1 scaled: eta_r(alpha 0, s) against eta_r(alpha 1, delta^2 s)")
    for phi in res["phi"].values:
        s0, st0 = curve(res, delta=delta, alpha=0.0, phi=phi)
        s1, st1 = curve(res, delta=delta, alpha=1.0, phi=phi)
        ok1 = np.isfinite(st1["mean"])
        for k, sv in enumerate(s0):
            if not np.isfinite(st0["mean"][k]):
                continue
            target = delta ** 2 * sv
            if ok1.sum() >= 2 and s1[ok1].min() <= target <= s1[ok1].max():
                val = 10 ** np.interp(np.log10(target), np.log10(s1[ok1]), np.log10(st1["mean"][ok1]))
                other = f"alpha 1 at {target:g} (log-log interpolated) {val:.3g}"
            else:
                top = int(np.argmax(np.where(ok1, s1, -np.inf))) if ok1.any() else None
                other = (f"alpha 1 at {target:g} not bracketed; at its highest stress {s1[top]:g}: "
                         f"{fmt(st1['mean'][top], st1['sem'][top])}" if top is not None else "alpha 1 not run")
            print(f"phi {phi:g}: alpha 0 at {sv:g}: {fmt(st0['mean'][k], st0['sem'][k])}; {other}")

    print("\n## claim 4: contact shares of eta_r at stress", hi, "(LS / LL / SS, all contacts)")
    for phi in res["phi"].values:
        alpha, st = curve(res, delta=delta, phi=phi, stress=hi)
        if not np.isfinite(st["mean"]).any():
            continue
        sh = {p: curve(res, f"eta_r_contact_{p}", over="eta_r", delta=delta, phi=phi, stress=hi)[1]
              for p in ("LS", "LL", "SS")}
        tot = curve(res, "eta_r_contact", over="eta_r", delta=delta, phi=phi, stress=hi)[1]
        cells = []
        for k, a in enumerate(alpha):
            if np.isfinite(st["mean"][k]):
                cells.append(f"{a:g}: " + " / ".join(f"{100 * sh[p]['mean'][k]:.0f}" for p in ("LS", "LL", "SS"))
                             + f" ({100 * tot['mean'][k]:.0f} %)")
        print(f"phi {phi:g}: " + "; ".join(cells))

    print("\n## claim 5: status at the densest phi, stress", hi)
    phi = float(res["phi"].values.max())
    alpha, st = curve(res, delta=delta, phi=phi, stress=hi)
    print(f"phi {phi:g}: " + "; ".join(f"{a:g}: {fmt(m, e, j, n)}" for a, m, e, j, n in
                                       zip(alpha, st["mean"], st["sem"], st["jammed"], st["n"]) if n > 0 or j))

    print("\n## shear thickening: eta_r(stress", hi, ") / eta_r(stress", lo, ")")
    for phi in res["phi"].values:
        alpha, a_lo = curve(res, delta=delta, phi=phi, stress=lo)
        _, a_hi = curve(res, delta=delta, phi=phi, stress=hi)
        r = a_hi["mean"] / a_lo["mean"]
        cells = [f"{a:g}: {x:.1f}" for a, x in zip(alpha, r) if np.isfinite(x)]
        if cells:
            print(f"phi {phi:g}: " + "; ".join(cells))

    print("\n## claim 3: jamming points (susp fit) against Yu-Standish")
    # Yu-Standish from the measured monodisperse jamming points: alpha = 1 of the delta 4 fit
    # (all small spheres: the same system at any delta), else the usual 0.64 / 0.58
    pure = {"0": 0.64, "mu": 0.58}
    src = "0.64 / 0.58 (not measured)"
    main_jam = DATA / "validation" / "jamming.nc"
    if main_jam.exists():
        jam4 = xr.open_dataset(main_jam).load()
        got = {b: float(jam4[f"phi_j{b}"].sel(delta=4.0, alpha=1.0)) for b in ("0", "mu")}
        if all(np.isfinite(v) for v in got.values()):
            pure, src = got, f"{got['0']:.3f} / {got['mu']:.3f} (measured, alpha 1 at delta 4)"
    print(f"Yu-Standish from the pure values phi_J^0 / phi_J^mu = {src}")
    for folder in ("validation", "validation_delta2"):
        path = DATA / folder / "jamming.nc"
        if not path.exists():
            print(f"{folder}: no jamming.nc")
            continue
        jam = xr.open_dataset(path).load()
        for d in jam["delta"].values:
            for branch in ("0", "mu"):
                var = f"phi_j{branch}"
                cells, offs = [], []
                for a in jam["alpha"].values:
                    v = float(jam[var].sel(delta=d, alpha=a))
                    e = float(jam[f"{var}_err"].sel(delta=d, alpha=a))
                    ys = float(YuStandish(pure[branch]).phi_j(float(d), float(a)))
                    if np.isfinite(v):
                        cells.append(f"{a:g}: {v:.3f} +- {e:.3f} (YS {ys:.3f}, off {v - ys:+.3f})")
                        if 0 < a < 1:
                            offs.append(abs(v - ys))
                mean_off = f"; mean |off| over mixtures {np.mean(offs):.3f}" if offs else ""
                print(f"{folder}, delta {d:g}, phi_J^{branch}: " + ("; ".join(cells) or "none fitted") + mean_off)

    claim5_n1000()
    fig2_n1000()
    pure_end_order()
    fig2_stationarity()
    fig2_finite_size()
    fig2_quasimono()


def claim5_n1000() -> None:
    """The per-run table of claim 5 at N = 1000 (configs/claim5.yaml): status, strain,
    eta_r or, for a jammed run, the creep eta_r of the engine's jam test (its job file)."""
    path = DATA / "claim5" / "results.nc"
    print("\n## claim 5 at N = 1000 (docs/data/claim5, configs/claim5.yaml)")
    if not path.exists():
        print("not run yet")
        return
    res = xr.open_dataset(path).load()
    for line in claim5_rows(res):
        print(line)
    print()
    for line in realization_spread_rows(res):
        print(line)


SPREAD_HEADER = ("| points with two flowing realizations | mean z^2 | largest abs z | chi^2 p | "
                 "spread over the runs' own errors, rms |")


def realization_spread_rows(res: xr.Dataset) -> list[str]:
    """Whether the jobs' own (blocking) errors cover the spread between realizations: at each
    point where both realizations flowed, z = (eta_0 - eta_1) / sqrt(sem_0^2 + sem_1^2).  Were
    the errors right, z would be standard normal: mean z^2 about 1, and sum z^2 chi^2 with one
    degree of freedom per point (p its upper tail).  The last column, sqrt(mean z^2), is by
    how much the blocking errors understate the spread between packings."""
    from scipy.stats import chi2

    ok = (res["status"].astype(str) == "ok") & np.isfinite(res["eta_r"])
    both = ok.sum("realization") == 2  # whichever two realizations flowed (a grid may start past 0)
    pair = ok & both
    eta = res["eta_r"].where(pair).transpose(..., "realization").values
    sem = res["eta_r_sem"].where(pair).transpose(..., "realization").values
    first = np.argsort(np.isnan(eta), axis=-1, kind="stable")[..., :2]  # the two flowing ones, in order
    e, se = np.take_along_axis(eta, first, -1), np.take_along_axis(sem, first, -1)
    z = ((e[..., 0] - e[..., 1]) / np.hypot(se[..., 0], se[..., 1]) if e.shape[-1] == 2
         else np.empty(0))  # one realization: no pair
    z = z[np.isfinite(z)]
    rows = [SPREAD_HEADER, "| --- " * SPREAD_HEADER.count(" | ") + "| --- |"]
    if z.size:
        z2 = float(np.mean(z**2))
        rows.append(f"| {z.size} | {z2:.2f} | {np.max(np.abs(z)):.2f} | {chi2.sf(np.sum(z**2), z.size):.1g} | "
                    f"{math.sqrt(z2):.2f} |")
    return rows


CLAIM5_HEADER = ("| alpha | phi | stress | realization | status | strain reached | eta_r (jammed: creep eta_r "
                 "at the stop) | steps | wall time [min] | ms per step |")


def claim5_rows(res: xr.Dataset) -> list[str]:
    """The markdown rows of the claim-5 table of docs/validation.md, one per finished run
    (tests/test_validation_data.py checks that the document has each of them)."""
    rows = [CLAIM5_HEADER, "| --- " * CLAIM5_HEADER.count(" | ") + "| --- |"]
    for a in res["alpha"].values:
        for phi in res["phi"].values:
            for s in res["stress"].values:
                for r in res["realization"].values:
                    pt = res.sel(delta=4.0, alpha=a, phi=phi, stress=s, realization=r)
                    status = str(pt["status"].values)
                    if status in ("missing", "not_in_grid"):
                        continue
                    steps, wall = int(pt["n_steps"]), float(pt["wall_time"])
                    creep = float(pt["eta_r_creep"]) if "eta_r_creep" in pt else math.nan
                    if status == "jammed" and np.isfinite(creep):
                        eta = f"creep {creep:.2g}"
                    elif status == "jammed" and np.isinf(creep):  # held the stress: no strain in a pace window
                        eta = "creep inf (no strain in 10,000 steps)"
                    elif status == "jammed":  # a job file from before eta_r_creep: the number of its reason
                        job = DATA / "claim5" / "jobs" / f"{pt['job_id'].values}.nc"
                        with xr.open_dataset(job) as jf:
                            reason = jf.attrs.get("jam_reason", "")
                        m = re.search(r"eta_r ([0-9.e+-]+)", reason)
                        eta = f"creep {float(m.group(1)):.2g}" if m else "jammed (0.02-strain test)"
                    else:
                        eta = fmt(float(pt["eta_r"]), float(pt["eta_r_sem"]))
                    rows.append(f"| {a:g} | {phi:g} | {s:g} | {int(r)} | {status} | "
                                f"{float(pt['strain_reached']):.3g} | {eta} | {steps:,} | {wall / 60:.1f} | "
                                f"{1e3 * wall / steps:.1f} |")
    return rows


# the paper's quoted jamming points (Fig. 2, delta 4, near alpha 0.25)
PAPER_DELTA4_ALPHA025 = {"0": 0.75, "mu": 0.65}

FIG2_HEADER = ("| delta | alpha | N | phi_J^0 | its phi (densest eta_r) | Yu-Standish | "
               "phi_J^mu | its phi (densest eta_r) | Yu-Standish |")


def _branch_cells(jam: xr.Dataset, res: xr.Dataset, branch: str, d: float, a: float,
                  ys: float) -> list[str]:
    """One branch of a fig2 row: the fit with its flag, how many phi it used and
    the densest flowing eta_r among them (pooled pure ends as ``susp fit`` pools them)."""
    from susp_cli.analysis import realization_stats
    from susp_cli.model.fit import MISFIT_NOTE, pooled_monodisperse

    var = f"phi_j{branch}"
    v, e = float(jam[var].sel(delta=d, alpha=a)), float(jam[f"{var}_err"].sel(delta=d, alpha=a))
    note = str(jam[f"{var}_note"].sel(delta=d, alpha=a).values) if f"{var}_note" in jam else "ok"
    s = float(jam[f"{var}_stress"].sel(delta=d, alpha=a))
    pure = pooled_monodisperse(res, s) if a in (0.0, 1.0) else None
    if pure is not None:
        eta = pure[0]
    elif d in res["delta"].values and a in res["alpha"].values:
        eta = realization_stats(res.sel(delta=d, alpha=a, stress=s), "eta_r")["mean"].values
    else:
        eta = np.array([np.nan])
    flowing = eta[np.isfinite(eta)]
    n = int(jam[f"{var}_npoints"].sel(delta=d, alpha=a))
    used = f"{n} ({flowing.max():.0f})" if flowing.size else f"{n}"
    fit = f"{v:.3f} +- {e:.3f}" if np.isfinite(v) else "-"
    # the fit's flags, the misfit (error scaled by it where above 1) said in short
    parts = [p for p in note.split("; ") if p != "ok" and not p.startswith(MISFIT_NOTE)]
    chi2_red = float(jam[f"{var}_chi2_red"].sel(delta=d, alpha=a)) if f"{var}_chi2_red" in jam else np.nan
    if chi2_red > 1:
        parts.append(f"chi2/dof {chi2_red:.3g}")
    if np.isfinite(v) and parts:
        fit += f" ({'; '.join(parts)})"
    return [fit, used, f"{ys:.3f}" if np.isfinite(ys) else "-"]


def fig2_rows(jam: xr.Dataset, res: xr.Dataset) -> list[str]:
    """The markdown rows of the Fig. 2 table of docs/validation.md: per (delta,
    alpha) with a fit on either branch, phi_J^0 and phi_J^mu from ``susp fit``
    (``jam``) with the number of flowing phi used and the densest eta_r among
    them, next to Yu-Standish from the fitted pure values (the figure's dashed
    lines, :func:`susp_cli.model.fit.add_yu_standish`)."""
    from susp_cli.model.fit import add_yu_standish

    jam = add_yu_standish(jam)
    rows = [FIG2_HEADER, "| --- " * FIG2_HEADER.count(" | ") + "| --- |"]
    for d in jam["delta"].values:
        for a in jam["alpha"].values:
            fits = [float(jam[f"phi_j{b}"].sel(delta=d, alpha=a)) for b in ("0", "mu")]
            if not np.isfinite(fits).any():
                continue
            have = "n_particles" in res and d in res["delta"].values and a in res["alpha"].values
            n = res["n_particles"].sel(delta=d, alpha=a).values if have else []
            n = np.unique(np.asarray(n, dtype=float)[np.isfinite(n)])
            cells = [f"{d:g}", f"{a:g}", "/".join(f"{x:.0f}" for x in n) or "-"]
            for b in ("0", "mu"):
                ys = float(jam[f"phi_j{b}_yu_standish"].sel(delta=d, alpha=a))
                cells += _branch_cells(jam, res, b, float(d), float(a), ys)
            rows.append("| " + " | ".join(cells) + " |")
    return rows


def fig2_verdicts(jam: xr.Dataset) -> list[str]:
    """Claim 3's "Yu-Standish is closer in the frictionless limit", per delta: the
    mean |fit - Yu-Standish| over the fitted mixtures of each branch
    (:func:`susp_cli.model.fit.yu_standish_deviation`, as ``susp fit`` prints it)."""
    from susp_cli.model.fit import add_yu_standish, yu_standish_deviation

    dev = yu_standish_deviation(add_yu_standish(jam))
    lines = []
    for d in jam["delta"].values:
        (d0, n0), (dmu, nmu) = dev[(float(d), "0")], dev[(float(d), "mu")]
        if n0 and nmu:
            word = "holds" if d0 < dmu else "does not hold"
        else:
            word = "not established"
        lines.append(f"delta {d:g}: mean |fit - Yu-Standish| frictionless {d0:.3f} ({n0} mixtures), "
                     f"frictional {dmu:.3f} ({nmu}): Yu-Standish closer in the frictionless limit {word}")
    return lines


#: the window of the fit-window check: the law is fitted through this many densest flowing phi
FIG2_WINDOW = 3
WINDOW_HEADER = ("| delta | alpha | branch | phi_J, all flowing phi (n) | phi_J, the 3 densest | "
                 "densest minus all |")


def fig2_window_rows(res: xr.Dataset) -> list[str]:
    """How much each Fig. 2 jamming point depends on the points far from jamming:
    ``susp fit`` through all flowing phi against ``susp fit --densest 3``, for every
    (delta, alpha, branch) fitted through more than three points (pure ends: their
    pooled fit, once)."""
    from susp_cli.model.fit import fit_jamming

    _, fits = fit_jamming(res, source="results.nc")
    _, near = fit_jamming(res, source="results.nc", densest=FIG2_WINDOW)
    rows = [WINDOW_HEADER, "| --- " * WINDOW_HEADER.count(" | ") + "| --- |"]
    pure_done = set()
    for (branch, d, a), bf in fits.items():
        if not bf.npoints > FIG2_WINDOW:
            continue
        if a in (0.0, 1.0):  # one pooled fit, written at every delta's ends
            if branch in pure_done:
                continue
            pure_done.add(branch)
            d_cell, a_cell = "any", "0 and 1"
        else:
            d_cell, a_cell = f"{d:g}", f"{a:g}"
        nb = near[(branch, d, a)]
        rows.append(f"| {d_cell} | {a_cell} | phi_J^{branch} | {bf.phi_j:.3f} +- {bf.err:.3f} ({bf.npoints}) | "
                    f"{nb.phi_j:.3f} +- {nb.err:.3f} | {nb.phi_j - bf.phi_j:+.3f} |")
    return rows


def fig2_n1000() -> None:
    """The Fig. 2 table (configs/fig2_jamming.yaml) and claim 3's numbers from it."""
    folder = DATA / "fig2_jamming"
    print("\n## Fig. 2 at N = 1000 (docs/data/fig2_jamming, configs/fig2_jamming.yaml)")
    if not (folder / "jamming.nc").exists():
        print("not fitted yet: susp fit docs/data/fig2_jamming/results.nc --output docs/data/fig2_jamming/jamming.nc")
        return
    jam = xr.open_dataset(folder / "jamming.nc").load()
    res = xr.open_dataset(folder / "results.nc").load()
    for line in fig2_rows(jam, res):
        print(line)
    for line in fig2_verdicts(jam):
        print(line)
    print(f"\nfit window (susp fit against susp fit --densest {FIG2_WINDOW}):")
    for line in fig2_window_rows(res):
        print(line)
    if 4.0 in jam["delta"].values and 0.25 in jam["alpha"].values:
        got = {b: float(jam[f"phi_j{b}"].sel(delta=4.0, alpha=0.25)) for b in ("0", "mu")}
        print("delta 4, alpha 0.25 against the paper's quoted values: " + "; ".join(
            f"phi_J^{b} {got[b]:.3f} (paper about {PAPER_DELTA4_ALPHA025[b]:.2f})" for b in ("0", "mu")))


ORDER_HEADER = ("| campaign | N | alpha | phi | stress | seed | status | strain reached | Q6 | "
                "crystal-like share | bonds per particle | layer order y (spacing) | layer order z |")
#: a final configuration with more crystal-like particles than this is flagged (a
#: disordered packing has none to a few per thousand; tests/test_validation_data.py)
CRYSTAL_SHARE_LIMIT = 0.05


def _pure_end_jobs(folder: Path) -> list[Path]:
    """The job files of ``folder`` at its grid's pure ends (alpha 0 or 1, or delta 1), read
    from its results.nc so that the mixtures' files are not opened (~0.1 s each, 148 files);
    every job file where the folder has no results.nc.  A campaign over PSDs has none."""
    jobs = folder / "jobs"
    results = folder / "results.nc"
    if not results.exists():
        return sorted(jobs.glob("*.nc"))
    with xr.open_dataset(results) as res:
        if "alpha" not in res.dims or "delta" not in res.dims:
            return []
        ids = res["job_id"].astype(str)
        pure = (res["alpha"] == 0) | (res["alpha"] == 1) | (res["delta"] == 1)
        chosen = {str(v) for v in ids.where(pure, "").values.ravel() if str(v)}
    return sorted(p for p in (jobs / f"{i}.nc" for i in chosen) if p.exists())


def order_rows() -> list[tuple[str, float]]:
    """Bond-orientational order of the final configuration of every shipped pure-end
    (monodisperse) job (susp_cli.sim.structure): the markdown rows of the table of
    docs/validation.md, each with its crystal-like share."""
    from susp_cli.sim.structure import bond_order

    rows = []
    for folder in sorted(p for p in DATA.iterdir() if (p / "jobs").is_dir()):
        found = []
        for job in _pure_end_jobs(folder):
            with xr.open_dataset(job) as ds:
                if "final_pos" not in ds or "radius" not in ds:
                    continue
                radius = ds["radius"].values
                if radius.max() != radius.min():
                    continue  # a mixture: these measures are for the monodisperse ends
                par = json.loads(ds.attrs["params_json"])
                bo = bond_order(ds["final_pos"].values, radius, float(ds.attrs["box_length"]),
                                float(ds.attrs["final_le_offset"]))
                ly, lz = species_layering(ds, radius > 0)
                line = (f"| {folder.name} | {par['n_particles']} | {par['alpha']:g} | {par['phi']:g} | "
                        f"{par['stress']:g} | {par['seed']} | {ds.attrs['status']} | "
                        f"{float(ds['strain_reached']):.3g} | {bo.q_global:.3f} | {bo.crystal_fraction:.3f} | "
                        f"{bo.bonds_per_particle:.1f} | {ly.order:.3f} ({ly.spacing:.2f}) | {lz.order:.3f} |")
                found.append(((par["alpha"], par["phi"], par["stress"], par["seed"]), line, bo.crystal_fraction))
        rows += [(line, share) for _, line, share in sorted(found)]
    return rows


def species_layering(ds: xr.Dataset, sel: np.ndarray):
    """Layer order (susp_cli.sim.structure.layering) of the final centres ``sel`` of a job
    file along the gradient y and the vorticity z, over spacings down to their radius."""
    from susp_cli.sim.structure import species_layering

    args = (ds["final_pos"].values, ds["radius"].values, sel, float(ds.attrs["box_length"]))
    return species_layering(*args, axis=1), species_layering(*args, axis=2)


def job_measures(ds: xr.Dataset) -> dict:
    """A flowing job's eta_r over the two halves of its steady state
    (susp_cli.sim.observables.steady_halves, as its eta_r_late_over_early) and the
    layering of its large (or only) and small spheres (as its layer_order_*)."""
    from susp_cli.sim.observables import steady_halves

    par = json.loads(ds.attrs["params_json"])
    early, late = steady_halves(ds["ts_strain"].values, ds["ts_eta_r"].values, par["transient_strain"])
    radius = ds["radius"].values
    big = radius == radius.max()
    ly, lz = species_layering(ds, big)
    sy, sz = species_layering(ds, ~big) if radius.max() != radius.min() else (None, None)
    return dict(par=par, early=early, late=late, large_y=ly, large_z=lz, small_y=sy, small_z=sz,
                n_large=int(big.sum()), box=float(ds.attrs["box_length"]) / (2 * radius.max()))


STATIONARITY_HEADER = ("| delta | alpha | phi | stress | seed | eta_r, strain 2-4 | eta_r, strain 4-6 | "
                       "late / early | large: layer order y (spacing) | large: z | small: y | small: z |")
#: large spheres whose final layer order along y is above this are counted as layered
#: (45 random centres give about 0.05; a 4-layer stack in the N = 1000 box 0.4 to 0.9)
LAYERED_LIMIT = 0.3


def stationarity_rows(folder: Path) -> tuple[list[str], list[dict]]:
    """Per flowing job of ``folder``: eta_r over the two halves of its steady state
    (susp_cli.sim.observables.steady_halves, as the job files' eta_r_late_over_early)
    and the layering of each species' final centres (structure.species_layering, as
    their layer_order_*).  Returns the markdown rows and, per job, a dict of its
    point, the two halves and the large spheres' layer order along y."""
    found = []
    for job in sorted((folder / "jobs").glob("*.nc")):
        with xr.open_dataset(job) as ds:
            if ds.attrs.get("status") != "ok" or "final_pos" not in ds or "ts_eta_r" not in ds:
                continue
            m = job_measures(ds)
            par, early, late, ly, lz = m["par"], m["early"], m["late"], m["large_y"], m["large_z"]
            small = f"{m['small_y'].order:.3f} | {m['small_z'].order:.3f}" if m["small_y"] else "- | -"
            line = (f"| {par['delta']:g} | {par['alpha']:g} | {par['phi']:g} | {par['stress']:g} | {par['seed']} | "
                    f"{early:.1f} | {late:.1f} | {late / early:.2f} | {ly.order:.3f} ({ly.spacing:.2f}) | "
                    f"{lz.order:.3f} | {small} |")
            found.append(((par["stress"], par["delta"], par["alpha"], par["phi"], par["seed"]), line,
                          dict(stress=float(par["stress"]), delta=float(par["delta"]), alpha=float(par["alpha"]),
                               phi=float(par["phi"]), early=early, late=late, layer=ly.order)))
    found.sort(key=lambda f: f[0])
    return [line for _, line, _ in found], [v for _, _, v in found]


def stationarity_verdicts(values: list[dict]) -> list[str]:
    """Per exact-limit branch: how the runs' eta_r moved between the halves of their
    steady state and how many ended with layered large spheres; then, per mixture
    line with three or more phi, phi_J fitted (susp_cli.model.fit.fit_branch, the
    realizations' mean per phi, unweighted) through each half alone."""
    from susp_cli.model.fit import fit_branch

    lines = []
    for stress, name in ((0.0, "frictionless (stress 0)"), (math.inf, "frictional (stress inf)")):
        sub = [v for v in values if v["stress"] == stress]
        if not sub:
            continue
        ratios = np.array([v["late"] / v["early"] for v in sub])
        mixtures = [v for v in sub if v["alpha"] not in (0.0, 1.0)]
        layered = sum(v["layer"] > LAYERED_LIMIT for v in mixtures)
        lines.append(f"{name}: {len(sub)} runs, late / early median {np.median(ratios):.2f} "
                     f"(range {ratios.min():.2f} to {ratios.max():.2f}), {int((ratios < 1).sum())} below 1; "
                     f"large spheres layered along y (order > {LAYERED_LIMIT:g}) in {layered} of "
                     f"{len(mixtures)} mixture runs")
    for key in sorted({(v["stress"], v["delta"], v["alpha"]) for v in values}):
        sub = [v for v in values if (v["stress"], v["delta"], v["alpha"]) == key]
        phis = sorted({v["phi"] for v in sub})
        if len(phis) < 3 or key[2] in (0.0, 1.0):
            continue
        fits = []
        for half in ("early", "late"):
            eta = [np.mean([v[half] for v in sub if v["phi"] == p]) for p in phis]
            fits.append(fit_branch(np.array(phis), np.array(eta)).phi_j)
        branch = "phi_J^0" if key[0] == 0 else "phi_J^mu"
        lines.append(f"delta {key[1]:g}, alpha {key[2]:g}, {branch} through strain 2-4 alone {fits[0]:.3f}, "
                     f"through strain 4-6 alone {fits[1]:.3f} ({len(phis)} phi)")
    return lines


def fig2_stationarity() -> None:
    """Do Fig. 2's runs reach a steady state, and do they layer?"""
    folder = DATA / "fig2_jamming"
    print("\n## stationarity and layering of Fig. 2's runs (docs/data/fig2_jamming; final configurations)")
    if not (folder / "jobs").is_dir():
        print("no job files yet")
        return
    rows, values = stationarity_rows(folder)
    print(STATIONARITY_HEADER)
    print("| --- " * STATIONARITY_HEADER.count(" | ") + "| --- |")
    for line in rows:
        print(line)
    for line in stationarity_verdicts(values):
        print(line)


FINITE_SIZE_HEADER = ("| N | box [large diameters] | large spheres | eta_r | eta_r, strain 2-4 | eta_r, strain 4-6 | "
                      "late / early | large: layer order y (spacing) | large: z | small: y |")


def finite_size_rows() -> list[str]:
    """Each job of docs/data/fig2_finite_size (configs/fig2_finite_size.yaml) beside the
    Fig. 2 job of the same point and seed at its N: eta_r, its two halves and the
    layering of both species."""
    def point(ds):
        par = json.loads(ds.attrs["params_json"])
        return (par["delta"], par["alpha"], par["phi"], par["stress"], par["seed"]), par

    base = {}
    for job in sorted((DATA / "fig2_jamming" / "jobs").glob("*.nc")):
        with xr.open_dataset(job) as ds:
            base[point(ds)[0]] = job
    rows = [FINITE_SIZE_HEADER, "| --- " * FINITE_SIZE_HEADER.count(" | ") + "| --- |"]
    for job in sorted((DATA / "fig2_finite_size" / "jobs").glob("*.nc")):
        with xr.open_dataset(job) as ds:
            key = point(ds)[0]
        for path in ([base[key]] if key in base else []) + [job]:
            with xr.open_dataset(path) as ds:
                if ds.attrs.get("status") != "ok":
                    continue
                m = job_measures(ds)
                early, late, ly = m["early"], m["late"], m["large_y"]
                rows.append(f"| {m['par']['n_particles']} | {m['box']:.2f} | {m['n_large']} | "
                            f"{float(ds['eta_r']):.1f} +- {float(ds['eta_r_sem']):.1f} | {early:.1f} | {late:.1f} | "
                            f"{late / early:.2f} | {ly.order:.3f} ({ly.spacing:.2f}) | {m['large_z'].order:.3f} | "
                            f"{m['small_y'].order:.3f} |")
    return rows


def print_section(title: str, needs: Path, spec: str, make_lines) -> None:
    """One section of the output: its title, then ``make_lines()``, or how to run
    ``configs/<spec>.yaml`` where ``needs`` is not there yet."""
    print(f"\n## {title}")
    if not needs.exists():
        print(f"not run yet: susp run configs/{spec}.yaml --output docs/data/{spec}")
        return
    for line in make_lines():
        print(line)


def fig2_finite_size() -> None:
    """Fig. 2's frictionless point delta 4, alpha 0.25, phi 0.69 at N = 1000 and 2000."""
    print_section("finite size (docs/data/fig2_finite_size beside docs/data/fig2_jamming)",
                  DATA / "fig2_finite_size" / "jobs", "fig2_finite_size", finite_size_rows)


#: the frictionless jamming point of the 50:50 a / 1.4 a mixture in the field's simulations
QUASIMONO_LITERATURE = (0.64, 0.66)


def quasimono_lines() -> list[str]:
    """configs/fig2_quasimono.yaml (the 50:50 a / 1.4 a mixture, frictionless limit)
    beside Fig. 2's pooled monodisperse frictionless fit: per job its two halves and
    layering (as the stationarity table), its crystal-like share, then phi_J^0 of both
    through all flowing phi and through the 3 densest (``susp fit``, ``--densest 3``)."""
    from susp_cli.model.fit import fit_branch, fit_jamming, pooled_monodisperse, realization_mean
    from susp_cli.sim.structure import bond_order

    folder = DATA / "fig2_quasimono"
    rows, _ = stationarity_rows(folder)
    lines = [STATIONARITY_HEADER, "| --- " * STATIONARITY_HEADER.count(" | ") + "| --- |"] + rows
    shares = []
    for job in sorted((folder / "jobs").glob("*.nc")):
        with xr.open_dataset(job) as ds:
            if "final_pos" not in ds:
                continue
            par = json.loads(ds.attrs["params_json"])
            bo = bond_order(ds["final_pos"].values, ds["radius"].values, float(ds.attrs["box_length"]),
                            float(ds.attrs["final_le_offset"]))
            shares.append((par["phi"], f"{par['phi']:g}: {bo.crystal_fraction:.3f}"))
    lines.append("crystal-like share of the final configurations, per phi: " + ", ".join(c for _, c in sorted(shares)))
    fig2 = DATA / "fig2_jamming" / "results.nc"
    for name, path, delta, alpha in (("50:50 a / 1.4 a", folder / "results.nc", 1.4, 0.5),
                                     ("monodisperse (alpha 0 and 1 pooled)", fig2, 2.0, 0.0),
                                     ("Fig. 2, delta 4, alpha 0.25", fig2, 4.0, 0.25)):
        res = xr.open_dataset(path).load()
        cells = []
        for densest in (None, FIG2_WINDOW):
            bf = fit_jamming(res, source="results.nc", densest=densest)[1][("0", delta, alpha)]
            cells.append(f"{bf.phi_j:.3f} +- {bf.err:.3f} ({bf.npoints} phi)" if densest is None
                         else f"the {densest} densest {bf.phi_j:.3f} +- {bf.err:.3f}")
        # the local phi_J of each pair of neighbouring phi, from the means `susp fit` fits
        # (the pure ends pooled): it falls as the pair nears jamming where eta_r^-1/2
        # bends, which a fit through points far from jamming does not see
        eta = (pooled_monodisperse(res, 0.0)[0] if alpha in (0.0, 1.0)
               else realization_mean(res)[0].sel(stress=0.0, delta=delta, alpha=alpha).values)
        phi = res["phi"].values[np.isfinite(eta)]
        eta = eta[np.isfinite(eta)]
        pairs = [f"{phi[i]:g}-{phi[i + 1]:g} {fit_branch(phi[i:i + 2], eta[i:i + 2]).phi_j:.3f}"
                 for i in range(len(phi) - 1)]
        lines.append(f"phi_J^0, {name}: " + "; ".join(cells) + f"; eta_r up to {eta.max():.0f}; "
                     "through each pair of neighbouring phi: " + ", ".join(pairs))
    lo, hi = QUASIMONO_LITERATURE
    lines.append(f"the field's value for the 50:50 a / 1.4 a mixture: {lo:g} to {hi:g}")
    return lines


def fig2_quasimono() -> None:
    """Is the pure frictionless value the engine's or the layering monodisperse spheres'?"""
    print_section("the 50:50 a / 1.4 a mixture, frictionless (docs/data/fig2_quasimono beside docs/data/fig2_jamming)",
                  DATA / "fig2_quasimono" / "results.nc", "fig2_quasimono", quasimono_lines)


def pure_end_order() -> None:
    """Did the monodisperse runs stay disordered?  Q6 and the crystal-like share of each
    pure-end job's final configuration."""
    print("\n## order of the pure ends (final configurations; susp_cli.sim.structure)")
    print(ORDER_HEADER)
    print("| --- " * ORDER_HEADER.count(" | ") + "| --- |")
    for line, _ in order_rows():
        print(line)


if __name__ == "__main__":
    main()
