"""The stress-controlled time loop (LF-DEM under imposed shear stress).

Each step: neighbour list (rebuilt when needed), pair geometry, resistance
matrix and strain forcing, contact forces; one factorisation, two solves:

    R U1 = R_FE : E_hat        (velocities per unit shear rate)
    R U_C = F_C                (velocities driven by the contacts)

The shear stress is linear in the shear rate, ``sigma_xy = rate * A + B``
(A: solvent + lubrication stresslets of U1 and M:E; B: contact virial +
lubrication stresslets of U_C), and the rate that meets the imposed stress is
``rate = (stress - B) / A``.  Then ``U' = rate U1 + U_C``, an adaptive
explicit Euler step moves positions, the Lees-Edwards offset and the
tangential springs.

Observables are integrated over time within fixed strain intervals
(``output_interval``), so that per-sample and steady-state means are exact
ratios of integrals: ``eta_r = stress * dt_total / strain_total`` and the
contributions (solvent + hydro + contact, by pair class) sum to it exactly.

Units: lengths a_S, forces F0, stress sigma0 = F0/(6 pi a_S^2), time
6 pi eta0 a_S^2 / F0 (so rate 1 = F0/(6 pi eta0 a_S^2)).
"""

from __future__ import annotations

import math
import time as _time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from susp_cli.sim import observables
from susp_cli.sim.assembly import assemble, build_pattern, constants_table, pair_geometry
from susp_cli.sim.box import le_offset, wrap_positions
from susp_cli.sim.contacts import (
    contact_forces,
    contact_virial,
    sliding_velocities,
)
from susp_cli.sim.lubrication import XX, XY, YY, ZZ
from susp_cli.sim.neighbors import needs_rebuild_sheared, neighbor_pairs, pair_cutoff
from susp_cli.sim.packing import min_particles_for_box, random_packing, species_counts
from susp_cli.sim.params import SimParams
from susp_cli.sim.solver import FactorReuseSolver, SPDSolver
from susp_cli.sim.stress import PAIR_CLASS_NAMES, hydro_stresslets, pair_classes

SIX_PI = 6.0 * math.pi
# Keep the factor of the resistance matrix over steps and solve by PCG with it
# (FactorReuseSolver); False: factorize every step.
FACTOR_REUSE = True

# Per-sample accumulator layout and the sample columns: from the tables of
# susp_cli.sim.observables (time integrals unless said otherwise there).
_ACC = observables.accumulator_layout()
_OBS = observables.observable_layout()
A_TIME, A_STRAIN = _ACC["time"].start, _ACC["strain"].start
A_NCON = _ACC["contacts"].start        # per pair class, number of contacts (time-integrated)
A_NFRIC = _ACC["frictional"].start     # per pair class, frictional contacts (time-integrated)
A_OVSUM = _ACC["overlap_sum"].start    # time integral of the per-step largest overlap
A_OVMAX = _ACC["overlap_max"].start    # largest overlap in the sample
A_STEPS = _ACC["steps"].start          # steps in the sample
N_ACC = max(sl.stop for sl in _ACC.values())
N_OBS = max(sl.stop for sl in _OBS.values())  # per-step observables that the integrator weights
O_SIG, O_HYD, O_CON, O_LFDEM = (_OBS[k] for k in ("sigma", "hydro", "contact", "contact_driven"))
assert observables.PAIR_CLASSES == PAIR_CLASS_NAMES
N_PAIR = len(PAIR_CLASS_NAMES)
assert all(observables.SIGMA_COMPONENTS.index(c) == k for c, k in (("xx", XX), ("xy", XY), ("yy", YY), ("zz", ZZ)))

SAMPLE_FIELDS = observables.sample_fields()


@njit(cache=True)
def _advance(pos, na_disp, vel, shear_rate, dt, n):
    """Euler step of the positions with the affine flow rate*y e_x plus U'; the
    non-affine part is also accumulated (for the neighbour-list test)."""
    for i in range(n):
        pos[i, 0] += (shear_rate * pos[i, 1] + vel[6 * i + 0]) * dt
        pos[i, 1] += vel[6 * i + 1] * dt
        pos[i, 2] += vel[6 * i + 2] * dt
        na_disp[i, 0] += vel[6 * i + 0] * dt
        na_disp[i, 1] += vel[6 * i + 1] * dt
        na_disp[i, 2] += vel[6 * i + 2] * dt


@njit(cache=True)
def _max_speed(vel, n):
    """Largest non-affine translational speed [a_S x rate]."""
    vmax = 0.0
    for i in range(n):
        s = math.sqrt(vel[6 * i] ** 2 + vel[6 * i + 1] ** 2 + vel[6 * i + 2] ** 2)
        if s > vmax:
            vmax = s
    return vmax


@njit(cache=True)
def _carry_springs(old_i, old_j, old_ut, new_i, new_j, new_ut):
    """Copy tangential stretches of pairs present in both (sorted) pair lists."""
    new_ut[:] = 0.0
    a = 0
    na = old_i.shape[0]
    for b in range(new_i.shape[0]):
        while a < na and (old_i[a] < new_i[b] or (old_i[a] == new_i[b] and old_j[a] < new_j[b])):
            a += 1
        if a < na and old_i[a] == new_i[b] and old_j[a] == new_j[b]:
            new_ut[b, 0] = old_ut[a, 0]
            new_ut[b, 1] = old_ut[a, 1]
            new_ut[b, 2] = old_ut[a, 2]


@njit(cache=True)
def _count_contacts(gap, frictional, pair_class, out_n, out_f):
    for p in range(gap.shape[0]):
        if gap[p] < 0.0:
            c = pair_class[p]
            out_n[c] += 1.0
            if frictional[p]:
                out_f[c] += 1.0


PROFILE_PHASES = ("neighbours", "assembly", "contacts", "factorization", "solves", "stress", "update", "rebuilds",
                  "steps")


class JammedError(Exception):
    """Internal signal: the jamming criterion was met."""


class StallError(RuntimeError):
    """The run cannot reach its target strain within max_steps at its pace."""


STALL_CHECK_STEPS = 10_000  # steps between two checks of the run's pace
# The automatic k_n is steered once a quarter of the transient strain has passed,
# or once the run has taken this many steps if that comes first: a run creeping
# near jamming (1e-6 strain per step) would otherwise spend 1e5 steps and more at
# its start-up stiffness, its overlaps far above target_overlap, before the strain
# clock lets it stiffen.  By then its contacts have long formed (it creeps on
# them).  Of the automatic-k_n job files shipped before this rule, one only ran
# that many steps short of the quarter (a jammed N = 300 run at delta 2 of the
# pre-2026-12-21 engine); the others are what the rule would have run too.
KN_STEER_AFTER_STEPS = 50_000


def pace(step: int, strain: float, mark_step: int, mark_strain: float, target: float) -> tuple[float, float]:
    """(strain per step since the mark, steps still needed to reach strain ``target`` at
    that pace; inf when no strain was gained).  The mark is step ``mark_step`` at strain
    ``mark_strain``.  The pace check ends a run whose ``step + need`` exceeds
    ``max_steps``; :func:`pace_outlook` projects the same rule for the progress reports."""
    per_step = (strain - mark_strain) / (step - mark_step) if step > mark_step else 0.0
    return per_step, ((target - strain) / per_step if per_step > 0 else math.inf)


def pace_outlook(step: int, strain: float, mark_step: int, mark_strain: float, recent_per_step: float,
                 target: float, max_steps: int, window: int) -> int | None:
    """Steps until the pace check that ends the run if it keeps its recent pace
    (``recent_per_step``, strain per step over the last steps), or None when
    neither the next check nor the one after ends it.

    The check at ``mark_step + window`` judges the pace since the mark, which
    still holds the steps before the run began to creep (a run that jams flows
    for a while first): at the recent pace that check may let it pass, and the
    one after, whose window is all creep, end it.  Both are projected with the
    rule of :func:`pace` as the check applies it (``step + need > max_steps``);
    ``window``: the steps between two checks (``STALL_CHECK_STEPS``).
    """
    r = max(recent_per_step, 0.0)
    check = mark_step + window
    if step > check:  # (the check runs before the next step: at step == check it is due now)
        return None
    at_check = strain + r * (check - step)
    if check + pace(check, at_check, mark_step, mark_strain, target)[1] > max_steps:
        return check - step
    if check + window + pace(check + window, at_check + r * window, check, at_check, target)[1] > max_steps:
        return check + window - step
    return None


@dataclass
class SimState:
    """Everything needed to continue a run bit for bit (checkpoint content)."""

    pos: np.ndarray
    radius: np.ndarray
    species: np.ndarray
    L: float
    strain: float = 0.0
    time: float = 0.0
    step: int = 0
    kn: float = 1.0
    pi: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    pj: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    ut: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, len(SAMPLE_FIELDS))))
    jam_tau_mark: float = 0.0
    jam_strain_mark: float = 0.0
    max_overlap: float = 0.0
    status: str = "running"
    alpha_realized: float = float("nan")
    phi_realized: float = float("nan")
    wall_time: float = 0.0
    # the neighbour list is part of the state: a resumed run reuses it, so that
    # the sparse pattern (and with it every round-off) is the same as without a stop
    # non-affine displacement of each particle and strain since the list was built
    na_disp: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    strain_at_build: float = 0.0
    # Adams-Bashforth 2: the last step's velocities, spring rates (per pair of
    # the current list), shear rate, step and observables; ab_dt = 0: none yet
    ab_vel: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ab_vt: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ab_obs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ab_rate: float = 0.0
    ab_dt: float = 0.0
    # the stress split's size class of each particle (0, 1, 2) and the scheme:
    # "SL" bidisperse (small 0, large 2: pairs SS, LS, LL), "FMC" three
    # volume-equal classes of a polydisperse suspension (observables.SCHEMES)
    size_class: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    size_classes: str = "SL"
    # eta_r [eta0] of the creep over which a jam test ended the run (NaN unless jammed)
    jam_creep_eta_r: float = float("nan")
    # the time integrals of the sample still open at a checkpoint (empty: none, the
    # checkpoint is at a sample boundary): a creeping run is checkpointed every
    # checkpoint_steps even where one sample spans far more steps
    sample_acc: np.ndarray = field(default_factory=lambda: np.zeros(0))

    ARRAYS = ("pos", "radius", "species", "pi", "pj", "ut", "samples", "na_disp", "ab_vel", "ab_vt", "ab_obs",
              "size_class", "sample_acc")
    SCALARS = ("L", "strain", "time", "step", "kn", "jam_tau_mark", "jam_strain_mark",
               "max_overlap", "status", "alpha_realized", "phi_realized", "wall_time", "strain_at_build",
               "ab_rate", "ab_dt", "size_classes", "jam_creep_eta_r")
    # what a state saved before polydispersity lacks: a bidisperse split (and
    # before the creep eta_r was kept: none, as in any running state)
    _LATER = {"size_classes": "SL", "jam_creep_eta_r": float("nan")}

    def __post_init__(self):
        self.species = np.asarray(self.species, np.int64)
        if self.size_class.shape[0] != self.species.shape[0]:
            if self.size_classes != "SL":
                raise ValueError("a polydisperse state needs the size class of every particle")
            self.size_class = 2 * self.species  # small 0, large 2
        self.size_class = np.asarray(self.size_class, np.int64)

    def species_radii(self) -> np.ndarray:
        """Radius of each species [a_S] (species k: ``species == k``); 1 for a species absent.

        Every particle of a species has its radius: the lubrication constants are tabulated per species pair.
        """
        k = int(self.species.max()) + 1 if self.species.size else 1
        radii = np.ones(k)
        for sp in range(k):
            r = self.radius[self.species == sp]
            if r.size:
                if np.any(r != r[0]):
                    raise ValueError(f"species {sp} holds particles of different radii")
                radii[sp] = r[0]
        return radii

    def to_dict(self) -> dict:
        d = {k: np.array(getattr(self, k)) for k in self.ARRAYS}
        d.update({k: getattr(self, k) for k in self.SCALARS})
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SimState":
        kw = {k: np.array(d[k]) for k in cls.ARRAYS if k in d}
        for k in cls.SCALARS:
            if k not in d and k in cls._LATER:
                kw[k] = cls._LATER[k]
                continue
            v = d[k]
            v = v.item() if hasattr(v, "item") else v
            kw[k] = str(v) if k in ("status", "size_classes") else (int(v) if k == "step" else float(v))
        return cls(**kw)


def initial_kn(params: SimParams) -> float:
    """The fixed k_n, or the automatic choice's starting value [F0/a_S^2].

    100 x stress: LF_DEM practice (1e4 at stress 100, 2e5 at 1885 for
    delta 4, phi 0.55), since contact forces scale with the stress.  No floor
    in F0 units: below stress 0.1 a floor would make the contacts stiffer
    relative to the stress the lower it goes, so that a small stress would not
    tend to the frictionless limit in its overlaps and its contact share.
    """
    return float(params.kn) if params.kn is not None else 100.0 * params.stress_sim


def initial_state(params: SimParams) -> SimState:
    """Random non-overlapping packing for the job's state point and seed."""
    if params.psd is not None:
        return _initial_state_psd(params)
    pk = random_packing(params.n_particles, params.phi, params.delta, params.alpha, params.seed)
    radius = np.asarray(pk["radius"], dtype=np.float64)
    # random_packing lists the small particles first; labels also hold at delta = 1
    n_small, n_large, _ = species_counts(params.n_particles, params.alpha, params.delta)
    species = np.concatenate([np.zeros(n_small, np.int64), np.ones(n_large, np.int64)])
    kn = initial_kn(params)
    return SimState(pos=np.ascontiguousarray(pk["pos"], dtype=np.float64), radius=radius,
                    species=species, L=float(pk["L"]), kn=float(kn),
                    alpha_realized=float(pk["alpha_realized"]), phi_realized=float(pk["phi_realized"]))


def _initial_state_psd(params: SimParams) -> SimState:
    """A polydisperse sample: N radii drawn from the PSD (reproducible from the seed), packed at phi."""
    from susp_cli.sim.composition import psd_box_too_small
    from susp_cli.sim.packing import random_packing_radii
    from susp_cli.sim.polydisperse import draw_radii, size_classes

    psd = params.psd
    why = psd_box_too_small(params.n_particles, psd.radius, psd.volume_fraction, params.phi, params.seed)
    if why:
        raise ValueError(why)
    radius, species = draw_radii(psd.radius, psd.volume_fraction, params.n_particles, params.seed)
    pk = random_packing_radii(radius, params.phi, params.seed)
    return SimState(pos=np.ascontiguousarray(pk["pos"], dtype=np.float64), radius=radius, species=species,
                    L=float(pk["L"]), kn=float(initial_kn(params)), size_class=size_classes(radius),
                    size_classes="FMC", alpha_realized=math.nan, phi_realized=float(pk["phi_realized"]))


class Simulation:
    """One stress-controlled simulation.  ``run()`` advances to ``params.strain``."""

    def __init__(self, params: SimParams, state: SimState | None = None, solver: str = "auto",
                 solver_threads: int | None = None, factor_reuse: bool = FACTOR_REUSE):
        self.p = params
        self.s = state if state is not None else initial_state(params)
        s = self.s
        self.n = s.radius.shape[0]
        a_max = float(s.radius.max())
        # Minimum image: contacts (range 2 a_max) must never see two images of a
        # particle, or forces would be missed: refuse.  The lubrication tail
        # (up to 2 a_max + lub_max_gap * a_max) may in small boxes reach a second
        # image at gaps near the cut-off; LF_DEM accepts the same; say so.
        if 2.0 * a_max >= 0.5 * s.L and params.psd is not None:
            raise ValueError(f"box too small: L = {s.L:.3g} a_S but contacts of the largest particles reach "
                             f"{2 * a_max:.3g} a_S (must be < L/2): use more particles")
        if 2.0 * a_max >= 0.5 * s.L:
            raise ValueError(
                f"box too small: L = {s.L:.3g} a_S but contacts of the largest particles reach {2 * a_max:.3g} a_S "
                f"(must be < L/2): n_particles = {params.n_particles} is too few at delta = {params.delta:g}, "
                f"alpha = {params.alpha:g}, phi = {params.phi:g}; use n_particles >= "
                f"{min_particles_for_box(params.alpha, params.delta, params.phi)}")
        reach = 2.0 * a_max + params.lub_max_gap * a_max
        self.image_note = (
            "" if reach < 0.5 * s.L else
            f"box L = {s.L:.3g} a_S < 2 x lubrication range {reach:.3g} a_S of the largest pair: a far lubrication "
            f"gap can miss the second image of a pair (as in LF_DEM); contacts are unaffected")
        self._rc_max = pair_cutoff(a_max, a_max, params.lub_max_gap, 0.0)
        # disp_max is a fraction of the smallest radius present: a_S, or a_L at
        # alpha = 0, where a_S-sized steps would cost delta times more for the
        # same dynamics (the system is then a monodisperse one scaled by delta)
        self._a_min = float(s.radius.min())
        self.volume = s.L ** 3
        self.stress_factor = SIX_PI / self.volume
        # lubrication constants per species pair (bidisperse: 0 has radius 1 = a_S, 1 radius delta)
        self.consts = constants_table(*s.species_radii())
        # the factor of a step preconditions the next ones (FactorReuseSolver):
        # the same solutions to the same residual, a fraction of the factorizations
        self.solver = (FactorReuseSolver(solver, threads=solver_threads) if factor_reuse
                       else SPDSolver(solver, threads=solver_threads))
        self.kn_fixed = params.kn is not None
        # the imposed stress and the critical load in the engine's force unit:
        # (stress, F0 = 1) at a finite stress, (1, inf) at stress 0, (1, 0) at
        # stress inf, where the imposed stress is the force unit (SimParams.stress_sim)
        self.stress = params.stress_sim
        self.critical_load = params.critical_load
        self._ab2 = params.integrator == "ab2"
        self._lever_gap = 0.5 if params.contact_lever == "contact_point" else 0.0
        self._acc = np.zeros(N_ACC)
        if s.sample_acc.shape == (N_ACC,):  # resumed from a checkpoint inside a sample
            self._acc[:] = s.sample_acc
            s.sample_acc = np.zeros(0)  # the open sample lives in _acc from here; a checkpoint saves it again
        n6 = 6 * self.n
        self._b = np.zeros((n6, 2))
        self._data = None
        self._next_sample = (math.floor(s.strain / params.output_interval + 1e-9) + 1) * params.output_interval
        self._force_rebuild = s.na_disp.shape[0] != self.n
        self._pace_mark = (s.step, s.strain)  # (step, strain) of the pace check's last look; set by run()
        # (step, strain) every tenth of a pace window, the last two: the recent pace of the outlook
        self._pace_recent: deque = deque([(s.step, s.strain)], maxlen=2)
        if not self._force_rebuild:
            self._install_pairs()
        self.last_eta_r = float("nan")
        self.last_shear_rate = float("nan")
        self.last_sigma_xy = float("nan")
        self.last_dt = float("nan")
        self.jam_reason = ""  # why a jam test ended the run, if one did
        # wall seconds per phase of step(), summed (benchmarks/profile_step.py)
        self.profile = dict.fromkeys(PROFILE_PHASES, 0.0)

    # -- neighbour list -------------------------------------------------------
    def _rebuild(self) -> None:
        s, p = self.s, self.p
        offset = le_offset(s.strain, s.L)
        pi, pj = neighbor_pairs(s.pos, s.radius, s.L, offset, p.lub_max_gap, p.neighbor_skin)
        ut = np.zeros((len(pi), 3))
        if len(s.pi):
            _carry_springs(s.pi, s.pj, s.ut, pi, pj, ut)
        if s.ab_dt > 0.0:
            # the last step's spring rates follow their pairs into the new list
            ab_vt = np.zeros((len(pi), 3))
            if len(s.pi):
                _carry_springs(s.pi, s.pj, s.ab_vt, pi, pj, ab_vt)
            s.ab_vt = ab_vt
        s.pi, s.pj, s.ut = pi, pj, ut
        s.na_disp = np.zeros((self.n, 3))
        s.strain_at_build = s.strain
        self._install_pairs()
        self._force_rebuild = False
        self.profile["rebuilds"] += 1

    def _install_pairs(self) -> None:
        """Work arrays and the sparse pattern for the state's pair list."""
        s = self.s
        m = len(s.pi)
        self._nvec = np.zeros((m, 3))
        self._dist = np.zeros(m)
        self._gap = np.zeros(m)
        self._img = np.zeros(m, np.int64)
        self._lub = np.zeros(m)
        self._loglub = np.zeros(m)
        self._active = np.zeros(m, np.bool_)
        self._strain_scale = np.ones(m)
        self._fn = np.zeros(m)
        self._ft = np.zeros((m, 3))
        self._fric = np.zeros(m, np.int64)
        self._vt = np.zeros((m, 3))
        self._class = np.zeros(m, np.int64)
        pair_classes(s.size_class, s.pi, s.pj, self._class)
        indptr, indices, self._diag_ptr, self._pair_ptr = build_pattern(self.n, s.pi, s.pj)
        self._data = np.zeros(len(indices))
        self.solver.set_pattern(indptr, indices, 6 * self.n)

    # -- one step -------------------------------------------------------------
    def step(self) -> None:
        s, p = self.s, self.p
        n = self.n
        clock = _time.perf_counter
        prof = self.profile
        t0 = clock()
        offset = le_offset(s.strain, s.L)
        if self._force_rebuild or needs_rebuild_sheared(s.na_disp, s.strain - s.strain_at_build,
                                                        self._rc_max, p.neighbor_skin):
            self._rebuild()
        t1 = clock()
        prof["neighbours"] += t1 - t0
        pair_geometry(s.pos, s.radius, s.L, offset, s.pi, s.pj, self._nvec, self._dist, self._gap, self._img)
        b = self._b
        b_strain = np.zeros(6 * n)
        assemble(s.radius, s.species, s.pi, s.pj, self._nvec, self._gap, self.consts,
                 p.lub_max_gap, p.lub_regularization, self._diag_ptr, self._pair_ptr,
                 self._data, b_strain, self._lub, self._loglub, self._active, self._strain_scale,
                 p.contact_strain_forcing == "separation")
        b_con = np.zeros(6 * n)
        t_c = clock()
        prof["assembly"] += t_c - t1
        max_ov = contact_forces(s.radius, s.pi, s.pj, self._nvec, self._dist, self._gap, s.ut,
                                s.kn, p.kt_ratio * s.kn, p.mu, self.critical_load, b_con,
                                self._fn, self._ft, self._fric, self._lever_gap)
        b[:, 0] = b_strain
        b[:, 1] = b_con
        t2 = clock()
        prof["contacts"] += t2 - t_c
        self.solver.factorize(self._data)
        t3 = clock()
        prof["factorization"] += t3 - t2
        x = self.solver.solve(b)
        t4 = clock()
        prof["solves"] += t4 - t3
        u1 = np.ascontiguousarray(x[:, 0])
        uc = np.ascontiguousarray(x[:, 1])
        rate_h = np.zeros((N_PAIR, 6))
        con_h = np.zeros((N_PAIR, 6))
        vir = np.zeros((N_PAIR, 6))
        hydro_stresslets(s.pi, s.pj, self._nvec, self._lub, self._loglub, self._active, s.species,
                         self.consts, self._class, u1, uc, rate_h, con_h, self._strain_scale)
        contact_virial(s.pi, s.pj, self._nvec, self._dist, self._gap, self._fn, self._ft, self._class, vir)
        t5 = clock()
        prof["stress"] += t5 - t4
        f = self.stress_factor
        coef_a = 1.0 + f * rate_h[:, XY].sum()
        coef_b = f * (con_h[:, XY].sum() + vir[:, XY].sum())
        rate = (self.stress - coef_b) / coef_a
        if rate < 0.0:
            rate = 0.0  # cannot flow at this stress right now; the jam test decides
        vel = rate * u1 + uc
        vslide = sliding_velocities(s.radius, s.pi, s.pj, self._nvec, self._gap, vel, rate, self._vt,
                                    self._lever_gap)
        a_min = self._a_min
        vmax = max(_max_speed(vel, n) / a_min, vslide / a_min, rate, self.stress / p.jam_eta_r)
        dt = p.disp_max / vmax

        # --- the step: explicit Euler, or Adams-Bashforth 2 ------------------
        # AB2 advances with (1 + r/2) V_n - (r/2) V_(n-1), r = dt_n/dt_(n-1): second
        # order for one factorisation per step (the velocities of the last step are
        # kept).  Shear rate, non-affine velocities, spring rates and the stress
        # integrals all take the same weights, so the strain advanced and the
        # booked stress still meet the imposed stress exactly (weights sum to 1).
        hyd = f * (rate * rate_h[:, XY] + con_h[:, XY])
        con = f * vir[:, XY]
        sig = f * (rate * rate_h.sum(axis=0) + con_h.sum(axis=0) + vir.sum(axis=0))
        obs = np.empty(N_OBS)
        obs[O_SIG] = sig
        obs[O_HYD] = hyd
        obs[O_CON] = con
        obs[O_LFDEM] = f * (con_h[:, XY].sum() + vir[:, XY].sum())
        c1, c0 = 1.0, 0.0
        if self._ab2 and s.ab_dt > 0.0:
            r = dt / s.ab_dt
            c1, c0 = 1.0 + 0.5 * r, -0.5 * r
            if c1 * rate + c0 * s.ab_rate <= 0.0:
                c1, c0 = 1.0, 0.0  # no extrapolation through a stop (jam test, clipped rate)
        if c0 != 0.0:
            rate_eff = c1 * rate + c0 * s.ab_rate
            vel_eff = c1 * vel + c0 * s.ab_vel
            vt_eff = c1 * self._vt + c0 * s.ab_vt
            obs_eff = c1 * obs + c0 * s.ab_obs
        else:
            rate_eff, vel_eff, vt_eff, obs_eff = rate, vel, self._vt, obs
        if self._ab2:
            s.ab_rate, s.ab_dt = rate, dt
            s.ab_vel = vel
            s.ab_vt = self._vt.copy()
            s.ab_obs = obs

        # --- time integrals of the observables --------------------------------
        acc = self._acc
        acc[A_TIME] += dt
        acc[A_STRAIN] += rate_eff * dt
        for name, sl in _OBS.items():  # the weighted observables, each into its accumulator block
            acc[_ACC[name]] += obs_eff[sl] * dt
        ncon = np.zeros(N_PAIR)
        nfric = np.zeros(N_PAIR)
        _count_contacts(self._gap, self._fric, self._class, ncon, nfric)
        acc[A_NCON:A_NCON + N_PAIR] += ncon * dt
        acc[A_NFRIC:A_NFRIC + N_PAIR] += nfric * dt
        acc[A_OVSUM] += max_ov * dt
        acc[A_OVMAX] = max(acc[A_OVMAX], max_ov)
        acc[A_STEPS] += 1
        s.max_overlap = max(s.max_overlap, max_ov)
        self.last_eta_r = self.stress / rate if rate > 0 else float("inf")
        self.last_shear_rate = rate
        self.last_sigma_xy = rate + sig[XY]  # solvent + particles [sigma0]; = stress unless rate was clipped
        self.last_dt = dt

        # --- move ----------------------------------------------------------------
        s.ut += vt_eff * dt
        _advance(s.pos, s.na_disp, vel_eff, rate_eff, dt, n)
        s.strain += rate_eff * dt
        s.time += dt
        s.step += 1
        wrap_positions(s.pos, s.L, le_offset(s.strain, s.L))
        prof["update"] += clock() - t5
        prof["steps"] += 1

    # -- samples ----------------------------------------------------------------
    def _close_sample(self) -> None:
        s, p, acc = self.s, self.p, self._acc
        row = observables.sample_row(observables.SampleIntegrals(acc, _ACC, s, self.stress, self.n))
        s.samples = np.vstack([s.samples, np.array([[row[k] for k in SAMPLE_FIELDS]])])
        # automatic stiffness: steer the overlap to its target during the transient
        # only (averages are then taken at fixed parameters), after the start-up
        # quarter of it when contacts are still forming (or KN_STEER_AFTER_STEPS
        # steps, for a creeping run); never below half the initial estimate, which
        # is calibrated on LF_DEM practice (1e4 at stress 100)
        started = 0.25 * p.transient_strain <= s.strain or s.step >= KN_STEER_AFTER_STEPS
        # not at the close of a run that has ended (jammed): no step would use it
        if (not self.kn_fixed and started and s.strain < p.transient_strain and s.status == "running"
                and row["mean_max_overlap"] > 0):
            factor = math.sqrt(row["mean_max_overlap"] / p.target_overlap)
            s.kn = max(0.5 * initial_kn(p), s.kn * min(1.5, max(0.8, factor)))
        self._acc[:] = 0.0

    def _check_jammed(self) -> bool:
        s, p = self.s, self.p
        tau = self.stress * s.time  # strain the solvent alone would have reached
        if tau - s.jam_tau_mark >= p.jam_eta_r * p.jam_strain_window:
            gained = s.strain - s.jam_strain_mark
            if gained < p.jam_strain_window:
                s.jam_creep_eta_r = (tau - s.jam_tau_mark) / gained if gained > 0 else math.inf
                self.jam_reason = (f"crept {gained:.3g} strain while the solvent alone would have sheared "
                                   f"{tau - s.jam_tau_mark:.3g} (eta_r {s.jam_creep_eta_r:.3g} >= jam_eta_r)")
                return True
            s.jam_tau_mark = tau
            s.jam_strain_mark = s.strain
        return False

    # -- driver -------------------------------------------------------------------
    def run(self, progress=None, checkpoint=None, snapshot=None, progress_every: float = 0.5) -> SimState:
        """Advance to ``params.strain`` or until jammed.

        ``checkpoint(state)`` is called at strain multiples of
        ``checkpoint_interval`` (sample boundaries, accumulators empty);
        ``snapshot(state)`` every ``snapshot_interval``; ``progress(info)``
        every ``progress_every`` seconds of wall time.
        """
        s, p = self.s, self.p
        t_wall0 = _time.perf_counter() - s.wall_time
        t_last = -1e9
        ck_next = (math.floor(s.strain / p.checkpoint_interval + 1e-9) + 1) * p.checkpoint_interval
        # a resumed run starts at its checkpoint's step: the step schedule goes on as uninterrupted
        ck_step = s.step
        sn_next = None
        if p.snapshot_interval:
            sn_next = (math.floor(s.strain / p.snapshot_interval + 1e-9) + 1) * p.snapshot_interval
            if s.step == 0 and snapshot is not None:
                snapshot(s)
        stall_step, stall_strain, stall_time = s.step, s.strain, s.time
        self._pace_mark = (stall_step, stall_strain)
        self._pace_recent = deque([(s.step, s.strain)], maxlen=2)
        recent_every = max(1, STALL_CHECK_STEPS // 10)
        while s.strain < p.strain and s.status == "running":
            if s.step >= p.max_steps:
                raise StallError(f"step cap max_steps = {p.max_steps} reached at strain {s.strain:.4f}")
            if s.step - stall_step >= STALL_CHECK_STEPS:
                # the pace of the last steps must reach the target strain within
                # max_steps: a run whose strain does not advance ends here, not
                # after days.  If it crept at a viscosity above jam_eta_r it is
                # jammed (the jam test, which waits for the solvent to advance
                # jam_eta_r x its window, would say so only after ~1e6 more steps
                # when overlap relaxation keeps the steps short); otherwise the
                # steps themselves are the trouble (e.g. far too stiff contacts): failed
                per_step, need = pace(s.step, s.strain, stall_step, stall_strain, p.strain)
                if s.step + need > p.max_steps:
                    gained = s.strain - stall_strain
                    eta_creep = self.stress * (s.time - stall_time) / gained if gained > 0 else math.inf
                    if eta_creep >= p.jam_eta_r:
                        s.status = "jammed"
                        s.jam_creep_eta_r = eta_creep
                        self.jam_reason = (f"creeping at eta_r {eta_creep:.3g} >= jam_eta_r over the last "
                                           f"{s.step - stall_step} steps ({per_step:.2e} strain per step)")
                        break
                    raise StallError(
                        f"stalled at strain {s.strain:.4g}: {per_step:.2e} strain per step over the last "
                        f"{s.step - stall_step} steps (eta_r {eta_creep:.3g} there) would need {need:.3g} more "
                        f"steps to reach strain {p.strain:g} (max_steps = {p.max_steps})")
                stall_step, stall_strain, stall_time = s.step, s.strain, s.time
                self._pace_mark = (stall_step, stall_strain)
            self.step()
            if (s.step - stall_step) % recent_every == 0:
                self._pace_recent.append((s.step, s.strain))
            if self._check_jammed():
                s.status = "jammed"
            if s.strain >= self._next_sample or s.status != "running" or s.strain >= p.strain:
                if self._acc[A_STEPS] > 0:
                    self._close_sample()
                self._next_sample = (math.floor(s.strain / p.output_interval + 1e-9) + 1) * p.output_interval
                if sn_next is not None and snapshot is not None and s.strain >= sn_next:
                    snapshot(s)
                    sn_next = (math.floor(s.strain / p.snapshot_interval + 1e-9) + 1) * p.snapshot_interval
            # at a strain checkpoint (a sample boundary), or checkpoint_steps after the
            # last one wherever that falls: a creeping run's sample can span 1e5 steps
            if ((s.strain >= ck_next or s.step - ck_step >= p.checkpoint_steps)
                    and s.strain < p.strain and s.status == "running"):
                if checkpoint is not None:
                    s.wall_time = _time.perf_counter() - t_wall0
                    s.sample_acc = self._acc.copy() if self._acc[A_STEPS] > 0 else np.zeros(0)
                    checkpoint(s)
                # a run resumed from here starts with a fresh solver (new
                # ordering): so does this one, checkpointed or not, so
                # that both continue bit for bit
                self.solver.forget_ordering()
                self._install_pairs()
                ck_next = (math.floor(s.strain / p.checkpoint_interval + 1e-9) + 1) * p.checkpoint_interval
                ck_step = s.step
            now = _time.perf_counter()
            if progress is not None and now - t_last >= progress_every:
                t_last = now
                progress(self.progress_info(now - t_wall0))
        if s.status == "running":
            s.status = "ok"
        s.wall_time = _time.perf_counter() - t_wall0
        if progress is not None:
            progress(self.progress_info(s.wall_time))
        return s

    def progress_info(self, wall: float) -> dict:
        s = self.s
        eta_mean = float("nan")
        if len(s.samples):
            col = SAMPLE_FIELDS.index
            t = s.samples[:, col("time")]
            dt = np.diff(np.concatenate([[0.0], t]))
            dg = np.diff(np.concatenate([[0.0], s.samples[:, col("strain")]]))
            sel = observables.steady_samples(s.samples[:, col("strain")], self.p.transient_strain)
            if sel.any() and dg[sel].sum() > 0:
                eta_mean = self.stress * dt[sel].sum() / dg[sel].sum()
        # the pace check's outlook: at the pace of the last tenth to fifth of a
        # window, will the next check or the one after end the run (jammed or
        # stalled)?  Judged once a tenth of a window has passed, so that a few
        # slow steps do not decide it
        mark_step, mark_strain = self._pace_mark
        seen = s.step - mark_step
        end = None
        old_step, old_strain = self._pace_recent[0]
        if s.status == "running" and s.step - old_step >= max(1, STALL_CHECK_STEPS // 10):
            recent = (s.strain - old_strain) / (s.step - old_step)
            end = pace_outlook(s.step, s.strain, mark_step, mark_strain, recent, self.p.strain,
                               self.p.max_steps, STALL_CHECK_STEPS)
        return {"strain": s.strain, "strain_target": self.p.strain, "eta_r": self.last_eta_r,
                "eta_r_mean": eta_mean, "shear_rate": self.last_shear_rate, "steps": s.step,
                "wall": wall, "status": s.status,
                "steps_to_pace_check": max(0, STALL_CHECK_STEPS - seen), "ends_at_pace_check": end is not None,
                "steps_to_pace_end": end}


def blocking_sem(values: np.ndarray, weights: np.ndarray, min_blocks: int = 3) -> float:
    """Standard error of a weighted mean of a correlated series, by blocking.

    Flyvbjerg-Petersen: the series is cut into blocks of 1, 2, 4, ... samples
    (the remainder dropped), the standard error of the block means is computed
    at each size while at least ``min_blocks`` blocks remain, and the largest
    is returned.  Blocks shorter than the correlation strain underestimate the
    error; once they are longer the estimate levels off; the maximum over the
    levels guards against a level that is small by chance, as a fixed small
    number of blocks is (two blocks of about one strain unit each give an
    error with one degree of freedom, which can be near zero).  Near jamming
    eta_r stays correlated over ~0.5-1 strain, so for a run of a few strain
    units even the largest level (three blocks) is a lower estimate; the
    spread over realizations is the better error where there are several.
    """
    m = len(values)
    if m < min_blocks or min_blocks < 2:
        return float("nan")
    best = float("nan")
    size = 1
    while m // size >= min_blocks:
        nb = m // size
        v = values[: nb * size].reshape(nb, size)
        w = weights[: nb * size].reshape(nb, size)
        ws = w.sum(axis=1)
        ok = ws > 0
        if ok.sum() >= 2:
            means = (v[ok] * w[ok]).sum(axis=1) / ws[ok]
            sem = float(np.std(means, ddof=1) / math.sqrt(ok.sum()))
            if not best >= sem:  # also replaces the initial NaN
                best = sem
        size *= 2
    return best


def summarize(params: SimParams, state: SimState) -> dict:
    """Steady-state summary (names of ``susp_cli.schema.SUMMARY_VARS``; the rules: ``observables.OBSERVABLES``)."""
    return observables.steady_summary(params, state, blocking_sem)
