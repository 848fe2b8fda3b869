"""susp against LF_DEM from the same initial packings (issue 14).

For each state point (N, stress) and seed, at delta 4, alpha 0.25, phi 0.55:

1. build susp's initial packing (``susp_cli.sim.engine.initial_state``) and
   write it in LF_DEM's text configuration format, mapping the axes
   susp (x flow, y gradient, z vorticity) -> LF_DEM (x flow, z gradient,
   y vorticity) by the proper rotation about x

       x_L = x_s,   y_L = (L - z_s) mod L,   z_L = y_s

   (u = rate y_s e_x becomes u = rate z_L e_x, and susp's imposed rotation
   -rate/2 e_z becomes LF_DEM's +rate/2 e_y);  both codes start at Lees-Edwards
   offset 0 and shift the image box above (+gradient) by +strain L in x;
2. run LF_DEM (user-built binary, ``--lfdem``) in its own temporary folder,
   ``LF_DEM -s <stress>cl conf.dat params.txt``, with the parameter file of
   :func:`lfdem_parameters`;
3. run susp from the same state with SimParams(kn = 100 x stress, kt_ratio
   0.5, mu 1, disp_max 1e-3, lub_max_gap 0.5, lub_regularization 1e-3);
4. store one small JSON per run under ``--out`` (steady-state means with
   blocking errors, and the time series per 0.01 strain), keyed by code, N,
   stress, seed and strain: finished runs are skipped on a rerun (resumable,
   files written atomically).

``--report`` only tabulates what exists: per (N, stress) the mean of each
code over seeds and the paired difference susp - LF_DEM with its standard
error over seeds (std of the per-seed differences / sqrt(n)) and its size in
standard errors, for eta_r, its contact and hydrodynamic parts, N1/stress,
the frictional fraction and the mean largest overlap; writes
``compare.csv`` and ``compare.png`` in the out dir.

``--check`` is the step-by-step test of the mapping: both codes from the same
packing to strain 0.2, the instantaneous eta_r (and shear rate, contact
number) at every 0.01 strain side by side.  ``--dense-check`` does the same
from a configuration susp has sheared for ``--from-strain`` (many contacts,
springs reset in both), with ``--lfdem-variant NAME=PATH`` for repaired
copies of LF_DEM.  ``--windows`` restarts LF_DEM from susp's full states
(springs included) at ``--window-starts`` strains of one susp run and
compares the means over the next ``--window-strain`` pair by pair.

LF_DEM variants (``--codes``):

* ``lfdem``: LF_DEM with ``contact_relaxation_time = -1``: its contact
  dashpot is then the lubrication resistance at h = 0 (normal 1/delta_lub,
  tangential log(1/delta_lub)), which is susp's model (docs/physics.md, "Resistance":
  the lubrication at contact is the contact's dashpot);
* ``lfdem_keep``: the ``lfdem`` parameters run by ``--lfdem-keep PATH``, a
  copy of LF_DEM repaired to keep a contact's tangential spring when its
  interaction is moved in LF_DEM's vector (benchmarks/README.md, "LF_DEM
  loses tangential springs");
* ``lfdem_rt``: LF_DEM's default ``contact_relaxation_time = 1e-3`` (in the
  critical-load time unit): a normal dashpot ``4 k_n t_r`` in place of
  ``1/delta_lub`` (40 instead of 1000 at k_n = 1e4), the tangential one
  unchanged.

Bookkeeping: LF_DEM's ``Viscosity(contact)`` is the xF virial of the spring
AND dashpot forces of contacting pairs (Contact::calcContactStress,
System::calcContactXFPerParticleStressControlled) plus the lubrication
stresslets (gap > 0 pairs) of the contact-driven velocities (velocity
component "contact"); ``Viscosity(hydro)`` is solvent + R_SE:E + the
lubrication stresslets of the rate-proportional velocities.  susp's
``eta_r_contact`` is the spring virial only, ``eta_r_contact_driven`` the
spring virial + all lubrication stresslets (contacting pairs included) of the
contact-driven velocities; it lacks the dashpot's rate-proportional part,
which LF_DEM books as contact and susp as hydro.

Usage::

    python benchmarks/lfdem_compare.py --lfdem /work/lfdem_src/LF_DEM/LF_DEM \
        --n 500 --stress 100 --seeds 1 2 3 4 5 6 --strain 6 --transient 2
    python benchmarks/lfdem_compare.py --lfdem PATH --check --n 500 --stress 100 --seeds 1
    python benchmarks/lfdem_compare.py --report

Run single-threaded (NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
OPENBLAS_NUM_THREADS=1 OMP_THREAD_LIMIT=1; the harness sets them if unset).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "lfdem_compare"

DELTA, ALPHA, PHI = 4.0, 0.25, 0.55
KN_PER_STRESS = 100.0
CODES = ("susp", "lfdem", "lfdem_rt", "lfdem_keep")
LFDEM_CODES = ("lfdem", "lfdem_rt", "lfdem_keep")
# lfdem_keep: LF_DEM built with its contact-history repair (benchmarks/README.md,
# "LF_DEM loses tangential springs"), run with the lfdem parameters
LFDEM_PARAMS = {"lfdem": "lfdem", "lfdem_rt": "lfdem_rt", "lfdem_keep": "lfdem"}

# quantities compared (name in the per-run summary, label)
QUANTITIES = (
    ("eta_r", "eta_r"),
    ("eta_r_contact", "eta_r contact (own booking)"),
    ("eta_r_hydro", "eta_r hydro incl. solvent (own booking)"),
    ("eta_r_contact_lfbook", "eta_r contact, LF_DEM's booking (susp: spring virial + all lubrication "
                             "stresslets of contacting pairs + of contact-driven velocities)"),
    ("eta_r_hydro_lfbook", "eta_r hydro incl. solvent, LF_DEM's booking (eta_r minus the line above; LF_DEM: "
                           "its own hydro)"),
    ("eta_r_contact_driven", "susp eta_r_contact_driven (no rate-proportional dashpot part) vs LF_DEM contact"),
    ("N1_over_stress", "N1 / stress"),
    ("frictional_fraction", "frictional fraction"),
    ("contacts_per_particle", "contacts per particle"),
    ("mean_max_overlap", "mean largest overlap |h|/abar (susp: time mean; LF_DEM: every 0.01 strain)"),
    ("max_overlap_sampled", "largest overlap |h|/abar per 0.01 strain (susp: max over the sample, >= LF_DEM's "
                            "instantaneous value)"),
)


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _susp_commit(repo: Path | None = None) -> str:
    """The git commit of the susp checkout that ran (which engine a run file comes from).

    '-dirty' when a tracked file outside benchmarks/results/ differs from that
    commit: the run files and tables that ``--report`` rewrites there say
    nothing about the engine (git's own ``--dirty`` counted them).
    """
    repo = Path(__file__).resolve().parent if repo is None else repo
    try:
        out = subprocess.run(["git", "-C", str(repo), "describe", "--always"],
                             capture_output=True, text=True, timeout=30)
        commit = out.stdout.strip()
        if not commit:
            return "unknown"
        changed = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no",
                                  "--", ":(top)", ":(top,exclude)benchmarks/results"],
                                 capture_output=True, text=True, timeout=30)
        return commit + ("-dirty" if changed.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def atomic_write_json(path: Path, obj) -> None:
    """Compact JSON, written atomically by the project's own writer."""
    from susp_cli.atomic import atomic_write_text

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(obj, separators=(",", ":"), allow_nan=True))


def run_key(code: str, n: int, stress: float, seed: int, strain: float) -> str:
    return f"{code}_N{n}_S{stress:g}_seed{seed}_g{strain:g}"


def kn_for(stress: float) -> float:
    return KN_PER_STRESS * stress


def sim_params(n: int, stress: float, seed: int, strain: float, transient: float):
    from susp_cli.sim.params import SimParams
    return SimParams(delta=DELTA, alpha=ALPHA, phi=PHI, stress=stress, n_particles=n, seed=seed,
                     kn=kn_for(stress), kt_ratio=0.5, mu=1.0, disp_max=1e-3, lub_max_gap=0.5,
                     lub_regularization=1e-3, strain=strain, transient_strain=min(transient, 0.5 * strain),
                     output_interval=0.01, checkpoint_interval=1e9, **_EULER)


# LF_DEM's integrator (explicit Euler, disp_max 1e-3 above), named where the
# engine has the option (susp's default step is 2e-3)
def _euler() -> dict:
    """LF_DEM's integrator and its lever arms for the tangential contact force
    (the radii), named where the engine has the options."""
    from susp_cli.sim.params import SimParams
    out = {"integrator": "euler"} if "integrator" in SimParams.model_fields else {}
    if "contact_lever" in SimParams.model_fields:
        out["contact_lever"] = "radius"
    return out


_EULER = _euler()


def _double_solver() -> dict:
    """LF_DEM solves in double precision: so does susp here (its default is
    single precision refined to a residual of 1e-5)."""
    try:
        from susp_cli.sim.solver import double_precision_backend
    except ImportError:  # engines before pardiso32 solve in double anyway
        return {}
    return {"solver": double_precision_backend()}


def blocking_sem_equal(values: np.ndarray) -> float:
    from susp_cli.sim.engine import blocking_sem
    v = np.asarray(values, float)
    return blocking_sem(v, np.ones_like(v))


# ---------------------------------------------------------------------------
# LF_DEM side
# ---------------------------------------------------------------------------
def susp_to_lfdem_positions(pos: np.ndarray, L: float) -> np.ndarray:
    """susp (x flow, y gradient, z vorticity) -> LF_DEM (x flow, y vorticity, z gradient).

    Proper rotation by -90 degrees about x: (x, y, z)_L = (x_s, -z_s, y_s),
    with y wrapped back into [0, L).
    """
    out = np.empty_like(pos)
    out[:, 0] = pos[:, 0]
    y = (L - pos[:, 2]) % L
    y[y >= L] -= L
    out[:, 1] = y
    out[:, 2] = pos[:, 1]
    return out


def write_lfdem_conf(path: Path, pos: np.ndarray, radius: np.ndarray, L: float, dispx: float = 0.0) -> None:
    """LF_DEM text configuration (Configuration.h readTxtBaseConfiguration):
    two header lines (names, values; lx ly lz vf and dispx read by name, dispy
    default 0), then ``x y z radius`` per particle.  ``dispx`` is the
    Lees-Edwards x shift of the image box above (susp's ``le_offset``: the
    rotation about x keeps x and maps susp's +y image onto LF_DEM's +z one)."""
    p = susp_to_lfdem_positions(pos, L)
    small = radius < radius.max() - 1e-12 if radius.max() > radius.min() else np.ones(len(radius), bool)
    vol = 4.0 / 3.0 * np.pi * radius ** 3
    V = L ** 3
    vf1 = vol[small].sum() / V
    vf2 = vol[~small].sum() / V
    with open(path, "w") as f:
        f.write("# np1 np2 vf lx ly lz vf1 vf2 dispx\n")
        f.write(f"# {int(small.sum())} {int((~small).sum())} {vf1 + vf2:.15g} {L:.15g} {L:.15g} {L:.15g} "
                f"{vf1:.15g} {vf2:.15g} {dispx:.15g}\n")
        for (x, y, z), a in zip(p, radius):
            f.write(f"{x:.15g} {y:.15g} {z:.15g} {a:.15g}\n")


def write_lfdem_binary_conf(path: Path, pos: np.ndarray, radius: np.ndarray, L: float, dispx: float,
                            pi: np.ndarray, pj: np.ndarray, ut: np.ndarray) -> None:
    """LF_DEM binary configuration (Configuration.h readBinaryBaseConfiguration,
    format 2): the positions of :func:`write_lfdem_conf` and, per contact, its
    tangential stretch (LF_DEM's ``disp_tan``, displacement of p1 relative to
    p0, as susp's ``ut`` for i < j), rotated into LF_DEM's axes.  Read with
    LF_DEM's ``-n`` option.  Pairs with no stretch are left out."""
    import struct
    p = susp_to_lfdem_positions(pos, L)
    keep = np.flatnonzero(np.abs(ut).sum(axis=1) > 0)
    vol = (4.0 / 3.0 * np.pi * radius ** 3).sum() / L ** 3
    with open(path, "wb") as f:
        f.write(struct.pack("<iiidddddd", -1, 2, len(radius), vol, L, L, L, dispx, 0.0))
        for (x, y, z), a in zip(p, radius):
            f.write(struct.pack("<dddd", x, y, z, a))
        f.write(struct.pack("<I", len(keep)))
        for k in keep:
            u = ut[k]
            # the rotation about x of susp_to_lfdem_positions, for a vector: (x, -z, y)
            f.write(struct.pack("<IIdddddd", int(pi[k]), int(pj[k]), u[0], -u[2], u[1], 0.0, 0.0, 0.0))


def read_lfdem_binary_conf(path: Path) -> dict:
    """LF_DEM binary configuration, format 2 (Simulation::outputConfigurationBinary)
    back in susp's axes: positions, radii, the Lees-Edwards x shift and, per
    contact (i < j, sorted), the tangential stretch (the inverse rotation of
    :func:`write_lfdem_binary_conf`)."""
    import struct
    b = Path(path).read_bytes()
    sw, fmt, n = struct.unpack_from("<iii", b, 0)
    if sw != -1 or fmt != 2:
        raise ValueError(f"{path}: LF_DEM binary configuration format {fmt} (switch {sw}); 2 is read")
    vf, lx, ly, lz, dispx, dispy = struct.unpack_from("<dddddd", b, 12)
    off = 12 + 48
    a = np.frombuffer(b, "<f8", 4 * n, off).reshape(n, 4)
    off += 32 * n
    (nc,) = struct.unpack_from("<I", b, off)
    off += 4
    rec = np.frombuffer(b, np.dtype([("p0", "<u4"), ("p1", "<u4"), ("d", "<f8", 6)]), nc, off)
    L = lx
    pos = np.empty((n, 3))
    pos[:, 0] = a[:, 0]
    pos[:, 1] = a[:, 2]
    z = (L - a[:, 1]) % L
    z[z >= L] -= L
    pos[:, 2] = z
    i = np.minimum(rec["p0"], rec["p1"]).astype(np.int64)
    j = np.maximum(rec["p0"], rec["p1"]).astype(np.int64)
    sign = np.where(rec["p0"] <= rec["p1"], 1.0, -1.0)[:, None]  # displacement of j relative to i
    d = rec["d"][:, :3]
    ut = sign * np.stack([d[:, 0], d[:, 2], -d[:, 1]], axis=1)
    order = np.lexsort((j, i))
    return {"pos": pos, "radius": a[:, 3].copy(), "L": L, "dispx": dispx, "pi": i[order], "pj": j[order],
            "ut": np.ascontiguousarray(ut[order])}


def lfdem_parameters(stress: float, strain: float, code: str, every: float = 0.01,
                     config_every: float | None = None, binary_conf: bool = False) -> str:
    """LF_DEM parameter file (``key = value;``, comments ``/* */``).  ``binary_conf``:
    configurations (with the contacts' tangential stretches) every ``config_every``
    strain as ``conf_*.bin``."""
    kn = kn_for(stress)
    lines = [
        "lubrication_model = tangential;",
        "lub_max_gap = 0.5;",
        "lub_reduce_parameter = 1e-3;",
        "sd_coeff = 1;",
        "critical_load = 1cl;",          # CLM: friction_model switched to 2 by LF_DEM
        f"kn = {kn:.12g}cl;",
        "kt = 0.5kn;",
        "kr = 0kn;",
        "mu_static = 1;",
        "integration_method = 0;",        # Euler
        "disp_max = 1e-3;",
        f"time_end = {strain:g}h;",       # h suffix under stress control = strain
        f"time_interval_output_data = {every:g}h;",
        f"time_interval_output_config = {config_every if config_every else max(strain, 1.0):g}h;",
        f"out_binary_conf = {'true' if binary_conf else 'false'};",
        "out_data_particle = false;",
        "out_data_interaction = false;",
    ]
    code = LFDEM_PARAMS.get(code, code)
    if code == "lfdem":
        # dashpot = lubrication at contact (normal 1/delta_lub, tangential log(1/delta_lub))
        lines += ["contact_relaxation_time = -1cl;", "contact_relaxation_time_tan = -1cl;"]
    elif code == "lfdem_rt":
        lines += ["contact_relaxation_time = 1e-3cl;", "contact_relaxation_time_tan = -1cl;"]
    else:
        raise ValueError(code)
    return "\n".join(lines) + "\n"


def read_lfdem_data(path: Path) -> dict:
    """data_*.dat: header lines ``#k: name`` (1-based columns), then rows."""
    names = {}
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                s = line[1:].strip()
                if ":" in s:
                    k, _, name = s.partition(":")
                    if k.strip().isdigit():
                        names[int(k.strip()) - 1] = name.strip()
                continue
            if line.strip():
                rows.append([float(v) for v in line.split()])
    a = np.array(rows) if rows else np.zeros((0, max(names) + 1 if names else 0))
    return {"names": names, "data": a}


def _col(d: dict, *cands: str) -> np.ndarray:
    names = d["names"]
    for c in cands:
        for i, n in names.items():
            if n.lower() == c.lower():
                return d["data"][:, i]
    for c in cands:
        for i, n in names.items():
            if n.lower().startswith(c.lower()):
                return d["data"][:, i]
    raise KeyError(f"none of {cands} in LF_DEM data columns {sorted(names.values())}")


def lfdem_series(d: dict, stress: float) -> dict:
    a = d["data"]
    strain = _col(d, "cumulated shear strain")
    rate = _col(d, "shear rate")
    eta = _col(d, "viscosity")
    eta_c = _col(d, "Viscosity(contact)")
    eta_h = _col(d, "Viscosity(hydro)")
    try:  # lubrication stresslets of the velocities driven by the dashpot's R_FU.U_inf (rate proportional)
        eta_d = _col(d, "Viscosity(dashpot)")
    except KeyError:
        eta_d = np.zeros_like(eta_h)
    n1v = _col(d, "N1 viscosity")
    z = _col(d, "contact number")
    zf = _col(d, "frictional contact number")
    mingap = _col(d, "min gap")
    with np.errstate(invalid="ignore", divide="ignore"):
        ff = np.where(z > 0, zf / z, np.nan)
    return {
        "strain": strain, "shear_rate": rate, "eta_r": eta, "eta_r_contact": eta_c,
        # everything LF_DEM does not book as contact (solvent, R_SE:E, lubrication stresslets of the
        # rate-proportional velocities, "dashpot" group) is hydro
        "eta_r_hydro": eta_h + eta_d, "eta_r_contact_driven": eta_c, "eta_r_contact_lfbook": eta_c,
        "eta_r_dashpot_group": eta_d,
        # N1 viscosity = N1 / rate (viscosity units), so N1/stress = N1v * rate / stress (rate x eta_r = stress)
        "N1_over_stress": n1v * rate / stress,
        "contacts_per_particle": z, "frictional_contacts_per_particle": zf, "frictional_fraction": ff,
        "max_overlap": np.maximum(-mingap, 0.0),
        "n_rows": a.shape[0],
    }


def run_lfdem_conf(binary: str, code: str, stress: float, strain: float, pos: np.ndarray, radius: np.ndarray,
                   L: float, workdir: str | None, prefix: str, dispx: float = 0.0,
                   every: float = 0.01, springs=None, **conf_out) -> tuple[dict, dict, float, Path, list]:
    """LF_DEM from one configuration (susp's axes) for ``strain``, data every
    ``every`` strain: (data columns, series, wall time [s], run folder, command).
    ``springs`` = (pi, pj, ut): start with these tangential stretches (binary
    configuration)."""
    wd = Path(tempfile.mkdtemp(prefix=prefix, dir=workdir))
    if springs is None:
        write_lfdem_conf(wd / "conf.dat", pos, radius, L, dispx)
        cmd = [os.path.abspath(binary), "-s", f"{stress:g}cl", "conf.dat", "params.txt"]
    else:
        write_lfdem_binary_conf(wd / "conf.bin", pos, radius, L, dispx, *springs)
        cmd = [os.path.abspath(binary), "-n", "-s", f"{stress:g}cl", "conf.bin", "params.txt"]
    (wd / "params.txt").write_text(lfdem_parameters(stress, strain, code, every, **conf_out))
    t0 = time.perf_counter()
    with open(wd / "stdout.log", "w") as fo, open(wd / "stderr.log", "w") as fe:
        rc = subprocess.call(cmd, cwd=wd, stdout=fo, stderr=fe)
    wall = time.perf_counter() - t0
    datas = sorted(wd.glob("data_*.dat"))
    if rc != 0 or not datas:
        raise RuntimeError(f"LF_DEM failed (rc {rc}) in {wd}: {(wd / 'stderr.log').read_text()[-2000:]}")
    d = read_lfdem_data(datas[0])
    return d, lfdem_series(d, stress), wall, wd, cmd


def lfdem_binary(args, code: str) -> str:
    """The LF_DEM binary that runs ``code``: --lfdem-keep for lfdem_keep, else --lfdem."""
    binary = args.lfdem_keep if code == "lfdem_keep" else args.lfdem
    if not binary:
        raise SystemExit(f"{'--lfdem-keep' if code == 'lfdem_keep' else '--lfdem'} PATH is needed to run {code}")
    return binary


def run_lfdem(binary: str, code: str, n: int, stress: float, seed: int, strain: float,
              transient: float, workdir: str | None, keep: bool = False) -> dict:
    from susp_cli.sim.engine import initial_state
    p = sim_params(n, stress, seed, strain, transient)
    st = initial_state(p)
    d, ser, wall, wd, cmd = run_lfdem_conf(binary, code, stress, strain, st.pos, st.radius, st.L, workdir,
                                      f"lfdem_{code}_N{n}_S{stress:g}_s{seed}_")
    t_file = sorted(wd.glob("t_*.dat"))
    n_steps = float("nan")
    if t_file:
        try:
            vals = t_file[0].read_text().splitlines()[-1].split()
            n_steps = float(vals[3])
        except Exception:
            pass
    res = {"code": code, "n": n, "stress": stress, "seed": seed, "strain": strain, "transient": transient,
           "kn": kn_for(stress), "wall_time": wall, "n_steps": n_steps, "cmd": " ".join(cmd[1:]),
           "params_file": lfdem_parameters(stress, strain, code), "columns": d["names"],
           "status": "ok"}
    res.update(summarize_series(ser, transient))
    res["series"] = pack_series(ser)
    if not keep:
        shutil.rmtree(wd, ignore_errors=True)
    else:
        res["workdir"] = str(wd)
    return res


# ---------------------------------------------------------------------------
# susp side
# ---------------------------------------------------------------------------
def susp_series(state) -> dict:
    from susp_cli.sim.engine import SAMPLE_FIELDS
    S = state.samples
    col = SAMPLE_FIELDS.index
    out = {k: S[:, col(k)] for k in ("strain", "shear_rate", "eta_r", "eta_r_contact",
                                     "contacts_per_particle", "frictional_fraction", "max_overlap",
                                     "mean_max_overlap")}
    # the engine's name since the rename (before: eta_r_contact_lfdem, which it is not)
    out["eta_r_contact_driven"] = S[:, col("eta_r_contact_driven" if "eta_r_contact_driven" in SAMPLE_FIELDS
                                           else "eta_r_contact_lfdem")]
    out["eta_r_hydro"] = S[:, col("eta_r_hydro")] + 1.0  # with the solvent, as LF_DEM's Viscosity(hydro)
    out["N1_over_stress"] = S[:, col("N1")] / state_stress(state)
    return out


_STRESS = {}


def state_stress(state) -> float:
    return _STRESS[id(state)]


_CURRENT = [None]


def _booked_simulation_class():
    """A Simulation that also integrates LF_DEM's contact booking.

    LF_DEM books as "contact" the spring virial, the dashpot (= lubrication at
    contact) force virial for ALL velocities (affine, shear-driven and
    contact-driven) and the lubrication stresslets of the contact-driven
    velocities.  susp's ``eta_r_contact_driven`` lacks the contacting pairs'
    stresslet of the rate-proportional velocities (affine + U1), which susp
    books as hydro.  This subclass evaluates that missing piece each step (the
    engine's own ``hydro_stresslets`` restricted to pairs with h < 0) without
    touching the engine's numbers: ``eta_r_contact_lfbook`` per sample.
    """
    import susp_cli.sim.engine as eng
    from susp_cli.sim.lubrication import XY

    if not getattr(eng, "_lfdem_compare_patched", False):
        orig = eng.hydro_stresslets

        def hydro_stresslets_booked(pi, pj, nvec, lub, loglub, active, species, consts, pair_class,
                                    vel_rate, vel_contact, out_rate, out_contact, *rest):
            # rest: the arguments engines after these gained (the contact strain scale)
            orig(pi, pj, nvec, lub, loglub, active, species, consts, pair_class,
                 vel_rate, vel_contact, out_rate, out_contact, *rest)
            sim = _CURRENT[0]
            if sim is not None and sim._gap.shape[0] == pi.shape[0]:
                act = active & (sim._gap < 0.0)
                rh = np.zeros_like(out_rate)  # one row per pair class, as many as the engine books
                ch = np.zeros_like(out_contact)
                orig(pi, pj, nvec, lub, loglub, act, species, consts, pair_class, vel_rate, vel_contact, rh, ch,
                     *rest)
                sim._contact_rate_xy = float(rh[:, XY].sum())

        eng.hydro_stresslets = hydro_stresslets_booked
        orig_contacts = eng.contact_forces

        def contact_forces_recorded(*args):
            # the step's largest overlap |h|/a_bar, kept so that a sample can report the
            # instantaneous value at its end, as LF_DEM writes it (not the sample's maximum)
            max_ov = orig_contacts(*args)
            sim = _CURRENT[0]
            if sim is not None:
                sim._last_max_ov = float(max_ov)
            return max_ov

        eng.contact_forces = contact_forces_recorded
        eng._lfdem_compare_patched = True

    class BookedSimulation(eng.Simulation):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            self._contact_rate_xy = 0.0
            self._lf_extra = 0.0
            self.lf_extra_samples = []
            self._last_max_ov = float("nan")
            self.overlap_now_samples = []

        def step(self):
            _CURRENT[0] = self
            self._contact_rate_xy = 0.0
            try:
                super().step()
            finally:
                _CURRENT[0] = None
            self._lf_extra += self.stress_factor * self.last_shear_rate * self._contact_rate_xy * self.last_dt

        def _close_sample(self):
            g = self._acc[eng.A_STRAIN]
            self.lf_extra_samples.append(self._lf_extra / g if g > 0 else float("nan"))
            self.overlap_now_samples.append(self._last_max_ov)
            self._lf_extra = 0.0
            super()._close_sample()

    return BookedSimulation


def run_susp(n: int, stress: float, seed: int, strain: float, transient: float) -> dict:
    from susp_cli.sim.engine import initial_state, summarize
    p = sim_params(n, stress, seed, strain, transient)
    st = initial_state(p)
    _STRESS[id(st)] = stress
    sim = _booked_simulation_class()(p, st, solver_threads=1, **_double_solver())
    t0 = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - t0
    summ = summarize(p, st)
    ser = susp_series(st)
    extra = np.asarray(sim.lf_extra_samples, float)
    if len(extra) == len(ser["eta_r"]):
        ser["eta_r_contact_lfbook"] = ser["eta_r_contact_driven"] + extra
    now = np.asarray(sim.overlap_now_samples, float)
    if len(now) == len(ser["eta_r"]):
        ser["max_overlap_now"] = now  # the instantaneous value at each sample's end, LF_DEM's estimator
    res = {"code": "susp", "n": n, "stress": stress, "seed": seed, "strain": strain, "transient": transient,
           "kn": kn_for(stress), "wall_time": wall, "n_steps": float(st.step), "status": st.status,
           "susp_summary": {k: (float(v) if isinstance(v, (int, float, np.floating)) else v)
                            for k, v in summ.items()}}
    # the same steady-state estimator as for LF_DEM (mean of the 0.01-strain samples, i.e. strain
    # weighted), so that both codes are averaged alike
    res.update(summarize_series(ser, transient))
    res["series"] = pack_series(ser)
    return res


# ---------------------------------------------------------------------------
# steady state
# ---------------------------------------------------------------------------
SERIES_KEYS = ("strain", "shear_rate", "eta_r", "eta_r_contact", "eta_r_hydro", "eta_r_contact_driven",
               "eta_r_contact_lfbook", "eta_r_dashpot_group",
               "N1_over_stress", "contacts_per_particle", "frictional_fraction", "max_overlap",
               "max_overlap_now")


def pack_series(ser: dict) -> dict:
    out = {}
    for k in SERIES_KEYS:
        if k in ser:
            out[k] = [float(f"{v:.6g}") if np.isfinite(v) else None for v in np.asarray(ser[k], float)]
    return out


def summarize_series(ser: dict, transient: float) -> dict:
    """Steady-state means over samples with strain > transient (samples are
    0.01 strain apart in both codes, so a plain mean is the strain-weighted
    mean), with blocking standard errors."""
    g = np.asarray(ser["strain"], float)
    sel = g > transient + 1e-9
    out = {"n_samples": int(sel.sum())}
    ov = ser.get("mean_max_overlap", ser["max_overlap"])
    vals = {
        "eta_r": ser["eta_r"], "eta_r_contact": ser["eta_r_contact"], "eta_r_hydro": ser["eta_r_hydro"],
        "eta_r_contact_driven": ser["eta_r_contact_driven"], "N1_over_stress": ser["N1_over_stress"],
        "eta_r_contact_lfbook": ser.get("eta_r_contact_lfbook", np.full(len(g), np.nan)),
        "contacts_per_particle": ser["contacts_per_particle"], "mean_max_overlap": ov,
    }
    for k, v in vals.items():
        v = np.asarray(v, float)[sel]
        ok = np.isfinite(v)
        out[k] = float(v[ok].mean()) if ok.any() else float("nan")
        out[k + "_sem"] = blocking_sem_equal(v[ok]) if ok.sum() >= 3 else float("nan")
    # frictional fraction: ratio of means (weighted by the contact number)
    z = np.asarray(ser["contacts_per_particle"], float)[sel]
    ff = np.asarray(ser["frictional_fraction"], float)[sel]
    ok = np.isfinite(ff) & (z > 0)
    out["frictional_fraction"] = float((ff[ok] * z[ok]).sum() / z[ok].sum()) if ok.any() else float("nan")
    out["frictional_fraction_sem"] = blocking_sem_equal(ff[ok]) if ok.sum() >= 3 else float("nan")
    mo = np.asarray(ser["max_overlap"], float)[sel]
    out["peak_overlap"] = float(np.nanmax(mo)) if len(mo) else float("nan")
    return out


# ---------------------------------------------------------------------------
# step-by-step check
# ---------------------------------------------------------------------------
def check_susp_instantaneous(n: int, stress: float, seed: int, strain: float = 0.2, every: float = 0.01) -> dict:
    """Step susp by hand and record instantaneous values at the first step that
    crosses each multiple of ``every`` (LF_DEM writes the values of the step
    that lands on the output strain)."""
    from susp_cli.sim.engine import initial_state
    p = sim_params(n, stress, seed, max(strain, 0.3), 0.1)
    return _step_and_record(p, initial_state(p), strain, every)


def _step_and_record(p, st, strain: float, every: float) -> dict:
    """Steps susp from ``st`` for ``strain`` and records the instantaneous
    values at the first step that crosses each multiple of ``every`` past the
    start (``every`` 0: at every step), each at the strain before the step
    (the configuration its stress is computed on), relative to the start."""
    from susp_cli.sim.engine import Simulation
    sim = Simulation(p, st, solver_threads=1, **_double_solver())
    out = {"strain": [], "eta_r": [], "shear_rate": [], "contacts_per_particle": [], "frictional_fraction": []}
    g0 = st.strain
    nxt = every
    t0 = time.perf_counter()
    while st.strain - g0 < strain + 1e-9:
        g_before = st.strain - g0
        sim.step()
        if every <= 0 or st.strain - g0 >= nxt - 1e-12:
            ncon = int((sim._gap < 0).sum())
            nf = int(((sim._gap < 0) & (sim._fric > 0)).sum())
            out["strain"].append(g_before)
            out["eta_r"].append(sim.last_eta_r)
            out["shear_rate"].append(sim.last_shear_rate)
            out["contacts_per_particle"].append(2.0 * ncon / sim.n)
            out["frictional_fraction"].append(nf / ncon if ncon else float("nan"))
            while every > 0 and nxt <= st.strain - g0 + 1e-12:
                nxt += every
    out["wall_time"] = time.perf_counter() - t0
    out["n_steps"] = st.step
    return out


def sheared_configuration(n: int, stress: float, seed: int, strain: float, cache: Path) -> dict:
    """susp's configuration after ``strain`` from the seed's packing (kept in
    ``cache``, an .npz, so that a rerun compares from the same state)."""
    if cache.exists():
        with np.load(cache) as z:
            return {k: z[k] for k in z.files}
    from susp_cli.sim.engine import Simulation, initial_state
    p = sim_params(n, stress, seed, strain, 0.5 * strain)
    st = initial_state(p)
    sim = Simulation(p, st, solver_threads=1, **_double_solver())
    t0 = time.perf_counter()
    sim.run()
    conf = {"pos": st.pos.copy(), "radius": st.radius.copy(), "species": st.species.copy(),
            "L": np.float64(st.L), "strain": np.float64(st.strain), "wall_time": np.float64(time.perf_counter() - t0),
            # the pair list and its tangential stretches (for --with-springs)
            "pi": st.pi.copy(), "pj": st.pj.copy(), "ut": st.ut.copy()}
    _save_npz(cache, conf)
    return conf


def do_dense_check(args) -> None:
    """Step by step from a sheared state, where nearly every particle touches
    another: susp shears the seed's packing for ``--from-strain``, then susp
    and LF_DEM (and any ``--lfdem-variant``) continue from that configuration
    for ``--check-strain`` with outputs every ``--check-every``.  Both start
    with no tangential spring (LF_DEM's text configuration carries none) and
    the same Lees-Edwards offset.  The first outputs, before the trajectories
    part, compare the instantaneous stress of the same dense configuration."""
    from susp_cli.sim.box import le_offset
    from susp_cli.sim.engine import SimState
    out = Path(args.out)
    variants = dict(v.split("=", 1) for v in (args.lfdem_variant or []))
    for n in args.n:
        for stress in args.stress:
            for seed in args.seeds:
                tag = f"N{n}_S{stress:g}_seed{seed}_from{args.from_strain:g}"
                conf_path = out / "check" / f"dense_{tag}_conf.npz"
                if args.with_springs:
                    tag += "_springs"
                    if conf_path.exists() and "ut" not in np.load(conf_path).files:
                        conf_path = out / "check" / f"dense_{tag}_conf.npz"  # an older cache without them
                path = out / "check" / f"dense_{tag}.json"
                conf = sheared_configuration(n, stress, seed, args.from_strain, conf_path)
                springs = (conf["pi"], conf["pj"], conf["ut"]) if args.with_springs else None
                res = json.loads(path.read_text()) if path.exists() and not args.force else {}
                res.update({"n": n, "stress": stress, "seed": seed, "from_strain": args.from_strain,
                            "every": args.check_every, "check_strain": args.check_strain,
                            "with_springs": bool(args.with_springs)})
                L, g0 = float(conf["L"]), float(conf["strain"])
                p = sim_params(n, stress, seed, g0 + args.check_strain + 0.1, 0.1)
                if "susp" not in res:
                    st = SimState(pos=conf["pos"].copy(), radius=conf["radius"].copy(),
                                  species=conf["species"].copy(), L=L, strain=g0, kn=kn_for(stress))
                    if springs is not None:  # the stretches follow their pairs into the first list
                        st.pi, st.pj, st.ut = (a.copy() for a in springs)
                    # every step: compared at LF_DEM's output strains by interpolation
                    res["susp"] = _step_and_record(p, st, args.check_strain, 0.0)
                runs = [(c, lfdem_binary(args, c), c) for c in args.codes if c != "susp"]
                runs += [(name, path_, "lfdem") for name, path_ in variants.items()]
                for name, binary, code in runs:
                    if name in res:
                        continue
                    _, ser, wall, wd, _ = run_lfdem_conf(binary, code, stress, args.check_strain, conf["pos"],
                                                      conf["radius"], L, args.workdir, f"dense_{name}_{tag}_",
                                                      dispx=le_offset(g0, L), every=args.check_every,
                                                      springs=springs)
                    shutil.rmtree(wd, ignore_errors=True)
                    res[name] = {k: [float(v) for v in ser[k]] for k in
                                 ("strain", "eta_r", "shear_rate", "contacts_per_particle", "frictional_fraction")}
                    res[name].update({"wall_time": wall, "binary": os.path.abspath(binary), "params": code})
                atomic_write_json(path, res)
                print_dense_check(res)


def print_dense_check(res: dict) -> None:
    """The table of a dense check: each LF_DEM variant at its output strains,
    susp's every-step series interpolated there (linear in strain)."""
    lf = [c for c in res if isinstance(res[c], dict) and c != "susp"]
    print(f"\ndense check N={res['n']} stress={res['stress']:g} seed={res['seed']} from strain "
          f"{res['from_strain']:g}: instantaneous eta_r (contacts per particle, frictional fraction) at "
          f"the strain since the common start")
    print(f"{'strain':>8} {'susp':>10} {'Z':>6} {'ff':>6}" + "".join(f" {c:>10} {c + '/susp':>14}" for c in lf))
    s = res["susp"]
    gs = np.asarray(s["strain"], float)
    ref = lf[0] if lf else None
    if ref is None:
        return
    for k, g in enumerate(res[ref]["strain"]):
        if g > gs[-1] + 1e-12:
            break
        eta_s = float(np.interp(g, gs, s["eta_r"]))
        z = float(np.interp(g, gs, s["contacts_per_particle"]))
        ff = float(np.interp(g, gs, s["frictional_fraction"]))
        line = f"{g:8.4f} {eta_s:10.5g} {z:6.3f} {ff:6.3f}"
        for c in lf:
            d = res[c]
            i = int(np.argmin(np.abs(np.asarray(d["strain"], float) - g)))
            line += f" {d['eta_r'][i]:10.5g} {d['eta_r'][i] / eta_s - 1:14.2%}"
        print(line)


def _save_npz(path: Path, arrays: dict) -> None:
    """A cache of arrays, written atomically (a file object: savez adds no suffix)."""
    from susp_cli.atomic import atomic_path
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)


def _cached_states(cache: Path, starts) -> dict:
    with np.load(cache) as z:
        conf = {k: z[k] for k in z.files}
    if not np.array_equal(np.asarray(conf["starts"], float), np.asarray(sorted(starts), float)):
        raise SystemExit(f"{cache} holds the states at strains {conf['starts'].tolist()}, not at "
                         f"--window-starts {sorted(starts)}: move it away or use another --out")
    return conf


def _window_states(n: int, stress: float, seed: int, starts: list[float], window: float, cache: Path) -> dict:
    """susp's own run from the seed's packing to ``max(starts) + window``, with
    its full state (positions, pair list, tangential stretches) at each start
    strain.  The engine continues bit for bit from a checkpoint (it drops its
    solver ordering there either way), so its window after a start is what a
    restart of susp from that state gives.  Kept in ``cache`` (an .npz)."""
    if cache.exists():
        return _cached_states(cache, starts)
    from susp_cli.sim.engine import SAMPLE_FIELDS, Simulation, initial_state
    end = max(starts) + window
    p = sim_params(n, stress, seed, end, min(starts))
    p = p.model_copy(update={"checkpoint_interval": _start_step(starts)})
    st = initial_state(p)
    _STRESS[id(st)] = stress
    saved = {}

    def checkpoint(s):
        for g in starts:
            if abs(s.strain - g) < 0.5 * p.output_interval and g not in saved:
                saved[g] = {"pos": s.pos.copy(), "pi": s.pi.copy(), "pj": s.pj.copy(), "ut": s.ut.copy(),
                            "strain": float(s.strain)}

    sim = Simulation(p, st, solver_threads=1, **_double_solver())
    t0 = time.perf_counter()
    sim.run(checkpoint=checkpoint)
    missing = [g for g in starts if g not in saved]
    if missing:
        raise RuntimeError(f"no checkpoint at strains {missing} (checkpoint interval {p.checkpoint_interval})")
    col = SAMPLE_FIELDS.index
    conf = {"radius": st.radius.copy(), "species": st.species.copy(), "L": np.float64(st.L),
            "starts": np.asarray(starts, float), "wall_time": np.float64(time.perf_counter() - t0),
            "samples_strain": st.samples[:, col("strain")].copy(),
            "samples_eta_r": st.samples[:, col("eta_r")].copy(),
            "samples_eta_r_contact": st.samples[:, col("eta_r_contact")].copy(),
            "samples_z": st.samples[:, col("contacts_per_particle")].copy()}
    for k, g in enumerate(starts):
        for key, v in saved[g].items():
            conf[f"w{k}_{key}"] = np.asarray(v)
    _save_npz(cache, conf)
    return conf


def _lfdem_window_states(binary: str, code: str, n: int, stress: float, seed: int, starts: list[float],
                         window: float, workdir: str | None, cache: Path) -> dict:
    """LF_DEM's own run from the seed's packing to ``max(starts) + window``,
    writing its full state (binary configuration: positions and the contacts'
    tangential stretches) at every start strain; read back in susp's axes.
    Kept in ``cache`` (an .npz) with LF_DEM's 0.01-strain series."""
    if cache.exists():
        return _cached_states(cache, starts)
    from susp_cli.sim.engine import initial_state
    end = max(starts) + window
    p = sim_params(n, stress, seed, end, min(starts))
    st = initial_state(p)
    _, ser, wall, wd, _ = run_lfdem_conf(binary, code, stress, end, st.pos, st.radius, st.L, workdir,
                                         f"winsrc_{code}_N{n}_S{stress:g}_s{seed}_", config_every=_start_step(starts),
                                         binary_conf=True)
    conf = lfdem_states_from_run(wd, ser, st, starts, wall)
    shutil.rmtree(wd, ignore_errors=True)
    _save_npz(cache, conf)
    return conf


def _start_step(starts) -> float:
    """The configuration interval that lands on every start strain."""
    return float(min(np.diff(sorted({0.0, *starts}))))


def lfdem_states_from_run(wd: Path, ser: dict, st, starts, wall: float = float("nan")) -> dict:
    """The window states of a finished LF_DEM run folder ``wd`` (its binary
    configurations, one every :func:`_start_step` from strain 0) with its
    series ``ser``, for the packing ``st`` it started from."""
    import re
    every = _start_step(starts)
    g = np.asarray(ser["strain"], float)
    conf = {"radius": st.radius.copy(), "species": st.species.copy(), "L": np.float64(st.L),
            "starts": np.asarray(starts, float), "wall_time": np.float64(wall), "samples_strain": g,
            "samples_eta_r": np.asarray(ser["eta_r"], float),
            "samples_eta_r_contact": np.asarray(ser["eta_r_contact"], float),
            "samples_z": np.asarray(ser["contacts_per_particle"], float)}
    # LF_DEM numbers its configurations 1, 2, ... from strain 0 on, one every `every` (it lands
    # its steps on the output strains); the Lees-Edwards shift cannot tell them apart, as
    # every whole strain has shift 0
    bins = {}
    for f in Path(wd).glob("conf_*.bin"):
        m = re.search(r"_(\d+)\.bin$", f.name)
        if m:
            bins[round((int(m.group(1)) - 1) * every, 9)] = f
    for k, g0 in enumerate(starts):
        f = bins.get(round(g0, 9))
        if f is None:
            raise RuntimeError(f"no LF_DEM configuration at strain {g0:g} in {wd}")
        c = read_lfdem_binary_conf(f)
        # its exact strain from its Lees-Edwards shift (dispx = strain L mod L; the step that
        # reached g0), checked against the data row of that step
        gg = g0 + ((c["dispx"] / st.L - g0 + 0.5) % 1.0 - 0.5)
        near = g[(g > g0 - 0.005) & (g < g0 + 0.02)]
        if not (g0 - 1e-9 <= gg < g0 + 0.02) or not len(near) or np.min(np.abs(near - gg)) > 1e-4:
            raise RuntimeError(f"{f}: its Lees-Edwards shift (strain {gg:.6g}) matches no data row near {g0:g}")
        if np.max(np.abs(c["radius"] - st.radius)) > 1e-9:
            raise RuntimeError("LF_DEM's configuration does not hold the packing's particles in order")
        conf.update({f"w{k}_pos": c["pos"], f"w{k}_pi": c["pi"], f"w{k}_pj": c["pj"], f"w{k}_ut": c["ut"],
                     f"w{k}_strain": np.float64(gg)})
    return conf


def _susp_window(n: int, stress: float, seed: int, conf: dict, k: int, window: float) -> dict:
    """susp restarted from window state ``k`` of ``conf`` (springs included) for
    ``window`` strain: its 0.01-strain samples, strain counted from the start."""
    from susp_cli.sim.engine import SAMPLE_FIELDS, SimState, Simulation
    g0 = float(conf[f"w{k}_strain"])
    p = sim_params(n, stress, seed, g0 + window, 0.0)
    st = SimState(pos=np.array(conf[f"w{k}_pos"], float), radius=np.array(conf["radius"], float),
                  species=np.array(conf["species"]), L=float(conf["L"]), strain=g0, kn=kn_for(stress))
    st.pi, st.pj, st.ut = (np.array(conf[f"w{k}_{q}"]) for q in ("pi", "pj", "ut"))
    sim = Simulation(p, st, solver_threads=1, **_double_solver())
    t0 = time.perf_counter()
    sim.run()
    col = SAMPLE_FIELDS.index
    S = st.samples
    return {"start": g0, "wall_time": time.perf_counter() - t0,
            "strain": (S[:, col("strain")] - g0).tolist(), "eta_r": S[:, col("eta_r")].tolist(),
            "eta_r_contact": S[:, col("eta_r_contact")].tolist(),
            "contacts_per_particle": S[:, col("contacts_per_particle")].tolist()}


def do_windows(args) -> None:
    """Windows of ``--window-strain`` from common full states: susp shears the
    seed's packing and keeps its state (springs included) at each
    ``--window-starts`` strain; LF_DEM (each of ``--codes`` but susp) restarts
    from each of those states.  susp's window is its own run after the start.
    Both are sampled every 0.01 strain; the window means are compared pair by
    pair, so that the common start takes out the state-to-state spread that
    makes steady-state runs noisy."""
    from susp_cli.sim.box import le_offset
    out = Path(args.out)
    starts = sorted(args.window_starts)
    W = args.window_strain
    source = args.window_source
    for n in args.n:
        for stress in args.stress:
            for seed in args.seeds:
                tag = f"N{n}_S{stress:g}_seed{seed}_w{W:g}" + ("" if source == "susp" else f"_from_{source}")
                cache = out / "check" / f"windows_{tag}_conf.npz"
                if source == "susp":
                    conf = _window_states(n, stress, seed, starts, W, cache)
                else:
                    conf = _lfdem_window_states(lfdem_binary(args, source), source, n, stress, seed, starts, W,
                                                args.workdir, cache)
                path = out / "check" / f"windows_{tag}.json"
                res = json.loads(path.read_text()) if path.exists() and not args.force else {}
                res.update({"n": n, "stress": stress, "seed": seed, "window": W, "base": source})
                gs = np.asarray(conf["samples_strain"], float)
                res[source] = {"strain": gs.tolist(), "eta_r": conf["samples_eta_r"].tolist(),
                               "eta_r_contact": conf["samples_eta_r_contact"].tolist(),
                               "contacts_per_particle": conf["samples_z"].tolist()}
                L = float(conf["L"])
                if source != "susp":
                    done = res.setdefault("susp", {})
                    for k, g in enumerate(conf["starts"]):
                        if f"{float(g):g}" not in done:
                            done[f"{float(g):g}"] = _susp_window(n, stress, seed, conf, k, W)
                            atomic_write_json(path, res)
                for code in (c for c in args.codes if c not in ("susp", source)):
                    done = res.setdefault(code, {})
                    for k, g in enumerate(conf["starts"]):
                        key = f"{float(g):g}"
                        if key not in done:
                            g0 = float(conf[f"w{k}_strain"])
                            springs = (conf[f"w{k}_pi"], conf[f"w{k}_pj"], conf[f"w{k}_ut"])
                            _, ser, wall, wd, _ = run_lfdem_conf(
                                lfdem_binary(args, code), code, stress, W, conf[f"w{k}_pos"], conf["radius"], L,
                                args.workdir, f"win_{code}_{tag}_{key}_", dispx=le_offset(g0, L), every=0.01,
                                springs=springs)
                            shutil.rmtree(wd, ignore_errors=True)
                            done[key] = {"start": g0, "wall_time": wall,
                                         **{q: [float(v) for v in ser[q]] for q in
                                            ("strain", "eta_r", "eta_r_contact", "contacts_per_particle")}}
                            atomic_write_json(path, res)  # each window as it finishes: resumable
                atomic_write_json(path, res)
    print_windows(out, args.codes)
    for code in (c for c in args.codes if c != "susp"):
        for n in args.n:
            for stress in args.stress:
                plot_windows(out, code, stress, n)


def window_pairs(res: dict, code: str, quantity: str = "eta_r") -> list[dict]:
    """Per start of one windows file: both codes' window means of
    ``quantity`` (samples past the start, 0.01 strain apart: strain weighted)
    and, per fifth of the window, the two means (to see whether a difference
    builds up).  The code whose run gave the states (``res["base"]``, susp if
    absent) continues in its own series; the other restarts (windows keyed by
    start)."""
    base = res.get("base", "susp")
    other = code if base == "susp" else "susp"
    if base != "susp" and base != code:
        return []
    s = res[base]
    gs = np.asarray(s["strain"], float)
    es = np.asarray(s[quantity], float)
    W = float(res["window"])
    rows = []
    for key, w in sorted(res.get(other, {}).items(), key=lambda kv: float(kv[0])):
        g0 = float(w["start"])
        gl = np.asarray(w["strain"], float)
        el = np.asarray(w[quantity], float)
        sel_l = (gl > 1e-9) & (gl <= W + 1e-9)
        sel_s = (gs > g0 + 1e-9) & (gs <= g0 + W + 1e-9)
        if not sel_l.any() or not sel_s.any():
            continue
        fifths = []
        for a in np.arange(0, W - 1e-9, W / 5):
            ml = el[(gl > a + 1e-9) & (gl <= a + W / 5 + 1e-9)]
            ms = es[(gs > g0 + a + 1e-9) & (gs <= g0 + a + W / 5 + 1e-9)]
            fifths.append((float(ms.mean()) if len(ms) else np.nan, float(ml.mean()) if len(ml) else np.nan))
        m_base, m_other = float(es[sel_s].mean()), float(el[sel_l].mean())
        if base != "susp":  # columns stay (susp, LF_DEM)
            m_base, m_other = m_other, m_base
            fifths = [(b, a) for a, b in fifths]
        rows.append({"seed": res["seed"], "start": g0, "from": base, "susp": m_base, code: m_other,
                     "fifths": fifths})
    return rows


def plot_windows(out: Path, code: str = "lfdem_keep", stress: float = 1885.0, n: int = 500) -> Path | None:
    """``check/windows_N<n>_S<stress>.png``: each window's mean in LF_DEM against susp's, from
    either code's states, beside the steady-state means of the paired seeds;
    and the mean LF_DEM/susp - 1 per fifth of the window."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out)
    rows = []
    W = None
    for f in sorted((out / "check").glob("windows_*_w*.json")):
        res = json.loads(f.read_text())
        if res["n"] == n and res["stress"] == stress:
            rows += window_pairs(res, code)
            W = float(res["window"])
    if not rows:
        return None
    runs = {(r["code"], r["seed"]): r["eta_r"] for r in load_runs(out)
            if r.get("n") == n and r.get("stress") == stress and r.get("strain") == 6.0}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    for base, mk, col, lab in (("susp", "o", "C0", "from susp's state"), (code, "s", "C3", "from LF_DEM's state")):
        sel = [r for r in rows if r["from"] == base]
        if sel:
            ax1.plot([r["susp"] for r in sel], [r[code] for r in sel], mk, color=col, ms=6,
                     label=f"{W:g}-strain window {lab} ({len(sel)})")
            rel = np.asarray([[b / a - 1 for a, b in r["fifths"]] for r in sel])
            m = np.nanmean(rel, axis=0) * 100
            e = np.nanstd(rel, axis=0, ddof=1) * 100 / np.sqrt(len(sel)) if len(sel) > 1 else np.zeros_like(m)
            x = (np.arange(len(m)) + 0.5) * W / len(m)
            ax2.errorbar(x + (0.005 if base != "susp" else 0.0), m, yerr=e, fmt=mk + "-", color=col, capsize=3,
                         label=lab)
    seeds = sorted(s for (c, s) in runs if c == "susp" and (code, s) in runs)
    if seeds:
        ax1.plot([runs["susp", s] for s in seeds], [runs[code, s] for s in seeds], "^", color="0.4", ms=7,
                 label=f"steady state, strain 2-6 ({len(seeds)} seeds)")
    lo, hi = ax1.get_xlim()
    lo, hi = min(lo, ax1.get_ylim()[0]), max(hi, ax1.get_ylim()[1])
    ax1.plot([lo, hi], [lo, hi], "k-", lw=0.8)
    ax1.set_xlim(lo, hi)
    ax1.set_ylim(lo, hi)
    ax1.set_xlabel("eta_r, susp")
    ax1.set_ylabel("eta_r, LF_DEM (springs kept)")
    ax1.set_title(f"N {n}, stress {stress:g}: window means and steady-state means")
    ax1.legend(fontsize=8)
    ax2.axhline(0, color="k", lw=0.8)
    ax2.set_xlabel("strain since the common start")
    ax2.set_ylabel("LF_DEM/susp - 1 [%], mean over windows +- s.e.")
    ax2.set_title("per fifth of the window")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    path = out / "check" / f"windows_N{n}_S{stress:g}.png"
    from susp_cli.atomic import atomic_path
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)
    return path


def _window_group(res: dict) -> tuple:
    return res["n"], res["stress"], res["window"], res.get("base", "susp")


def print_windows(out: Path, codes) -> None:
    files = sorted((Path(out) / "check").glob("windows_*_w*.json"))
    for code in (c for c in codes if c != "susp"):
        groups: dict = {}
        contacts: dict = {}  # the contact number over the same windows
        for f in files:
            res = json.loads(f.read_text())
            groups.setdefault(_window_group(res), []).extend(window_pairs(res, code))
            contacts.setdefault(_window_group(res), []).extend(window_pairs(res, code, "contacts_per_particle"))
        for (n, stress, W, base), rows in sorted(groups.items()):
            if not rows:
                continue
            print(f"\nwindows N={n} stress={stress:g} window {W:g} strain, {code} against susp from {base}'s "
                  f"state at each start (window means of eta_r)")
            print(f"{'seed':>4} {'start':>6} {'susp':>9} {code:>11} {'rel':>8}   per fifth of the window: "
                  f"{code}/susp - 1")
            rel = []
            fifths = []
            for r in rows:
                x = r[code] / r["susp"] - 1
                rel.append(x)
                fr = [b / a - 1 for a, b in r["fifths"]]
                fifths.append(fr)
                print(f"{r['seed']:4d} {r['start']:6.2f} {r['susp']:9.4g} {r[code]:11.4g} {x:8.1%}   "
                      + " ".join(f"{v:+6.1%}" for v in fr))
            rel = np.asarray(rel)
            if len(rel) >= 2:
                se = rel.std(ddof=1) / np.sqrt(len(rel))
                print(f"mean {rel.mean():+.1%} +- {se:.1%} (s.e. over {len(rel)} windows; {rel.mean() / se:+.2f} s.e.)"
                      + "   per fifth: " + " ".join(f"{v:+6.1%}" for v in np.nanmean(np.asarray(fifths), axis=0)))
                # the contact number from the same states: a steady-state difference in it is
                # sampling only if a state's next window has the same contacts in both codes
                zs = np.asarray([r[code] / r["susp"] - 1 for r in contacts[n, stress, W, base]])
                if len(zs) >= 2:
                    print(f"contacts per particle: {code}/susp - 1 = {zs.mean():+.2%} +- "
                          f"{zs.std(ddof=1) / np.sqrt(len(zs)):.2%} (each window within {np.abs(zs).max():.2%})")


def _full_states(path: Path):
    """The full states (positions, pair list, stretches) kept in one cached
    configuration of ``--dense-check --with-springs`` or ``--windows``:
    (label, state dict) pairs."""
    with np.load(path) as z:
        c = {k: z[k] for k in z.files}
    if "ut" in c:
        yield path.stem, {"pos": c["pos"], "pi": c["pi"], "pj": c["pj"], "ut": c["ut"], "strain": float(c["strain"]),
                          "radius": c["radius"], "species": c["species"], "L": float(c["L"])}
    k = 0
    while f"w{k}_pos" in c:
        yield f"{path.stem}:{k}", {"pos": c[f"w{k}_pos"], "pi": c[f"w{k}_pi"], "pj": c[f"w{k}_pj"],
                                   "ut": c[f"w{k}_ut"], "strain": float(c[f"w{k}_strain"]),
                                   "radius": c["radius"], "species": c["species"], "L": float(c["L"])}
        k += 1


def do_parts_check(args) -> None:
    """The stress parts of one full state in both codes, LF_DEM's booking:
    eta_r, contact (spring and dashpot virial, lubrication stresslets of
    contacting pairs and of contact-driven velocities) and hydro (the rest,
    solvent included).  susp: one step of the booked engine; LF_DEM: its first
    output (strain 0) from the binary configuration, for each LF_DEM code and
    ``--lfdem-variant``.  The states: every cached full state under check/
    whose file name matches ``--parts-states``."""
    from susp_cli.sim.box import le_offset
    from susp_cli.sim.engine import SAMPLE_FIELDS, SimState
    out = Path(args.out)
    path = out / "check" / "parts.json"
    res = json.loads(path.read_text()) if path.exists() and not args.force else {}
    variants = dict(v.split("=", 1) for v in (args.lfdem_variant or []))
    runs = [(c, lfdem_binary(args, c), c) for c in args.codes if c != "susp"]
    runs += [(name, path_, "lfdem") for name, path_ in variants.items()]
    col = SAMPLE_FIELDS.index
    for f in sorted((out / "check").glob(args.parts_states)):
        for label, c in _full_states(f):
            n = len(c["radius"])
            stress = float(label.split("_S")[1].split("_")[0])
            row = res.setdefault(label, {"stress": stress, "strain": c["strain"]})
            springs = (c["pi"], c["pj"], c["ut"])
            if "susp" not in row:
                p = sim_params(n, stress, 1, c["strain"] + 1e-3, 0.0).model_copy(update={"output_interval": 1e-6})
                st = SimState(pos=c["pos"].copy(), radius=c["radius"].copy(), species=c["species"].copy(),
                              L=c["L"], strain=c["strain"], kn=kn_for(stress))
                st.pi, st.pj, st.ut = (a.copy() for a in springs)
                _STRESS[id(st)] = stress
                sim = _booked_simulation_class()(p, st, solver_threads=1, **_double_solver())
                sim.step()
                sim._close_sample()
                r = st.samples[0]
                contact = float(r[col("eta_r_contact_driven")] + sim.lf_extra_samples[0])
                row["susp"] = {"eta_r": float(r[col("eta_r")]), "contact": contact,
                               "hydro": float(r[col("eta_r")]) - contact,
                               "contacts_per_particle": float(r[col("contacts_per_particle")])}
            for name, binary, code in runs:
                if name in row:
                    continue
                _, ser, _, wd, _ = run_lfdem_conf(binary, code, stress, 0.002, c["pos"], c["radius"], c["L"],
                                                  args.workdir, f"parts_{name}_", dispx=le_offset(c["strain"], c["L"]),
                                                  every=0.001, springs=springs)
                shutil.rmtree(wd, ignore_errors=True)
                row[name] = {"eta_r": float(ser["eta_r"][0]), "contact": float(ser["eta_r_contact"][0]),
                             "hydro": float(ser["eta_r_hydro"][0]),
                             "contacts_per_particle": float(ser["contacts_per_particle"][0])}
            atomic_write_json(path, res)
    names = [r[0] for r in runs]
    print(f"\nstress parts of one state, LF_DEM's booking: code/susp - 1 for eta_r, contact, hydro")
    print(f"{'state':>44} {'Z':>5} {'susp eta/contact/hydro':>26}" + "".join(f" {c:>24}" for c in names))
    rel = {c: [] for c in names}
    for label, row in res.items():
        s_ = row["susp"]
        line = (f"{label:>44} {s_['contacts_per_particle']:5.2f} {s_['eta_r']:8.4g} {s_['contact']:8.4g} "
                f"{s_['hydro']:8.4g}")
        for c in names:
            if c in row:
                x = [row[c][q] / s_[q] - 1 for q in ("eta_r", "contact", "hydro")]
                rel[c].append(x)
                line += " " + " ".join(f"{v:+7.2%}" for v in x) + " "
            else:
                line += f" {'':>24}"
        print(line)
    for c in names:
        if rel[c]:
            m = np.mean(rel[c], axis=0)
            print(f"mean over {len(rel[c])} states, {c}/susp - 1: eta_r {m[0]:+.2%}, contact {m[1]:+.2%}, "
                  f"hydro {m[2]:+.2%}")


# ---------------------------------------------------------------------------
# two-sphere hydrodynamics (static: the stress of one configuration)
# ---------------------------------------------------------------------------
def do_pairs(args) -> None:
    """eta_r - 1 of two spheres (apart, or overlapping with --pair-gaps < 0) in a periodic box, both codes.

    Separates hydrodynamic differences from the contact model: for each pair
    (small-small, small-large, large-large), gap and orientation n (in susp's
    axes: x flow, y gradient, z vorticity) the first-step eta_r of each code.
    n = (1, 1, 0) is a pure squeeze (X functions), n = (1, 0, 0) a pure
    tangential mode (Y functions).  LF_DEM writes eta_r with 6 digits.
    """
    from susp_cli.sim.engine import Simulation, SimState
    from susp_cli.sim.params import SimParams
    L = 17.0
    rows = []
    print(f"{'a_i':>4} {'a_j':>4} {'gap':>5} {'n':>10} {'LF_DEM eta-1':>13} {'susp eta-1':>13} {'susp/LF_DEM':>11}")
    for a0, a1 in ((1.0, 1.0), (1.0, 4.0), (4.0, 4.0)):
        for h in args.pair_gaps:
            for nv in ((1, 1, 0), (1, 0, 0), (1, 0, 1)):
                n = np.array(nv, float) / np.linalg.norm(nv)
                c = np.full(3, L / 2)
                r = a0 + a1 + h
                pos = np.array([c - 0.5 * r * n, c + 0.5 * r * n])
                rad = np.array([a0, a1])
                wd = Path(tempfile.mkdtemp(prefix="lfdem_pair_", dir=args.workdir))
                write_lfdem_conf(wd / "conf.dat", pos, rad, L)
                par = lfdem_parameters(100.0, 1e-4, "lfdem").replace(
                    "time_interval_output_data = 0.01h", "time_interval_output_data = 0.00005h")
                (wd / "params.txt").write_text(par)
                subprocess.call([os.path.abspath(args.lfdem), "-s", "100cl", "conf.dat", "params.txt"], cwd=wd,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                d = read_lfdem_data(sorted(wd.glob("data_*.dat"))[0])
                e_l = float(_col(d, "viscosity")[0])
                shutil.rmtree(wd, ignore_errors=True)
                sp = np.array([0 if a == 1.0 else 1 for a in rad])
                p = SimParams(delta=DELTA, alpha=ALPHA, phi=0.01, stress=100.0, n_particles=2, seed=1, kn=1e4,
                              kt_ratio=0.5, strain=1e-3, transient_strain=0.0)
                st = SimState(pos=pos.copy(), radius=rad.copy(), species=sp, L=L, kn=1e4)
                sim = Simulation(p, st, solver_threads=1, **_double_solver())
                sim.step()
                e_s = float(sim.last_eta_r)
                ratio = (e_s - 1) / (e_l - 1) if e_l != 1 else float("nan")
                rows.append({"a_i": a0, "a_j": a1, "gap": h, "n": list(nv), "lfdem": e_l - 1, "susp": e_s - 1,
                             "ratio": ratio})
                print(f"{a0:4g} {a1:4g} {h:5g} {str(nv):>10} {e_l - 1:13.5e} {e_s - 1:13.5e} {ratio:11.4f}",
                      flush=True)
    name = "pairs.json" if list(args.pair_gaps) == [0.05, 0.3] else \
        "pairs_" + "_".join(f"{h:g}" for h in args.pair_gaps) + ".json"
    atomic_write_json(Path(args.out) / "check" / name, {"lfdem": os.path.abspath(args.lfdem), "rows": rows}
                      if name != "pairs.json" else rows)


# ---------------------------------------------------------------------------
# two-sphere dynamics: a sheared pair, approaching or overlapping, both codes
# ---------------------------------------------------------------------------
# (radius i, radius j, start, stress, strain): start > 0 is the y offset b of two
# spheres 6 a_S apart in x that the shear brings together (lubrication only);
# start < 0 is an initial overlap h/abar on the compressional axis (spring, dashpot, CLM)
COLLISIONS = ((1.0, 1.0, 1.0, 10.0, 8.0), (1.0, 1.0, -0.02, 0.1, 2.0), (1.0, 1.0, -0.02, 10.0, 2.0),
              (1.0, 4.0, -0.03, 10.0, 2.0), (4.0, 4.0, -0.03, 100.0, 1.0))
COLLISION_EVERY = 0.002


def _collision_start(a0: float, a1: float, start: float, L: float = 17.0):
    if start < 0:
        r = (a0 + a1) * (1 + 0.5 * start)
        d = r / 2 / math.sqrt(2)
        pos = np.array([[L / 2 + d, L / 2 - d, L / 2], [L / 2 - d, L / 2 + d, L / 2]])
    else:
        pos = np.array([[L / 2 + 3.0, L / 2 - start / 2, L / 2], [L / 2 - 3.0, L / 2 + start / 2, L / 2]])
    return pos, np.array([a0, a1]), L


def do_collisions(args) -> None:
    """The reduced gap h/abar and eta_r of one sheared pair every 0.002 strain in both codes
    (check/collision.json). Deterministic: the two must follow each other."""
    from susp_cli.sim.engine import Simulation, SimState
    from susp_cli.sim.params import SimParams
    rows = []
    for a0, a1, start, stress, strain in COLLISIONS:
        pos, rad, L = _collision_start(a0, a1, start)
        wd = Path(tempfile.mkdtemp(prefix="lfdem_coll_", dir=args.workdir))
        write_lfdem_conf(wd / "conf.dat", pos, rad, L)
        (wd / "params.txt").write_text(lfdem_parameters(stress, strain, "lfdem").replace(
            "time_interval_output_data = 0.01h", f"time_interval_output_data = {COLLISION_EVERY:g}h"))
        subprocess.call([os.path.abspath(args.lfdem), "-s", f"{stress:g}cl", "conf.dat", "params.txt"], cwd=wd,
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        d = read_lfdem_data(sorted(wd.glob("data_*.dat"))[0])
        lf = {"strain": _col(d, "cumulated shear strain"), "gap": _col(d, "min gap"), "eta_r": _col(d, "viscosity")}
        shutil.rmtree(wd, ignore_errors=True)
        sizes, sp = np.unique(rad, return_inverse=True)
        p = SimParams(delta=max(1.0, float(sizes[-1] / sizes[0])), alpha=0.5, phi=0.01, stress=stress,
                      n_particles=2, seed=1, kn=kn_for(stress), kt_ratio=0.5, mu=1.0, disp_max=1e-3,
                      lub_max_gap=0.5, lub_regularization=1e-3, strain=strain, transient_strain=0.0,
                      checkpoint_interval=1e9, **_EULER)
        st = SimState(pos=pos.copy(), radius=rad.copy(), species=sp.astype(np.int64), L=L, kn=kn_for(stress))
        sim = Simulation(p, st, solver_threads=1, **_double_solver())
        su = {"strain": [], "gap": [], "eta_r": []}
        nxt = 0.0
        while st.strain < strain:
            g0 = st.strain
            sim.step()  # the values of the step that starts at each output strain, as LF_DEM writes them
            if g0 >= nxt - 1e-12:
                gap = sim._gap / (0.5 * (rad[0] + rad[1]))
                su["strain"].append(g0)
                su["gap"].append(float(gap.min()) if gap.size else float("inf"))
                su["eta_r"].append(sim.last_eta_r)
                while nxt <= st.strain + 1e-12:
                    nxt += COLLISION_EVERY
        g_s = np.interp(lf["strain"], su["strain"], np.minimum(su["gap"], 1e3))
        near = lf["gap"] < 0.5  # where the pair interacts
        dev = float(np.max(np.abs(g_s[near] - lf["gap"][near]))) if near.any() else float("nan")
        scale = float(np.max(np.abs(lf["gap"][near]))) if near.any() else float("nan")
        row = {"a_i": a0, "a_j": a1, "start": start, "stress": stress, "strain": strain,
               "max_abs_gap_difference": dev, "max_abs_gap_lfdem": scale,
               "susp": {k: list(map(float, v)) for k, v in su.items()},
               "lfdem": {k: list(map(float, v)) for k, v in lf.items()}, "susp_commit": _susp_commit()}
        rows.append(row)
        print(f"a {a0:g},{a1:g} start {start:+g} stress {stress:g}: largest |h_susp - h_LF| {dev:.2e} "
              f"(|h| up to {scale:.3g}); end gap susp {g_s[-1]:+.5f}, LF_DEM {lf['gap'][-1]:+.5f}", flush=True)
    atomic_write_json(Path(args.out) / "check" / "collision.json", rows)


# ---------------------------------------------------------------------------
# production
# ---------------------------------------------------------------------------
def do_runs(args) -> None:
    out = Path(args.out)
    codes = [c for c in args.codes if args.only is None or (c == "susp") == (args.only == "susp")]
    for n in args.n:
        for stress in args.stress:
            for seed in args.seeds:
                for code in codes:
                    key = run_key(code, n, stress, seed, args.strain)
                    path = out / "runs" / f"{key}.json"
                    if path.exists() and not args.force:
                        print(f"[skip] {key} (done)", flush=True)
                        continue
                    print(f"[run ] {key} ...", flush=True)
                    t0 = time.time()
                    try:
                        if code == "susp":
                            res = run_susp(n, stress, seed, args.strain, args.transient)
                        else:
                            binary = lfdem_binary(args, code)
                            res = run_lfdem(binary, code, n, stress, seed, args.strain,
                                            args.transient, args.workdir)
                            res["binary"] = os.path.abspath(binary)
                    except Exception as e:  # keep going with the other runs
                        print(f"[fail] {key}: {e}", flush=True)
                        continue
                    res["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
                    res["susp_commit"] = _susp_commit()
                    atomic_write_json(path, res)
                    print(f"[done] {key}: eta_r {res['eta_r']:.4g} +- {res['eta_r_sem']:.2g}, "
                          f"contact {res['eta_r_contact']:.4g}, ff {res['frictional_fraction']:.3f}, "
                          f"wall {time.time() - t0:.0f} s", flush=True)


# ---------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------
def _upgrade(obj):
    """Run files written before the rename of eta_r_contact_lfdem: today's key."""
    if isinstance(obj, dict):
        return {("eta_r_contact_driven" if k == "eta_r_contact_lfdem" else k): _upgrade(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_upgrade(v) for v in obj]
    return obj


def _with_sampled_overlap(run: dict) -> dict:
    """Add ``max_overlap_sampled``: the largest overlap of each 0.01-strain sample of the
    steady state, averaged over samples.  For LF_DEM that is the instantaneous value
    it writes at each output; for susp runs made since the harness records it,
    the same (``max_overlap_now``, the last step of each sample); for older susp
    runs the largest over the sample's steps, which is at least the instantaneous
    one, so a lower susp value is, if anything, understated.  (susp's own
    ``mean_max_overlap`` is a time mean, a third estimator.)"""
    ser = run.get("series") or {}
    key = "max_overlap_now" if "max_overlap_now" in ser else "max_overlap"
    if "strain" in ser and key in ser:
        run["max_overlap_sampled_estimator"] = key
        strain = np.asarray(ser["strain"], float)
        h = np.asarray(ser[key], float)
        keep = (strain >= run.get("transient", 2.0)) & np.isfinite(h)
        if keep.any():
            run["max_overlap_sampled"] = float(h[keep].mean())
    return run


def _with_hydro_lfbook(run: dict) -> dict:
    """Add ``eta_r_hydro_lfbook``, the hydrodynamic part as LF_DEM books it, so that
    both codes' hydro parts compare like for like: LF_DEM's own ``eta_r_hydro``;
    for susp, eta_r minus ``eta_r_contact_lfbook`` per sample (its own hydro part
    also holds the contacting pairs' stresslets that LF_DEM books as contact)."""
    ser = run.get("series") or {}
    if "strain" not in ser or "eta_r" not in ser:
        return run
    g = np.asarray(ser["strain"], float)
    if run.get("code") == "susp":
        if "eta_r_contact_lfbook" not in ser:
            return run
        h = np.asarray(ser["eta_r"], float) - np.asarray(ser["eta_r_contact_lfbook"], float)
    else:
        h = np.asarray(ser.get("eta_r_hydro", [np.nan] * len(g)), float)
    v = h[(g > run.get("transient", 2.0) + 1e-9) & np.isfinite(h)]
    if len(v) >= 3:
        run["eta_r_hydro_lfbook"] = float(v.mean())
        run["eta_r_hydro_lfbook_sem"] = blocking_sem_equal(v)
    return run


def load_runs(out: Path) -> list[dict]:
    res = []
    for p in sorted((out / "runs").glob("*.json")):
        try:
            res.append(_with_hydro_lfbook(_with_sampled_overlap(_upgrade(json.loads(p.read_text())))))
        except Exception:
            pass
    return res


def _mean_se(x: np.ndarray) -> tuple[float, float]:
    """Mean of ``x`` and its standard error from the spread (nan for one value)."""
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else np.nan)


def _p_two_sided(z: float, n: int) -> float:
    """Two-sided p of a mean ``z`` standard errors from zero, the error estimated
    from ``n`` values: Student's t with n - 1 degrees of freedom (the paired
    t-test).  With six pairs 2 s.e. is p = 0.10, not the normal 0.046: the
    issue's 2-s.e. line is a prompt to look, and this says how surprising the
    lean is."""
    from scipy.stats import t

    return float(2 * t.sf(abs(z), n - 1)) if n > 1 and np.isfinite(z) else np.nan


def pooled_over_n(rows: list[dict], quantity: str = "eta_r") -> list[dict]:
    """Per (stress, strain, LF_DEM code): the per-seed relative differences
    susp/LF_DEM - 1 of ``quantity`` pooled over every N that has pairs, with
    their mean, standard error and z.  At one N a lean of 1.5 s.e. is no
    verdict; the same lean at two N is the question a referee asks."""
    by = {}
    for r in rows:
        if r["quantity"] == quantity and "rel_per_seed" in r:
            by.setdefault((r["stress"], r["strain"], r["lfdem_variant"]), []).append(r)
    out = []
    for (stress, strain, lc), group in sorted(by.items()):
        if len(group) < 2:
            continue
        rel = np.concatenate([r["rel_per_seed"] for r in group])
        mean, se = _mean_se(rel)
        out.append({"stress": stress, "strain": strain, "lfdem_variant": lc, "quantity": quantity,
                    "n": " ".join(f"{r['n']}" for r in group),
                    "n_pairs": len(rel), "rel_diff": mean, "rel_diff_se": se,
                    "z": mean / se if se and np.isfinite(se) else np.nan})
        out[-1]["p_t"] = _p_two_sided(out[-1]["z"], len(rel))
    return out


def pooled_over_everything(rows: list[dict], code: str = "lfdem_keep") -> dict | None:
    """The per-seed relative differences of eta_r against ``code`` at strain 6,
    every stress and N together: is there one lean common to all of them?"""
    rel = [r["rel_per_seed"] for r in rows if r["quantity"] == "eta_r" and r["lfdem_variant"] == code
           and r["strain"] == 6.0 and "rel_per_seed" in r]
    if not rel:
        return None
    rel = np.concatenate(rel)
    mean, se = _mean_se(rel)
    z = mean / se if se and np.isfinite(se) else np.nan
    return {"n_pairs": len(rel), "rel_diff": mean, "rel_diff_se": se, "z": z, "p_t": _p_two_sided(z, len(rel))}


def markdown_pooled_table(pooled: list[dict]) -> str:
    """The pooled-over-N table of docs/validation.md, from ``pooled_over_n``."""
    lines = ["| stress | LF_DEM | N | pairs | susp/LF_DEM - 1 | z | p (t-test) |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in pooled:
        if r["lfdem_variant"] == "lfdem_rt":
            continue
        lines.append(f"| {r['stress']:g} | {VARIANT_NAMES[r['lfdem_variant']]} | {r['n'].replace(' ', ', ')} | "
                     f"{r['n_pairs']} | {100 * r['rel_diff']:+.1f} +- {100 * r['rel_diff_se']:.1f} % | "
                     f"{r['z']:.2f} | {r['p_t']:.2f} |")
    return "\n".join(lines)


def paired_rows(runs: list[dict]) -> list[dict]:
    """Per (N, stress, strain), LF_DEM code and quantity: both codes' means over
    the paired seeds, the paired difference susp - LF_DEM with its standard
    error from the spread of the per-seed differences (``diff_se``, ``z``: the
    issue's criterion) and from the runs' own blocking errors
    (``diff_se_within``, ``z_within``)."""
    by = {}
    for r in runs:
        by.setdefault((r["n"], r["stress"], r["strain"]), {}).setdefault(r["code"], {})[r["seed"]] = r
    rows = []
    for (n, stress, strain), codes in sorted(by.items()):
        su = codes.get("susp", {})
        for lc in LFDEM_CODES:
            lf = codes.get(lc, {})
            seeds = sorted(set(su) & set(lf))
            for q, label in QUANTITIES:
                a = np.array([su[s].get(q, np.nan) for s in seeds], float)
                b = np.array([lf[s].get(q, np.nan) for s in seeds], float)
                row = {"n": n, "stress": stress, "strain": strain, "lfdem_variant": lc, "quantity": q,
                       "n_pairs": len(seeds), "seeds": " ".join(map(str, seeds))}
                sa = np.array([v.get(q, np.nan) for v in su.values()], float)
                sb = np.array([v.get(q, np.nan) for v in lf.values()], float)
                row["susp_mean_all"] = float(np.nanmean(sa)) if len(sa) else np.nan
                row["susp_n_all"] = len(sa)
                row["lfdem_mean_all"] = float(np.nanmean(sb)) if len(sb) else np.nan
                row["lfdem_n_all"] = len(sb)
                if len(seeds) >= 1:
                    d = a - b
                    row["susp_mean"] = float(a.mean())
                    row["lfdem_mean"] = float(b.mean())
                    row["susp_se"] = float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else np.nan
                    row["lfdem_se"] = float(b.std(ddof=1) / math.sqrt(len(b))) if len(b) > 1 else np.nan
                    row["diff"] = float(d.mean())
                    row["diff_se"] = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else np.nan
                    row["z"] = row["diff"] / row["diff_se"] if row["diff_se"] and np.isfinite(row["diff_se"]) \
                        else np.nan
                    rel = a / b - 1.0
                    row["rel_per_seed"] = rel
                    row["rel_diff"], row["rel_diff_se"] = _mean_se(rel)
                    row["significant"] = bool(np.isfinite(row["z"]) and abs(row["z"]) > 2)
                    row["p_t"] = _p_two_sided(row["z"], len(seeds))
                    # the same error from the runs' own blocking errors: with few seeds the spread
                    # of the pairs estimates it poorly (a 6-strain N 500 run decorrelates from its
                    # partner after about 0.3 strain, so pairing removes little variance)
                    ea = np.array([su[s].get(q + "_sem", np.nan) for s in seeds], float)
                    eb = np.array([lf[s].get(q + "_sem", np.nan) for s in seeds], float)
                    row["diff_se_within"] = float(np.sqrt(np.sum(ea ** 2 + eb ** 2)) / len(seeds))
                    row["z_within"] = row["diff"] / row["diff_se_within"] if row["diff_se_within"] > 0 else np.nan
                    row["per_seed"] = " ".join(f"{s}:{x:.4g}/{y:.4g}" for s, x, y in zip(seeds, a, b))
                if len(seeds) or len(lf):
                    rows.append(row)
    return rows


def paired_runs(runs: list[dict], code: str = "lfdem_keep") -> dict:
    """Per (N, stress, strain): the seeds that have runs of both susp and
    ``code``, in seed order, each as {code: run}."""
    by: dict = {}
    for r in runs:
        if r["code"] in ("susp", code):
            by.setdefault((r["n"], r["stress"], r["strain"]), {}).setdefault(r["seed"], {})[r["code"]] = r
    return {key: [v for _, v in sorted(seeds.items()) if len(v) == 2] for key, seeds in sorted(by.items())}


def _unit_means(run: dict, quantity: str, units: int = 6) -> np.ndarray:
    """Mean of ``quantity`` over each unit of strain k < strain <= k + 1 (nan where none)."""
    g = np.asarray(run["series"]["strain"], float)
    v = np.asarray(run["series"][quantity], float)
    out = np.full(units, np.nan)
    for k in range(units):
        sel = (g > k + 1e-9) & (g <= k + 1 + 1e-9) & np.isfinite(v)
        if sel.any():
            out[k] = v[sel].mean()
    return out


def strain_unit_rows(runs: list[dict], code: str = "lfdem_keep", quantity: str = "eta_r",
                     typo: float | None = None) -> list[dict]:
    """Per (N, stress) of the strain-6 runs: over the paired seeds, the mean
    and standard error of susp/LF_DEM - 1 of ``quantity`` averaged over each
    unit of strain (samples with k < strain <= k + 1, as the steady-state
    mean selects them).  Both codes start from the same packing, so the first
    unit is a dynamical comparison of the two codes on the same
    configurations; where the error jumps, the trajectories have parted and
    the pairs are independent samples from then on.

    With ``typo`` (LF_DEM's Y^H typo as a share of its hydrodynamic part,
    :func:`yh_typo_share`) and ``quantity`` eta_r, each row also has the first
    unit with LF_DEM's eta_r corrected for it: its hydrodynamic part over
    that unit, a share ``hydro_share`` of its eta_r, divided by 1 + typo
    (``first_unit_less_typo``, mean and standard error over the pairs)."""
    out = []
    for (n, stress, strain), pairs in paired_runs(runs, code).items():
        pairs = [p for p in pairs if "series" in p["susp"] and "series" in p[code]]
        if strain != 6.0 or len(pairs) < 2:
            continue
        other = [_unit_means(p[code], quantity) for p in pairs]
        rel = np.array([_unit_means(p["susp"], quantity) / o - 1.0 for p, o in zip(pairs, other)])
        units = []
        for k in range(rel.shape[1]):
            mean, se = _mean_se(rel[:, k])
            units.append({"from": k, "to": k + 1, "rel_diff": mean, "rel_diff_se": se})
        row = {"n": n, "stress": stress, "lfdem_variant": code, "quantity": quantity,
               "n_pairs": len(pairs), "units": units}
        if typo is not None and quantity == "eta_r":
            share = np.array([_unit_means(p[code], "eta_r_hydro")[0] / o[0] for p, o in zip(pairs, other)])
            # LF_DEM's eta_r with its hydrodynamic part booked right: eta (1 + h (1/(1 + typo) - 1))
            fixed = (rel[:, 0] + 1.0) / (1.0 + share * (1.0 / (1.0 + typo) - 1.0)) - 1.0
            row["hydro_share"] = float(share.mean())
            row["first_unit_less_typo"], row["first_unit_less_typo_se"] = _mean_se(fixed)
        out.append(row)
    return out


def markdown_strain_unit_table(units: list[dict]) -> str:
    """The table of :func:`strain_unit_rows` (docs/validation.md, "Per unit of strain")."""
    lines = ["| N | stress | pairs | " + " | ".join(f"strain {k}-{k + 1}" for k in range(6)) + " |",
             "| --- | --- | --- |" + " --- |" * 6]
    for u in units:
        cells = " | ".join(f"{100 * c['rel_diff']:+.1f} +- {100 * c['rel_diff_se']:.1f}" for c in u["units"])
        lines.append(f"| {u['n']} | {u['stress']:g} | {u['n_pairs']} | {cells} |")
    return "\n".join(lines)


def markdown_first_unit_typo_table(units: list[dict]) -> str:
    """The first unit of :func:`strain_unit_rows` before and after LF_DEM's Y^H
    typo is taken out of its eta_r (docs/validation.md, stress 1)."""
    lines = ["| N | stress | pairs | strain 0-1 | hydrodynamic share of LF_DEM's eta_r | less the typo |",
             "| --- | --- | --- | --- | --- | --- |"]
    for u in units:
        if "first_unit_less_typo" not in u:
            continue
        c = u["units"][0]
        lines.append(f"| {u['n']} | {u['stress']:g} | {u['n_pairs']} | {100 * c['rel_diff']:+.2f} +- "
                     f"{100 * c['rel_diff_se']:.2f} % | {100 * u['hydro_share']:.1f} % | "
                     f"{100 * u['first_unit_less_typo']:+.2f} +- {100 * u['first_unit_less_typo_se']:.2f} % |")
    return "\n".join(lines)


VARIANT_NAMES = {"lfdem": "as published", "lfdem_keep": "springs kept", "lfdem_rt": "default dashpot"}


def markdown_eta_table(rows: list[dict], n: int = 500) -> str:
    """The steady-state eta_r table of docs/validation.md, from ``paired_rows``
    (tests/test_lfdem_compare_data.py checks the docs against it)."""
    lines = ["| stress | LF_DEM | seeds | susp | LF_DEM | susp - LF_DEM | z (z from the runs' errors) | p (t-test) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if r["quantity"] != "eta_r" or r["n"] != n or "diff" not in r or r["lfdem_variant"] == "lfdem_rt":
            continue
        lines.append(f"| {r['stress']:g} | {VARIANT_NAMES[r['lfdem_variant']]} | {r['n_pairs']} | "
                     f"{r['susp_mean']:.1f} | {r['lfdem_mean']:.1f} | {r['diff']:+.1f} +- {r['diff_se']:.1f} "
                     f"({100 * r['rel_diff']:+.1f} %) | {r['z']:.2f} ({r['z_within']:.2f}) | {r['p_t']:.2f} |")
    return "\n".join(lines)


DOC_TABLE_MARKS = {500: "*N = 500:*", 1000: "*N = 1000*", "pooled": "*Pooled over N*",
                   "units": "*Per unit of strain*", "hydro": "*Hydrodynamic part*",
                   "first_unit": "*First unit, less the typo*"}


def splice_doc_tables(text: str, rows: list[dict], runs: list[dict] | None = None,
                      typo: float | None = None) -> str:
    """``text`` (docs/validation.md) with the first markdown table after each of
    ``DOC_TABLE_MARKS`` replaced by this report's: the doc's tables are the
    harness's, never retyped (tests/test_lfdem_compare_data.py checks them)."""
    import re

    tables = {500: markdown_eta_table(rows, 500), 1000: markdown_eta_table(rows, 1000),
              "pooled": markdown_pooled_table(pooled_over_n(rows))}
    if runs is not None:
        units = strain_unit_rows(runs, typo=typo)
        tables["units"] = markdown_strain_unit_table(units)
    if runs is not None and typo is not None:
        tables["hydro"] = markdown_hydro_table(hydro_residuals(runs, typo))
        tables["first_unit"] = markdown_first_unit_typo_table(units)
    start = text.index("### Where it stands")
    for key, mark in DOC_TABLE_MARKS.items():
        if key not in tables:
            continue
        i = text.index(mark, start)
        m = re.compile(r"(?m)^\|.*\n(?:\|.*\n)*").search(text, i)
        text = text[:m.start()] + tables[key] + "\n" + text[m.end():]
    return text


def yh_typo_share(out: Path) -> float | None:
    """Mean of LF_DEM's (springs kept) hydrodynamic part over that of the same
    binary with its Y^H typo corrected, minus 1, over the states of
    check/parts.json (--parts-check): what the typo alone does to LF_DEM's
    booking of the hydrodynamic part (about -2.4 %)."""
    path = Path(out) / "check" / "parts.json"
    if not path.exists():
        return None
    rows = [r for r in json.loads(path.read_text()).values() if "lfdem_keep" in r and "lfdem_keep_yh" in r]
    if not rows:
        return None
    return float(np.mean([r["lfdem_keep"]["hydro"] / r["lfdem_keep_yh"]["hydro"] - 1 for r in rows]))


def hydro_residuals(runs: list[dict], typo: float, code: str = "lfdem_keep") -> list[dict]:
    """The hydrodynamic part in LF_DEM's booking, per (N, stress), once what is
    known is taken out: the per-seed log ratio susp/LF_DEM of it, less LF_DEM's
    Y^H typo (``typo``, from :func:`yh_typo_share`), and less the share that
    follows the pair's eta_r difference (within either code, a run with a
    higher eta_r has a higher hydrodynamic part: the slope ``b`` of
    ln hydro on ln eta_r, fitted over both codes' runs about their means).
    Mean and standard error over the seeds, both before and after the eta_r
    term."""
    out = []
    for (n, stress, strain), pairs in paired_runs(runs, code).items():
        if len(pairs) < 3:
            continue
        xs, ys = [], []
        for c, key in (("susp", "eta_r_hydro_lfbook"), (code, "eta_r_hydro")):
            e = np.log([p[c]["eta_r"] for p in pairs])
            h = np.log([p[c][key] for p in pairs])
            xs.append(e - e.mean())
            ys.append(h - h.mean())
        x, y = np.concatenate(xs), np.concatenate(ys)
        slope = float(x @ y / (x @ x))
        d_eta = np.log([p["susp"]["eta_r"] / p[code]["eta_r"] for p in pairs])
        d_hydro = np.log([p["susp"]["eta_r_hydro_lfbook"] / p[code]["eta_r_hydro"] for p in pairs]) + math.log1p(typo)
        rest = d_hydro - slope * d_eta
        (m1, e1), (m2, e2) = _mean_se(d_hydro), _mean_se(rest)
        out.append({"n": n, "stress": stress, "strain": strain, "n_pairs": len(pairs), "slope": slope,
                    "after_typo": m1, "after_typo_se": e1, "after_eta": m2, "after_eta_se": e2,
                    "z": m2 / e2 if e2 > 0 else np.nan})
    return out


def markdown_hydro_table(hydro: list[dict]) -> str:
    """The table of :func:`hydro_residuals` (docs/validation.md, "Hydrodynamic part")."""
    lines = ["| N | stress | pairs | less the typo | slope | less the eta_r term too | z |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for h in hydro:
        lines.append(f"| {h['n']} | {h['stress']:g} | {h['n_pairs']} | {100 * h['after_typo']:+.2f} +- "
                     f"{100 * h['after_typo_se']:.2f} % | {h['slope']:.2f} | {100 * h['after_eta']:+.2f} +- "
                     f"{100 * h['after_eta_se']:.2f} % | {h['z']:.2f} |")
    return "\n".join(lines)


def do_report(args) -> list[dict]:
    out = Path(args.out)
    runs = load_runs(out)
    if not runs:
        print("no finished runs under", out / "runs")
        return []
    rows = paired_rows(runs)
    for n in sorted({r["n"] for r in rows if "diff" in r}):
        print(f"N = {n}:\n{markdown_eta_table(rows, n)}\n")
    pooled = pooled_over_n(rows)
    if pooled:
        print(f"eta_r, per-seed relative differences pooled over N:\n{markdown_pooled_table(pooled)}\n")
    allp = pooled_over_everything(rows)
    if allp:
        print(f"every springs-kept pair, all stresses and N: susp/LF_DEM - 1 = {100 * allp['rel_diff']:+.1f} +- "
              f"{100 * allp['rel_diff_se']:.1f} % ({allp['n_pairs']} pairs, z {allp['z']:.2f}, p {allp['p_t']:.2f})\n")
    typo = yh_typo_share(out)
    units = strain_unit_rows(runs, typo=typo)
    if units:
        print("eta_r per unit of strain, springs kept: susp/LF_DEM - 1 (%) over the paired seeds, from the "
              "common packing at strain 0")
        print(markdown_strain_unit_table(units) + "\n")
        if typo is not None:
            print(f"strain 0-1 with LF_DEM's hydrodynamic part corrected for its Y^H typo ({100 * typo:+.2f} % "
                  "of that part, check/parts.json): its share of LF_DEM's eta_r over the unit, and what is left")
            print(markdown_first_unit_typo_table(units) + "\n")
    if typo is not None:
        print(f"hydrodynamic part in LF_DEM's booking, springs kept (its Y^H typo: {100 * typo:+.2f} % of it, "
              f"check/parts.json): ln(susp/LF_DEM) less the typo, then less slope x ln(eta_r ratio)")
        print(markdown_hydro_table(hydro_residuals(runs, typo)) + "\n")
    # table
    print(f"\n{'N':>5} {'stress':>7} {'LF_DEM':>9} {'quantity':>22} {'n':>2} {'susp':>10} {'LF_DEM':>10} "
          f"{'diff':>10} {'+-se':>9} {'z':>6} {'rel':>8} {'+-se_run':>9} {'z_run':>6}")
    for r in rows:
        if "diff" not in r:
            continue
        print(f"{r['n']:>5} {r['stress']:>7g} {r['lfdem_variant']:>9} {r['quantity']:>22} {r['n_pairs']:>2} "
              f"{r['susp_mean']:10.4g} {r['lfdem_mean']:10.4g} {r['diff']:10.4g} {r['diff_se']:9.3g} "
              f"{r['z']:6.2f} {r['rel_diff']:8.1%} {r['diff_se_within']:9.3g} {r['z_within']:6.2f}")
    # CSV
    fields = ["n", "stress", "strain", "lfdem_variant", "quantity", "n_pairs", "seeds", "susp_mean", "susp_se",
              "lfdem_mean", "lfdem_se", "diff", "diff_se", "z", "p_t", "significant", "rel_diff", "rel_diff_se",
              "diff_se_within", "z_within",
              "susp_mean_all", "susp_n_all", "lfdem_mean_all", "lfdem_n_all", "per_seed"]
    from susp_cli.atomic import atomic_path

    with atomic_path(out / "compare.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    # per-run table with timings
    rf = ["code", "n", "stress", "seed", "strain", "eta_r", "eta_r_sem", "eta_r_contact", "eta_r_hydro",
          "eta_r_contact_driven", "eta_r_contact_lfbook", "N1_over_stress", "frictional_fraction", "contacts_per_particle",
          "mean_max_overlap", "peak_overlap", "n_steps", "wall_time"]
    with atomic_path(out / "runs.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=rf, extrasaction="ignore")
        w.writeheader()
        for r in sorted(runs, key=lambda r: (r["n"], r["stress"], r["seed"], r["code"])):
            w.writerow(r)
    try:
        plot(rows, out / "compare.png")
    except Exception as e:
        print("plot failed:", e)
    return rows


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    mk = {500: "o", 1000: "s"}
    names = {"lfdem": "lub dashpot", "lfdem_rt": "t_r 1e-3", "lfdem_keep": "springs kept"}
    shift = {"lfdem": 1.0, "lfdem_rt": 1.03, "lfdem_keep": 1.06}
    for lc, col in (("lfdem", "C1"), ("lfdem_rt", "C2"), ("lfdem_keep", "C3")):
        for n in sorted({r["n"] for r in rows}):
            sel = sorted([r for r in rows if r["quantity"] == "eta_r" and r["lfdem_variant"] == lc
                          and r["n"] == n and "diff" in r], key=lambda r: r["stress"])
            if not sel:
                continue
            s = np.array([r["stress"] for r in sel])
            ax1.errorbar(s * shift[lc], [r["lfdem_mean"] for r in sel],
                         [r["lfdem_se"] for r in sel], fmt=mk.get(n, "^") + "--", color=col, capsize=3,
                         label=f"LF_DEM ({names[lc]}) N={n}")
            ax2.errorbar(s * shift[lc], [100 * r["rel_diff"] for r in sel],
                         [100 * r["rel_diff_se"] for r in sel], fmt=mk.get(n, "^") + "-", color=col, capsize=3,
                         label=f"vs LF_DEM {names[lc]} N={n}")
    for n in sorted({r["n"] for r in rows}):
        seen = {}
        for r in rows:
            if r["quantity"] == "eta_r" and r["n"] == n and "diff" in r:
                if r["stress"] not in seen or r["n_pairs"] > seen[r["stress"]]["n_pairs"]:
                    seen[r["stress"]] = r
        sel = [seen[k] for k in sorted(seen)]
        if sel:
            ax1.errorbar([r["stress"] * 0.97 for r in sel], [r["susp_mean"] for r in sel],
                         [r["susp_se"] for r in sel], fmt=mk.get(n, "^") + "-", color="C0", capsize=3,
                         label=f"susp N={n}")
    ax1.set_xscale("log")
    ax1.set_yscale("log")
    ax1.set_xlim(0.5, 4000)
    ax2.set_xlim(0.5, 4000)
    ax1.set_xlabel("stress / sigma0")
    ax1.set_ylabel("eta_r (mean over seeds, +- s.e.)")
    ax1.set_title("delta 4, alpha 0.25, phi 0.55")
    ax1.legend(fontsize=7)
    ax2.axhline(0, color="k", lw=0.8)
    ax2.set_xscale("log")
    ax2.set_xlabel("stress / sigma0")
    ax2.set_ylabel("paired (susp/LF_DEM - 1) [%], +- s.e. over seeds")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lfdem", help="path to the LF_DEM binary (built by the user, see benchmarks/README.md)")
    ap.add_argument("--n", type=int, nargs="+", default=[500])
    ap.add_argument("--stress", type=float, nargs="+", default=[100.0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5, 6])
    ap.add_argument("--strain", type=float, default=6.0)
    ap.add_argument("--transient", type=float, default=2.0)
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--workdir", default=None, help="where LF_DEM's temporary run folders go (default: system tmp)")
    ap.add_argument("--lfdem-keep", help="path to an LF_DEM binary with the contact-history repair "
                                         "(benchmarks/README.md), for --codes lfdem_keep")
    ap.add_argument("--only", choices=("susp", "lfdem"), default=None)
    ap.add_argument("--codes", nargs="+", choices=CODES, default=["susp", "lfdem"],
                    help="lfdem: dashpot = lubrication at contact (susp's model); lfdem_rt: LF_DEM's default "
                         "contact_relaxation_time 1e-3")
    ap.add_argument("--report", action="store_true", help="only tabulate the finished runs")
    ap.add_argument("--update-doc", metavar="MD", default=None,
                    help="with --report: write its three eta_r tables into this markdown file "
                         "(docs/validation.md), in place of those after their headings")
    ap.add_argument("--check", action="store_true", help="step-by-step comparison of the first --check-strain")
    ap.add_argument("--check-strain", type=float, default=0.2)
    ap.add_argument("--dense-check", action="store_true",
                    help="step-by-step comparison from a state susp sheared for --from-strain (springs reset)")
    ap.add_argument("--from-strain", type=float, default=2.0)
    ap.add_argument("--check-every", type=float, default=0.001)
    ap.add_argument("--with-springs", action="store_true",
                    help="--dense-check: both codes start with susp's tangential springs (LF_DEM from a binary "
                         "configuration) instead of none")
    ap.add_argument("--lfdem-variant", action="append", metavar="NAME=PATH",
                    help="--dense-check: also run this LF_DEM binary with the 'lfdem' parameters")
    ap.add_argument("--windows", action="store_true",
                    help="windows of --window-strain from susp's full states at --window-starts (springs "
                         "included), LF_DEM restarted from each; window means compared pair by pair")
    ap.add_argument("--window-starts", type=float, nargs="+", default=[2.0, 3.0, 4.0, 5.0])
    ap.add_argument("--window-strain", type=float, default=0.5)
    ap.add_argument("--window-source", default="susp", choices=CODES,
                    help="--windows: whose run gives the states (an LF_DEM code: its binary configurations, "
                         "and susp restarts from them)")
    ap.add_argument("--parts-check", action="store_true",
                    help="the stress parts (LF_DEM's booking) of the cached full states in both codes")
    ap.add_argument("--parts-states", default="*_conf.npz",
                    help="--parts-check: which cached states under check/ (a glob on the file name)")
    ap.add_argument("--pairs", action="store_true",
                    help="static two-sphere test of the hydrodynamics (eta_r - 1 of one pair, both codes)")
    ap.add_argument("--pair-gaps", type=float, nargs="+", default=[0.05, 0.3],
                    help="--pairs: the surface gaps h [a_S]; negative: overlapping pairs (spring, dashpot)")
    ap.add_argument("--collision", action="store_true",
                    help="two-sphere dynamics: one sheared pair, approaching or overlapping, in both codes")
    ap.add_argument("--force", action="store_true", help="rerun even if a result exists")
    args = ap.parse_args(argv)
    # OMP_THREAD_LIMIT: Debian's CHOLMOD (libgomp) starts 3 helper threads in LF_DEM even with
    # OMP_NUM_THREADS=1; the limit keeps LF_DEM on one thread
    for v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_THREAD_LIMIT"):
        os.environ.setdefault(v, "1")
    if args.update_doc and not args.report:
        ap.error("--update-doc goes with --report")
    if args.report:
        rows = do_report(args)
        if args.update_doc and rows:
            from susp_cli.atomic import atomic_path

            doc = Path(args.update_doc)
            text = splice_doc_tables(doc.read_text(), rows, load_runs(Path(args.out)), yh_typo_share(Path(args.out)))
            with atomic_path(doc) as tmp:
                Path(tmp).write_text(text)
            print("tables written into", doc)
        return 0
    if args.check:
        do_check(args)
        return 0
    if args.dense_check:
        do_dense_check(args)
        return 0
    if args.windows:
        do_windows(args)
        return 0
    if args.parts_check:
        do_parts_check(args)
        return 0
    if args.pairs:
        do_pairs(args)
        return 0
    if args.collision:
        do_collisions(args)
        return 0
    do_runs(args)
    do_report(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
