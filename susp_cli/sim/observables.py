"""The engine's outputs, declared once: the table every other place is built from.

Two tables:

* :data:`ACCUMULATORS`: what the time loop integrates within a sample (one
  ``output_interval`` of strain): their order and sizes give the
  accumulator layout of :mod:`susp_cli.sim.engine` (``A_*`` offsets,
  ``N_ACC``) and, for the ``weighted`` ones, the per-step observable vector
  that the integrator extrapolates (``N_OBS``);
* :data:`OBSERVABLES`: every output variable, with its units and long name,
  how one sample's value is computed from that sample's integrals
  (``sample``: the job file's time series ``ts_<name>``), and how the job's
  steady-state summary is formed (``steady``: the strain- or time-weighted
  mean of the samples after the transient, or a function; ``sem``: also a
  block-averaged standard error ``<name>_sem``; ``final``: a value of the
  final state; ``jammed``: the value of a jammed run).

From them: the sample columns (:func:`sample_fields`, ``engine.SAMPLE_FIELDS``),
one sample (:func:`sample_row`, ``Simulation._close_sample``), the summary
(:func:`steady_summary`, ``engine.summarize``), the summary variables of the
job files and of ``results.nc`` (:func:`summary_vars`, ``schema.SUMMARY_VARS``)
and the attributes of the time series (:func:`series_vars`).  Adding an output
computed from the existing integrals is one entry here; a new integral is one
entry in ACCUMULATORS plus the line of ``Simulation.step`` that computes it.

The order of the sampled entries is the column order of a run's samples (in
checkpoints too): a new sampled entry goes at the end of its group or, where
it must go elsewhere, older checkpoints are refused rather than misread
(``jobrun.inspect_checkpoint`` compares the stored column names).

Units are the code's (stress sigma0 = F0/(6 pi a_S^2), viscosity eta0,
length a_S, ...; see :mod:`susp_cli.schema` for how they are stored in CF form).
This module imports neither numba nor the kernels, so that the schema can
use it anywhere.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from susp_cli.sim import polydisperse  # numpy only: the moments of a sample's radii

#: Size classes of the stress split.  The per-pair-class accumulators hold the
#: pairs of three size classes in the order PAIR_CLASSES (``stress.pair_classes``).
#: A polydisperse suspension (a PSD) books three volume-equal classes, F (fine),
#: M (medium) and C (coarse) (``sim.polydisperse.size_classes``); a bidisperse
#: one books its small spheres as class 0 and its large ones as class 2, so its
#: SS, LS, LL pairs are the FF, FC, CC entries and the split stays exactly
#: small-small, large-small, large-large.  ``state.size_classes`` says which.
SIZE_CLASSES = ("F", "M", "C")
PAIR_CLASSES = ("FF", "FM", "FC", "MM", "MC", "CC")
#: the pair classes of a bidisperse suspension, and where they are booked
CLASSES = ("SS", "LS", "LL")
BIDISPERSE_PAIR_INDEX = {"SS": 0, "LS": 2, "LL": 5}
#: the class scheme of a run (``SimState.size_classes``) -> its pair classes and their accumulator index
SCHEMES = {"SL": tuple(BIDISPERSE_PAIR_INDEX.items()),
           "FMC": tuple((k, i) for i, k in enumerate(PAIR_CLASSES))}
N_PAIR_CLASSES = len(PAIR_CLASSES)
#: components of the particle stress in the order the kernels store them (``lubrication.XX`` ...)
SIGMA_COMPONENTS = ("xx", "xy", "xz", "yy", "yz", "zz")
_XX, _YY, _ZZ = (SIGMA_COMPONENTS.index(c) for c in ("xx", "yy", "zz"))


# ----------------------------------------------------------------------------- accumulators


@dataclass(frozen=True)
class Accumulator:
    """One block of the per-sample accumulator: ``size`` numbers."""

    name: str
    size: int
    doc: str
    weighted: bool = False  # a per-step observable that the integrator weights (AB2), integrated over time


ACCUMULATORS: tuple[Accumulator, ...] = (
    Accumulator("time", 1, "time: sum of dt"),
    Accumulator("strain", 1, "strain: sum of shear_rate dt"),
    Accumulator("sigma", 6, "particle stress (xx xy xz yy yz zz) [sigma0], time integral", weighted=True),
    Accumulator("hydro", N_PAIR_CLASSES, "xy lubrication stress per pair class (PAIR_CLASSES) [sigma0], "
                                         "time integral", weighted=True),
    Accumulator("contact", N_PAIR_CLASSES, "xy contact stress per pair class [sigma0], time integral",
                weighted=True),
    Accumulator("contact_driven", 1, "xy contact + lubrication stress of the contact-driven velocities "
                                     "[sigma0], time integral", weighted=True),
    Accumulator("contacts", N_PAIR_CLASSES, "number of contacts per pair class, time integral"),
    Accumulator("frictional", N_PAIR_CLASSES, "number of frictional contacts per pair class, time integral"),
    Accumulator("overlap_sum", 1, "per-step largest overlap |h|/a_bar, time integral"),
    Accumulator("overlap_max", 1, "largest overlap |h|/a_bar in the sample (a maximum)"),
    Accumulator("steps", 1, "number of steps"),
)


def accumulator_layout(accumulators=None) -> dict[str, slice]:
    """name -> slice of the accumulator vector, in table order."""
    out, k = {}, 0
    for a in accumulators or ACCUMULATORS:
        out[a.name] = slice(k, k + a.size)
        k += a.size
    return out


def observable_layout(accumulators=None) -> dict[str, slice]:
    """name -> slice of the per-step observable vector (the ``weighted`` accumulators, in order)."""
    return accumulator_layout([a for a in accumulators or ACCUMULATORS if a.weighted])


class SampleIntegrals:
    """One sample's integrals, as the ``sample`` functions of the table see them.

    ``t``/``g``: time and strain of the sample; ``raw(name)``: an accumulator
    block as stored; ``per_time(name)``/``per_strain(name)``: the block divided
    by the sample's time/strain (NaN where the sample has no strain); scalars
    for blocks of one number.  ``state`` is the engine state at the end of the
    sample, ``stress`` the imposed stress in the engine's unit, ``n`` the number
    of particles.
    """

    def __init__(self, acc: np.ndarray, layout: dict[str, slice], state: Any, stress: float, n: int):
        self._acc, self._layout = acc, layout
        self.state, self.stress, self.n = state, stress, n
        self.t = acc[layout["time"].start]
        self.g = acc[layout["strain"].start]
        self._cache: dict = {}

    def raw(self, name: str):
        sl = self._layout[name]
        return self._acc[sl.start] if sl.stop - sl.start == 1 else self._acc[sl]

    def per_time(self, name: str):
        key = ("t", name)
        if key not in self._cache:
            self._cache[key] = self.raw(name) / self.t
        return self._cache[key]

    def per_strain(self, name: str):
        key = ("g", name)
        if key not in self._cache:
            sl = self._layout[name]
            size = sl.stop - sl.start
            if self.g > 0:
                self._cache[key] = self.raw(name) / self.g
            else:
                self._cache[key] = np.nan if size == 1 else np.full(size, np.nan)
        return self._cache[key]


# ----------------------------------------------------------------------------- steady state


@dataclass
class SteadyState:
    """The samples of a finished run, as the ``steady``/``jammed`` functions of the table see them.

    ``S``: the samples (columns :func:`sample_fields`); ``dt``/``dg``: time and
    strain of each sample; ``sel``: the samples after the transient; ``T``/``G``:
    their total time and strain.
    """

    params: Any
    state: Any
    S: np.ndarray
    fields: tuple[str, ...]
    dt: np.ndarray
    dg: np.ndarray
    sel: np.ndarray | None = None
    T: float = math.nan
    G: float = math.nan

    def column(self, name: str) -> np.ndarray:
        return self.S[:, self.fields.index(name)]

    def series(self, name: str) -> np.ndarray:
        """The steady-state samples of ``name``."""
        return self.S[self.sel, self.fields.index(name)]

    def weights(self, kind: str) -> np.ndarray:
        """The steady-state samples' strains (``"strain"``) or times (``"time"``)."""
        return {"strain": self.dg, "time": self.dt}[kind][self.sel]

    def mean(self, name: str, kind: str) -> float:
        """The strain- or time-weighted steady-state mean of ``name``."""
        return float(np.sum(self.series(name) * self.weights(kind)) / (self.G if kind == "strain" else self.T))


def steady_samples(strain_end: np.ndarray, transient_strain: float) -> np.ndarray:
    """The samples of the steady state: those that start at or past ``transient_strain``.

    A sample starts where the one before it ended (the first at 0) and ends at
    the first step past its nominal boundary, so its end overshoots that
    boundary by up to a step's strain: the end alone cannot tell the sample
    that ends at the transient from the first one after it.  1e-9 absorbs the
    round-off of a boundary that is the transient itself.
    """
    strain_end = np.asarray(strain_end, float)
    start = np.concatenate([[0.0], strain_end[:-1]])
    return start >= transient_strain - 1e-9


def steady_halves(strain_end: np.ndarray, values: np.ndarray, transient_strain: float) -> tuple[float, float]:
    """Strain-weighted means of a sample series over the first and the second half
    of the steady state (:func:`steady_samples`; split at the strain halfway from
    ``transient_strain`` to the last sample's end).  Their ratio is a stationarity
    check: about 1 within the noise in a steady state, steadily below or above 1
    where the run still drifts (structure still evolving, such as layering)."""
    strain_end = np.asarray(strain_end, float)
    values = np.asarray(values, float)
    dg = np.diff(np.concatenate([[0.0], strain_end]))
    steady = steady_samples(strain_end, transient_strain)
    late = steady_samples(strain_end, 0.5 * (transient_strain + strain_end[-1]))
    out = []
    for sel in (steady & ~late, late):
        out.append(float(np.sum(values[sel] * dg[sel]) / np.sum(dg[sel])) if sel.any() else math.nan)
    return out[0], out[1]


def _frictional_fraction(c: SteadyState) -> float:
    # per sample nfric/ncon; weighted by contacts x time
    classes = [k for k, _ in SCHEMES[scheme_of(c.state)]]
    ncon = sum(np.sum(c.series(f"contacts_{k}") * c.dt[c.sel]) for k in classes)
    w = sum(c.series(f"contacts_{k}") for k in classes) * c.dt[c.sel]
    ff = c.series("frictional_fraction")
    ok = np.isfinite(ff)
    return float(np.sum(ff[ok] * w[ok]) / np.sum(w[ok])) if ncon > 0 and ok.any() else 0.0


# ----------------------------------------------------------------------------- the table


@dataclass(frozen=True)
class Observable:
    """One output variable of the engine (see the module docstring)."""

    name: str
    units: str
    long_name: str
    sample: Callable[[SampleIntegrals], float] | None = None
    steady: str | Callable[[SteadyState], float] | None = None
    sem: str | None = None
    final: Callable[[Any, Any], float] | None = None
    jammed: Callable[[SteadyState], float] | None = None
    ts_long_name: str | None = None  # long name of the time series where it differs from the summary's

    @property
    def in_summary(self) -> bool:
        return self.steady is not None or self.final is not None


ETA = "eta/eta0"
SIGMA0 = "sigma0"
RATE = "F0/(6 pi eta0 a_S^2)"


_SIZE_LONG = {"S": "small", "L": "large", "F": "fine-third", "M": "medium-third", "C": "coarse-third"}
CLASS_LONG = {k: f"{_SIZE_LONG[k[0]]}-{_SIZE_LONG[k[1]]}" for k in CLASSES + PAIR_CLASSES}


def scheme_of(state) -> str:
    """The class scheme of a run's state: "SL" (bidisperse; states from before polydispersity) or "FMC"."""
    return getattr(state, "size_classes", "SL")


def _class_entries(kind: str, what: str, sem: bool, schemes=("SL",)) -> list[Observable]:
    out = []
    for scheme in schemes:
        pairs = SCHEMES[scheme]
        for k, i in pairs:
            out.append(Observable(
                f"eta_r_{kind}_{k}", ETA, f"{what} contribution to eta_r from {CLASS_LONG[k]} pairs"
                + ("" if scheme == "SL" else " (polydisperse runs; NaN in bidisperse ones)"),
                sample=lambda v, i=i, scheme=scheme: (v.per_strain(kind)[i] if scheme_of(v.state) == scheme
                                                      else math.nan),
                steady="strain", sem="strain" if sem else None))
    return out


def _late_over_early(c: SteadyState) -> float:
    """eta_r over the second half of the steady state over that of the first
    (:func:`steady_halves`): about 1 when the run is steady."""
    early, late = steady_halves(c.column("strain"), c.column("eta_r"), c.params.transient_strain)
    return late / early if early > 0 else math.nan


def _layer_order(p, s, species: int, axis: int) -> float:
    """Layer order (``structure.layering``) of one species' final centres along
    ``axis`` (1: gradient y, 2: vorticity z), over spacings down to its radius;
    NaN for a PSD run or a species the box does not hold."""
    if p.psd is not None:
        return math.nan
    sel = np.asarray(s.species) == species
    if sel.sum() < 2:
        return math.nan
    from susp_cli.sim.structure import species_layering

    return species_layering(s.pos, s.radius, sel, float(s.L), axis).order


def _layer_entries() -> list[Observable]:
    return [Observable(f"layer_order_{ax}_{name}", "1",
                       f"layer order of the {name} spheres' final centres along {ax} ({what}): max over the box's "
                       "harmonics of |<exp(2 pi i m x/L)>|^2, 1 for planes, ~ln(M)/n for n random centres; shear "
                       "stacks monodisperse or few large spheres in layers along y (bidisperse runs; NaN for a PSD)",
                       final=lambda p, s, sp=sp, axis=axis: _layer_order(p, s, sp, axis))
            for name, sp in (("large", 1), ("small", 0)) for ax, axis, what in (("y", 1, "gradient"),
                                                                                  ("z", 2, "vorticity"))]


def _kn_used_last(s) -> float:
    """The stiffness the run's last steps used [F0/a_S^2].  Job files of runs that
    jammed during the transient until 2026-12-24 hold a kn steered at the close of
    their last sample, after the run had ended, which no step used: where the
    samples account for every step, the last one's kn is the one used; where
    steps came after the last stored sample (a final sample without strain is
    not stored), they ran at the state's kn."""
    fields = sample_fields()
    if len(s.samples) and s.samples[:, fields.index("n_steps")].sum() >= s.step:
        return float(s.samples[-1, fields.index("kn")])
    return float(s.kn)


def _contact_count_entries(schemes=("SL",)) -> list[Observable]:
    return [Observable(f"contacts_{k}", "1", f"mean number of {CLASS_LONG[k]} contacts"
                       + ("" if scheme == "SL" else " (polydisperse runs; NaN in bidisperse ones)"),
                       sample=lambda v, i=i, scheme=scheme: (v.per_time("contacts")[i]
                                                             if scheme_of(v.state) == scheme else math.nan))
            for scheme in schemes for k, i in SCHEMES[scheme]]


def _sigma_entries() -> list[Observable]:
    return [Observable(f"sigma_{c}", SIGMA0, f"particle stress {c} (lubrication + contacts), time mean",
                       sample=lambda v, i=i: v.per_time("sigma")[i]) for i, c in enumerate(SIGMA_COMPONENTS)]


def _default_table() -> list[Observable]:
    sig = lambda v: v.per_time("sigma")  # noqa: E731
    ncon = lambda v: v.per_time("contacts").sum()  # noqa: E731
    return [
        Observable("strain", "1", "strain at the end of the sample", sample=lambda v: v.state.strain),
        Observable("time", "6 pi eta0 a_S^2/F0", "time at the end of the sample", sample=lambda v: v.state.time),
        # jammed: no steady flow, so 0, as eta_r is inf (how fast it still crept at the stop is eta_r_creep)
        Observable("shear_rate", RATE, "steady-state mean shear rate; 0 if jammed (the creep at the stop: "
                                       "eta_r_creep)", sample=lambda v: v.g / v.t,
                   steady=lambda c: c.G / c.T, jammed=lambda c: 0.0,
                   ts_long_name="mean shear rate over the sample"),
        Observable("eta_r", ETA, "relative viscosity sigma/(eta0 shear_rate), steady-state mean; inf if jammed",
                   sample=lambda v: v.stress * v.t / v.g if v.g > 0 else math.inf,
                   steady=lambda c: c.params.stress_sim * c.T / c.G, sem="strain", jammed=lambda c: math.inf,
                   ts_long_name="relative viscosity sigma/(eta0 shear_rate) over the sample"),
        Observable("eta_r_late_over_early", "1",
                   "stationarity: strain-weighted eta_r over the second half of the steady state over that of "
                   "the first; about 1 in a steady state, steadily below 1 where the structure still evolves "
                   "(layering, a slow transient)", steady=_late_over_early),
        Observable("eta_r_std", ETA, "standard deviation of the steady-state samples of eta_r (ts_eta_r: each "
                                     "a mean over one output_interval of strain, not an instantaneous value)",
                   steady=lambda c: float(np.std(c.series("eta_r"))) if len(c.series("eta_r")) > 1 else math.nan),
        Observable("eta_r_solvent", ETA, "solvent contribution to eta_r (= 1)", steady=lambda c: 1.0),
        Observable("eta_r_hydro", ETA,
                   "lubrication (hydrodynamic stresslet) contribution to eta_r, all velocities",
                   sample=lambda v: v.per_strain("hydro").sum(), steady="strain", sem="strain"),
        Observable("eta_r_contact", ETA, "contact-force contribution to eta_r (-(1/V) sum r F), all pairs",
                   sample=lambda v: v.per_strain("contact").sum(), steady="strain", sem="strain"),
        *_class_entries("hydro", "lubrication", sem=False),
        *_class_entries("contact", "contact", sem=True),
        Observable("eta_r_contact_driven", ETA,
                   "contact stress plus the lubrication stresslets of the contact-driven velocities U_C "
                   "(R U_C = F_C): the stress the contact forces cause. Not LF_DEM's contact viscosity, which "
                   "books the dashpot of touching pairs from the full velocities instead",
                   sample=lambda v: v.per_strain("contact_driven"), steady="strain"),
        *_sigma_entries(),
        Observable("N1", SIGMA0, "first normal stress difference sigma_xx - sigma_yy, steady-state mean",
                   sample=lambda v: sig(v)[_XX] - sig(v)[_YY], steady="time", sem="time"),
        Observable("N2", SIGMA0, "second normal stress difference sigma_yy - sigma_zz, steady-state mean",
                   sample=lambda v: sig(v)[_YY] - sig(v)[_ZZ], steady="time", sem="time"),
        Observable("pressure", SIGMA0, "particle pressure -(1/3) tr(sigma_particles), steady-state mean",
                   sample=lambda v: -(sig(v)[_XX] + sig(v)[_YY] + sig(v)[_ZZ]) / 3.0, steady="time", sem="time"),
        Observable("contacts_per_particle", "1", "mean number of contacts per particle",
                   sample=lambda v: 2.0 * ncon(v) / v.n, steady="time"),
        Observable("frictional_fraction", "1",
                   "fraction of contacts that are frictional (F_n >= F0), steady-state mean",
                   sample=lambda v: v.per_time("frictional").sum() / ncon(v) if ncon(v) > 0 else np.nan,
                   steady=_frictional_fraction),
        *_contact_count_entries(),
        Observable("max_overlap", "a_bar = (a_i+a_j)/2", "largest overlap |h|/a_bar over the run",
                   sample=lambda v: v.raw("overlap_max"), final=lambda p, s: s.max_overlap,
                   ts_long_name="largest overlap |h|/a_bar in the sample"),
        Observable("mean_max_overlap", "a_bar = (a_i+a_j)/2", "time-mean of the per-step largest overlap |h|/a_bar",
                   sample=lambda v: v.per_time("overlap_sum"), steady="time"),
        Observable("kn", "F0/a_S^2", "normal contact stiffness used (force = kn * a_bar * overlap); at stress 0 "
                                     "and inf, where there is no F0, the force unit is 6 pi a_S^2 sigma instead",
                   sample=lambda v: v.state.kn, final=lambda p, s: _kn_used_last(s)),
        Observable("n_steps", "1", "number of time steps", sample=lambda v: v.raw("steps"),
                   final=lambda p, s: float(s.step), ts_long_name="time steps in the sample"),
        Observable("stress_over_kn", "1", "imposed shear stress over the normal stiffness, sigma/k_n: the force "
                                          "scale of the run (the only one at stress 0 and inf; overlaps grow with it)",
                   final=lambda p, s: p.stress_sim / (6.0 * math.pi * _kn_used_last(s))),
        Observable("alpha_realized", "1", "realised small-particle volume fraction of the solids",
                   final=lambda p, s: s.alpha_realized),
        Observable("n_particles", "1", "number of particles N in the box", final=lambda p, s: float(len(s.radius))),
        Observable("n_large", "1", "number of large spheres in the box (bidisperse runs; NaN for a PSD)",
                   final=lambda p, s: float(np.count_nonzero(s.species == 1)) if p.psd is None else math.nan),
        Observable("phi_realized", "1", "realised solids volume fraction", final=lambda p, s: s.phi_realized),
        *[Observable(f"radius_moment_{k}", "a_S" if k == 1 else f"a_S^{k}",
                     f"realised number moment M_{k} = mean(a^{k}) of the particle radii",
                     final=lambda p, s, k=k: polydisperse.number_moments(s.radius)[k - 1]) for k in (1, 2, 3)],
        Observable("volume_mean_radius", "a_S", "realised volume-weighted mean radius sum a^4 / sum a^3 "
                                                "(half the D[4,3] of laser diffraction)",
                   final=lambda p, s: polydisperse.volume_mean_radius(s.radius)),
        Observable("strain_reached", "1", "total strain reached", final=lambda p, s: s.strain),
        Observable("eta_r_creep", ETA, "jammed runs: relative viscosity of the creep over which the jam test "
                   "ended the run (the last pace-check window, or the jam_strain_window); NaN unless jammed "
                   "(and in job files written before it was kept: their jam_reason attribute gives it)",
                   final=lambda p, s: s.jam_creep_eta_r),
        Observable("wall_time", "s", "wall-clock time of the job", final=lambda p, s: s.wall_time),
        *_layer_entries(),
        # the split of a polydisperse run between its three size classes: after
        # every older column, so that a bidisperse checkpoint of before (where
        # these are NaN) continues (PSD_ONLY_FIELDS, jobrun.inspect_checkpoint)
        *_class_entries("hydro", "lubrication", sem=False, schemes=("FMC",)),
        *_class_entries("contact", "contact", sem=True, schemes=("FMC",)),
        *_contact_count_entries(schemes=("FMC",)),
    ]


#: Every output variable of the engine (edit here to add or remove one).
OBSERVABLES: list[Observable] = _default_table()


def _table(table=None) -> list[Observable]:
    return list(OBSERVABLES if table is None else table)


#: sample columns that only a polydisperse run fills (NaN in a bidisperse one)
PSD_ONLY_FIELDS = tuple(f"{pre}_{k}" for pre in ("eta_r_hydro", "eta_r_contact", "contacts") for k in PAIR_CLASSES)


# ----------------------------------------------------------------------------- what is built from it


def sample_fields(table=None) -> tuple[str, ...]:
    """The columns of a run's samples (the ``ts_*`` series of a job file), in table order."""
    return tuple(o.name for o in _table(table) if o.sample is not None)


def sem_name(name: str) -> str:
    return f"{name}_sem"


def summary_vars(table=None) -> dict[str, tuple[str, str]]:
    """The steady-state summary of a job: name -> (units, long_name), each ``<name>_sem`` after its value."""
    out: dict[str, tuple[str, str]] = {}
    for o in _table(table):
        if o.in_summary:
            out[o.name] = (o.units, o.long_name)
        if o.sem is not None:
            out[sem_name(o.name)] = (o.units, f"standard error of {o.name} (block averaging)")
    return out


def series_vars(table=None) -> dict[str, tuple[str, str]]:
    """The time series of a job file: sample field -> (units, long_name)."""
    return {o.name: (o.units, f"time series: {o.ts_long_name or o.long_name}")
            for o in _table(table) if o.sample is not None}


def sample_row(v: SampleIntegrals, table=None) -> dict[str, float]:
    """The values of one sample: sample field -> value."""
    return {o.name: o.sample(v) for o in _table(table) if o.sample is not None}


def steady_summary(params, state, blocking_sem: Callable[[np.ndarray, np.ndarray], float],
                   table=None) -> dict[str, float]:
    """The steady-state summary of a run (names of :func:`summary_vars`).

    Every value is NaN unless set: ``final`` values always; when the run has
    samples, a jammed run gets its ``jammed`` values, a flowing one the steady
    state of the samples past ``params.transient_strain`` (:func:`steady_samples`;
    all of them if none is past it) and the block-averaged standard errors.
    """
    table = _table(table)
    out = dict.fromkeys(summary_vars(table), math.nan)
    for o in table:
        if o.final is not None:
            out[o.name] = o.final(params, state)
    S = state.samples
    if len(S) == 0:
        return out
    fields = sample_fields(table)
    c = SteadyState(params=params, state=state, S=S, fields=fields, dt=np.array([]), dg=np.array([]))
    c.dt = np.diff(np.concatenate([[0.0], c.column("time")]))
    c.dg = np.diff(np.concatenate([[0.0], c.column("strain")]))
    if state.status == "jammed":
        for o in table:
            if o.jammed is not None:
                out[o.name] = o.jammed(c)
        return out
    sel = steady_samples(c.column("strain"), params.transient_strain)
    if not sel.any():
        sel = np.ones(len(S), bool)
    c.sel = sel
    c.T = c.dt[sel].sum()
    c.G = c.dg[sel].sum()
    for o in table:
        if o.steady is None:
            continue
        out[o.name] = c.mean(o.name, o.steady) if isinstance(o.steady, str) else o.steady(c)
    # standard errors by blocking (the series are correlated over ~0.1-1 strain)
    for o in table:
        if o.sem is not None:
            out[sem_name(o.name)] = blocking_sem(c.series(o.name), c.weights(o.sem))
    return out
