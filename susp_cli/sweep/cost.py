"""Cost estimate of a campaign for ``susp run --dry-run`` and the ETA of ``susp run``.

The cost of one job is ``s_per_strain(N) * strain`` wall seconds, with
``s_per_strain(N)`` (seconds per unit strain of the whole system, with the
threads the benchmark used) measured by ``benchmarks/engine.py`` at the
reference state point.  Between measured N it is interpolated in log-log;
outside, extrapolated with the power law fitted to the measurements.

The model ships with the package as ``susp_cli/data/cost_model.json`` (fitted
from ``benchmarks/results/engine.csv`` by ``python benchmarks/cost_model.py``),
so an installed wheel has it without the repository's ``benchmarks/``.  A CSV
written by ``benchmarks/engine.py`` can be given instead; without any usable
data a placeholder is used (the constants below, the one place they live).
The benchmark knows N only.  Near jamming a job costs far more per strain
(the step follows the fastest non-affine velocity, which grows with eta_r),
and in a mixture the step is set on the small spheres while the large ones
move faster.  So the model also carries a state factor (:class:`StateFactor`),
fitted by ``benchmarks/cost_model.py`` to the wall times of the campaign job
files shipped in ``docs/data/``: wall per strain ~ eta_r^b1 (a_V/a_min)^b2,
with eta_r the Wyart-Cates prediction of ``susp predict`` (its default
packing) at the job's state point and a_V/a_min the volume-mean radius over
the smallest; a job the model calls jammed costs what the shipped jammed jobs
took.  Over the 84 flowing jobs it was fitted to it is within a factor 2.0
rms of their times (the N-only model: 2.7 about its median, which is itself
1.9 times too low, and 3 to 5 times too low on claim 5's dense points):
still an order of magnitude, as the predicted eta_r is.
``susp run --dry-run`` calibrates it by the finished jobs of the output folder
(``runner.Plan``), and the ETA of a run by the jobs finished and running in it,
pooled with the folder's finished ones (``display.CampaignProgress``).
"""

from __future__ import annotations

import csv
import functools
import json
import math
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

# Placeholder when no cost data can be read: 0.1 s per unit strain per
# particle at N = 500, step cost growing as N^1.6 (docs/validation_targets.md
# section 4: the sparse Cholesky of LF_DEM).
PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE = 0.1
PLACEHOLDER_N_REF = 500
PLACEHOLDER_EXPONENT = 1.6

# Step of the model's seconds per strain; rows measured at another step are
# brought to it (steps per strain scale as 1/disp_max).
MODEL_DISP_MAX = 1e-3
COST_MODEL_SCHEMA = "susp-cost-model-1"


def packaged_model_path():
    """The cost model inside the installed package (a Traversable; a Path for a plain install)."""
    return resources.files("susp_cli") / "data" / "cost_model.json"


# The state factor's prediction of eta_r: the Wyart-Cates model with
# `susp predict`'s default packing (Yu-Standish from 0.64 / 0.58); a predicted
# eta_r above STATE_ETA_CAP counts as the cap (no shipped job flowed above ~1e3).
STATE_ETA_CAP = 1e3


@functools.lru_cache(maxsize=1)
def _default_wyart_cates():
    from susp_cli.model.packing import DEFAULT_PHI_J0, DEFAULT_PHI_JMU, YS_DEFAULT, make_packing
    from susp_cli.model.wyart_cates import WyartCates

    return WyartCates(make_packing("yu-standish", "0", DEFAULT_PHI_J0, constants=YS_DEFAULT),
                      make_packing("yu-standish", "mu", DEFAULT_PHI_JMU, constants=YS_DEFAULT))


@functools.lru_cache(maxsize=65536)
def state_features(delta: float, alpha: float, phi: float, stress: float) -> tuple[float, float]:
    """``(eta_r, a_V / a_min)`` of a state point for the state factor: the
    predicted eta_r [1] (inf when the model says jammed; capped at
    STATE_ETA_CAP otherwise) and the volume-mean radius over the smallest [1]
    (``alpha + (1 - alpha) delta`` for a mixture, 1 for a pure suspension)."""
    eta = float(_default_wyart_cates().evaluate(delta, alpha, phi, stress).eta_r)
    if math.isfinite(eta):
        eta = min(eta, STATE_ETA_CAP)
    size = alpha + (1.0 - alpha) * delta if 0.0 < alpha < 1.0 else 1.0
    return eta, size


@dataclass(frozen=True)
class StateFactor:
    """How a job's state point scales the N-only model.

    A flowing job costs ``seconds_per_strain(N) * strain * exp(log_scale) *
    eta_r^eta_exponent * (a_V/a_min)^size_exponent`` (:func:`state_features`);
    one the model calls jammed costs ``seconds_per_strain(N) * jammed_strain``
    whatever its target strain (jammed runs end early).  Fitted to measured
    campaign jobs, so ``log_scale`` also holds their speed against the
    benchmark's (two jobs sharing a machine, denser contact networks).
    """

    log_scale: float
    eta_exponent: float
    size_exponent: float
    jammed_strain: float  # wall of a jammed job / seconds_per_strain(N) [1]
    source: str

    def flowing_factor(self, eta_r: float, size: float) -> float:
        return math.exp(self.log_scale + self.eta_exponent * math.log(eta_r)
                        + self.size_exponent * math.log(size))


@dataclass(frozen=True)
class MeasuredJob:
    """One finished job for :func:`fit_state_factor`: its state point, size, and cost."""

    delta: float
    alpha: float
    phi: float
    stress: float
    n_particles: int
    strain: float      # strain reached [1]
    disp_max: float    # its step [a_S]
    wall: float        # wall time [s]
    jammed: bool


def fit_state_factor(jobs: list[MeasuredJob], base: "CostModel", source: str) -> StateFactor | None:
    """Least squares in log of wall / (seconds_per_strain(N) * strain) over the
    flowing jobs the model predicts flowing, against log eta_r and log a_V/a_min;
    the jammed cost is the median over the jammed jobs.  None with fewer than
    four flowing jobs or no jammed one."""
    import numpy as np

    rows, jammed = [], []
    for j in jobs:
        unit = base.seconds_per_strain(j.n_particles)
        if j.jammed:
            jammed.append(j.wall / unit)
            continue
        eta, size = state_features(j.delta, j.alpha, j.phi, j.stress)
        if not math.isfinite(eta) or j.strain <= 0 or j.wall <= 0:
            continue  # flowed where the model says jammed: no eta_r to fit it by
        per_strain = j.wall / (unit * j.strain * base.disp_max / j.disp_max)
        rows.append((math.log(eta), math.log(size), math.log(per_strain)))
    if len(rows) < 4 or not jammed:
        return None
    a = np.array(rows)
    design = np.column_stack([np.ones(len(a)), a[:, 0], a[:, 1]])
    coef, *_ = np.linalg.lstsq(design, a[:, 2], rcond=None)
    rms = float(np.exp(np.sqrt(np.mean((a[:, 2] - design @ coef) ** 2))))
    return StateFactor(float(coef[0]), float(coef[1]), float(coef[2]), float(np.median(jammed)),
                       f"{source}: {len(rows)} flowing and {len(jammed)} jammed jobs, rms factor {rms:.2f}")


@dataclass(frozen=True)
class CostModel:
    """Seconds per unit strain as a function of N: measured points and a power law beyond them."""

    n: tuple[float, ...]          # measured N, ascending
    s_per_strain: tuple[float, ...]
    exponent: float
    source: str
    disp_max: float = MODEL_DISP_MAX  # the step of s_per_strain [a_S] (steps per strain scale as 1/disp_max)
    state: StateFactor | None = None  # None: the N-only benchmark model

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

    def job_seconds(self, n_particles: int, strain: float, disp_max: float | None = None,
                    point: tuple[float, float, float, float] | None = None) -> float:
        """Estimated wall time [s] of one job run to ``strain`` with step ``disp_max``
        (default: the benchmark's), at the state point ``(delta, alpha, phi, stress)``
        if given and the model has a state factor (else at the benchmark's)."""
        steps = self.disp_max / disp_max if disp_max else 1.0
        unit = self.seconds_per_strain(n_particles)
        if self.state is None or point is None:
            return unit * strain * steps
        eta, size = state_features(*point)
        if not math.isfinite(eta):
            return unit * self.state.jammed_strain
        return unit * strain * steps * self.state.flowing_factor(eta, size)

    def to_json(self) -> str:
        """The model as the JSON of ``susp_cli/data/cost_model.json`` (``source`` is where it came from)."""
        d = {"schema": COST_MODEL_SCHEMA, **asdict(self)}
        if self.state is None:
            del d["state"]
        d["units"] = {"n": "1 (particles)", "s_per_strain": "s per unit strain", "disp_max": "a_S",
                      "state.jammed_strain": "1 (wall of a jammed job / s_per_strain)"}
        return json.dumps(d, indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str, where: str) -> "CostModel":
        """Parse :meth:`to_json` output; ValueError if it is not a usable model."""
        d = json.loads(text)
        if d.get("schema") != COST_MODEL_SCHEMA:
            raise ValueError(f"not a {COST_MODEL_SCHEMA} file")
        n = tuple(float(v) for v in d["n"])
        s = tuple(float(v) for v in d["s_per_strain"])
        exponent, disp_max = float(d["exponent"]), float(d["disp_max"])
        values = n + s + (exponent, disp_max)
        if not n or len(n) != len(s) or list(n) != sorted(set(n)) or not all(map(math.isfinite, values)) \
                or min(n + s) <= 0 or disp_max <= 0:
            raise ValueError("n and s_per_strain must be positive, n ascending and of equal length")
        state = None
        if d.get("state") is not None:
            st = d["state"]
            vals = tuple(float(st[k]) for k in ("log_scale", "eta_exponent", "size_exponent", "jammed_strain"))
            if not all(map(math.isfinite, vals)) or vals[3] <= 0:
                raise ValueError("state: its coefficients must be finite and jammed_strain positive")
            state = StateFactor(*vals, str(st.get("source", "?")))
        return cls(n, s, exponent, f"{where} ({d.get('source', '?')})", disp_max, state)


def placeholder_model() -> CostModel:
    s = PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE * PLACEHOLDER_N_REF
    return CostModel((float(PLACEHOLDER_N_REF),), (s,), PLACEHOLDER_EXPONENT,
                     f"placeholder ({PLACEHOLDER_S_PER_STRAIN_PER_PARTICLE} s per strain per particle at "
                     f"N = {PLACEHOLDER_N_REF}, ~N^{PLACEHOLDER_EXPONENT}; no cost model data found)",
                     MODEL_DISP_MAX)


def fit_cost_model(csv_path: str | Path) -> CostModel | None:
    """The model fitted to a ``benchmarks/engine.py`` CSV: the fastest solver
    measured at each N, a least-squares power law in log-log beyond them.
    None if the file is absent or has no usable row."""
    path = Path(csv_path)
    try:
        with open(path, newline="") as fh:
            # benchmark files may start with '#' comment lines (machine, load)
            rows = list(csv.DictReader(line for line in fh if not line.lstrip().startswith("#")))
    except OSError:
        return None
    best: dict[float, float] = {}
    solvers: dict[float, str] = {}
    for row in rows:
        try:
            n = float(row["n_particles"])
            s = float(row["s_per_strain"]) * float(row.get("disp_max") or MODEL_DISP_MAX) / MODEL_DISP_MAX
        except (KeyError, TypeError, ValueError):
            continue
        if n > 0 and math.isfinite(s) and 0 < s < best.get(n, math.inf):
            best[n] = s  # the fastest solver measured at that N
            solvers[n] = str(row.get("solver") or "?")
    if not best:
        return None
    ns = tuple(sorted(best))
    ss = tuple(best[n] for n in ns)
    if len(ns) >= 2:
        lx = [math.log(v) for v in ns]
        ly = [math.log(v) for v in ss]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        exponent = sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
    else:
        exponent = PLACEHOLDER_EXPONENT
    return CostModel(ns, ss, exponent,
                     f"{path.name} of benchmarks/engine.py, solver {', '.join(sorted(set(solvers.values())))}; "
                     f"N = {', '.join(f'{n:g}' for n in ns)}; ~N^{exponent:.2f} beyond", MODEL_DISP_MAX)


def load_cost_model(path: str | Path | None = None) -> CostModel:
    """The cost model: the package's ``data/cost_model.json`` by default, else
    the given JSON (as written by :meth:`CostModel.to_json`) or benchmark CSV;
    the placeholder if that cannot be read."""
    if path is None:
        try:
            return CostModel.from_json(packaged_model_path().read_text(encoding="utf-8"),
                                       "susp_cli/data/cost_model.json")
        except (OSError, ValueError, KeyError, TypeError):
            return placeholder_model()
    path = Path(path)
    if path.suffix == ".json":
        try:
            return CostModel.from_json(path.read_text(encoding="utf-8"), str(path))
        except (OSError, ValueError, KeyError, TypeError):
            return placeholder_model()
    model = fit_cost_model(path)
    if model is None:
        return placeholder_model()
    return CostModel(model.n, model.s_per_strain, model.exponent, f"{path} ({model.source})", model.disp_max)


def describe_model(model: CostModel) -> str:
    """One line on what the model is: its source and, if it has one, its state factor."""
    if model.state is None:
        return model.source
    return f"{model.source}; state factor from {model.state.source}"
