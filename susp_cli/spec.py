"""The run spec of a campaign (``susp run SPEC.yaml``): pydantic models and the YAML loader.

A spec has five sections::

    name: delta4-quick                       # campaign name: the output goes to runs/<name>/
    system:   {n_particles: 500, mu: 1.0}    # the suspension and the contact / lubrication model
    grid:                                    # the state points: every combination is run
      delta: [4]                             # size ratio a_L/a_S [1]
      alpha: [0.0, 0.25, 0.5]                # small-particle fraction of the solids volume [1]
      phi: [0.55]                            # solids volume fraction [1]
      stress: [0.1, 1, 10, 100]              # sigma/sigma0, sigma0 = F0/(6 pi a_S^2)
      realizations: 2                        # independent initial configurations per point
    run:      {strain: 6, transient_strain: 2, seed: 1}   # run length [strain units] and seed
    execution: {workers: 2}                  # or {scheduler: "tcp://127.0.0.1:8786"}

A campaign over particle size distributions (polydisperse suspensions) lists
them under ``system.psd`` instead of giving ``grid.delta`` and ``grid.alpha``;
its jobs run over (psd, phi, stress, realization)::

    system:
      n_particles: 1000
      psd:
        - {name: ln03, lognormal: [10, 0.3], size_unit: um, n_classes: 100}   # D50 [size_unit], sigma_ln [1]
        - {name: lab, file: psd/limestone.csv}      # CSV, relative to the spec file's folder
    grid: {phi: [0.55], stress: [0, .inf]}

A campaign whose state points are not one full product (near jamming, each
branch and composition needs its own phi values) lists several grids; the
union of their combinations is run, each job once, and ``results.nc`` spans
the union of their values (points no grid names have status
``not_in_grid``)::

    grid:
      - {delta: [4], alpha: [0.25], phi: [0.66, 0.70, 0.72], stress: [0], realizations: 2}
      - {delta: [4], alpha: [0.25], phi: [0.58, 0.61, 0.63], stress: [.inf], realizations: 2}

Defaults, units, descriptions and allowed ranges of every simulation field are
taken from :class:`susp_cli.sim.params.SimParams` (the single source of truth),
so a spec, ``susp simulate`` and the engine never disagree.  Unknown keys are
errors.  Every error names the YAML path and what is allowed, e.g.
``grid.alpha[3] = 1.2: must be in [0, 1]``, and is raised as
:class:`susp_cli.errors.InputError` (exit code 2 from the CLI).

This module must not import numba: validating a spec is instant.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Optional

import annotated_types as at
import yaml
from pydantic import (AfterValidator, BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, ValidationInfo,
                      create_model, field_validator, model_serializer, model_validator)
from pydantic.fields import FieldInfo

from susp_cli.errors import InputError
from susp_cli.sim.composition import box_too_small, min_particles_for_large, psd_box_too_small
from susp_cli.sim.params import N_PARTICLES_MAX, STRESS_ALLOWED, SimParams, check_stress, drop_unset_psd

# Which SimParams fields go where in the spec (each in exactly one place).
GRID_FIELDS = ("delta", "alpha", "phi", "stress")
# The suspension and its interaction model; every other SimParams field (run
# length, seed, numerics) goes to `run`, so a new engine parameter appears in
# the spec by itself, with its default, unit and range.
SYSTEM_FIELDS = tuple(f for f in ("n_particles", "mu", "kn", "kt_ratio", "target_overlap", "lub_max_gap",
                                  "lub_regularization", "contact_lever", "contact_strain_forcing")
                      if f in SimParams.model_fields)
# psd: a campaign over size distributions has its own keys (issue 13), not a copy of the field
RUN_FIELDS = tuple(f for f in SimParams.model_fields if f not in GRID_FIELDS + SYSTEM_FIELDS + ("psd",))

SCHEDULER_RE = re.compile(r"^(tcp|tls|ucx|inproc|ws|wss)://[^\s/:]+(:\d+)?/?$")
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


def _valid_name(v: str) -> str:
    """A campaign's or a PSD's name: it names folders and coordinate labels."""
    if not NAME_RE.match(v):
        raise ValueError("must start with a letter or digit and hold only letters, digits, '.', '_', '-' "
                         "(ASCII: A-Z, a-z, 0-9)")
    return v


def _sim_field(name: str) -> FieldInfo:
    """A copy of SimParams' field (default, description with unit, range), finite floats only."""
    info = copy.deepcopy(SimParams.model_fields[name])
    if info.annotation in (float, Optional[float]):
        info.metadata.append(at.Predicate(_finite_or_none))
    return info


def _finite_or_none(v: Any) -> bool:
    return v is None or math.isfinite(v)


def _item_type(name: str):
    """The type of one grid value: SimParams' constraints; finite, except the
    stress, whose inf (YAML ``.inf``) is the frictional limit."""
    meta = SimParams.model_fields[name].metadata
    if name == "stress":  # check_stress is the whole range (SimParams uses the same)
        return Annotated[float, Field(allow_inf_nan=True), AfterValidator(check_stress)]
    return Annotated[(float, *meta, Field(allow_inf_nan=False))]


def _grid_list(name: str, optional: bool = False) -> FieldInfo:
    desc = SimParams.model_fields[name].description
    if optional:
        return Field(None, min_length=1, description=f"list of values of {desc}; every combination of the grid is "
                                                      "run; required, except with system.psd (not allowed then)")
    return Field(..., min_length=1, description=f"list of values of {desc}; every combination of the grid is run")


def _scalar_to_list(v: Any) -> Any:
    # `delta: 4` means `delta: [4]`.
    return [v] if isinstance(v, (int, float, str)) and not isinstance(v, bool) else v


class _Section(BaseModel):
    # strict: a YAML true is not the integer 1, a quoted "500" is not a number
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="constants", strict=True)


def _sim_section(name: str, doc: str, fields: tuple[str, ...], **extra) -> type[_Section]:
    """A spec section whose fields are copies of SimParams' (default, unit, range)."""
    defs = {f: (SimParams.model_fields[f].annotation, _sim_field(f)) for f in fields}
    defs.update(extra)
    return create_model(name, __base__=_Section, __doc__=doc, __module__=__name__, **defs)


PSD_SOURCES = ("file", "lognormal", "normal")
MAX_PSD_CLASSES = 200  # as model.psd.MAX_CLASSES (not imported: that module pulls in numpy at import)


class PsdSpec(_Section):
    """One particle size distribution of a campaign over PSDs (``system.psd``):
    a name and exactly one of ``file``, ``lognormal``, ``normal``."""

    name: str = Field(..., min_length=1, max_length=64,
                      description="label of the PSD [-]: the value of the psd coordinate of results.nc; letters, "
                                  "digits, '.', '_', '-'; part of each job's identity (renaming reruns its jobs)")
    file: Optional[str] = Field(None, min_length=1,
                                description="CSV of size classes [-] (columns as `susp predict psd --psd`); a "
                                            "relative path is relative to the spec file's folder")
    lognormal: Optional[list[Annotated[float, Field(allow_inf_nan=False)]]] = Field(
        None, min_length=2, max_length=2,
        description="[D50, SIGMA_LN]: log-normal volume distribution of the diameter, median D50 [size_unit] > 0 "
                    "and sigma_ln [1] in (0, 3]")
    normal: Optional[list[Annotated[float, Field(allow_inf_nan=False)]]] = Field(
        None, min_length=2, max_length=2,
        description="[MEAN, SD]: truncated normal volume distribution of the diameter [size_unit], "
                    "MEAN > 0, SD in (0, MEAN]")
    size_unit: Optional[str] = Field(None, min_length=1,
                                     description="length unit of the sizes [-]: nm, um, mm, cm or m (a CSV's "
                                                 "column may state it); None: the file's, or um")
    n_classes: int = Field(100, ge=2, le=MAX_PSD_CLASSES,
                           description="size classes of lognormal / normal [1], in [2, 200]")

    @field_validator("name")
    @classmethod
    def _check_name(cls, v: str) -> str:
        return _valid_name(v)


class _SystemBase(_Section):
    @field_validator("psd", mode="before", check_fields=False)
    @classmethod
    def _wrap_mapping(cls, v: Any) -> Any:
        return [v] if isinstance(v, dict) else v  # one PSD may be given without the list

    @model_serializer(mode="wrap")
    def _serialize(self, handler):
        # a bidisperse spec serialises as before PSDs (and min_large_spheres) existed: its results.nc's
        # spec_json is unchanged
        data = drop_unset_psd(handler(self))
        if isinstance(data, dict) and data.get("min_large_spheres", 1) == 0:
            del data["min_large_spheres"]
        if isinstance(data, dict) and data.get("max_particles", 1) is None:
            del data["max_particles"]
        return data


SystemSpec = create_model(
    "SystemSpec", __base__=_SystemBase, __module__=__name__,
    __doc__="The suspension and its interaction model (the same for every grid point).",
    **{f: (SimParams.model_fields[f].annotation, _sim_field(f)) for f in SYSTEM_FIELDS},
    psd=(Optional[list[PsdSpec]], Field(
        None, min_length=1,
        description="particle size distributions [-]: a list of {name, one of file / lognormal / normal, "
                    "size_unit, n_classes}; the campaign then runs over (psd, phi, stress, realization) "
                    "and grid.delta, grid.alpha are not given (each PSD's equivalent bidisperse mixture has its own)")),
    n_particles_by_delta=(dict[float, Annotated[(int, *SimParams.model_fields["n_particles"].metadata)]], Field(
        default_factory=dict,
        description="number of particles N [1] for particular size ratios, overriding n_particles, "
                    "e.g. {12: 12000} (larger delta needs more particles for the same number of large ones)")),
    min_large_spheres=(int, Field(
        0, ge=0, le=100000,
        description="at least this many large spheres in every box with any [1], in [0, 100000]: a (delta, "
                    "alpha) point whose n_particles (or n_particles_by_delta) holds fewer gets the smallest N "
                    "that holds them (alpha = 1, all small, and delta = 1, one size, keep their N); 0: off. N of each job is in "
                    "results.nc (n_particles, n_large) and in --dry-run")),
    max_particles=(Optional[Annotated[(int, *SimParams.model_fields["n_particles"].metadata)]], Field(
        None,
        description="the most particles min_large_spheres may ask for [1] (a point that would need more runs "
                    "at this N, with fewer large spheres: --dry-run's 'large' column says how many); "
                    "null: no bound")),
)

RunSpec = _sim_section("RunSpec", "Run length, seed and numerics of every job.", RUN_FIELDS)


class GridSpec(_Section):
    """The state points: the campaign runs every (delta, alpha, phi, stress, realization), or
    every (psd, phi, stress, realization) when ``system.psd`` lists size distributions."""

    # required without system.psd, refused with it (SweepSpec._check): a PSD has its own delta, alpha
    delta: Optional[list[_item_type("delta")]] = _grid_list("delta", optional=True)
    alpha: Optional[list[_item_type("alpha")]] = _grid_list("alpha", optional=True)
    phi: list[_item_type("phi")] = _grid_list("phi")
    stress: list[_item_type("stress")] = _grid_list("stress")
    realizations: int = Field(1, ge=1, le=1000,
                              description="number of independent initial configurations per state point [1], "
                                          "in [1, 1000]; realization r uses a seed derived from run.seed and r")
    # a realization's seed is the same at every (delta, alpha): at an exact limit the pure
    # ends alpha 0 and 1 of one realization are one packing scaled, so a line of one of
    # them starts past the other's realizations to run packings of its own
    first_realization: int = Field(0, ge=0, le=999,
                                   description="index of the first realization [1], in [0, 999]: the "
                                               "grid runs realizations first_realization ... first_realization "
                                               "+ realizations - 1 (e.g. a line that adds packings to "
                                               "another's, with seeds of their own)")

    @field_validator("first_realization")
    @classmethod
    def _check_last_index(cls, v: int, info: ValidationInfo) -> int:
        # one index range for every grid, so that the union of a list of grids is a grid too
        n = info.data.get("realizations")
        if n is not None and v + n > 1000:
            raise ValueError(f"with realizations = {n} the last index would be {v + n - 1}; indices run 0 to 999")
        return v

    @property
    def realization_indices(self) -> range:
        """The realizations this grid runs: ``first_realization`` onwards, ``realizations`` of them."""
        return range(self.first_realization, self.first_realization + self.realizations)

    @field_validator(*GRID_FIELDS, mode="before")
    @classmethod
    def _wrap_scalar(cls, v: Any) -> Any:
        return _scalar_to_list(v)

    @model_serializer(mode="wrap")
    def _serialize(self, handler):
        # a PSD campaign's grid has no delta, alpha: leave them out rather than write null
        data = handler(self)
        if isinstance(data, dict):
            for k in ("delta", "alpha"):
                if data.get(k, 0) is None:
                    del data[k]
            if data.get("first_realization") == 0:  # the default: a spec's JSON as before the key
                del data["first_realization"]
        return data


class ExecutionSpec(_Section):
    """Where the jobs run (not part of any job's identity: changing it never reruns a job)."""

    workers: Optional[int] = Field(None, ge=1, le=4096,
                                   description="local pool: number of worker processes [1]; "
                                               "None: one per core (at most one per job)")
    threads_per_worker: Optional[int] = Field(None, ge=1, le=1024,
                                              description="numba threads per worker [1]; None: cores // workers, "
                                                          "so that workers x threads <= cores")
    scheduler: Optional[str] = Field(None,
                                     description="address of a dask.distributed scheduler, e.g. "
                                                 "'tcp://10.0.0.5:8786'; None: the local process pool")
    # costliest first keeps a pool or cluster busy to the end; a campaign run a
    # few hours at a time on one core wants whole grid lines (one fit each) done first,
    # or a first pass over every point (one realization) before any point is repeated
    order: Literal["cost", "grid", "realization"] = Field("cost",
                                           description="order in which jobs start (after those resuming "
                                                       "from a checkpoint): 'cost', costliest first (the "
                                                       "shortest wall time on many workers); 'grid', the "
                                                       "order of the spec, grid line by grid line as "
                                                       "--dry-run lists them (finished lines can be fitted "
                                                       "while the rest runs); 'realization', realization "
                                                       "0 of every point in the spec's order, then "
                                                       "realization 1, and so on (a whole first pass to "
                                                       "fit before the repeats)")

    @field_validator("scheduler")
    @classmethod
    def _check_scheduler(cls, v: Optional[str]) -> Optional[str]:
        if v is not None and not SCHEDULER_RE.match(v):
            raise ValueError("must be a dask scheduler address such as tcp://HOST:PORT")
        return v


class SweepSpec(_Section):
    """A campaign: the grid of state points, the system, the run length and where to run."""

    name: str = Field(..., min_length=1, max_length=100,
                      description="campaign name: letters, digits, '.', '_', '-' (the default output folder "
                                  "is runs/<name>/)")
    system: SystemSpec = Field(default_factory=SystemSpec, description="the suspension and its interaction model")
    grid: GridSpec = Field(..., description="the state points: one grid (every combination is run) or a list of "
                                            "grids (the union of their combinations is run, each job once)")
    # the blocks of a grid given as a list (None: one grid); filled from `grid` by _split_grid, never typed
    grid_blocks: Optional[list[GridSpec]] = Field(None, description="set from a list under grid; not a spec key")
    run: RunSpec = Field(default_factory=RunSpec, description="run length, seed and numerics")
    execution: ExecutionSpec = Field(default_factory=ExecutionSpec, description="where the jobs run")

    @field_validator("name")
    @classmethod
    def _check_name(cls, v: str) -> str:
        return _valid_name(v)

    @model_validator(mode="before")
    @classmethod
    def _split_grid(cls, data: Any) -> Any:
        """A list under ``grid``: validate each block (errors named ``grid[i].key``), keep them
        as ``grid_blocks`` and put their union (every value of any block) under ``grid``."""
        if not isinstance(data, dict):
            return data
        if "grid_blocks" in data:
            raise ValueError(_MODEL_ERROR_MARK + "grid_blocks: unknown key; allowed keys: "
                             + ", ".join(k for k in cls.model_fields if k not in HIDDEN_FIELDS))
        raw = data.get("grid")
        if not isinstance(raw, list):
            return data
        if not raw:
            raise ValueError(_MODEL_ERROR_MARK + "grid: must not be an empty list; a mapping {delta, alpha, phi, "
                             "stress, realizations} or a list of such mappings")
        blocks, msgs = [], []
        for i, block in enumerate(raw):
            if not isinstance(block, dict):
                msgs.append(f"grid[{i}] = {_fmt(block)}: must be a mapping with keys "
                            f"{', '.join(GridSpec.model_fields)}")
                continue
            try:
                blocks.append(GridSpec.model_validate(block))
            except ValidationError as exc:
                for err in exc.errors():
                    m = _message({**err, "loc": ("grid", i, *err["loc"])})
                    if m not in msgs:
                        msgs.append(m)
        if msgs:
            raise ValueError(_MODEL_ERROR_MARK + "; ".join(msgs))
        union = {}
        for key in GRID_FIELDS:
            given = [getattr(b, key) for b in blocks if getattr(b, key) is not None]
            if given:
                union[key] = sorted({v for values in given for v in values})
        # the union spans every block's realizations (a gap between blocks is not in any grid)
        first = min(b.first_realization for b in blocks)
        union["first_realization"] = first
        union["realizations"] = max(b.realization_indices.stop for b in blocks) - first
        return {**data, "grid": GridSpec.model_validate(union), "grid_blocks": blocks}

    @model_serializer(mode="wrap")
    def _serialize(self, handler):
        # as typed: one grid, or the list of blocks under grid
        data = handler(self)
        if isinstance(data, dict):
            blocks = data.pop("grid_blocks", None)
            if blocks is not None:
                data["grid"] = blocks
        return data

    # the size distributions of system.psd, read and resolved once at load time (see psd_points)
    _psd_points: list = PrivateAttr(default_factory=list)

    @model_validator(mode="after")
    def _check(self, info: ValidationInfo) -> "SweepSpec":
        errors = []
        psd = self.system.psd
        for where, block in self._named_blocks():
            for key in ("delta", "alpha"):
                if psd is None and getattr(block, key) is None:
                    errors.append(f"{where}.{key}: missing ({GridSpec.model_fields[key].description})")
                elif psd is not None and getattr(block, key) is not None:
                    errors.append(f"{where}.{key}: not with system.psd (each PSD's equivalent bidisperse {key} is "
                                  f"computed from it); remove {where}.{key} or system.psd")
        if psd is not None:
            if self.system.n_particles_by_delta:
                errors.append("system.n_particles_by_delta: not with system.psd (a campaign over PSDs uses "
                              "system.n_particles for every PSD)")
            for key in ("min_large_spheres", "max_particles"):
                if getattr(self.system, key):
                    errors.append(f"system.{key}: not with system.psd (a PSD has no two sizes; a "
                                  "campaign over PSDs uses system.n_particles for every PSD)")
        if errors:
            raise ValueError(_MODEL_ERROR_MARK + "; ".join(errors))
        n_jobs = 0
        for where, block in self._named_blocks():
            names, sizes = self.grid_shape(block)
            n_jobs += math.prod(sizes)
            if n_jobs > MAX_JOBS:
                errors.append(f"{where}: {n_jobs:.3g} jobs ({' x '.join(f'{n} {k}' for n, k in zip(sizes, names))}"
                              f"{' in this and the grids before it' if self.grid_blocks else ''}): "
                              f"at most {MAX_JOBS} in one spec; split the campaign into several specs")
                raise ValueError(_MODEL_ERROR_MARK + "; ".join(errors))
        for where, block in self._named_blocks():
            for key in GRID_FIELDS:
                values = getattr(block, key) or []
                seen = set()
                for i, v in enumerate(values):
                    if v in seen:
                        errors.append(f"{where}.{key}[{i}] = {_fmt(v)}: duplicate value (each value once)")
                    seen.add(v)
        if self.system.max_particles is not None and not self.system.min_large_spheres and psd is None:
            errors.append(f"system.max_particles = {self.system.max_particles}: bounds the N that "
                          "system.min_large_spheres asks for; set system.min_large_spheres too, or leave it out")
        if self.run.transient_strain >= self.run.strain:
            if "transient_strain" in self.run.model_fields_set:
                errors.append(f"run.transient_strain = {_fmt(self.run.transient_strain)}: must be < run.strain "
                              f"= {_fmt(self.run.strain)}")
            else:  # a short run that left the default in place: name the key written
                errors.append(f"run.strain = {_fmt(self.run.strain)}: must exceed run.transient_strain, the strain "
                              f"discarded before averaging ({_fmt(self.run.transient_strain)} by default); give "
                              f"run.transient_strain in [0, {_fmt(self.run.strain)})")
        for d in self.system.n_particles_by_delta:
            if d not in self.grid.delta:
                errors.append(f"system.n_particles_by_delta.{_fmt(d)}: not in grid.delta "
                              f"({', '.join(map(_fmt, self.grid.delta))})")
        if psd is not None and not errors:
            base = Path((info.context or {}).get("base", "."))
            errors += self._read_psds(base)
        if not errors:
            errors += self._box_errors()
        if errors:
            # Plain ValueError text is turned into the path-named message by load_spec.
            raise ValueError(_MODEL_ERROR_MARK + "; ".join(errors))
        return self

    def _read_psds(self, base: Path) -> list[str]:
        """Read every PSD of system.psd (files relative to ``base``, the spec's folder) into
        its SimParams fields (``sim.polydisperse.psd_state_point``); the errors, path-named."""
        from susp_cli.model.psd import lognormal_psd, normal_psd, read_psd_csv
        from susp_cli.sim.polydisperse import psd_state_point

        errors, points, seen = [], [], {}
        for i, entry in enumerate(self.system.psd):
            where = f"system.psd[{i}]"
            if entry.name in seen:
                errors.append(f"{where}.name = {entry.name!r}: duplicate name (also system.psd[{seen[entry.name]}]); "
                              "each PSD needs its own name")
                continue
            seen[entry.name] = i
            given = [k for k in PSD_SOURCES if getattr(entry, k) is not None]
            if len(given) != 1:
                errors.append(f"{where}: give exactly one of {', '.join(PSD_SOURCES)} "
                              f"(got {', '.join(given) if given else 'none'})")
                continue
            unit_option = f"{where}.size_unit"
            try:
                if entry.file is not None:
                    path = Path(entry.file)
                    path = path if path.is_absolute() else base / path
                    try:
                        dist = read_psd_csv(str(path), entry.size_unit, option=f"{where}.file", unit_option=unit_option)
                    except InputError as exc:
                        # the reader names the path it opened; say it as the spec wrote it
                        raise InputError(str(exc).replace(f"= {path}", f"= {entry.file}")) from None
                elif entry.lognormal is not None:
                    dist = lognormal_psd(*entry.lognormal, n_classes=entry.n_classes, size_unit=entry.size_unit,
                                         option=f"{where}.lognormal", unit_option=unit_option)
                else:
                    dist = normal_psd(*entry.normal, n_classes=entry.n_classes, size_unit=entry.size_unit,
                                      option=f"{where}.normal", unit_option=unit_option)
                fields = psd_state_point(dist)
            except (InputError, ValueError) as exc:
                errors.append(str(exc).splitlines()[0])
                continue
            if "psd" in fields:  # the label of the coordinate is the PSD's name in the job files too
                fields["psd"] = fields["psd"].model_copy(update={"name": entry.name})
            why = psd_point_refusal(fields, **self._fixed_fields(), phi=self.grid.phi[0], stress=self.grid.stress[0])
            if why:
                errors.append(f"{where} ({entry.name}): {why}")
                continue
            points.append(PsdPoint(name=entry.name, index=i, fields=fields, distribution=dist))
        self._psd_points = points
        return errors

    def _box_errors(self) -> list[str]:
        """The engine refuses a box too small for its largest spheres: say so for the
        first grid point of each size ratio (or PSD) where that happens, before any job runs."""
        errors = []
        if self.system.psd is not None:
            from susp_cli.sweep.seeds import realization_seed

            n = self.system.n_particles
            # the box side falls with phi and the radii drawn do not depend on it: the largest phi is the test
            phi = max(self.grid.phi)
            for pt in self._psd_points:
                pp = pt.fields.get("psd")
                # the realizations some grid runs (the union's range may have gaps between grids)
                for r in sorted({r for b in self.blocks for r in b.realization_indices}):
                    seed = realization_seed(self.run.seed, r)
                    if pp is None:  # a two-class PSD is a bidisperse suspension
                        why = box_too_small(n, pt.fields["alpha"], pt.fields["delta"], phi)
                    else:
                        why = psd_box_too_small(n, pp.radius, pp.volume_fraction, phi, seed)
                    if why:
                        errors.append(f"system.n_particles = {n}: {why.removeprefix('box too small: ')} "
                                      f"(system.psd[{pt.index}] {pt.name}, phi {_fmt(phi)}, realization {r})")
                        break
            return errors
        phis: dict[tuple[float, float], set] = {}  # (delta, alpha) -> every phi a grid runs it at
        for block in self.blocks:
            for d in block.delta:
                for a in block.alpha:
                    phis.setdefault((d, a), set()).update(block.phi)
        for d in self.grid.delta:
            for a in self.grid.alpha:
                if (d, a) not in phis:
                    continue
                n = self.n_particles_for(d, a)
                if n > N_PARTICLES_MAX:
                    errors.append(f"system.min_large_spheres = {self.system.min_large_spheres}: needs N = {n} at "
                                  f"delta {_fmt(d)}, alpha {_fmt(a)}, above the engine's {N_PARTICLES_MAX}; ask for fewer "
                                  "large spheres or leave out this alpha")
                    continue
                why = next(filter(None, (box_too_small(n, a, d, p) for p in sorted(phis[d, a], reverse=True))), None)
                if why:
                    key = (f"system.n_particles_by_delta.{_fmt(d)}" if d in self.system.n_particles_by_delta
                           else "system.n_particles")
                    errors.append(f"{key} = {n}: {why.removeprefix('box too small: ')} (grid point delta "
                                  f"{_fmt(d)}, alpha {_fmt(a)}; set system.n_particles_by_delta for this delta)")
                    break
        return errors

    # ------------------------------------------------------------------ helpers
    @property
    def is_psd(self) -> bool:
        """Whether the campaign runs over particle size distributions (system.psd)."""
        return self.system.psd is not None

    @property
    def psd_points(self) -> list["PsdPoint"]:
        """The PSDs of system.psd in spec order, resolved (empty for a bidisperse campaign)."""
        return list(self._psd_points)

    @property
    def blocks(self) -> list[GridSpec]:
        """The grids whose combinations the campaign runs: the one grid, or the list under grid."""
        return list(self.grid_blocks) if self.grid_blocks is not None else [self.grid]

    def _named_blocks(self) -> list[tuple[str, GridSpec]]:
        """Each grid with its YAML path (``grid``, or ``grid[i]`` in a list)."""
        if self.grid_blocks is None:
            return [("grid", self.grid)]
        return [(f"grid[{i}]", b) for i, b in enumerate(self.grid_blocks)]

    def grid_shape(self, block: GridSpec | None = None) -> tuple[tuple[str, ...], list[int]]:
        """Names and lengths of the job dimensions of ``block`` (default: ``grid``, the
        union of the blocks; realizations last)."""
        g = self.grid if block is None else block
        names = (("psd",) if self.is_psd else ("delta", "alpha")) + ("phi", "stress", "realizations")
        comp = [len(self.system.psd)] if self.is_psd else [len(g.delta), len(g.alpha)]
        return names, comp + [len(g.phi), len(g.stress), g.realizations]

    def n_particles_for(self, delta: float, alpha: float | None = None) -> int:
        """Number of particles N [1] used at size ratio ``delta`` (and, with
        system.min_large_spheres, small-particle fraction ``alpha``)."""
        n = int(self.system.n_particles_by_delta.get(delta, self.system.n_particles))
        # at delta 1 the "large" spheres are the small ones: no environment of a large sphere to sample
        if alpha is not None and self.system.min_large_spheres and delta != 1.0:
            need = min_particles_for_large(self.system.min_large_spheres, alpha, delta)
            if self.system.max_particles is not None:
                need = min(need, self.system.max_particles)
            n = max(n, need)
        return n

    def _fixed_fields(self) -> dict:
        fields = {k: getattr(self.system, k) for k in SYSTEM_FIELDS}
        fields.update({k: getattr(self.run, k) for k in RUN_FIELDS})
        return fields

    def sim_params(self, delta: float, alpha: float, phi: float, stress: float, seed: int,
                   psd: Any = None) -> SimParams:
        """The resolved parameters of one job (the seed already derived for its realization).

        ``psd``: a ``sim.params.PsdParams`` (a PSD campaign; ``delta``, ``alpha`` [1] are then its
        equivalent bidisperse mixture's, and N is system.n_particles)."""
        fields = self._fixed_fields()
        fields.update(delta=delta, alpha=alpha, phi=phi, stress=stress, seed=seed,
                      n_particles=self.system.n_particles if self.is_psd else self.n_particles_for(delta, alpha))
        if psd is not None:
            fields["psd"] = psd
        return SimParams(**fields)


class PsdPoint(BaseModel):
    """One PSD of a campaign, resolved: its name, its index in system.psd, its SimParams
    fields (``psd``, ``delta``, ``alpha``: ``sim.polydisperse.psd_state_point``) and the distribution
    (``model.psd.PSD``, lengths in its own unit)."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)

    name: str
    index: int
    fields: dict
    distribution: Any


_MODEL_ERROR_MARK = "\x00spec:"
# fields of the models that are not spec keys (SweepSpec.grid_blocks is filled from a list under grid)
HIDDEN_FIELDS = frozenset({"grid_blocks"})
# Jobs in one spec at most: the paper's whole campaign is ~25,000; a grid far
# beyond is a typo, and its job list alone would take minutes to build.
MAX_JOBS = 100_000

# ----------------------------------------------------------------------------- error messages


def _fmt(v: Any) -> str:
    # a value as YAML spells it (true, null), not as Python does (True, None)
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return repr(v)
    return str(v)


def _path(loc: tuple) -> str:
    out = ""
    for i, part in enumerate(loc):
        if isinstance(part, (int, float)) and i > 0 and loc[i - 1] == "n_particles_by_delta":
            out += f".{_fmt(part)}"  # a mapping key, not a list index
        elif isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + ("grid" if part == "grid_blocks" and i == 0 else str(part))
    return out or "(top level)"


def psd_point_refusal(fields: dict, **other) -> str | None:
    """Why the engine refuses the state point of a PSD (``fields`` from
    ``polydisperse.psd_state_point``, with the run's ``other`` SimParams fields),
    or None: its equivalent bidisperse mixture must be one it takes (delta <= 20, ...).
    Shared by the spec's ``system.psd`` and ``susp simulate --psd``."""
    try:
        SimParams(**other, **fields)
    except ValidationError as exc:
        why = "; ".join(f"{e['loc'][0]} = {_fmt(e['input'])}: "
                        + (_bounds_text(SimParams.model_fields[e['loc'][0]].metadata, False)
                           if e["loc"] and e["loc"][0] in SimParams.model_fields else e["msg"])
                        for e in exc.errors())
        return (f"its equivalent bidisperse mixture (delta {fields['delta']:.4g}, alpha {fields['alpha']:.4g}) "
                f"is not a state point the engine takes: {why}")
    return None


def _bounds_text(metadata: list, is_int: bool) -> str:
    lo = hi = None
    lo_open = hi_open = False
    for m in metadata:
        if isinstance(m, at.Ge):
            lo, lo_open = m.ge, False
        elif isinstance(m, at.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, at.Le):
            hi, hi_open = m.le, False
        elif isinstance(m, at.Lt):
            hi, hi_open = m.lt, True
    kind = "an integer" if is_int else "a finite number"
    if lo is None and hi is None:
        return f"must be {kind}"
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    if is_int:
        return f"must be an integer in {left}{lo_s}, {hi_s}{right}"
    return f"must be a number in {left}{lo_s}, {hi_s}{right}"


def _field_at(loc: tuple) -> tuple[type[BaseModel] | None, FieldInfo | None]:
    """The model and field that a pydantic error location points at (list indices skipped)."""
    model: type[BaseModel] | None = SweepSpec
    info = None
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return model, None
        info = model.model_fields[part]
        model = _model_in(info.annotation)
    return model, info


def _model_in(ann: Any) -> type[BaseModel] | None:
    """The spec model an annotation holds (``PsdSpec`` of ``Optional[list[PsdSpec]]``), or None."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for arg in typing.get_args(ann):
        model = _model_in(arg)
        if model is not None:
            return model
    return None


def _allowed(loc: tuple) -> str | None:
    """What a value at ``loc`` must be, in words, from the field's constraints."""
    _, info = _field_at(loc)
    if info is None:
        return None
    leaf = [p for p in loc if not isinstance(p, int)][-1]
    in_list = isinstance(loc[-1], int)
    if leaf in GRID_FIELDS:
        meta = SimParams.model_fields[leaf].metadata
        text = _bounds_text(meta, False)
        if leaf == "stress":
            text = STRESS_ALLOWED
        return text if in_list else f"must be a list of numbers, each {text.removeprefix('must be ')}"
    if leaf == "n_particles_by_delta":
        if in_list:  # a value (pydantic gives the dict key as the last location part)
            return _bounds_text(SimParams.model_fields["n_particles"].metadata, True)
        return "must be a mapping {size ratio in grid.delta: number of particles}"
    if leaf == "psd" and not in_list:
        return ("must be a list of mappings {name, one of file / lognormal / normal, size_unit, n_classes} "
                "(at least one)")
    if leaf in ("lognormal", "normal"):
        return "must be a list of two finite numbers " + info.description.split(":")[0]
    ann = info.annotation
    if typing.get_origin(ann) is Literal:
        return "must be one of " + ", ".join(repr(v) for v in typing.get_args(ann))
    is_int = ann in (int, Optional[int])
    if ann in (int, float, Optional[float], Optional[int]):
        text = _bounds_text(info.metadata, is_int)
        if ann in (Optional[float], Optional[int]):
            text += " or null"
        return text
    if ann in (str, Optional[str]):
        return (info.description or "must be a string")
    return None


def _message(err: dict) -> str:
    loc = tuple(err["loc"])
    typ = err["type"]
    # A model-level check raised its own path-named text.
    msg = err.get("msg", "")
    if _MODEL_ERROR_MARK in msg:
        return msg.split(_MODEL_ERROR_MARK, 1)[1]
    if "[key]" in loc:
        path = _path(tuple(p for p in loc if p != "[key]"))
        return f"{path}: the key must be a size ratio listed in grid.delta"
    # Union/dict validators put the type name in the location; drop it.
    loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p in ("int", "float", "str", "none"))))
    path = _path(loc)
    if typ == "extra_forbidden":
        model, _ = _field_at(loc[:-1])
        allowed = [k for k in model.model_fields if k not in HIDDEN_FIELDS] if model is not None else []
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        return f"{path}: unknown key{hint}; allowed keys: {', '.join(allowed)}"
    if typ == "missing":
        _, info = _field_at(loc)
        desc = f" ({info.description})" if info is not None and info.description else ""
        return f"{path}: missing{desc}"
    value = err.get("input")
    allowed = _allowed(loc)
    if typ == "string_type" and isinstance(value, (bool, int, float)):
        # YAML reads 2024, 1e3 or yes as a number or a boolean, not as the text typed
        kind = "a true/false" if isinstance(value, bool) else "a number"
        return f"{path} = {_fmt(value)}: must be text, and YAML reads this as {kind}: put it in quotes " \
               f"(\"{_fmt(value)}\")"
    if typ in ("model_type", "model_attributes_type", "dict_type"):
        model, _ = _field_at(loc)
        keys = f" with keys {', '.join(k for k in model.model_fields if k not in HIDDEN_FIELDS)}" if model is not None else ""
        return f"{path} = {_fmt(value)}: must be a mapping{keys}"
    if typ == "too_short" and allowed and not value:
        return f"{path}: must not be empty; {allowed}"
    if typ == "finite_number" and allowed:
        return f"{path} = {_fmt(value)}: {allowed}"
    if typ in ("string_too_short", "string_too_long"):
        # the field's description says what the text means, not how long it may be
        _, info = _field_at(loc)
        lo = next((m.min_length for m in info.metadata if isinstance(m, at.MinLen)), 0) if info else 0
        hi = next((m.max_length for m in info.metadata if isinstance(m, at.MaxLen)), None) if info else None
        most = f"at most {hi} characters" if hi is not None else ""
        if not value and lo <= 1:
            size = "must not be empty" + (f" and hold {most}" if most else "")
        else:
            size = f"has {len(value)} characters; must hold {lo} to {hi}" if most else \
                f"has {len(value)} characters; must hold at least {lo}"
        return f"{path} = {_fmt(value)}: {size}" + (f"; {allowed}" if allowed else "")
    if typ == "value_error":
        text = msg.removeprefix("Value error, ")
        return f"{path} = {_fmt(value)}: {text}"
    if allowed:
        return f"{path} = {_fmt(value)}: {allowed}"
    return f"{path} = {_fmt(value)}: {msg}"


def format_validation_error(exc: ValidationError, source: str | None = None) -> str:
    """One line naming every bad YAML path and what it allows."""
    msgs = []
    for err in exc.errors():
        m = _message(err)
        if m not in msgs:
            msgs.append(m)
    text = "; ".join(msgs)
    return f"{source}: {text}" if source else text


# ----------------------------------------------------------------------------- loading


def parse_spec(data: Any, source: str | None = None, base: str | Path | None = None) -> SweepSpec:
    """Validate a spec given as a (YAML-loaded) mapping; raise InputError on any problem.

    ``base``: the folder relative PSD file paths (system.psd[i].file) are read from
    (load_spec: the spec file's folder; default the current folder)."""
    prefix = f"{source}: " if source else ""
    if not isinstance(data, dict):
        raise InputError(f"{prefix}a run spec must be a YAML mapping with keys "
                         f"{', '.join(k for k in SweepSpec.model_fields if k not in HIDDEN_FIELDS)} (see configs/example.yaml)")
    try:
        return SweepSpec.model_validate(data, context={"base": str(base) if base is not None else "."})
    except ValidationError as exc:
        raise InputError(format_validation_error(exc, source)) from None


class _SpecLoader(yaml.SafeLoader):
    """PyYAML's safe loader with what a spec needs of YAML 1.2: ``1e4`` is a
    number (PyYAML, YAML 1.1, reads it as the string "1e4"); a number too
    large for a double is refused, not read as inf (only ``.inf`` means the
    frictional limit); a key given twice in one mapping is refused, not
    silently replaced by its last value."""


# YAML 1.2 core schema floats, exponent without a dot included
_FLOAT_12 = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$"
                       r"|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$")
_SpecLoader.yaml_implicit_resolvers = {k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
                                       for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_SpecLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = loader.construct_scalar(node)
    value = yaml.SafeLoader.construct_yaml_float(loader, node)
    if re.fullmatch(r"[-+]?[0-9]+[eE]\+?[0-9]+", text) and value.is_integer() and abs(value) < 2 ** 53:
        return int(value)  # 1e3 particles is the integer 1000 (a float field takes it too)
    if math.isinf(value) and "inf" not in text.lower():
        raise yaml.constructor.ConstructorError(None, None, f"{text}: too large for a number (at most ~1.8e308; "
                                                "write .inf for infinity)", node.start_mark)
    return value


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # "<<: *anchor" merges a mapping; a key written here overrides what it brings
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r} appears twice in one mapping (first at line {seen[key] + 1})",
                key_node.start_mark)
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_SpecLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)
_SpecLoader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)


def load_spec(path: str | Path) -> tuple[SweepSpec, str]:
    """Read and validate a YAML run spec; return it with the file's text (kept as provenance)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"SPEC = {path}: no such file (a YAML run spec; see configs/example.yaml)")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"SPEC = {path}: not a text file (byte {exc.start} is not UTF-8); "
                         "a run spec is YAML text, see configs/example.yaml") from None
    try:
        data = yaml.load(text, Loader=_SpecLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{path}: not valid YAML{where}: {problem}") from None
    return parse_spec(data, str(path), base=p.parent), text


def describe_spec() -> str:
    """A plain-text reference of every spec key, with its default and unit (for --help and docs)."""
    lines = []
    for section, model in (("system", SystemSpec), ("grid", GridSpec), ("run", RunSpec),
                           ("execution", ExecutionSpec)):
        lines.append(f"{section}:")
        for key, info in model.model_fields.items():
            default = "required" if info.is_required() else f"default {_fmt(info.get_default(call_default_factory=True))}"
            lines.append(f"  {key}: {info.description} ({default})")
    return "\n".join(lines)
