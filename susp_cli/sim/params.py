"""Parameters of one simulation job: the single source of truth for their
names, defaults, units and allowed ranges.  The run spec (``susp_cli.spec``)
and the ``susp simulate`` options take their defaults from here.

Units (docs/physics.md, "Units"): length a_S, force F0 (critical load), viscosity eta0,
stress sigma0 = F0/(6 pi a_S^2), rate F0/(6 pi eta0 a_S^2), strain 1.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_serializer, model_validator


# In the stress 0 and stress inf limits the imposed stress is the force unit
# (see SimParams.stress_sim): the engine imposes this stress.
LIMIT_STRESS = 1.0


# A finite stress outside this range is its limit to within 1e-6 in the
# critical-load model (frictional fraction exp(-1/stress) per unit load), and
# its force and time scales under- or overflow: the limits are 0 and inf.
STRESS_FINITE_MIN = 1e-6
STRESS_FINITE_MAX = 1e6
# the most particles a job may have (the engine's limit, checked by SimParams)
N_PARTICLES_MAX = 200_000
STRESS_ALLOWED = (f"must be 0, inf, or a number in [{STRESS_FINITE_MIN:g}, {STRESS_FINITE_MAX:g}] "
                  "(0 and inf, YAML .inf: the frictionless and frictional limits)")


def check_stress(v: float) -> float:
    """The one range check of an imposed stress sigma/sigma0 (SimParams, the spec's grid)."""
    if math.isnan(v) or v < 0 or (0 < v < STRESS_FINITE_MIN) or (STRESS_FINITE_MAX < v < math.inf):
        raise ValueError(STRESS_ALLOWED)
    return v


def drop_unset_psd(data):
    """A serialised model without its ``psd`` key where that is None (bidisperse):
    the form written before PSDs existed (SimParams, the spec's system section)."""
    if isinstance(data, dict) and data.get("psd", 0) is None:
        del data["psd"]
    return data


class PsdParams(BaseModel):
    """A polydisperse suspension's particle size distribution, as the engine draws it.

    Size classes (3 to 200; two classes are a bidisperse suspension: delta and
    alpha) with radii in units of a_S, the small radius of the PSD's equivalent
    bidisperse mixture (matched number moments M0..M3), and the volume
    fraction of the solids in each class.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    name: str = Field(description="label of the PSD (file name or the distribution) [-]")
    radius: tuple[float, ...] = Field(description="class radii [a_S], ascending, > 0")
    volume_fraction: tuple[float, ...] = Field(description="volume fraction of the solids per class [1], sum 1")
    a_s: float = Field(gt=0.0, description="the unit a_S in length_unit: the equivalent bidisperse small radius")
    length_unit: str = Field("um", description="length unit of a_s [-]")

    @model_validator(mode="after")
    def _check(self) -> "PsdParams":
        r, x = self.radius, self.volume_fraction
        if len(r) != len(x):
            raise ValueError(f"psd: {len(r)} radii but {len(x)} volume fractions")
        if not (3 <= len(r) <= 200):
            raise ValueError(f"psd: {len(r)} size classes; must be 3 to 200 (two sizes: give delta and alpha)")
        if any(not (a > 0.0) for a in r) or any(b <= a for a, b in zip(r, r[1:])):
            raise ValueError("psd: the class radii must be > 0 and ascending")
        if any(v < 0.0 for v in x) or abs(sum(x) - 1.0) > 1e-6:
            raise ValueError("psd: the volume fractions must be >= 0 and sum to 1 within 1e-6")
        return self


def limit_of(stress: float) -> str | None:
    """Which exact limit a stress [sigma0] is: "frictionless" (0), "frictional" (inf), or None (finite)."""
    if stress == 0.0:
        return "frictionless"
    if math.isinf(stress):
        return "frictional"
    return None


class SimParams(BaseModel):
    """One state point and realization, plus the numerics to simulate it."""

    # inf (the frictional limit) is written to JSON as Infinity, not null
    # every number finite, except the stress (inf: the frictional limit)
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="constants", allow_inf_nan=False)

    # --- state point --------------------------------------------------------
    delta: float = Field(4.0, ge=1.0, le=20.0, description="size ratio a_L/a_S [1], in [1, 20]")
    alpha: float = Field(0.25, ge=0.0, le=1.0,
                         description="volume fraction of the solids that is small particles [1], in [0, 1]")
    # up to 0.85: a binary mixture of large size ratio flows well above the monodisperse
    # 0.64 (the paper's phi_J^0 is about 0.75 at delta 4); a phi above what the packing
    # protocol reaches fails with a message saying so
    phi: float = Field(0.55, gt=0.0, le=0.85, description="total solids volume fraction [1], in (0, 0.85]")
    stress: Annotated[float, AfterValidator(check_stress)] = Field(
        100.0, allow_inf_nan=True,
        description=f"imposed shear stress sigma/sigma0 [sigma0 = F0/(6 pi a_S^2)]: 0 (the frictionless limit), "
                    f"inf (the fully frictional limit) or in [{STRESS_FINITE_MIN:g}, {STRESS_FINITE_MAX:g}]")
    psd: Optional[PsdParams] = Field(
        None, description="polydisperse suspension: the size distribution the radii are drawn from; delta and "
                          "alpha are then those of its equivalent bidisperse mixture (for reference) [-]")
    n_particles: int = Field(500, ge=2, le=N_PARTICLES_MAX,
                             description=f"number of particles N [1], in [2, {N_PARTICLES_MAX}]")
    seed: int = Field(1, ge=0, description="seed of the initial configuration (and any randomness) [1], >= 0")

    # --- contact model ------------------------------------------------------
    mu: float = Field(1.0, ge=0.0, description="Coulomb friction coefficient [1], >= 0 (critical load model)")
    kn: Optional[float] = Field(None, gt=0.0, le=1e10,
                                description="normal stiffness k_n [F0/a_S^2] (force = k_n abar overlap), in (0, 1e10]; "
                                            "None: automatic from target_overlap")
    kt_ratio: float = Field(0.5, gt=0.0, le=10.0, description="tangential/normal stiffness ratio k_t/k_n [1]")
    contact_lever: Literal["contact_point", "radius"] = Field(
        "contact_point",
        description="lever arm of the tangential contact force and of the rotations in the sliding velocity [-]: "
                    "contact_point (a_i + h/2 and a_j + h/2, which sum to the centre distance: a rigidly "
                    "rotating pair keeps its spring) or radius (a_i and a_j, as LF_DEM; a rigid rotation of "
                    "an overlapping pair then stretches its spring at h W x n)")
    contact_strain_forcing: Literal["separation", "contact"] = Field(
        "separation",
        description="strain forcing and G/H/M stresslets of an overlapping pair [-]: separation (taken at the "
                    "pair's actual separation r < a_i + a_j, so that its lubrication at contact is a dashpot on "
                    "the motion relative to the strain, as LF_DEM's contact dashpot) or contact (at the contact "
                    "distance a_i + a_j, as susp before 2026-12-21: a spurious repulsion ~ rate |h| / delta_lub)")
    target_overlap: float = Field(0.03, gt=0.0, lt=0.5,
                                  description="target mean-of-largest overlap |h|/abar for automatic k_n [1]")

    # --- hydrodynamics ------------------------------------------------------
    lub_max_gap: float = Field(0.5, gt=0.0, le=2.0,
                               description="lubrication cut-off gap, in units of the pair's lubrication length [1]")
    lub_regularization: float = Field(1e-3, gt=0.0, lt=0.1,
                                      description="delta_lub: regularisation of the dimensionless gap xi [1]")

    # --- run length and numerics --------------------------------------------
    strain: float = Field(6.0, gt=0.0, description="total strain to reach [1], > 0")
    transient_strain: float = Field(2.0, ge=0.0, description="strain discarded before averaging [1], >= 0")
    integrator: Literal["euler", "ab2"] = Field(
        "euler", description="time integrator [-]: euler (explicit, first order, as LF_DEM under stress control) "
                             "or ab2 (Adams-Bashforth 2: second order, one factorisation per step, but stable "
                             "only to about half the step of Euler in dense contact networks)")
    disp_max: float = Field(2e-3, gt=0.0, lt=0.1,
                            description="largest displacement per step [smallest radius present: a_S, a_L at "
                                        "alpha 0]; 2e-3 (LF_DEM uses 1e-3 with Euler under stress control): the "
                                        "eta_r error stays ~1e-3, far below the statistical one "
                                        "(benchmarks/timestep.py)")
    output_interval: float = Field(0.01, gt=0.0, description="strain between time-series samples [1]")
    snapshot_interval: Optional[float] = Field(None, gt=0.0,
                                               description="strain between configuration snapshots [1]; None: none")
    checkpoint_interval: float = Field(0.5, gt=0.0, description="strain between checkpoints [1]")
    checkpoint_steps: int = Field(50_000, ge=1,
                                  description="also checkpoint this many steps after the last checkpoint [1], "
                                              "inside a sample if need be (its open integrals are saved): a "
                                              "creeping run, whose strain checkpoints and even samples are hours "
                                              "apart, loses little when stopped")
    max_steps: int = Field(50_000_000, ge=1, description="hard cap on the number of time steps [1]")
    jam_strain_window: float = Field(0.02, gt=0.0,
                                     description="jamming test: strain the suspension must advance [1] while the "
                                                 "solvent alone would advance jam_eta_r times as much")
    jam_eta_r: float = Field(1e5, gt=10.0,
                             description="jamming test: a mean eta_r above this over such a window means jammed [1]")
    neighbor_skin: float = Field(0.15, gt=0.0, le=5.0,
                                 description="neighbour-list skin added to the lubrication range [a_S]; small, "
                                             "because skin pairs are explicit zeros that add fill to the factorisation")

    # --- the two rate-independent limits --------------------------------------
    @property
    def limit(self) -> str | None:
        """"frictionless" at stress 0, "frictional" at stress inf, None at a finite stress."""
        return limit_of(self.stress)

    @property
    def stress_sim(self) -> float:
        """The shear stress the engine imposes, in its force unit [sigma0].

        At a finite stress the force unit is the critical load F0 and this is
        ``stress``.  In the two limits there is no F0 and eta_r does not depend
        on the stress: the imposed stress itself is the force unit
        (F = 6 pi a_S^2 sigma), so the engine imposes 1 and ``kn`` is the
        stiffness in units of 6 pi sigma a_S, i.e. a stiffness kn in a limit
        run matches ``kn x stress`` at a finite stress (LIMIT_STRESS).
        """
        return LIMIT_STRESS if self.limit else float(self.stress)

    @property
    def critical_load(self) -> float:
        """F0 in the engine's force unit: 1; inf in the frictionless limit (no
        contact ever frictional); 0 in the frictional limit (every contact
        obeys Coulomb with mu from the moment it forms)."""
        return {"frictionless": math.inf, "frictional": 0.0}.get(self.limit, 1.0)

    @model_serializer(mode="wrap")
    def _serialize(self, handler):
        # a bidisperse run's parameters serialise as before PSDs existed, so that
        # its job id, job files and checkpoints are unchanged
        return drop_unset_psd(handler(self))

    @property
    def a_max(self) -> float:
        """Radius of the largest particles the state point can hold [a_S]."""
        if self.psd is not None:
            return max(r for r, x in zip(self.psd.radius, self.psd.volume_fraction) if x > 0)
        return 1.0 if self.alpha == 1.0 else float(self.delta)

    @model_validator(mode="after")
    def _check(self) -> "SimParams":
        if self.transient_strain >= self.strain:
            raise ValueError(f"transient_strain = {self.transient_strain} must be < strain = {self.strain}")
        return self


# Parameters added after job files were first written, with the value that
# reproduces what the engine did before they existed.  A stored parameter set
# that lacks one of them was run with that value (params_from_json), and job
# ids leave them out while they hold it (susp_cli.sweep.grid.job_id), so the
# shipped jobs keep their ids.
LATER_FIELDS_NEUTRAL = {"integrator": "euler", "contact_lever": "radius", "contact_strain_forcing": "contact"}


# Parameters that change what a job writes besides its result, not the
# result itself (the engine's continued run equals an uninterrupted one):
# leaving them out of the id means changing them never reruns finished jobs.
NON_IDENTITY_FIELDS = frozenset({"checkpoint_interval", "checkpoint_steps", "snapshot_interval"})

# Floats enter a job's identity rounded to this many significant digits.  Values
# that are computed, not typed (a log-normal PSD's class radii, its equivalent
# mixture's delta and alpha), differ in their last bits between CPUs and builds
# of numpy's SIMD exp/log; unrounded, the same job got another id on another
# machine and a campaign did not resume there.  A typed value has fewer digits,
# so the rounding leaves it, and the id of every job file written before, as
# they were.  Two runs that differ by less than 1e-10 relative are the same run.
IDENTITY_DIGITS = 10


def _rounded(value):
    if isinstance(value, float):
        return float(f"{value:.{IDENTITY_DIGITS}g}") if math.isfinite(value) else value
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def identity_json(params: SimParams) -> str:
    """The canonical JSON of what a run computes: the parameters without
    NON_IDENTITY_FIELDS, without later fields that hold their neutral value
    (LATER_FIELDS_NEUTRAL), floats rounded to IDENTITY_DIGITS, sorted keys.
    Job ids hash it; a checkpoint belongs to a run when the two are equal."""
    import json

    data = params.model_dump(mode="json", exclude=set(NON_IDENTITY_FIELDS))
    for name, neutral in LATER_FIELDS_NEUTRAL.items():
        if data.get(name) == neutral:
            del data[name]
    return json.dumps(_rounded(data), sort_keys=True, separators=(",", ":"))


def params_from_json(text: str) -> SimParams:
    """SimParams from a job file's ``params_json``; fields it predates take the
    values the engine then used (LATER_FIELDS_NEUTRAL), not today's defaults."""
    import json

    data = json.loads(text)
    for name, value in LATER_FIELDS_NEUTRAL.items():
        data.setdefault(name, value)
    return SimParams.model_validate(data)
