"""Small analyses of measured flow curves (used by docs/validation_numbers.py and its tests)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr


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
