"""The datasets every layer agrees on: one module, one source of truth.

* the **results** dataset of a campaign (``results.nc``), dimensions
  ``(delta, alpha, phi, stress, realization)``, or ``(psd, phi, stress,
  realization)`` for a campaign over particle size distributions (a string
  coordinate ``psd``, each PSD's equivalent bidisperse delta, alpha and its
  moments as variables over psd: :data:`PSD_VARS`); written by the sweep
  runner (``susp run``) and read by ``susp fit``, ``susp show`` and ``susp
  plot``, which learn the layout from :func:`results_dims`;
* the **job summary**: the steady-state scalars one simulation job produces
  (the same names, without the grid dimensions);
* the **jamming** dataset (``jamming.nc``) over ``(delta, alpha)`` (or ``psd``),
  written by ``susp fit`` and read by ``susp predict --packing fitted``.

Units: stresses in sigma0 = F0/(6 pi a_S^2), rates in F0/(6 pi eta0 a_S^2),
lengths in a_S, viscosities relative to the solvent (eta0).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

from susp_cli.sim.observables import summary_vars

DIMS = ("delta", "alpha", "phi", "stress", "realization")
# a campaign over particle size distributions: one named PSD in place of (delta, alpha)
PSD_DIMS = ("psd", "phi", "stress", "realization")


def composition_dims(ds: xr.Dataset) -> tuple[str, ...]:
    """The dimensions that say what the suspension is made of: ``("psd",)`` in a
    results (or jamming) dataset of a campaign over PSDs, else ``("delta", "alpha")``.

    The one place that knows the two layouts: every reader of results files asks here."""
    return ("psd",) if "psd" in ds.dims else ("delta", "alpha")


def results_dims(ds: xr.Dataset) -> tuple[str, ...]:
    """The dimensions of a results dataset: :data:`PSD_DIMS` or :data:`DIMS`."""
    return PSD_DIMS if "psd" in ds.dims else DIMS

# ----------------------------------------------------------------------------- CF conventions
# Files are written in the CF-1.8 conventions (susp_cli.io.netcdf applies the
# rules below to every dataset it writes; tests/test_cf.py runs a CF checker).

CONVENTIONS = "CF-1.8"
PAPER = ("A. Singh, C. Ness, A. K. Sharma, J. J. de Pablo and H. M. Jaeger, "
         "Rheology of bidisperse non-Brownian suspensions")
SIMULATION_REFERENCES = (f"{PAPER}; the simulation method: R. Seto, R. Mari, J. F. Morris and M. M. Denn, "
                         "Phys. Rev. Lett. 111, 218301 (2013) and R. Mari, R. Seto, J. F. Morris and M. M. Denn, "
                         "J. Rheol. 58, 1693 (2014)")
MODEL_REFERENCES = f"{PAPER}; the model: M. Wyart and M. E. Cates, Phys. Rev. Lett. 112, 098302 (2014)"

# The code's units are not SI: every quantity is a number in a reference unit
# of the system (sigma0, eta0, a_S, ...).  CF wants a UDUNITS string in
# ``units``, so such a variable has ``units = "1"`` (the numbers are ratios)
# and names its reference unit in ``unit_definition``.  Keys: the spelling the
# tables below use; values: the unit_definition stored.
UNIT_DEFINITIONS: dict[str, str] = {
    "sigma0": "sigma0 = F0/(6 pi a_S^2)",
    "eta/eta0": "eta/eta0",
    "F0/(6 pi eta0 a_S^2)": "F0/(6 pi eta0 a_S^2)",
    "6 pi eta0 a_S^2/F0": "6 pi eta0 a_S^2/F0",
    "a_S": "a_S (small-particle radius)",
    "a_S^2": "a_S^2 (a_S: small-particle radius)",
    "a_S^3": "a_S^3 (a_S: small-particle radius)",
    "a_bar = (a_i+a_j)/2": "a_bar = (a_i+a_j)/2",
    "F0/a_S^2": "F0/a_S^2",
    # a run at stress 0 or inf has no F0: its force unit is 6 pi a_S^2 sigma (see at_limit_units)
    "sigma": "sigma (the imposed shear stress: a run at stress 0 or inf has no F0)",
    "sigma/eta0": "sigma/eta0 (a run at stress 0 or inf has no F0)",
    "eta0/sigma": "eta0/sigma (a run at stress 0 or inf has no F0)",
    "6 pi sigma": "6 pi sigma (F0/a_S^2 with the force unit 6 pi a_S^2 sigma of a run at stress 0 or inf)",
}
# The units of a run at stress 0 or inf, where the engine's force unit is 6 pi a_S^2 sigma
# (no F0): each unit built on F0 -> the same unit built on the imposed stress sigma.
AT_LIMIT_UNITS = {"sigma0": "sigma", "F0/(6 pi eta0 a_S^2)": "sigma/eta0", "6 pi eta0 a_S^2/F0": "eta0/sigma",
                  "F0/a_S^2": "6 pi sigma"}


def at_limit_units(units: str) -> str:
    """The unit that ``units`` (a key of UNIT_DEFINITIONS) becomes in a run at stress 0 or inf."""
    return AT_LIMIT_UNITS.get(units, units)


# unit strings of files written before the CF conventions -> the spelling above
LEGACY_UNITS = {
    "1 (eta/eta0)": "eta/eta0",
    "sigma0 = F0/(6 pi a_S^2)": "sigma0",
    "6 pi eta0 a_S^2 / F0": "6 pi eta0 a_S^2/F0",
}


def cf_units(units: str) -> dict[str, str]:
    """The CF attributes of a unit: ``{"units": "1", "unit_definition": ...}`` for the code's own units."""
    units = LEGACY_UNITS.get(units, units)
    if units in UNIT_DEFINITIONS:
        return {"units": "1", "unit_definition": UNIT_DEFINITIONS[units]}
    return {"units": units}


def var_attrs(units: str, long_name: str) -> dict[str, str]:
    """``units`` (CF form, see :func:`cf_units`) and ``long_name`` of a variable."""
    return {**cf_units(units), "long_name": long_name}


def cf_attrs(attrs: dict) -> dict:
    """A variable's attributes with its units in CF form (a copy; a set unit_definition is kept)."""
    out = dict(attrs)
    units = out.get("units")
    if isinstance(units, str) and "unit_definition" not in out:
        out.pop("units")
        out = {**cf_units(units), **out}
    return out


def display_units(attrs: dict) -> str:
    """The unit to show a person: the unit_definition where there is one, else ``units``."""
    return str(attrs.get("unit_definition") or attrs.get("units", ""))


def cf_header(title: str, source: str, references: str = SIMULATION_REFERENCES) -> dict:
    """The CF global attributes of a new dataset but ``history`` (which says what was done: :func:`add_history`)."""
    from susp_cli.provenance import code_version, institution

    return {"Conventions": CONVENTIONS, "title": title, "institution": institution(),
            "source": f"{source}; susp {code_version()}", "references": references}


def cf_global_attrs(attrs: dict, references: str = SIMULATION_REFERENCES) -> dict:
    """``attrs`` with the CF global attributes: Conventions set, defaults for what is missing."""
    from susp_cli.provenance import code_version, history_line, institution

    out = dict(attrs)
    out["Conventions"] = CONVENTIONS
    out.setdefault("title", "susp dataset")
    out.setdefault("institution", institution())
    out.setdefault("source", f"susp {code_version()}")
    out.setdefault("history", history_line("written"))
    out.setdefault("references", references)
    order = ("Conventions", "title", "institution", "source", "history", "references")
    return {**{k: out[k] for k in order}, **{k: v for k, v in out.items() if k not in order}}


def add_history(attrs: dict, action: str) -> None:
    """Prepend a line to the ``history`` attribute (newest first, as NCO does)."""
    from susp_cli.provenance import history_line

    old = str(attrs.get("history", "")).strip()
    attrs["history"] = history_line(action) + ("\n" + old if old else "")


COORD_ATTRS = {
    "delta": var_attrs("1", "size ratio a_L/a_S"),
    "alpha": var_attrs("1", "volume fraction of the solids that is small particles (requested)"),
    "phi": var_attrs("1", "total solids volume fraction"),
    "stress": var_attrs("sigma0", "imposed shear stress sigma/sigma0; 0 = frictionless limit, "
                                  "inf = frictional limit"),
    "realization": var_attrs("1", "index of the independent initial configuration"),
}

COORD_ATTRS["psd"] = {"long_name": "name of the particle size distribution (system.psd[i].name of the spec)"}

# Variables over ``psd`` of a campaign over PSDs: name -> (units, long_name).
# The moments are the PSD's own (of its classes), in a_S: the small radius of
# its equivalent bidisperse mixture; the jobs' realised ones are radius_moment_k.
PSD_VARS: dict[str, tuple[str, str]] = {
    "delta": ("1", "size ratio a_L/a_S of the PSD's equivalent bidisperse mixture (matched number moments M0..M3)"),
    "alpha": ("1", "volume fraction of the solids that is small particles in the PSD's equivalent bidisperse "
                   "mixture"),
    **{f"psd_radius_moment_{k}": ("a_S" if k == 1 else f"a_S^{k}", f"number moment M{k} = sum n_i a_i^{k} of the "
                                  "PSD's radius, in units of a_S") for k in (1, 2, 3)},
    "psd_volume_mean_radius": ("a_S", "volume-weighted mean radius sum x_i a_i of the PSD (D[4,3]/2)"),
    "psd_a_s": ("(length unit)", "a_S, the small radius of the PSD's equivalent bidisperse mixture: the unit of "
                                 "length of the campaign's jobs"),
}

STATUS_VALUES = ("ok", "jammed", "failed", "missing")
# the status of a point of results.nc that no job is: a spec with a list of grids
# spans the union of their values, and not every combination of them is run
NOT_IN_GRID = "not_in_grid"

# Steady-state summary of one job: name -> (units, long_name), built from the
# engine's table of observables (susp_cli.sim.observables: edit there).  The
# sweep runner copies exactly these into the results grid; the engine produces them.
SUMMARY_VARS: dict[str, tuple[str, str]] = summary_vars()

# Summary variables in a unit built on F0: a results grid holds them in that unit,
# so at stress 0 and inf (no F0) they are NaN there, and the stresses among them
# are also given per imposed stress, a unit every stress shares (RATIO_VARS).
F0_UNIT_VARS = tuple(name for name, (units, _) in SUMMARY_VARS.items() if units in AT_LIMIT_UNITS)
RATIO_OF = {f"{name.removesuffix('_sem')}_over_stress{'_sem' if name.endswith('_sem') else ''}": name
            for name, (units, _) in SUMMARY_VARS.items() if units == "sigma0"}
RATIO_VARS: dict[str, tuple[str, str]] = {
    ratio: ("1", (f"{SUMMARY_VARS[of][1]}, over the imposed shear stress sigma" if not of.endswith("_sem") else
                  f"standard error of {ratio.removesuffix('_sem')} (block averaging)")
            + " (the same unit at every stress, 0 and inf included)")
    for ratio, of in RATIO_OF.items()}


def limit_nan_note(long_name: str, name: str) -> str:
    """A results grid's long_name of an F0-unit variable: NaN at the two limits."""
    ratio = f"; {name.removesuffix('_sem')}_over_stress holds it per imposed stress" \
        if f"{name.removesuffix('_sem')}_over_stress" in RATIO_VARS else ""
    return f"{long_name}; NaN at stress 0 and inf, where there is no F0{ratio}"


# The string variables of a results grid besides the summary: name -> long_name.
RESULT_STRINGS = {
    "status": "job status: " + " / ".join(STATUS_VALUES) + f"; {NOT_IN_GRID}: no job (a point outside the spec's grids)",
    "job_id": "stable id of the job (hash of its resolved parameters)",
    "code_version": "version of susp that ran the job (with its git commit, '-dirty' if modified; "
                    "empty where there is no job file)",
}

RESULT_VARS = tuple(SUMMARY_VARS)
# Variables renamed since job files were first written: old name -> new name.
# Readers of job and results files apply it (``upgrade_dataset``).
RENAMED_VARS = {"eta_r_contact_lfdem": "eta_r_contact_driven"}


def upgrade_dataset(ds: xr.Dataset) -> xr.Dataset:
    """A job or results dataset written by an older susp, as today's would be:
    today's names (also the ``ts_`` series), and a jammed run's shear_rate 0
    (before 2026-12-23 it was the mean of the run's last five samples, which at
    an early jam is the start-up's flow, beside eta_r = inf)."""
    names = {}
    for old, new in RENAMED_VARS.items():
        for prefix in ("", "ts_"):
            if prefix + old in ds.variables and prefix + new not in ds.variables:
                names[prefix + old] = prefix + new
        if old + "_sem" in ds.variables and new + "_sem" not in ds.variables:
            names[old + "_sem"] = new + "_sem"
    ds = ds.rename(names) if names else ds
    if str(ds.attrs.get("limit", "none")) != "none":
        # a job at stress 0 or inf written before its units said so: the values are per sigma
        relabel = {UNIT_DEFINITIONS[f0]: UNIT_DEFINITIONS[lim] for f0, lim in AT_LIMIT_UNITS.items()}
        ds = ds.copy()  # the variables' attributes of the caller's dataset stay as read
        for name in ds.variables:
            old = ds[name].attrs.get("unit_definition")
            if old in relabel:
                ds[name].attrs["unit_definition"] = relabel[old]
    if "shear_rate" in ds.data_vars:
        rate = ds["shear_rate"]
        if rate.ndim == 0:  # one job's file
            status = ds["status"].values.item() if "status" in ds.variables else ds.attrs.get("status")
            if str(status) == "jammed":
                ds = ds.assign(shear_rate=xr.DataArray(0.0, attrs=rate.attrs))
        elif "status" in ds.data_vars:  # a results grid
            jammed = ds["status"].astype(str) == "jammed"
            if bool(jammed.any()):
                zero = 0.0
                if "stress" in ds.coords:  # at stress 0 and inf the grid's rate (an F0 unit) is NaN (F0_UNIT_VARS)
                    from susp_cli.sim.params import limit_of

                    stress = ds["stress"]
                    zero = stress.copy(data=[np.nan if limit_of(float(v)) else 0.0 for v in stress.values])
                ds = ds.assign(shear_rate=rate.where(~jammed, zero).assign_attrs(rate.attrs))
    return ds
# What `susp fit` needs from a results file.
FIT_REQUIRED = ("eta_r",)


def results_coords(delta: Sequence[float], alpha: Sequence[float], phi: Sequence[float],
                   stress: Sequence[float], realizations: int | Sequence[int]) -> dict[str, np.ndarray]:
    """Sorted coordinate arrays of the results grid."""
    if isinstance(realizations, (int, np.integer)):
        real = np.arange(int(realizations), dtype=np.int32)
    else:
        real = np.asarray(sorted(realizations), dtype=np.int32)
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
    for name, (units, long_name) in {**SUMMARY_VARS, **RATIO_VARS}.items():
        if name in F0_UNIT_VARS:
            long_name = limit_nan_note(long_name, name)
        data_vars[name] = (DIMS, np.full(shape, np.nan), var_attrs(units, long_name))
    for name, long_name in RESULT_STRINGS.items():
        fill = "missing" if name == "status" else ""
        data_vars[name] = (DIMS, np.full(shape, fill, dtype=object), {"long_name": long_name})
    ds = xr.Dataset(data_vars, coords=coords)
    for d in DIMS:
        ds[d].attrs.update(COORD_ATTRS[d])
    ds.attrs.update(cf_header(
        "susp results: steady-state rheology of bidisperse suspensions",
        "stress-controlled LF-DEM simulations (lubrication + critical-load-model contacts), one job file per "
        "grid point"))
    ds.attrs.update({
        "stress_unit": "sigma0 = F0/(6 pi a_S^2) (critical-load units of LF_DEM; the paper writes F0/a_S^2)",
        "length_unit": "a_S (small-particle radius)",
        "schema": "susp-results-1",
    })
    if attrs:
        ds.attrs.update(attrs)
    return ds


def empty_psd_results(psds: Sequence[dict], phi, stress, realizations, attrs: dict | None = None) -> xr.Dataset:
    """A results dataset of a campaign over PSDs, every point ``missing`` and NaN.

    ``psds``: one mapping per PSD in spec order, with ``name`` and the values of
    :data:`PSD_VARS` (``psd_a_s`` in ``length_unit``, a key of each mapping too:
    where the PSDs differ in it, ``psd_a_s`` is stored in metres).
    """
    from susp_cli.model.psd import LENGTH_UNITS

    base = empty_results([1.0], [0.0], phi, stress, realizations, attrs)
    names = [str(p["name"]) for p in psds]
    ds = base.isel(delta=0, alpha=0, drop=True).expand_dims(psd=len(names)).assign_coords(
        psd=np.asarray(names, dtype=object))
    ds = ds.transpose(*PSD_DIMS)
    # expand_dims shares the one point's buffer: fresh arrays, so that filling one PSD does not fill all
    for name in ds.data_vars:
        ds[name] = (PSD_DIMS, np.array(ds[name].values, copy=True), ds[name].attrs)
    ds["psd"].attrs.update(COORD_ATTRS["psd"])
    units = {p["length_unit"] for p in psds}
    unit = units.pop() if len(units) == 1 else "m"
    for name, (u, long_name) in PSD_VARS.items():
        if name == "psd_a_s":
            values = [p[name] * LENGTH_UNITS[p["length_unit"]] / LENGTH_UNITS[unit] for p in psds]
            ds[name] = ("psd", np.asarray(values, float), {"units": unit, "long_name": long_name})
        else:
            ds[name] = ("psd", np.asarray([p[name] for p in psds], float), var_attrs(u, long_name))
    ds.attrs["title"] = "susp results: steady-state rheology of polydisperse suspensions (one PSD per psd)"
    ds.attrs["length_unit"] = "a_S (small radius of each PSD's equivalent bidisperse mixture: psd_a_s)"
    return ds


def check_results(ds: xr.Dataset, source: str = "results file", required: Sequence[str] = FIT_REQUIRED) -> None:
    """Raise InputError naming what a results dataset lacks (either layout: :func:`results_dims`)."""
    from susp_cli.errors import InputError

    DIMS = results_dims(ds)  # noqa: N806 (the layout of this file)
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
    "phi_j0_chi2_red": ("1", "reduced chi-square of the weighted phi_j0 fit; phi_j0_err is scaled by "
                         "its square root where it exceeds 1 (NaN: unweighted, or two points)"),
    "phi_j0_stress": ("sigma0", "stress of the branch used for phi_j0"),
    "phi_jmu": ("1", "frictional jamming point phi_J^mu (high-stress branch)"),
    "phi_jmu_err": ("1", "standard error of phi_jmu"),
    "phi_jmu_npoints": ("1", "number of flowing state points used in the phi_jmu fit"),
    "phi_jmu_chi2_red": ("1", "reduced chi-square of the weighted phi_jmu fit; phi_jmu_err is scaled by "
                         "its square root where it exceeds 1 (NaN: unweighted, or two points)"),
    "phi_jmu_stress": ("sigma0", "stress of the branch used for phi_jmu"),
}


def jamming_for(results: xr.Dataset, attrs: dict | None = None) -> xr.Dataset:
    """An empty jamming dataset over the composition dims of ``results`` (:func:`composition_dims`):
    (delta, alpha), or psd with the PSD variables (:data:`PSD_VARS`) copied from ``results``."""
    if composition_dims(results) == ("delta", "alpha"):
        return empty_jamming(results["delta"].values, results["alpha"].values, attrs)
    base = empty_jamming([1.0], [0.0], attrs)
    names = np.asarray(results["psd"].values, dtype=object)
    ds = base.isel(delta=0, alpha=0, drop=True).expand_dims(psd=len(names)).assign_coords(psd=names)
    for name in ds.data_vars:
        ds[name] = ("psd", np.array(ds[name].values, copy=True), ds[name].attrs)
    ds["psd"].attrs.update(COORD_ATTRS["psd"])
    for name in PSD_VARS:
        if name in results:
            ds[name] = results[name].copy()
    return ds


def empty_jamming(delta: Sequence[float], alpha: Sequence[float], attrs: dict | None = None) -> xr.Dataset:
    """A jamming dataset over (delta, alpha), every value NaN."""
    coords = {"delta": np.asarray(sorted(set(map(float, delta)))),
              "alpha": np.asarray(sorted(set(map(float, alpha))))}
    shape = (len(coords["delta"]), len(coords["alpha"]))
    ds = xr.Dataset({name: (("delta", "alpha"), np.full(shape, np.nan), var_attrs(u, ln))
                     for name, (u, ln) in JAMMING_VARS.items()}, coords=coords)
    for d in ("delta", "alpha"):
        ds[d].attrs.update(COORD_ATTRS[d])
    ds.attrs.update(cf_header("susp jamming points fitted with eta_r = (1 - phi/phi_J)^-2",
                              "susp fit: weighted least-squares lines eta_r^-1/2 = a + b phi through the flowing "
                              "points of a susp results file"))
    ds.attrs["schema"] = "susp-jamming-1"
    if attrs:
        ds.attrs.update(attrs)
    return ds
