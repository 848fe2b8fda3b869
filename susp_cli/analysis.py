"""Small analyses of measured flow curves (used by docs/validation_numbers.py and its tests)."""

from __future__ import annotations

import math

import numpy as np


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
