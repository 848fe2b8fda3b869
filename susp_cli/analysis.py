"""Read-side analyses of results datasets.

:func:`realization_stats` is the one definition of a state point's value and
error bar over realizations: ``susp show``, ``susp plot`` and ``susp fit`` all
use it, so that they print, draw and fit the same numbers for the same
results.nc.  :func:`thickening_onset` reads the onset stress off a flow curve
(docs/validation_numbers.py and its tests).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from susp_cli.schema import NOT_IN_GRID


def thickening_onset(stress, eta_r) -> float:
    """Onset stress of shear thickening [the unit of ``stress``, sigma0].

    The stress at which log eta_r crosses halfway between its values at the
    lowest and the highest stress of the curve (the two Newtonian branches),
    by linear interpolation in (log stress, log eta_r), first crossing from
    below.  NaN unless both end stresses flowed (finite eta_r), at least three
    stresses are finite, and the curve thickens (eta_r higher at the top).
    """
    stress = np.asarray(stress, dtype=float)
    eta = np.asarray(eta_r, dtype=float)
    order = np.argsort(stress)
    stress, eta = stress[order], eta[order]
    ok = np.isfinite(eta) & (eta > 0)
    if ok.sum() < 3 or not (ok[0] and ok[-1]) or eta[-1] <= eta[0]:
        return math.nan
    s, e = np.log10(stress[ok]), np.log10(eta[ok])
    mid = 0.5 * (e[0] + e[-1])
    for k in range(len(s) - 1):
        if e[k] < mid <= e[k + 1]:
            return float(10.0 ** (s[k] + (mid - e[k]) * (s[k + 1] - s[k]) / (e[k + 1] - e[k])))
    return math.nan  # pragma: no cover - a rising curve always crosses its midpoint


def realization_mean_error(values, own_sem):
    """Mean over ``realization`` and its error bar [units of ``values``].

    ``values`` and ``own_sem`` (each run's own standard error, or None) are
    xarray DataArrays with a ``realization`` dimension, NaN where a run is not
    used.  Returns ``(mean, err, n)``: ``err`` is the larger of the spread's
    standard error (n >= 2) and the runs' own errors pooled,
    sqrt(sum sem^2)/n (for one run: its own error).  Two or three
    realizations give a spread with one or two degrees of freedom, which can
    be near zero by chance; the pooled errors keep it honest.
    """
    n = values.notnull().sum("realization")
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = values.mean("realization", skipna=True).where(n > 0)
        spread = (values.std("realization", ddof=1, skipna=True) / np.sqrt(n)).where(n > 1)
        if own_sem is None:
            pooled = xr.full_like(mean, np.nan)
        else:
            own = own_sem.where(values.notnull())
            pooled = np.sqrt((own ** 2).sum("realization", min_count=1)) / n.where(n > 0)
    return mean, np.fmax(spread, pooled), n


def job_status(ds: xr.Dataset) -> xr.DataArray:
    """The ``status`` of each job (ok / jammed / failed / missing); a dataset
    without one gets it from eta_r: inf jammed, finite ok, NaN missing."""
    if "status" in ds:
        return ds["status"].astype(str)
    eta = ds["eta_r"]
    return xr.where(np.isinf(eta), "jammed", xr.where(np.isfinite(eta), "ok", "missing"))


def realization_stats(ds: xr.Dataset, var: str = "eta_r", over: str | None = None) -> xr.Dataset:
    """Value and error bar of ``var`` at each state point, over its realizations.

    ``ds``: a results dataset or a selection of one, with a ``realization``
    dimension.  ``over``: the ratio ``var / over`` is taken realization by
    realization (e.g. the contact share ``eta_r_contact_LS / eta_r``).

    The rules, shared by ``susp show``, ``susp plot`` and ``susp fit``:

    * a realization is *jammed* when its status is ``jammed`` or its eta_r is
      inf (a job that failed or is missing is not); a state point is jammed
      when any of its realizations jammed, and then has no mean (eta_r = inf);
    * a realization *flowed* when its status is ``ok``, it did not jam and
      ``var`` is finite; only those are averaged (``n`` of them); failed and
      missing jobs are left out and counted;
    * ``sem`` is the larger of the spread's standard error std/sqrt(n)
      (ddof 1, n >= 2) and the jobs' own block-averaging errors
      (``<var>_sem``) pooled, sqrt(sum sem_r^2)/n; one realization gives its
      own error; no ``<var>_sem`` and n = 1 gives NaN.  For a ratio, each
      job's own error is the ratio times the two relative errors in
      quadrature (an unknown one counts as 0).

    Returns a Dataset over the other dimensions of ``ds``: ``mean``, ``sem``
    [units of ``var``, or 1 for a ratio], ``n`` (flowing realizations),
    ``n_jammed``, ``n_failed``, ``n_missing``, ``n_total`` (realizations of
    the point that are jobs: a point outside a spec's list of grids has none) and ``jammed`` (bool).
    """
    status = job_status(ds)
    jammed_r = status == "jammed"
    if "eta_r" in ds:
        jammed_r = jammed_r | (np.isinf(ds["eta_r"]) & ~status.isin(["failed", "missing"]))
    values = ds[var] if over is None else ds[var] / ds[over]
    flowed = (status == "ok") & ~jammed_r & np.isfinite(values)

    def own(name: str) -> xr.DataArray | None:
        return ds.get(f"{name}_sem")  # the job's own block-averaging error, where the file has it

    per_run = own(var)
    if over is not None:
        s_over = own(over)
        if per_run is not None or s_over is not None:
            with np.errstate(invalid="ignore", divide="ignore"):
                rel_var = (per_run / ds[var]).fillna(0.0) if per_run is not None else 0.0 * ds[var]
                rel_over = (s_over / ds[over]).fillna(0.0) if s_over is not None else 0.0 * ds[over]
                per_run = np.abs(values) * np.sqrt(rel_var ** 2 + rel_over ** 2)
    mean, sem, n = realization_mean_error(values.where(flowed), per_run)
    jammed = jammed_r.any("realization")
    return xr.Dataset({
        "mean": mean.where(~jammed),
        "sem": sem.where(~jammed & (n > 0)),
        "n": n,
        "n_jammed": jammed_r.sum("realization"),
        "n_failed": (status == "failed").sum("realization"),
        "n_missing": (status == "missing").sum("realization"),
        "n_total": (status != NOT_IN_GRID).sum("realization"),
        "jammed": jammed,
    })
