"""Cost estimate of a campaign for ``susp run --dry-run``.

The cost of one job is ``s_per_strain(N) * strain`` wall seconds, with
``s_per_strain(N)`` (seconds per unit strain of the whole system, with the
threads the benchmark used) read from ``benchmarks/results/engine.csv``
(written by ``benchmarks/engine.py``: columns n_particles, s_per_strain,
s_per_step, steps_per_strain, solver).  Between measured N it is interpolated
in log-log; outside, extrapolated with the power law fitted to the
measurements.  Without the file a placeholder is used (the constants below,
the one place they live).  The estimate ignores the dependence on phi and
stress (dense and frictional states take more steps per strain): treat it as
an order of magnitude.  ``susp run --dry-run`` calibrates it by the finished
jobs of the output folder (``runner.Plan``), which is what makes it useful
for the rest of a campaign.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import susp_cli

# Placeholder until benchmarks/results/engine.csv exists: 0.1 s per unit strain
# per particle at N = 500, step cost growing as N^1.6 (docs/validation_targets.md
# section 4: the sparse Cholesky of LF_DEM).
PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE = 0.1
PLACEHOLDER_N_REF = 500
PLACEHOLDER_EXPONENT = 1.6

DEFAULT_CSV = Path(susp_cli.__file__).resolve().parent.parent / "benchmarks" / "results" / "engine.csv"


@dataclass(frozen=True)
class CostModel:
    """Seconds per unit strain as a function of N: measured points and a power law beyond them."""

    n: tuple[float, ...]          # measured N, ascending
    s_per_strain: tuple[float, ...]
    exponent: float
    source: str
    disp_max: float = 1e-3        # the benchmark's step (steps per strain scale as 1/disp_max)

    def seconds_per_strain(self, n_particles: int) -> float:
        """Wall seconds per unit strain [s] of one job with ``n_particles`` particles."""
        x = math.log(n_particles)
        xs = [math.log(v) for v in self.n]
        ys = [math.log(v) for v in self.s_per_strain]
        if len(xs) == 1 or x <= xs[0]:
            return math.exp(ys[0] + self.exponent * (x - xs[0]))
        if x >= xs[-1]:
            return math.exp(ys[-1] + self.exponent * (x - xs[-1]))
        for i in range(len(xs) - 1):
            if xs[i] <= x <= xs[i + 1]:
                t = (x - xs[i]) / (xs[i + 1] - xs[i])
                return math.exp(ys[i] + t * (ys[i + 1] - ys[i]))
        raise AssertionError("unreachable")

    def job_seconds(self, n_particles: int, strain: float, disp_max: float | None = None) -> float:
        """Estimated wall time [s] of one job run to ``strain`` with step ``disp_max``
        (default: the benchmark's)."""
        steps = self.disp_max / disp_max if disp_max else 1.0
        return self.seconds_per_strain(n_particles) * strain * steps


def placeholder_model() -> CostModel:
    s = PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE * PLACEHOLDER_N_REF
    return CostModel((float(PLACEHOLDER_N_REF),), (s,), PLACEHOLDER_EXPONENT,
                     f"placeholder ({PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE} s per strain per particle at "
                     f"N = {PLACEHOLDER_N_REF}, ~N^{PLACEHOLDER_EXPONENT}; no benchmarks/results/engine.csv)")


def load_cost_model(csv_path: str | Path | None = None) -> CostModel:
    """The cost model from the benchmark CSV, or the placeholder if it is absent or unusable."""
    path = Path(csv_path) if csv_path is not None else DEFAULT_CSV
    try:
        with open(path, newline="") as fh:
            # benchmark files may start with '#' comment lines (machine, load)
            rows = list(csv.DictReader(line for line in fh if not line.lstrip().startswith("#")))
    except OSError:
        return placeholder_model()
    best: dict[float, float] = {}
    for row in rows:
        try:
            n = float(row["n_particles"])
            # rows of another step are brought to disp_max 1e-3 (steps scale as 1/disp_max)
            s = float(row["s_per_strain"]) * float(row.get("disp_max") or 1e-3) / 1e-3
        except (KeyError, TypeError, ValueError):
            continue
        if n > 0 and math.isfinite(s) and s > 0:
            best[n] = min(s, best.get(n, math.inf))  # the fastest solver measured at that N
    if not best:
        return placeholder_model()
    ns = tuple(sorted(best))
    ss = tuple(best[n] for n in ns)
    if len(ns) >= 2:
        lx = [math.log(v) for v in ns]
        ly = [math.log(v) for v in ss]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        exponent = sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
    else:
        exponent = PLACEHOLDER_EXPONENT
    return CostModel(ns, ss, exponent, f"{path} (N = {', '.join(f'{n:g}' for n in ns)}; "
                                       f"~N^{exponent:.2f} beyond)")
