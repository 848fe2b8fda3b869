"""Grid expansion: a spec becomes a list of jobs, each with a stable id.

One job is one state point (delta, alpha, phi, stress) and one realization;
in a campaign over particle size distributions (``system.psd``), one
(psd, phi, stress) and one realization, its delta and alpha those of the
PSD's equivalent bidisperse mixture.  Its id is a hash of its resolved
:class:`SimParams` (the derived seed and the PSD included), so the same physics always has the same id: rerunning a spec, or a
spec that shares points with another, finds the finished jobs by name.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass

from susp_cli.sim.params import NON_IDENTITY_FIELDS, SimParams, identity_json  # noqa: F401  (re-exported)
from susp_cli.sweep.seeds import realization_seed  # noqa: F401  (the jobs' seeds; re-exported)
from susp_cli.spec import SweepSpec

JOB_ID_LENGTH = 16  # hex digits of sha256: 64 bits, no collision in any feasible campaign


def job_id(params: SimParams) -> str:
    """Stable id of a job: sha256 of its identity (``identity_json``: the
    resolved parameters as canonical JSON, floats to 10 significant digits),
    the same on every machine."""
    return hashlib.sha256(identity_json(params).encode()).hexdigest()[:JOB_ID_LENGTH]


@dataclass(frozen=True)
class Job:
    """One simulation of a campaign: a grid point, a realization, its parameters and its id."""

    job_id: str
    delta: float
    alpha: float
    phi: float
    stress: float
    realization: int
    params: SimParams
    psd: str | None = None  # name of the PSD (system.psd[i].name) in a campaign over PSDs

    @property
    def point(self) -> dict:
        """Grid coordinates of the job in results.nc: (delta, alpha, phi, stress, realization),
        or (psd, phi, stress, realization) in a campaign over PSDs."""
        comp = {"psd": self.psd} if self.psd is not None else {"delta": self.delta, "alpha": self.alpha}
        return {**comp, "phi": self.phi, "stress": self.stress, "realization": self.realization}

    def label(self) -> str:
        """Short human-readable description of the state point."""
        comp = f"psd={self.psd}" if self.psd is not None else f"delta={self.delta:g} alpha={self.alpha:g}"
        return f"{comp} phi={self.phi:g} stress={self.stress:g} r={self.realization}"


def expand(spec: SweepSpec) -> list[Job]:
    """Every job of the spec, in grid order (delta, alpha, phi, stress, realization), or
    (psd, phi, stress, realization) with the PSDs in spec order.  A spec with a list of
    grids runs the union of their combinations: block by block, each job once (the first
    block that names it)."""
    jobs, seen = [], set()

    def add(job: Job) -> None:
        if job.job_id not in seen:
            seen.add(job.job_id)
            jobs.append(job)

    for g in spec.blocks:
        if spec.is_psd:
            for pt, phi, stress, r in itertools.product(spec.psd_points, g.phi, g.stress, g.realization_indices):
                f = pt.fields
                params = spec.sim_params(f["delta"], f["alpha"], phi, stress, realization_seed(spec.run.seed, r),
                                         psd=f.get("psd"))
                add(Job(job_id(params), f["delta"], f["alpha"], phi, stress, r, params, psd=pt.name))
            continue
        for delta, alpha, phi, stress, r in itertools.product(g.delta, g.alpha, g.phi, g.stress,
                                                              g.realization_indices):
            params = spec.sim_params(delta, alpha, phi, stress, realization_seed(spec.run.seed, r))
            add(Job(job_id(params), delta, alpha, phi, stress, r, params))
    return jobs
