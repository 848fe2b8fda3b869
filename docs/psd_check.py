"""The Pednekar check of docs/polydisperse.md (issue 13 part 4): numbers and figure.

    python docs/psd_check.py [--figure docs/figures/polydisperse/psd_check.png]

Reads the two shipped campaigns, docs/data/psd_check/ (the log-normal PSD of
configs/psd_check.yaml) and docs/data/psd_check_twin/ (its equivalent
bidisperse mixture, configs/psd_check_twin.yaml), and the model's prediction
for the same PSD (``susp predict psd``, written to
docs/data/psd_check/predict.nc).  Prints, for each (phi, stress), eta_r of the
two with their error bars (:func:`susp_cli.analysis.realization_stats`, the
rule of ``susp show``), their relative difference with its error, how many
standard errors it is, and the model's eta_r.  Every number of the table in
docs/polydisperse.md comes from this output.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import matplotlib
import numpy as np
import xarray as xr

from susp_cli.analysis import realization_stats
from susp_cli.plotting.common import save
from susp_cli.plotting.results import _finish, _mark_jammed
from susp_cli.plotting.style import LABELS, STYLE
from susp_cli.plotting.style import fmt as stress_text  # 0, 100, inf
from validation_numbers import fmt as value_text  # docs/ is on the path when run as a script

DATA = Path(os.environ.get("SUSP_PSD_CHECK_DATA", Path(__file__).resolve().parent / "data"))


def point_stats(ds: xr.Dataset, phi: float, stress: float, var: str = "eta_r") -> dict:
    """Value, error bar and run counts of ``var`` at one (phi, stress) of a
    campaign with a single composition (one psd, or one delta and alpha)."""
    sub = ds.sel(phi=phi, stress=stress)
    for dim in ("psd", "delta", "alpha"):
        if dim in sub.dims:
            sub = sub.isel({dim: 0})
    st = realization_stats(sub, var)
    return {k: st[k].item() for k in ("mean", "sem", "n", "n_jammed", "n_failed", "n_missing", "jammed")}


def relative_difference(a: dict, b: dict) -> tuple[float, float]:
    """(a - b) / b and its error, the two error bars independent [1]."""
    if not (a["n"] and b["n"]):
        return math.nan, math.nan
    d = a["mean"] / b["mean"] - 1.0
    err = (a["mean"] / b["mean"]) * math.hypot(a["sem"] / a["mean"], b["sem"] / b["mean"])
    return d, err


def fmt(st: dict) -> str:
    """A point as in docs/validation_numbers.py, with its run count always shown."""
    if not st["n"] and not st["jammed"]:
        return "-"
    return value_text(st["mean"], st["sem"], st["jammed"]) + ("" if st["jammed"] else f" ({st['n']} r)")


def table(psd: xr.Dataset, twin: xr.Dataset, pred: xr.Dataset | None) -> list[dict]:
    rows = []
    for phi in psd["phi"].values:
        for stress in psd["stress"].values:
            a, b = point_stats(psd, phi, stress), point_stats(twin, phi, stress)
            d, err = relative_difference(a, b)
            model = math.nan
            if pred is not None and phi in pred["phi"].values and stress in pred["stress"].values:
                model = float(pred["eta_r"].sel(phi=phi, stress=stress))
            rows.append({"phi": float(phi), "stress": float(stress), "psd": a, "twin": b,
                         "diff": d, "diff_err": err, "model": model})
    return rows


def print_table(rows: list[dict]) -> None:
    print("| phi | stress | eta_r log-normal | eta_r bidisperse twin | difference | s.e. | model |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        d, e = r["diff"], r["diff_err"]
        diff = "-" if not np.isfinite(d) else f"{100 * d:+.1f} % +- {100 * e:.1f} %"
        nse = "-" if not (np.isfinite(d) and e > 0) else f"{abs(d) / e:.1f}"
        model = "-" if not np.isfinite(r["model"]) else f"{r['model']:.3g}"
        print(f"| {r['phi']:g} | {stress_text(r['stress'])} | {fmt(r['psd'])} | {fmt(r['twin'])} | {diff} | {nse} "
              f"| {model} |")


def figure(rows: list[dict], path: str, name: str = "PSD") -> None:
    """eta_r at each (phi, stress): the PSD, its twin and the model, side by side."""
    from matplotlib.figure import Figure

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(6.4, 3.0), dpi=200, layout="constrained")
        ax = fig.add_subplot(1, 1, 1)
        x = np.arange(len(rows))
        any_jammed = False
        for key, shift, marker, color, name in (("psd", -0.12, "o", "C0", f"{name} (simulated)"),
                                                 ("twin", 0.12, "s", "C1", "equivalent bidisperse\n(simulated)")):
            m = np.array([r[key]["mean"] if r[key]["n"] and not r[key]["jammed"] else np.nan for r in rows])
            e = np.array([r[key]["sem"] if r[key]["n"] else np.nan for r in rows])
            ax.errorbar(x + shift, m, yerr=np.where(np.isfinite(e), e, 0.0), ls="none", marker=marker,
                        color=color, capsize=2, elinewidth=0.8, label=name)
            jam = np.array([bool(r[key]["jammed"]) for r in rows])
            if jam.any():  # the jammed marker of every susp figure, at the top edge
                _mark_jammed(ax, x + shift, jam, color)
                any_jammed = True
        model = np.array([r["model"] for r in rows])
        ax.plot(x, model, ls="none", marker="_", markersize=14, color="k", label="susp predict psd\n(model)")
        ax.set_yscale("log")
        ax.set_xticks(x, [f"$\\phi$ {r['phi']:g}\n{stress_text(r['stress'])}" for r in rows])
        ax.set_xlabel(LABELS["stress"])
        ax.set_ylabel(LABELS["eta_r"])
        n = [r[k]["n"] for r in rows for k in ("psd", "twin") if r[k]["n"]]
        _finish(ax, any_jammed, (min(n), max(n)) if n else None)  # the legend of every susp figure
        save(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", default=None, help="also draw the figure here")
    args = ap.parse_args()
    psd = xr.open_dataset(DATA / "psd_check" / "results.nc").load()
    twin = xr.open_dataset(DATA / "psd_check_twin" / "results.nc").load()
    pred_path = DATA / "psd_check" / "predict.nc"
    pred = xr.open_dataset(pred_path).load() if pred_path.exists() else None
    name = str(psd["psd"].values[0])
    print(f"PSD {name}: equivalent delta {float(psd['delta'].values[0]):.4g}, alpha {float(psd['alpha'].values[0]):.4g};"
          f" twin delta {float(twin['delta'].values[0]):.4g}, alpha {float(twin['alpha'].values[0]):.4g}")
    rows = table(psd, twin, pred)
    print_table(rows)
    if args.figure:
        figure(rows, args.figure, name)
        print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
