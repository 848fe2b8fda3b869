"""The datasets every layer agrees on: one module, one source of truth.

* the **results** dataset of a campaign (``results.nc``), dimensions
  ``(delta, alpha, phi, stress, realization)``; written by the sweep runner
  (``susp run``) and read by ``susp fit``, ``susp show`` and ``susp plot``;
* the **job summary**: the steady-state scalars one simulation job produces
  (the same names, without the grid dimensions);
* the **jamming** dataset (``jamming.nc``) over ``(delta, alpha)``, written by
  ``susp fit`` and read by ``susp predict --packing fitted``.

Units: stresses in sigma0 = F0/(6 pi a_S^2), rates in F0/(6 pi eta0 a_S^2),
lengths in a_S, viscosities relative to the solvent (eta0).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

DIMS = ("delta", "alpha", "phi", "stress", "realization")

COORD_ATTRS = {
    "delta": {"units": "1", "long_name": "size ratio a_L/a_S"},
    "alpha": {"units": "1", "long_name": "volume fraction of the solids that is small particles (requested)"},
    "phi": {"units": "1", "long_name": "total solids volume fraction"},
    "stress": {"units": "sigma0 = F0/(6 pi a_S^2)",
               "long_name": "imposed shear stress sigma/sigma0; 0 = frictionless limit, inf = frictional limit"},
    "realization": {"units": "1", "long_name": "index of the independent initial configuration"},
}

STATUS_VALUES = ("ok", "jammed", "failed", "missing")

# Steady-state summary of one job: name -> (units, long_name).  The sweep
# runner copies exactly these into the results grid; the engine produces them.
SUMMARY_VARS: dict[str, tuple[str, str]] = {
    "eta_r": ("1 (eta/eta0)", "relative viscosity sigma/(eta0 shear_rate), steady-state mean; inf if jammed"),
    "eta_r_sem": ("1 (eta/eta0)", "standard error of eta_r from block averaging"),
    "eta_r_std": ("1 (eta/eta0)", "standard deviation of the instantaneous eta_r in steady state"),
    "shear_rate": ("F0/(6 pi eta0 a_S^2)", "steady-state mean shear rate"),
    "eta_r_solvent": ("1 (eta/eta0)", "solvent contribution to eta_r (= 1)"),
    "eta_r_hydro": ("1 (eta/eta0)", "lubrication (hydrodynamic stresslet) contribution to eta_r, all velocities"),
    "eta_r_contact": ("1 (eta/eta0)", "contact-force contribution to eta_r (-(1/V) sum r F), all pairs"),
    "eta_r_contact_LL": ("1 (eta/eta0)", "contact contribution to eta_r from large-large pairs"),
    "eta_r_contact_LS": ("1 (eta/eta0)", "contact contribution to eta_r from large-small pairs"),
    "eta_r_contact_SS": ("1 (eta/eta0)", "contact contribution to eta_r from small-small pairs"),
    "eta_r_hydro_LL": ("1 (eta/eta0)", "lubrication contribution to eta_r from large-large pairs"),
    "eta_r_hydro_LS": ("1 (eta/eta0)", "lubrication contribution to eta_r from large-small pairs"),
    "eta_r_hydro_SS": ("1 (eta/eta0)", "lubrication contribution to eta_r from small-small pairs"),
    "eta_r_contact_driven": ("1 (eta/eta0)", "contact stress plus the lubrication stresslets of the contact-driven "
                                             "velocities U_C (R U_C = F_C): the stress the contact forces cause. Not "
                                             "LF_DEM's contact viscosity, which books the dashpot of touching pairs "
                                             "from the full velocities instead"),
    "frictional_fraction": ("1", "fraction of contacts that are frictional (F_n >= F0), steady-state mean"),
    "contacts_per_particle": ("1", "mean number of contacts per particle"),
    "N1": ("sigma0", "first normal stress difference sigma_xx - sigma_yy, steady-state mean"),
    "N2": ("sigma0", "second normal stress difference sigma_yy - sigma_zz, steady-state mean"),
    "pressure": ("sigma0", "particle pressure -(1/3) tr(sigma_particles), steady-state mean"),
    "max_overlap": ("a_bar = (a_i+a_j)/2", "largest overlap |h|/a_bar over the run"),
    "mean_max_overlap": ("a_bar = (a_i+a_j)/2", "time-mean of the per-step largest overlap |h|/a_bar"),
    "eta_r_hydro_sem": ("1 (eta/eta0)", "standard error of eta_r_hydro (block averaging)"),
    "eta_r_contact_sem": ("1 (eta/eta0)", "standard error of eta_r_contact (block averaging)"),
    "eta_r_contact_LL_sem": ("1 (eta/eta0)", "standard error of eta_r_contact_LL (block averaging)"),
    "eta_r_contact_LS_sem": ("1 (eta/eta0)", "standard error of eta_r_contact_LS (block averaging)"),
    "eta_r_contact_SS_sem": ("1 (eta/eta0)", "standard error of eta_r_contact_SS (block averaging)"),
    "N1_sem": ("sigma0", "standard error of N1 (block averaging)"),
    "N2_sem": ("sigma0", "standard error of N2 (block averaging)"),
    "pressure_sem": ("sigma0", "standard error of the particle pressure (block averaging)"),
    "kn": ("F0/a_S^2", "normal contact stiffness used (force = kn * a_bar * overlap); at stress 0 and inf, "
                       "where there is no F0, the force unit is 6 pi a_S^2 sigma instead"),
    "stress_over_kn": ("1", "imposed shear stress over the normal stiffness, sigma/k_n: the force scale of the "
                            "run (the only one at stress 0 and inf; overlaps grow with it)"),
    "alpha_realized": ("1", "realised small-particle volume fraction of the solids"),
    "phi_realized": ("1", "realised solids volume fraction"),
    "strain_reached": ("1", "total strain reached"),
    "n_steps": ("1", "number of time steps"),
    "wall_time": ("s", "wall-clock time of the job"),
}

RESULT_VARS = tuple(SUMMARY_VARS)
# Variables renamed since job files were first written: old name -> new name.
# Readers of job and results files apply it (``upgrade_names``).
RENAMED_VARS = {"eta_r_contact_lfdem": "eta_r_contact_driven"}


def upgrade_names(ds: xr.Dataset) -> xr.Dataset:
    """A dataset written before a rename, with today's names (also the ``ts_`` series)."""
    names = {}
    for old, new in RENAMED_VARS.items():
        for prefix in ("", "ts_"):
            if prefix + old in ds.variables and prefix + new not in ds.variables:
                names[prefix + old] = prefix + new
        if old + "_sem" in ds.variables and new + "_sem" not in ds.variables:
            names[old + "_sem"] = new + "_sem"
    return ds.rename(names) if names else ds
# What `susp fit` needs from a results file.
FIT_REQUIRED = ("eta_r",)


def results_coords(delta: Sequence[float], alpha: Sequence[float], phi: Sequence[float],
                   stress: Sequence[float], realizations: int | Sequence[int]) -> dict[str, np.ndarray]:
    """Sorted coordinate arrays of the results grid."""
    if isinstance(realizations, (int, np.integer)):
        real = np.arange(int(realizations))
    else:
        real = np.asarray(sorted(realizations), dtype=int)
    return {
        "delta": np.asarray(sorted(set(map(float, delta))), dtype=float),
        "alpha": np.asarray(sorted(set(map(float, alpha))), dtype=float),
        "phi": np.asarray(sorted(set(map(float, phi))), dtype=float),
        "stress": np.asarray(sorted(set(map(float, stress))), dtype=float),
        "realization": real,
    }


def empty_results(delta, alpha, phi, stress, realizations, attrs: dict | None = None) -> xr.Dataset:
    """A results dataset of the schema, every point ``missing`` and NaN.

    ``realizations`` is a count (0..n-1) or a list of indices.
    """
    coords = results_coords(delta, alpha, phi, stress, realizations)
    shape = tuple(len(coords[d]) for d in DIMS)
    data_vars = {}
    for name, (units, long_name) in SUMMARY_VARS.items():
        data_vars[name] = (DIMS, np.full(shape, np.nan), {"units": units, "long_name": long_name})
    data_vars["status"] = (DIMS, np.full(shape, "missing", dtype=object),
                           {"units": "1", "long_name": "job status: " + " / ".join(STATUS_VALUES)})
    data_vars["job_id"] = (DIMS, np.full(shape, "", dtype=object),
                           {"units": "1", "long_name": "stable id of the job (hash of its resolved parameters)"})
    ds = xr.Dataset(data_vars, coords=coords)
    for d in DIMS:
        ds[d].attrs.update(COORD_ATTRS[d])
    ds.attrs.update({
        "title": "susp results: steady-state rheology of bidisperse suspensions",
        "stress_unit": "sigma0 = F0/(6 pi a_S^2) (critical-load units of LF_DEM; the paper writes F0/a_S^2)",
        "length_unit": "a_S (small-particle radius)",
        "schema": "susp-results-1",
    })
    if attrs:
        ds.attrs.update(attrs)
    return ds


def check_results(ds: xr.Dataset, source: str = "results file", required: Sequence[str] = FIT_REQUIRED) -> None:
    """Raise InputError naming what a results dataset lacks."""
    from susp_cli.errors import InputError

    missing_dims = [d for d in DIMS if d not in ds.dims]
    missing_vars = [v for v in required if v not in ds.data_vars]
    if missing_dims or missing_vars:
        parts = []
        if missing_dims:
            parts.append("dimensions " + ", ".join(missing_dims))
        if missing_vars:
            parts.append("variables " + ", ".join(missing_vars))
        raise InputError(f"{source}: lacks {' and '.join(parts)} (needs dims {', '.join(DIMS)} "
                         f"and variables {', '.join(required)})")


JAMMING_VARS: dict[str, tuple[str, str]] = {
    "phi_j0": ("1", "frictionless jamming point phi_J^0 (low-stress branch)"),
    "phi_j0_err": ("1", "standard error of phi_j0"),
    "phi_j0_npoints": ("1", "number of flowing state points used in the phi_j0 fit"),
    "phi_j0_stress": ("sigma0", "stress of the branch used for phi_j0"),
    "phi_jmu": ("1", "frictional jamming point phi_J^mu (high-stress branch)"),
    "phi_jmu_err": ("1", "standard error of phi_jmu"),
    "phi_jmu_npoints": ("1", "number of flowing state points used in the phi_jmu fit"),
    "phi_jmu_stress": ("sigma0", "stress of the branch used for phi_jmu"),
}


def empty_jamming(delta: Sequence[float], alpha: Sequence[float], attrs: dict | None = None) -> xr.Dataset:
    """A jamming dataset over (delta, alpha), every value NaN."""
    coords = {"delta": np.asarray(sorted(set(map(float, delta)))),
              "alpha": np.asarray(sorted(set(map(float, alpha))))}
    shape = (len(coords["delta"]), len(coords["alpha"]))
    ds = xr.Dataset({name: (("delta", "alpha"), np.full(shape, np.nan), {"units": u, "long_name": ln})
                     for name, (u, ln) in JAMMING_VARS.items()}, coords=coords)
    for d in ("delta", "alpha"):
        ds[d].attrs.update(COORD_ATTRS[d])
    ds.attrs.update({"title": "susp jamming points fitted with eta_r = (1 - phi/phi_J)^-2",
                     "schema": "susp-jamming-1"})
    if attrs:
        ds.attrs.update(attrs)
    return ds
