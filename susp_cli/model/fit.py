"""Jamming points phi_J^0 and phi_J^mu fitted to simulation results.

For each (delta, alpha) of a results dataset (``schema.empty_results``), or
each psd of a campaign over size distributions (``schema.empty_psd_results``;
the layout from ``schema.composition_dims``):

1. take eta_r(phi) on the low-stress branch (default: the lowest stress in
   the data; the frictionless limit) and on the high-stress branch (default:
   the highest stress; the frictional limit);
2. average over realizations (:func:`susp_cli.analysis.realization_stats`,
   the statistic of ``susp show`` and ``susp plot``).  A phi where any
   realization jammed (eta_r = inf or status "jammed") has an infinite mean:
   it is a jammed point.  Failed and missing points (NaN) are left out;
3. fit ``eta_r = (1 - phi/phi_J)^-2`` by weighted least squares of the line
   ``eta_r^-1/2 = a + b phi`` through the flowing points (or only the K
   densest of them: ``susp fit --densest K``); phi_J = -a/b is
   where the line reaches zero, its standard error follows from the
   covariance of (a, b).  Weights are 1/var(eta_r^-1/2), propagated from the
   standard error of the realization mean (the larger of the spread between
   realizations and the reported ``eta_r_sem``); with three or more points
   the covariance is multiplied by the reduced chi-square where it exceeds 1
   (points off the line beyond their errors: the law bends far from jamming,
   and one run's blocking error understates the spread between packings),
   and the reduced chi-square is written beside the fit.  Where any point has
   no uncertainty the fit is unweighted and its covariance scaled by the
   residuals (which needs three or more points);
4. jammed points bound phi_J from above: a fitted phi_J above the smallest
   jammed phi is clipped to it and flagged;
5. on an exact-limit branch (stress 0 or inf) the pure ends, alpha 0 and 1,
   are one suspension at every delta: their runs are pooled into one fit,
   written at each delta's alpha 0 and 1 (:func:`pooled_monodisperse`), so a
   campaign needs to run them at one delta only.

Fewer than two flowing points (or a line that does not fall with phi) give
NaN and a reason for that (delta, alpha); only a dataset where nothing at
all can be fitted is an error.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr

from susp_cli import __version__
from susp_cli.analysis import job_status, realization_stats
from susp_cli.errors import InputError
from susp_cli.schema import NOT_IN_GRID, check_results, composition_dims, jamming_for
from susp_cli.sim.params import limit_of


# the note of a fit whose points lie off the line beyond chance (its error is scaled by the
# misfit); readers that state the misfit themselves (phi_j*_chi2_red) recognise it by this
MISFIT_NOTE = "points off the line beyond their errors"


@dataclass(frozen=True)
class BranchFit:
    """phi_J of one branch at one (delta, alpha)."""

    phi_j: float            # fitted jamming point [1] (NaN if it could not be fitted)
    err: float              # its standard error [1]
    npoints: int            # flowing phi values used
    jammed_bound: float     # smallest jammed phi [1] (inf if none)
    note: str               # "ok", or why it is NaN / flagged
    chi2_red: float = math.nan  # reduced chi-square of the weighted fit [1] (NaN: unweighted, or two points)


def wls_line(x, y, sigma=None) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares line ``y = a + b x``: returns ``([a, b], cov)``.

    ``sigma`` [units of y]: absolute standard errors of y (cov unscaled);
    ``None``: unweighted, cov scaled by the residual variance (needs 3+ points;
    NaN cov with 2).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    w = np.ones_like(x) if sigma is None else 1.0 / np.asarray(sigma, dtype=float) ** 2
    A = np.stack([np.ones_like(x), x], axis=1)
    normal = A.T @ (w[:, None] * A)
    cov = np.linalg.inv(normal)
    coef = cov @ (A.T @ (w * y))
    if sigma is None:
        dof = len(x) - 2
        if dof > 0:
            resid = y - A @ coef
            cov = cov * float(resid @ resid) / dof
        else:
            cov = np.full((2, 2), np.nan)
    return coef, cov


def fit_points(phi, eta_mean, densest: int | None = None) -> np.ndarray:
    """Mask of the points a branch fit uses: the flowing ones (finite eta_r > 0),
    or only the ``densest`` of them with the largest phi."""
    phi = np.asarray(phi, dtype=float)
    eta = np.asarray(eta_mean, dtype=float)
    flowing = np.isfinite(eta) & (eta > 0) & np.isfinite(phi)
    if densest is not None and flowing.sum() > densest:
        flowing &= phi >= np.sort(phi[flowing])[-densest]
    return flowing


def fit_branch(phi, eta_mean, eta_sem=None, densest: int | None = None) -> BranchFit:
    """Fit ``eta_r = (1 - phi/phi_J)^-2`` to one branch.

    ``phi`` [1]; ``eta_mean`` [1] realization means (inf: jammed, NaN: no
    data); ``eta_sem`` [1] their standard errors (NaN or None: unknown);
    ``densest``: fit only the ``densest`` flowing points of largest phi (None:
    all of them).  The law holds near jamming; far from it eta_r^-1/2 bends,
    so comparing the two says how much phi_J depends on the fit's window.
    """
    phi = np.asarray(phi, dtype=float)
    eta = np.asarray(eta_mean, dtype=float)
    sem = np.full_like(eta, np.nan) if eta_sem is None else np.asarray(eta_sem, dtype=float)
    jammed = np.isposinf(eta)
    jammed_bound = float(phi[jammed].min()) if jammed.any() else math.inf
    flowing = fit_points(phi, eta, densest)
    n = int(flowing.sum())
    if n < 2:
        return BranchFit(math.nan, math.nan, n, jammed_bound,
                         f"fewer than two flowing points ({n})")
    x = phi[flowing]
    y = eta[flowing] ** -0.5
    s = sem[flowing]
    if np.all(np.isfinite(s) & (s > 0)):
        # var(eta^-1/2) = (d eta^-1/2 / d eta)^2 var(eta) = (eta^-3/2 / 2)^2 var(eta)
        sigma_y = 0.5 * eta[flowing] ** -1.5 * s
    else:
        sigma_y = None
    (a, b), cov = wls_line(x, y, sigma_y)
    chi2_red = math.nan
    if sigma_y is not None and n > 2:
        # points off the line beyond their errors (the law bends far from jamming, or the
        # errors understate the spread): the covariance is scaled by the misfit, never shrunk
        # (Birge ratio; scipy's curve_fit with absolute_sigma=False scales it either way)
        chi2_red = float(np.sum(((y - a - b * x) / sigma_y) ** 2)) / (n - 2)
        cov = cov * max(1.0, chi2_red)
    if not b < 0:
        return BranchFit(math.nan, math.nan, n, jammed_bound, "eta_r does not increase with phi", chi2_red)
    phi_j = -a / b
    # delta method for phi_J = -a/b
    grad = np.array([-1.0 / b, a / b**2])
    var = float(grad @ cov @ grad)
    err = math.sqrt(var) if var >= 0 else math.nan
    notes = []
    if phi_j > jammed_bound:
        if phi_j - jammed_bound > 1e-9:  # beyond round-off: the data disagree with the bound
            notes.append(f"fit {phi_j:.4f} above the smallest jammed phi; clipped to it")
        phi_j = jammed_bound
    if phi_j <= x.max():
        notes.append(f"phi_J below the largest flowing phi {x.max():g}")
    if chi2_red > 1.0:
        from scipy.stats import chi2

        p = float(chi2.sf(chi2_red * (n - 2), n - 2))
        if p < 1e-3:  # the misfit is beyond chance: say so, since the line is then not the law
            notes.append(f"{MISFIT_NOTE} (chi2/dof {chi2_red:.3g}, p {p:.1g}): "
                         f"error scaled by {math.sqrt(chi2_red):.3g}, compare --densest 3")
    return BranchFit(float(phi_j), err, n, jammed_bound, "; ".join(notes) or "ok", chi2_red)


def realization_mean(ds: xr.Dataset) -> tuple[xr.DataArray, xr.DataArray]:
    """Mean eta_r over realizations and its standard error, as fitted.

    :func:`susp_cli.analysis.realization_stats` (the statistic ``susp show``
    prints and ``susp plot`` draws), with a jammed point's mean set to inf:
    a point where any realization jammed bounds phi_J.
    """
    st = realization_stats(ds, "eta_r")
    return xr.where(st["jammed"], np.inf, st["mean"]), st["sem"]


def pooled_monodisperse(ds: xr.Dataset, stress: float) -> tuple[np.ndarray, np.ndarray, int] | None:
    """eta_r(phi) of the monodisperse suspension at an exact limit, pooled over
    every delta and both pure ends.

    At stress 0 and inf eta_r has no stress scale left, and a suspension of one
    size has no length scale either: alpha = 0 (all large) and alpha = 1 (all
    small) are the same suspension at every delta.  Their realizations are
    pooled into one sample per phi (the statistic of
    :func:`susp_cli.analysis.realization_stats`), so a campaign runs the pure
    ends once, not once per delta.  Runs of one realization with the same N
    are copies of one packing (one seed) and count once
    (:func:`_distinct_packings`).  Returns ``(mean, sem, n_runs)`` over the
    dataset's phi (mean inf where any pooled run jammed), or None where the
    branch is a finite stress or the dataset has no pure end.
    """
    if limit_of(stress) is None or "alpha" not in ds.dims or "delta" not in ds.dims:
        return None
    ends = [a for a in ds["alpha"].values if float(a) in (0.0, 1.0)]
    if not ends:
        return None
    names = [v for v in ("eta_r", "eta_r_sem", "status") if v in ds]
    sub = ds[names].sel(alpha=ends).sel(stress=[stress])
    n = ds["n_particles"].sel(alpha=ends).sel(stress=[stress]) if "n_particles" in ds else None
    pool = _distinct_packings(sub, n)
    st = realization_stats(pool, "eta_r")
    mean = xr.where(st["jammed"], np.inf, st["mean"]).isel(stress=0).transpose("phi").values
    sem = st["sem"].isel(stress=0).transpose("phi").values
    return mean, sem, int(st["n_total"].max())


def _distinct_packings(sub: xr.Dataset, n_particles: xr.DataArray | None) -> xr.Dataset:
    """The pure-end runs of ``sub`` (over delta, alpha, phi, stress, realization) as one
    sample per distinct initial packing, along ``realization``.

    A campaign's realization r has the same seed at every (delta, alpha), so at an
    exact limit its pure ends at every delta and at alpha 0 and 1 with the same N
    start from one packing scaled, and run the same trajectory (to round-off, and
    then chaos: eta_r within 0.1 % at delta 2, N = 1000, phi 0.535 and 0.57).
    Pooled as separate realizations they would shrink the error bar by the square
    root of the number of copies.  Per (phi, realization, N) the copies become one
    sample: jammed if any copy jammed, else the mean of the flowing copies (eta_r and
    its own error); N unknown (an older file) counts as one N."""
    eta = sub["eta_r"].values
    sem = sub["eta_r_sem"].values if "eta_r_sem" in sub else np.full(eta.shape, np.nan)
    status = job_status(sub).values
    nd, na, nphi, ns, nr = eta.shape
    npart = (np.nan_to_num(n_particles.values, nan=-1.0) if n_particles is not None
             else np.zeros(eta.shape))  # -1: not recorded
    samples: dict[tuple[int, int], list[tuple[float, float, str]]] = {}
    for ip, js, r in itertools.product(range(nphi), range(ns), range(nr)):
        groups: dict[float, list[tuple[float, float, str]]] = {}
        unknown = []  # jobs not run yet (or failed) record no N
        for i, j in itertools.product(range(nd), range(na)):
            st = status[i, j, ip, js, r]
            if st in (NOT_IN_GRID, ""):  # no job here
                continue
            run = (float(eta[i, j, ip, js, r]), float(sem[i, j, ip, js, r]), st)
            n = float(npart[i, j, ip, js, r])
            (groups.setdefault(n, []) if n >= 0 else unknown).append(run)
        if unknown:  # a copy of the one known packing, else one more sample
            (next(iter(groups.values())) if len(groups) == 1 else groups.setdefault(-1.0, [])).extend(unknown)
        for copies in groups.values():
            jammed = any(c[2] == "jammed" or np.isposinf(c[0]) for c in copies)
            ok = [c for c in copies if c[2] == "ok" and np.isfinite(c[0])]
            if jammed:
                one = (np.inf, np.nan, "jammed")
            elif ok:
                one = (float(np.mean([c[0] for c in ok])), float(np.mean([c[1] for c in ok])), "ok")
            else:  # not run yet, or failed
                one = (np.nan, np.nan, "failed" if any(c[2] == "failed" for c in copies) else "missing")
            samples.setdefault((ip, js), []).append(one)
    width = max([len(v) for v in samples.values()] + [1])
    out_eta = np.full((nphi, ns, width), np.nan)
    out_sem = np.full((nphi, ns, width), np.nan)
    out_status = np.full((nphi, ns, width), NOT_IN_GRID, dtype=object)
    for (ip, js), vals in samples.items():
        for k, (e, se, st) in enumerate(vals):
            out_eta[ip, js, k], out_sem[ip, js, k], out_status[ip, js, k] = e, se, st
    dims = ("phi", "stress", "realization")
    coords = {"phi": sub["phi"].values, "stress": sub["stress"].values}
    return xr.Dataset({"eta_r": (dims, out_eta), "eta_r_sem": (dims, out_sem),
                       "status": (dims, out_status.astype(str))}, coords=coords)


def _pick_stress(stresses: np.ndarray, value: float | None, option: str, lowest: bool) -> float:
    """The stress coordinate of a branch: the lowest/highest one by default, else the one equal to ``value``."""
    if value is None:
        return float(stresses.min() if lowest else stresses.max())
    for s in stresses:
        if s == value or math.isclose(float(s), float(value), rel_tol=1e-9, abs_tol=1e-12):
            return float(s)
    have = ", ".join(f"{s:g}" for s in stresses)
    raise InputError(f"{option} = {value:g}: not a stress in the results file (has {have})")


# the frictionless branch of a fit should have (almost) no frictional contacts
LOW_BRANCH_MAX_FRICTIONAL = 0.05


def branch_kind(stress: float, limit: str) -> str:
    """What a fit branch stands for, as written to jamming.nc."""
    if limit_of(stress) is not None:
        return f"exact {limit} limit (stress {stress:g})"
    return f"finite stress {stress:g} standing in for the {limit} limit"


def fit_jamming(ds: xr.Dataset, low_stress: float | None = None, high_stress: float | None = None,
                source: str = "results file", densest: int | None = None) -> tuple[xr.Dataset, dict]:
    """phi_J^0 and phi_J^mu per (delta, alpha) of a results dataset.

    Returns the jamming dataset (``schema.empty_jamming`` plus
    ``phi_j0_note``, ``phi_jmu_note`` and the jammed bounds) and a dict of
    per-(delta, alpha) :class:`BranchFit` under keys ``("0"|"mu", delta, alpha)`` (``("0"|"mu", psd)``
    for a campaign over PSDs, whose jamming dataset is over psd).
    ``low_stress``/``high_stress`` [sigma0]: branches to use (default the
    lowest/highest stress in the data: the exact limits 0 and inf when the
    file has them; the attributes ``low_branch``/``high_branch`` say which).
    ``densest``: fit each branch through its ``densest`` flowing phi of
    largest phi only (:func:`fit_branch`; None: all flowing points; the
    attribute ``fit_points`` says which).
    """
    if densest is not None and densest < 2:
        raise ValueError(f"densest = {densest}: must be an integer >= 2 (a line needs two points)")
    check_results(ds, source=source)
    stresses = np.asarray(ds["stress"].values, dtype=float)
    if len(stresses) == 0:
        raise InputError(f"{source}: has no stress values")
    s_lo = _pick_stress(stresses, low_stress, "--low-stress", lowest=True)
    s_hi = _pick_stress(stresses, high_stress, "--high-stress", lowest=False)
    if s_lo > s_hi:  # swapped: the frictionless branch is never above the frictional one (one stress may be both)
        given, value = ("--low-stress", low_stress) if low_stress is not None else ("--high-stress", high_stress)
        raise InputError(f"{given} = {value:g}: the frictionless branch (--low-stress, here {s_lo:g}) must not be "
                         f"at a higher stress than the frictional one (--high-stress, here {s_hi:g}); {source} "
                         f"has stresses {', '.join(f'{v:g}' for v in stresses)}")
    # an exact limit stands for its own branch only: stress 0 is not a frictional
    # branch, nor stress inf a frictionless one (a file of one such stress fits one branch)
    missing = {}
    for option, given, s, branch, other in (("--high-stress", high_stress, s_hi, "mu", 0.0),
                                            ("--low-stress", low_stress, s_lo, "0", math.inf)):
        if s == other:
            if given is not None:
                kind = "frictionless" if branch == "mu" else "frictional"
                raise InputError(f"{option} = {given:g}: stress {s:g} is the exact {kind} limit, not a "
                                 f"{'frictional' if branch == 'mu' else 'frictionless'} branch; {source} has "
                                 f"stresses {', '.join(f'{v:g}' for v in stresses)}")
            missing[branch] = (f"not fitted: {source} has no stress "
                               f"{'above 0' if branch == 'mu' else 'below inf'}")
    mean, sem = realization_mean(ds)
    comp = composition_dims(ds)
    out = jamming_for(ds, attrs={
        "results_file": str(source),  # (CF "source" says how the data were made)
        "method": (f"per ({', '.join(comp)}): realization mean of eta_r on a stress branch, weighted least-squares line "
                   "eta_r^-1/2 = a + b phi through the flowing points, phi_J = -a/b, error from the fit covariance; "
                   "jammed points bound phi_J from above (fits above the bound are clipped and flagged)"),
        "low_stress": s_lo,
        "high_stress": s_hi,
        "low_branch": missing.get("0") or branch_kind(s_lo, "frictionless"),
        "high_branch": missing.get("mu") or branch_kind(s_hi, "frictional"),
        "stress_unit": "sigma0 = F0/(6 pi a_S^2)",
        "fit_points": "all flowing phi" if densest is None else f"the {densest} densest flowing phi",
        "susp_version": __version__,
    })
    shape = tuple(out.sizes[c] for c in comp)
    # how frictional each branch really is: the low-stress branch stands for
    # stress -> 0 only if few contacts are frictional there (at alpha -> 0 the
    # large spheres feel delta^2 times the stress in their own units)
    fric = None
    if "frictional_fraction" in ds:
        fric = realization_stats(ds, "frictional_fraction")["mean"]
    notes = {b: np.full(shape, "", dtype=object) for b in ("0", "mu")}
    fric_used = {b: np.full(shape, np.nan) for b in ("0", "mu")}
    bounds = {b: np.full(shape, np.nan) for b in ("0", "mu")}
    fits: dict = {}
    phi = np.asarray(ds["phi"].values, dtype=float)
    for branch, s in (("0", s_lo), ("mu", s_hi)):
        key = f"phi_j{branch}"
        absent = missing.get(branch)  # no stress for this branch: every cell NaN, with the reason
        m = mean.sel(stress=s).transpose(*comp, "phi").values
        e = sem.sel(stress=s).transpose(*comp, "phi").values
        fv_all = fric.sel(stress=s).transpose(*comp, "phi").values if fric is not None and not absent else None
        pure = pooled_monodisperse(ds, s) if comp == ("delta", "alpha") and not absent else None
        if pure is not None:
            out.attrs[f"{key}_monodisperse"] = (
                f"alpha 0 and 1 at every delta: one fit to their runs pooled (up to {pure[2]} per phi), the "
                f"same suspension at stress {s:g}, where a single size sets no length scale")
        alpha_index = comp.index("alpha") if "alpha" in comp else None
        for ij in np.ndindex(*shape):
            is_pure = pure is not None and float(out["alpha"].values[ij[alpha_index]]) in (0.0, 1.0)
            bf = (BranchFit(math.nan, math.nan, 0, math.nan, absent) if absent
                  else fit_branch(phi, pure[0], pure[1], densest) if is_pure
                  else fit_branch(phi, m[ij], e[ij], densest))
            where = tuple(out[c].values[k] for c, k in zip(comp, ij))
            fits[(branch, *(v if isinstance(v, str) else float(v) for v in where))] = bf
            out[key].values[ij] = bf.phi_j
            out[key + "_err"].values[ij] = bf.err
            out[key + "_npoints"].values[ij] = bf.npoints
            out[key + "_chi2_red"].values[ij] = bf.chi2_red
            out[key + "_stress"].values[ij] = math.nan if absent else s
            notes[branch][ij] = bf.note
            bounds[branch][ij] = bf.jammed_bound
            if fv_all is not None:
                fv = fv_all[ij]
                used = fit_points(phi, m[ij], densest) & np.isfinite(fv)
                if used.any():
                    fric_used[branch][ij] = float(np.mean(fv[used]))
                if branch == "0" and np.isfinite(bf.phi_j) and fric_used[branch][ij] > LOW_BRANCH_MAX_FRICTIONAL:
                    notes[branch][ij] = (
                        ("" if bf.note == "ok" else bf.note + "; ") +
                        f"{100 * fric_used[branch][ij]:.0f} % of contacts frictional at stress {s:g}: "
                        "not the frictionless limit, phi_J^0 biased low (use a lower --low-stress)")
    for branch, label in (("0", "phi_j0"), ("mu", "phi_jmu")):
        out[label + "_note"] = (comp, notes[branch].astype(str),
                                {"units": "1", "long_name": f"fit status of {label}: ok, or why it is NaN or flagged"})
        out[label + "_frictional_fraction"] = (
            comp, fric_used[branch],
            {"units": "1", "long_name": f"mean frictional fraction of contacts over the flowing points of the {label} fit"})
        out[label + "_bound"] = (comp, bounds[branch],
                                 {"units": "1", "long_name": f"smallest jammed phi on the {label} branch "
                                                             "(upper bound on it; inf if none jammed)"})
    if not (np.isfinite(out["phi_j0"].values).any() or np.isfinite(out["phi_jmu"].values).any()):
        reasons = sorted({bf.note for bf in fits.values()})
        raise InputError(f"{source}: nothing to fit: no ({', '.join(comp)}) has two flowing points on either "
                         f"stress branch ({'; '.join(reasons)})")
    return out, fits


YS = Callable[[float, np.ndarray], tuple[np.ndarray, np.ndarray]]


def yu_standish_from_endpoints(jam: xr.Dataset, constants: str = "1991",
                               fallback: tuple[float | None, float | None] = (None, None)) -> YS:
    """Yu-Standish curves whose pure-species values are the fitted ones.

    For each delta and branch, phi_L is the fitted jamming point at alpha = 0
    and phi_S the one at alpha = 1 (either alone stands for both: the
    monodisperse jamming point does not depend on size).  Returns
    ``ys(delta, alpha) -> (phi_j0, phi_jmu)``.  A branch with neither endpoint
    fitted (a campaign of mixtures only) uses ``fallback`` = (phi_J^0, phi_J^mu)
    of monodisperse spheres, e.g. ``susp fit``'s defaults (0.64, 0.58), or is
    NaN where that is None.
    """
    from susp_cli.model.packing import YuStandish

    def endpoint(var: str, delta: float, a: float) -> float:
        if var not in jam or not np.isclose(jam["alpha"].values, a).any():
            return np.nan
        idx = int(np.argmin(np.abs(jam["alpha"].values - a)))
        return float(jam[var].sel(delta=delta).isel(alpha=idx))

    def ys(delta: float, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = []
        for var, default in zip(("phi_j0", "phi_jmu"), fallback):
            phi_l, phi_s = endpoint(var, delta, 0.0), endpoint(var, delta, 1.0)
            if not np.isfinite(phi_l):
                phi_l = phi_s
            if not np.isfinite(phi_s):
                phi_s = phi_l
            if not np.isfinite(phi_l) and default is not None:
                phi_l = phi_s = float(default)
            if np.isfinite(phi_l) and 0 < phi_l < 1 and 0 < phi_s < 1:
                out.append(YuStandish(phi_l, phi_s, constants).phi_j(delta, alpha))
            else:
                out.append(np.full(np.shape(alpha), np.nan))
        return out[0], out[1]

    return ys


def add_yu_standish(jam: xr.Dataset, constants: str = "1991",
                    fallback: tuple[float | None, float | None] = (None, None)) -> xr.Dataset:
    """``jam`` with ``phi_j0_yu_standish`` and ``phi_jmu_yu_standish`` [1] over
    (delta, alpha): Yu-Standish from the fitted pure ends of each branch
    (:func:`yu_standish_from_endpoints`, the curves of the jamming figure), the
    reference the paper holds the fits against.  Returns ``jam`` unchanged for a
    campaign over PSDs (no alpha to draw the model along)."""
    if "alpha" not in jam.dims or "delta" not in jam.dims:
        return jam
    ys = yu_standish_from_endpoints(jam, constants, fallback=fallback)
    alpha = np.asarray(jam["alpha"].values, dtype=float)
    deltas = np.asarray(jam["delta"].values, dtype=float)
    vals = {"phi_j0": np.full((deltas.size, alpha.size), np.nan), "phi_jmu": np.full((deltas.size, alpha.size), np.nan)}
    for i, d in enumerate(deltas):
        v0, vmu = ys(float(d), alpha)
        vals["phi_j0"][i], vals["phi_jmu"][i] = v0, vmu
    out = jam.copy()
    for var, v in vals.items():
        out[f"{var}_yu_standish"] = (("delta", "alpha"), v, {
            "units": "1",
            "long_name": f"Yu-Standish ({constants}) {var} from the fitted pure ends of the branch (alpha 0 and 1; "
                         f"{fallback[0 if var == 'phi_j0' else 1]} where neither is fitted)"})
    return out


def yu_standish_deviation(jam: xr.Dataset) -> dict[tuple[float, str], tuple[float, int]]:
    """Mean |phi_J - Yu-Standish| [1] over the fitted mixtures (0 < alpha < 1) per
    (delta, branch "0" | "mu"), with the number of mixtures: how close the
    model is on each branch (the paper: closer in the frictionless limit)."""
    out = {}
    if "phi_j0_yu_standish" not in jam:
        return out
    mix = jam.sel(alpha=[a for a in jam["alpha"].values if 0.0 < float(a) < 1.0])
    for d in mix["delta"].values:
        for branch, var in (("0", "phi_j0"), ("mu", "phi_jmu")):
            dev = np.abs(mix[var].sel(delta=d).values - mix[f"{var}_yu_standish"].sel(delta=d).values)
            dev = dev[np.isfinite(dev)]
            out[(float(d), branch)] = (float(dev.mean()) if dev.size else math.nan, int(dev.size))
    return out
