"""Refit the cost model that ships with the package from the engine benchmark
and the finished campaign jobs.

    python benchmarks/cost_model.py [--csv benchmarks/results/engine.csv]
                                    [--jobs 'docs/data/*/jobs/*.nc' ...]
                                    [--out susp_cli/data/cost_model.json]

Reads the CSV written by ``benchmarks/engine.py`` (seconds per unit strain at
the reference state point per N; the fastest solver at each N counts), fits
the power law of ``susp_cli.sweep.cost``, then fits its state factor to the
wall times of the job files matched by ``--jobs`` (those with the automatic
k_n; a fixed one is a comparison run, not a campaign's), and writes the JSON
that ``susp run --dry-run`` and the ETA of ``susp run`` read from the
installed package.  Run it after rerunning ``benchmarks/engine.py`` or after
a campaign has finished more jobs, and commit the JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from susp_cli.atomic import atomic_path  # noqa: E402
from susp_cli.sweep.cost import MeasuredJob, fit_cost_model, fit_state_factor  # noqa: E402


def _relative(path: str) -> str:
    """``path`` relative to the repository if it lies in it (globs too), else as given."""
    full = Path(path).resolve()
    return str(full.relative_to(ROOT)) if full.is_relative_to(ROOT) else str(path)


def measured_jobs(patterns: list[str], paths: list[str] | None = None) -> list[MeasuredJob]:
    """The finished (ok or jammed) automatic-k_n job files matched by ``patterns``
    (globs, relative to the current directory), as the state factor's fit reads them;
    ``paths``, if given, gets the path of each one used."""
    import glob
    import math

    import xarray as xr

    from susp_cli.sim.params import params_from_json

    out = []
    for path in sorted({f for pat in patterns for f in glob.glob(pat)}):
        try:
            with xr.open_dataset(path) as ds:
                p = params_from_json(ds.attrs["params_json"])
                status = str(ds.attrs.get("status", ""))
                wall, strain = float(ds["wall_time"]), float(ds["strain_reached"])
        except (OSError, KeyError, ValueError):
            continue
        if p.kn is not None or status not in ("ok", "jammed") or not (math.isfinite(wall) and wall > 0):
            continue
        stress = math.inf if p.stress is None else float(p.stress)
        out.append(MeasuredJob(p.delta, p.alpha, p.phi, stress, p.n_particles, strain, p.disp_max, wall,
                               status == "jammed"))
        if paths is not None:
            paths.append(path)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", type=Path, default=ROOT / "benchmarks" / "results" / "engine.csv")
    ap.add_argument("--jobs", nargs="+", default=[str(ROOT / "docs" / "data" / "*" / "jobs" / "*.nc")],
                    help="globs of finished job files for the state factor (none matched: no state factor)")
    ap.add_argument("--out", type=Path, default=ROOT / "susp_cli" / "data" / "cost_model.json")
    args = ap.parse_args(argv)
    model = fit_cost_model(args.csv)
    if model is None:
        print(f"--csv = {args.csv}: no usable rows (n_particles, s_per_strain) in it", file=sys.stderr)
        return 2
    used: list[str] = []
    jobs = measured_jobs(args.jobs, used)
    where = ", ".join(sorted({_relative(p) for p in args.jobs}))
    state = fit_state_factor(jobs, model, f"job files {where}")
    if state is None:
        print(f"--jobs: {len(jobs)} usable job file(s), too few for a state factor (4 flowing and 1 jammed); "
              "the model knows N only", file=sys.stderr)
    model = dataclasses.replace(model, state=state)
    text = model.to_json()
    if state is not None:
        # the files it was fitted on, so that a test can refit exactly those
        # (campaigns that add job files later leave the shipped model as it was)
        d = json.loads(text)
        d["state"]["job_files"] = sorted(_relative(p) for p in used)
        text = json.dumps(d, indent=1) + "\n"
    with atomic_path(args.out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}: {model.source}")
    if model.state is not None:
        s = model.state
        print(f"  state factor: exp({s.log_scale:.3f}) eta_r^{s.eta_exponent:.3f} (a_V/a_min)^{s.size_exponent:.3f}"
              f" per strain, jammed {s.jammed_strain:.2f} strain units; {s.source}")
    for n in (250, 500, 1000, 2000, 6000, 12000):
        print(f"  N = {n:>5}: {model.seconds_per_strain(n):8.1f} s per unit strain at disp_max {model.disp_max:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
