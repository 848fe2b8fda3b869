"""What happens to eta_r when particles of the other species are added.

Start from a monodisperse suspension at solids fraction ``phi_init`` (large
particles for ``fines``, small ones for ``coarse``) and add particles of the
other species; ``alpha`` (small fraction of the solids) then moves from 0
upward (fines) or from 1 downward (coarse).  The path says what else is held
fixed:

``fixed-liquid`` (default, the paper's Fig. 3)
    dry particles are added to the same volume of liquid, so both alpha and
    phi grow: ``phi = phi_init/(phi_init + (1-alpha)(1-phi_init))`` (fines),
    ``phi = phi_init/(phi_init + alpha(1-phi_init))`` (coarse).
``replace-liquid``
    the total volume is fixed: each volume of added particles takes the place
    of the same volume of liquid (which is removed), so phi grows faster:
    ``phi = phi_init/(1-alpha)`` (fines), ``phi = phi_init/alpha`` (coarse).
    Compositions it cannot reach (phi would exceed 1) have ``phi = NaN`` and
    count as jammed.
``constant-phi``
    total and solids volume fixed: the added particles replace an equal
    volume of the initial species, so ``phi = phi_init`` at every alpha (the
    constant-phi cuts of the paper's Fig. 1d).

Outputs are xarray Datasets whose variables carry ``units`` and ``long_name``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from susp_cli import __version__
from susp_cli.model.wyart_cates import WyartCates

if TYPE_CHECKING:
    import xarray as xr  # imported where a dataset is built: the CLI checks its options without it

SCENARIOS = ("fines", "coarse")
PATHS = ("fixed-liquid", "replace-liquid", "constant-phi")

STRESS_UNIT = "sigma0 = F0/(6 pi a_S^2)"

PATH_MEANING = {
    "fixed-liquid": "dry particles added to a fixed volume of liquid (phi grows)",
    "replace-liquid": "total volume fixed: added particles replace an equal volume of liquid (phi grows faster)",
    "constant-phi": "total and solids volume fixed: added particles replace the initial species (phi = phi_init)",
}


def addition_phi(scenario: str, path: str, phi_init, alpha) -> np.ndarray:
    """Solids fraction [1] along an addition path at small fraction ``alpha`` [1].

    NaN where the path cannot reach ``alpha`` (``replace-liquid`` past phi = 1).
    """
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {SCENARIOS}")
    if path not in PATHS:
        raise ValueError(f"path must be one of {PATHS}")
    p0 = np.asarray(phi_init, dtype=float)
    a = np.asarray(alpha, dtype=float)
    # fraction of the solids that is the added species
    added = a if scenario == "fines" else 1.0 - a
    with np.errstate(divide="ignore", invalid="ignore"):
        if path == "fixed-liquid":
            phi = p0 / (p0 + (1.0 - added) * (1.0 - p0))
        elif path == "replace-liquid":
            phi = p0 / (1.0 - added)
            phi = np.where(phi > 1.0, np.nan, phi)
        else:
            phi = np.broadcast_to(p0, np.broadcast_shapes(p0.shape, a.shape)).astype(float)
    return phi


def _attrs(model: WyartCates, extra: dict) -> dict:
    from susp_cli.schema import MODEL_REFERENCES, cf_header

    attrs = cf_header("susp predict: bidisperse Wyart-Cates model",
                      "susp predict: the bidisperse Wyart-Cates model over a packing model (attribute packing_model)",
                      references=MODEL_REFERENCES)
    attrs.update({
        "model": ("eta_r = (1 - phi/phi_m)^-2, phi_m = f phi_J^mu + (1-f) phi_J^0, "
                  "f = exp(-sigma0_eff/stress), sigma0_eff/sigma0 = 1/(alpha + (1-alpha) delta)^2"),
        "packing_model": model.describe(),
        "stress_unit": STRESS_UNIT + " (critical-load units of LF_DEM; the paper writes F0/a_S^2)",
        "susp_version": __version__,
    })
    attrs.update(extra)
    return attrs


def _state_vars(state, dims) -> dict:
    return {
        "phi_m": (dims, state.phi_m, {"units": "1", "long_name": "stress-dependent jamming point phi_m"}),
        "phi_j0": (dims, state.phi_j0, {"units": "1", "long_name": "frictionless jamming point phi_J^0"}),
        "phi_jmu": (dims, state.phi_jmu, {"units": "1", "long_name": "frictional jamming point phi_J^mu"}),
        "f": (dims, state.f, {"units": "1", "long_name": "fraction of frictional contacts exp(-sigma0_eff/stress)"}),
        "sigma0_eff": (dims, state.sigma0_eff, {"units": STRESS_UNIT,
                                                "long_name": "onset stress of friction of the mixture"}),
        "eta_r": (dims, state.eta_r, {"units": "1 (eta/eta0)",
                                      "long_name": "relative viscosity (1 - phi/phi_m)^-2; inf when jammed"}),
        "jammed": (dims, state.jammed.astype(np.int8),
                   {"units": "1", "long_name": "1 where phi >= phi_m (jammed, eta_r = inf), else 0"}),
    }


def predict_addition(model: WyartCates, scenario: str, delta: float, phi_init: Sequence[float],
                     stress: Sequence[float], n_alpha: int = 201, path: str = "fixed-liquid") -> xr.Dataset:
    """eta_r along an addition path, over ``(phi_init, stress, alpha)``.

    ``delta`` [1]; ``phi_init`` [1] the solids fraction of the initial
    monodisperse suspension; ``stress`` [sigma0] (0 and inf allowed);
    ``alpha`` runs over ``n_alpha`` points of [0, 1] (stored ascending; a
    coarse path is read from alpha = 1 downward).
    """
    alpha = np.linspace(0.0, 1.0, int(n_alpha))
    p0 = np.asarray(phi_init, dtype=float)
    s = np.asarray(stress, dtype=float)
    phi = addition_phi(scenario, path, p0[:, None, None], alpha[None, None, :])
    phi = np.broadcast_to(phi, (len(p0), len(s), len(alpha)))
    state = model.evaluate(delta, alpha[None, None, :], phi, s[None, :, None])
    eta = state.eta_r
    jammed = state.jammed
    unreachable = np.isnan(phi)
    # A composition the path cannot reach lies beyond phi = 1 > phi_m: jammed.
    eta = np.where(unreachable, np.inf, eta)
    jammed = jammed | unreachable
    state = state._replace(eta_r=eta, jammed=jammed)
    dims = ("phi_init", "stress", "alpha")
    import xarray as xr

    data = _state_vars(state, dims)
    data["phi"] = (dims, phi.copy(), {"units": "1", "long_name": "total solids volume fraction along the path "
                                                                "(NaN: unreachable, phi would exceed 1)"})
    ds = xr.Dataset(data, coords={
        "phi_init": ("phi_init", p0, {"units": "1", "long_name": "solids fraction of the initial monodisperse suspension"}),
        "stress": ("stress", s, {"units": STRESS_UNIT, "long_name": "imposed shear stress sigma/sigma0"}),
        "alpha": ("alpha", alpha, {"units": "1", "long_name": "volume fraction of the solids that is small particles"}),
    })
    ds = ds[["phi", "phi_m", "eta_r", "jammed", "phi_j0", "phi_jmu", "f", "sigma0_eff"]]
    added = "small particles (fines) to large ones" if scenario == "fines" else "large particles (coarse) to small ones"
    ds.attrs.update(_attrs(model, {
        "scenario": scenario,
        "scenario_meaning": f"adding {added}, starting from a monodisperse suspension at phi_init",
        "path": path,
        "path_meaning": PATH_MEANING[path],
        "delta": float(delta),
    }))
    return ds


def predict_flow_curve(model: WyartCates, delta: float, alpha: Sequence[float], phi: Sequence[float],
                       stress: Sequence[float]) -> xr.Dataset:
    """eta_r against stress over ``(alpha, phi, stress)``; ``stress`` [sigma0] sorted ascending."""
    a = np.asarray(alpha, dtype=float)
    p = np.asarray(phi, dtype=float)
    s = np.asarray(stress, dtype=float)
    state = model.evaluate(delta, a[:, None, None], p[None, :, None], s[None, None, :])
    dims = ("alpha", "phi", "stress")
    import xarray as xr

    ds = xr.Dataset(_state_vars(state, dims), coords={
        "alpha": ("alpha", a, {"units": "1", "long_name": "volume fraction of the solids that is small particles"}),
        "phi": ("phi", p, {"units": "1", "long_name": "total solids volume fraction"}),
        "stress": ("stress", s, {"units": STRESS_UNIT, "long_name": "imposed shear stress sigma/sigma0"}),
    })
    ds = ds[["eta_r", "jammed", "phi_m", "f", "sigma0_eff", "phi_j0", "phi_jmu"]]
    ds.attrs.update(_attrs(model, {"scenario": "flow-curve", "delta": float(delta)}))
    return ds


# eta_r values within this relative distance of the lowest count as the lowest (round-off, not physics)
MIN_TIE_RTOL = 1e-9


def path_summary(ds: xr.Dataset) -> list[dict]:
    """Per (phi_init, stress) of an addition dataset: the start, the flowing minimum, the flowing range.

    Keys: ``phi_init``, ``stress``, ``eta_start`` (eta_r of the initial
    suspension, inf if it is jammed), ``eta_min``, ``alpha_min``, ``phi_min``
    (the lowest eta_r on the path), ``reduction`` (eta_start/eta_min: above 1
    when adding particles first lowers eta_r; inf when they unjam a jammed
    start), ``alpha_flow`` (lowest and highest alpha where it flows; NaN if
    nowhere).
    """
    scenario = ds.attrs.get("scenario", "fines")
    alpha = ds["alpha"].values
    start = 0 if scenario == "fines" else len(alpha) - 1
    rows = []
    for p0 in ds["phi_init"].values:
        for s in ds["stress"].values:
            eta = ds["eta_r"].sel(phi_init=p0, stress=s).values
            phi = ds["phi"].sel(phi_init=p0, stress=s).values
            flows = np.isfinite(eta)
            row = {"phi_init": float(p0), "stress": float(s), "eta_start": float(eta[start])}
            if flows.any():
                # the first point along the path (from its start) at the lowest eta_r: on a flat
                # stretch, such as any path at delta 1, round-off (1e-14) must not pick a minimum
                low = np.nanmin(np.where(flows, eta, np.nan))
                at_min = np.flatnonzero(flows & (eta <= low * (1 + MIN_TIE_RTOL)))
                k = int(at_min[0] if start == 0 else at_min[-1])
                with np.errstate(divide="ignore", invalid="ignore"):
                    row.update(eta_min=float(eta[k]), alpha_min=float(alpha[k]), phi_min=float(phi[k]),
                               reduction=float(eta[start] / eta[k]),
                               alpha_flow=(float(alpha[flows].min()), float(alpha[flows].max())))
            else:
                row.update(eta_min=np.inf, alpha_min=np.nan, phi_min=np.nan, reduction=np.nan,
                           alpha_flow=(np.nan, np.nan))
            rows.append(row)
    return rows
