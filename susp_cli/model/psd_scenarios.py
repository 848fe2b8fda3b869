"""The Wyart-Cates model for a particle size distribution (``susp predict psd``).

For a PSD (:class:`susp_cli.model.psd.PSD`):

* jamming points ``phi_J^0``, ``phi_J^mu``: by default from the n-component
  linear-mixture packing model (every class at the monodisperse 0.64 /
  0.58); with the fitted packing, from the jamming file at the PSD's
  equivalent bidisperse ``(delta, alpha)``: PCHIP in alpha at each delta of
  the file, then linear in delta between the two nearest deltas (a delta
  outside the file's range takes the nearest delta's values, and says so);
* onset stress: the paper's ``F0/(alpha a_S + (1-alpha) a_L)^2`` with the
  volume-weighted mean radius ``<a>_V = sum_i x_i a_i`` in the denominator;
* the stress unit: ``sigma0 = F0/(6 pi a^2)`` with ``a = a_S`` of the
  equivalent bidisperse mixture (of the first powder with ``--add``), so that
  ``sigma0_eff/sigma0 = (a_S/<a>_V)^2`` and an exactly bidisperse PSD gives
  the bidisperse prediction in the bidisperse unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from susp_cli.errors import InputError
from susp_cli.model.packing import FittedPacking, LinearMixturePacking
from susp_cli.model.psd import PSD
from susp_cli.model.scenarios import PATH_MEANING, STRESS_UNIT, _attrs, _state_vars, addition_phi
from susp_cli.model.wyart_cates import WCState, WyartCates, eta_r, frictional_fraction, phi_m

MATCHED = ("number-based moments M_k = sum_i n_i a_i^k, k = 0, 1, 2, 3, of the particle radius a in "
           "{unit} (n_i: number fraction of class i; M_0 = 1); matched exactly by the two-point Gauss "
           "quadrature of the number distribution (Pednekar, Chun & Morris, J. Rheol. 2018)")


def _fitted_at(model: FittedPacking, delta: float, alpha: float) -> tuple[float, bool]:
    """A fitted jamming point [1] at (delta, alpha): PCHIP in alpha per file delta, linear in delta.

    Returns ``(phi_J, outside)``; ``outside``: delta lies outside the file's deltas (nearest used).
    """
    deltas = np.array(sorted(d for d in model.knots if d in model._interp))
    if deltas.size == 0:
        raise InputError(f"{model.source}: no delta with two or more fitted alphas (--packing fitted)")
    outside = bool(delta < deltas[0] * (1 - 1e-9) or delta > deltas[-1] * (1 + 1e-9))
    d = float(np.clip(delta, deltas[0], deltas[-1]))
    k = int(np.searchsorted(deltas, d))
    if k < deltas.size and math.isclose(deltas[k], d, rel_tol=1e-12):
        return float(model.phi_j(deltas[k], alpha)), outside
    lo, hi = deltas[k - 1], deltas[k]
    p_lo, p_hi = float(model.phi_j(lo, alpha)), float(model.phi_j(hi, alpha))
    t = (d - lo) / (hi - lo)
    return (1 - t) * p_lo + t * p_hi, outside


def psd_jamming_points(model: WyartCates, psd: PSD) -> tuple[float, float, bool]:
    """``(phi_J^0, phi_J^mu, delta_outside)`` [1] of a PSD under the model's packing."""
    out = []
    outside = False
    for branch in (model.frictionless, model.frictional):
        if isinstance(branch, LinearMixturePacking):
            out.append(branch.phi_j_classes(psd.radius, psd.x))
        elif isinstance(branch, FittedPacking):
            eq = psd.equivalent_bidisperse()
            value, off = _fitted_at(branch, eq.delta, eq.alpha)
            out.append(value)
            outside |= off
        else:  # another registered model: through the equivalent bidisperse mixture
            eq = psd.equivalent_bidisperse()
            out.append(float(branch.phi_j(eq.delta, eq.alpha)))
    return out[0], out[1], outside


def _evaluate(j0, jmu, s0, phi, stress) -> WCState:
    j0, jmu, s0, phi, stress = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (j0, jmu, s0, phi, stress)))
    f = frictional_fraction(stress, s0)
    pm = phi_m(j0, jmu, f)
    return WCState(j0, jmu, s0, f, pm, eta_r(phi, pm), phi >= pm)


PERCENTILES = (0.1, 0.5, 0.9)  # Dv10, Dv50, Dv90 in the output


def _psd_vars(psd: PSD, prefix: str, what: str) -> tuple[dict, dict]:
    """The PSD's classes (coordinate ``{prefix}class``), its moments and its equivalent bidisperse mixture."""
    u = psd.length_unit
    dim = f"{prefix}size_class"
    eq = psd.equivalent_bidisperse()
    coords = {dim: (dim, np.arange(psd.n_classes, dtype=np.int32), {"long_name": f"size class of {what}"})}
    data = {
        f"{prefix}radius": (dim, psd.radius, {"units": u, "long_name": f"particle radius of each class of {what}"}),
        f"{prefix}volume_fraction": (dim, psd.x, {"units": "1", "long_name": f"volume fraction of the solids "
                                                                             f"in each class of {what}"}),
        f"{prefix}delta_eq": ((), eq.delta, {"units": "1", "long_name": f"size ratio a_L/a_S of the equivalent "
                                                                         f"bidisperse mixture of {what}"}),
        f"{prefix}alpha_eq": ((), eq.alpha, {"units": "1", "long_name": f"small-particle volume fraction of the "
                                                                         f"equivalent bidisperse mixture of {what}"}),
        f"{prefix}a_s_eq": ((), eq.a_s, {"units": u, "long_name": f"small radius of the equivalent bidisperse "
                                                                   f"mixture of {what}"}),
        f"{prefix}a_l_eq": ((), eq.a_l, {"units": u, "long_name": f"large radius of the equivalent bidisperse "
                                                                   f"mixture of {what}"}),
        f"{prefix}volume_mean_radius": ((), psd.volume_mean_radius, {
            "units": u, "long_name": f"volume-weighted mean radius sum_i x_i a_i of {what}"}),
    }
    # what a sizing instrument reports, to check the file was read as meant
    for q in PERCENTILES:
        data[f"{prefix}d{round(100 * q)}"] = ((), psd.percentile_diameter(q), {
            "units": u, "long_name": f"volume-based percentile diameter Dv{round(100 * q)} of {what} "
                                     f"({100 * q:g} % of the solids volume finer)"})
    data[f"{prefix}d32"] = ((), psd.sauter_diameter, {"units": u, "long_name": f"Sauter mean diameter D[3,2] of {what}"})
    data[f"{prefix}d43"] = ((), psd.de_brouckere_diameter, {
        "units": u, "long_name": f"volume-weighted mean diameter D[4,3] of {what}"})
    for k in range(4):
        unit = "1" if k == 0 else (u if k == 1 else f"{u}^{k}")
        data[f"{prefix}number_moment_{k}"] = ((), psd.number_moment(k), {
            "units": unit, "long_name": f"number-based moment M_{k} = sum_i n_i a_i^{k} of {what}"})
        data[f"{prefix}number_moment_{k}_eq"] = ((), eq.number_moment(k), {
            "units": unit, "long_name": f"M_{k} of the equivalent bidisperse mixture of {what} (matched)"})
    return coords, data


def _unit_attrs(a_unit: float, length_unit: str, whose: str) -> dict:
    return {
        "title": "susp predict: Wyart-Cates model of a particle size distribution",
        "model": ("eta_r = (1 - phi/phi_m)^-2, phi_m = f phi_J^mu + (1-f) phi_J^0, f = exp(-sigma0_eff/stress), "
                  "sigma0_eff as in onset_stress"),
        "stress_unit": (f"sigma0 = F0/(6 pi a^2) with a = {a_unit:.6g} {length_unit}, the small radius a_S of "
                        f"the equivalent bidisperse mixture of {whose}"),
        "stress_unit_radius": float(a_unit),
        "stress_unit_radius_units": length_unit,
        "onset_stress": ("sigma0_eff = F0/<a>_V^2 with <a>_V = sum_i x_i a_i the volume-weighted mean radius "
                         "(the paper's F0/(alpha a_S + (1-alpha) a_L)^2 for a PSD); sigma0_eff/sigma0 = (a/<a>_V)^2"),
    }


def predict_psd(model: WyartCates, psd: PSD, phi: Sequence[float], stress: Sequence[float]) -> xr.Dataset:
    """eta_r over ``(phi, stress)`` for one PSD; ``phi`` [1], ``stress`` [sigma0 of the equivalent a_S]."""
    p = np.asarray(phi, dtype=float)
    s = np.asarray(stress, dtype=float)
    eq = psd.equivalent_bidisperse()
    j0, jmu, outside = psd_jamming_points(model, psd)
    s0 = (eq.a_s / psd.volume_mean_radius) ** 2
    state = _evaluate(j0, jmu, s0, p[:, None], s[None, :])
    dims = ("phi", "stress")
    data = _state_vars(state, dims)
    for name in ("phi_j0", "phi_jmu", "sigma0_eff"):  # the same at every (phi, stress)
        values, attrs = data[name][1], data[name][2]
        data[name] = ((), float(np.asarray(values).flat[0]), attrs)
    coords, extra = _psd_vars(psd, "", "the PSD")
    data.update(extra)
    coords.update({
        "phi": ("phi", p, {"units": "1", "long_name": "total solids volume fraction"}),
        "stress": ("stress", s, {"units": STRESS_UNIT, "long_name": "imposed shear stress sigma/sigma0"}),
    })
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(_attrs(model, {
        "scenario": "psd", "psd_source": psd.describe(), "matched_moments": MATCHED.format(unit=psd.length_unit),
        "delta": eq.delta, "alpha": eq.alpha, "length_unit": psd.length_unit,
        **_unit_attrs(eq.a_s, psd.length_unit, "the PSD"),
        "delta_outside_jamming_file": int(outside),
        **({"psd_notes": "; ".join(psd.notes)} if psd.notes else {}),
    }))
    ds.attrs["model"] = ("eta_r = (1 - phi/phi_m)^-2, phi_m = f phi_J^mu + (1-f) phi_J^0, "
                         "f = exp(-sigma0_eff/stress), sigma0_eff/sigma0 = (a_S/<a>_V)^2")
    return ds


def predict_psd_addition(model: WyartCates, psd: PSD, added: PSD, phi_init: Sequence[float],
                         stress: Sequence[float], n_add: int = 101, path: str = "fixed-liquid",
                         progress: Callable[[int], None] | None = None) -> xr.Dataset:
    """eta_r as a second powder ``added`` is mixed into a suspension of ``psd``, over ``(phi_init, stress, x_add)``.

    ``x_add`` [1]: volume fraction of the solids that is the added powder,
    from 0 to 1; ``phi`` along the path as for ``susp predict fines``
    (``path``: fixed-liquid, replace-liquid, constant-phi); ``stress`` in
    sigma0 of the equivalent a_S of ``psd`` (the initial suspension).
    """
    x_add = np.linspace(0.0, 1.0, int(n_add))
    p0 = np.asarray(phi_init, dtype=float)
    s = np.asarray(stress, dtype=float)
    a_unit = psd.equivalent_bidisperse().a_s
    added = added.in_unit(psd.length_unit)
    n = x_add.size
    j0, jmu, s0, delta_eq, alpha_eq, a_mean = (np.empty(n) for _ in range(6))
    outside = np.zeros(n, dtype=bool)
    for i, w in enumerate(x_add):
        mix = psd if w == 0 else added if w == 1 else psd.mixed_with(added, float(w))
        eq = mix.equivalent_bidisperse()
        j0[i], jmu[i], outside[i] = psd_jamming_points(model, mix)
        a_mean[i] = mix.volume_mean_radius
        s0[i] = (a_unit / a_mean[i]) ** 2
        delta_eq[i], alpha_eq[i] = eq.delta, eq.alpha
    phi = addition_phi("fines", path, p0[:, None, None], x_add[None, None, :])
    phi = np.broadcast_to(phi, (p0.size, s.size, n))
    state = _evaluate(j0[None, None, :], jmu[None, None, :], s0[None, None, :], phi, s[None, :, None])
    unreachable = np.isnan(phi)
    state = state._replace(eta_r=np.where(unreachable, np.inf, state.eta_r), jammed=state.jammed | unreachable)
    dims = ("phi_init", "stress", "x_add")
    data = _state_vars(state, dims)
    for name, values in (("phi_j0", j0), ("phi_jmu", jmu), ("sigma0_eff", s0)):
        data[name] = (("x_add",), values, data[name][2])
    data["phi"] = (dims, phi.copy(), {"units": "1", "long_name": "total solids volume fraction along the path "
                                                                "(NaN: unreachable, phi would exceed 1)"})
    u = psd.length_unit
    data["delta_eq"] = (("x_add",), delta_eq, {"units": "1", "long_name": "size ratio a_L/a_S of the equivalent "
                                                                        "bidisperse mixture of the solids"})
    data["alpha_eq"] = (("x_add",), alpha_eq, {"units": "1", "long_name": "small-particle volume fraction of the "
                                                                        "equivalent bidisperse mixture of the solids"})
    data["volume_mean_radius"] = (("x_add",), a_mean, {"units": u, "long_name": "volume-weighted mean radius "
                                                                              "of the solids"})
    data["delta_outside_jamming_file"] = (("x_add",), outside.astype(np.int8), {
        "units": "1", "long_name": "1 where delta_eq lies outside the jamming file's deltas (nearest delta used)"})
    coords, first = _psd_vars(psd, "initial_", "the initial powder")
    coords2, second = _psd_vars(added, "added_", "the added powder")
    coords.update(coords2)
    data.update(first)
    data.update(second)
    coords.update({
        "phi_init": ("phi_init", p0, {"units": "1", "long_name": "solids fraction of the initial suspension"}),
        "stress": ("stress", s, {"units": STRESS_UNIT, "long_name": "imposed shear stress sigma/sigma0"}),
        "x_add": ("x_add", x_add, {"units": "1", "long_name": "volume fraction of the solids that is the added powder"}),
    })
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(_attrs(model, {
        "scenario": "psd-add", "psd_source": psd.describe(), "added_psd_source": added.describe(),
        "path": path, "path_meaning": PATH_MEANING[path], "length_unit": u,
        "matched_moments": MATCHED.format(unit=u),
        **_unit_attrs(a_unit, u, "the initial powder"),
        "delta_outside_jamming_file": int(outside.any()),
    }))
    ds.attrs["model"] = ("eta_r = (1 - phi/phi_m)^-2, phi_m = f phi_J^mu + (1-f) phi_J^0, "
                         "f = exp(-sigma0_eff/stress), sigma0_eff/sigma0 = (a_S/<a>_V)^2")
    return ds


def addition_summary(ds: xr.Dataset) -> list[dict]:
    """The table of ``susp predict fines`` (start, lowest eta_r, flowing range) over ``x_add``."""
    from susp_cli.model.scenarios import path_summary

    view = ds[["eta_r", "phi"]].rename(x_add="alpha")
    view.attrs["scenario"] = "fines"  # the path starts at x_add = 0
    rows = path_summary(view)
    for r in rows:
        r["x_add_min"], r["x_add_flow"] = r.pop("alpha_min"), r.pop("alpha_flow")
    return rows
