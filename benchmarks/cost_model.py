"""Refit the cost model that ships with the package from the engine benchmark.

    python benchmarks/cost_model.py [--csv benchmarks/results/engine.csv]
                                    [--out susp_cli/data/cost_model.json]

Reads the CSV written by ``benchmarks/engine.py`` (seconds per unit strain at
the reference state point per N; the fastest solver at each N counts), fits
the power law of ``susp_cli.sweep.cost`` and writes the JSON that
``susp run --dry-run`` and the ETA of ``susp run`` read from the installed
package.  Run it after rerunning ``benchmarks/engine.py`` and commit both files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from susp_cli.atomic import atomic_path  # noqa: E402
from susp_cli.sweep.cost import fit_cost_model  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--csv", type=Path, default=ROOT / "benchmarks" / "results" / "engine.csv")
    ap.add_argument("--out", type=Path, default=ROOT / "susp_cli" / "data" / "cost_model.json")
    args = ap.parse_args(argv)
    model = fit_cost_model(args.csv)
    if model is None:
        print(f"--csv = {args.csv}: no usable rows (n_particles, s_per_strain) in it", file=sys.stderr)
        return 2
    with atomic_path(args.out) as tmp:
        tmp.write_text(model.to_json(), encoding="utf-8")
    print(f"wrote {args.out}: {model.source}")
    for n in (250, 500, 1000, 2000, 6000, 12000):
        print(f"  N = {n:>5}: {model.seconds_per_strain(n):8.1f} s per unit strain at disp_max {model.disp_max:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
