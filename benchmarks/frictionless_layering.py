"""Does LF_DEM drift and layer as susp does in the frictionless limit?

Fig. 2's frictionless runs at N = 1000 (docs/validation.md, "Do the runs reach
a steady state") lose 10-37 % of eta_r between the two halves of their steady
state, and their monodisperse ones form sliding layers along the gradient.
That is either the model (frictionless spheres near jamming in a small box)
or susp.  This runs LF_DEM (the reference code, built outside the repository:
benchmarks/README.md) from the same initial packing as a finished susp job,
frictionless (mu = 0) at the job's stiffness, step and strain, and prints both
codes' eta_r over strain 2-4 and 4-6 and the layer order of their final
configurations (susp_cli.sim.structure.layering):

    python benchmarks/frictionless_layering.py docs/data/fig2_jamming/jobs/JOB.nc \\
        --lfdem /work/lfdem_src/LF_DEM/LF_DEM --out benchmarks/results/frictionless_layering.json

The result (one entry per job, added to --out) holds both codes' numbers and
the LF_DEM parameter file.  One LF_DEM run of N = 1000 to strain 6 takes some
3 times the susp job's wall time, one thread.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lfdem_compare as lc  # noqa: E402  (the harness of issue 14: LF_DEM's files and axes)


def lfdem_frictionless_parameters(kn: float, strain: float, disp_max: float, every: float,
                                  config_every: float | None = None) -> str:
    """LF_DEM parameters of the frictionless limit: the harness's (lubrication, dashpot =
    lubrication at contact, Euler) with mu = 0, the stress 1 cl and ``kn`` in that unit
    (susp's frictionless limit imposes stress 1 with F0 := 6 pi a_S^2 sigma), a binary
    configuration every ``config_every`` strain (default: at the end)."""
    text = lc.lfdem_parameters(1.0, strain, "lfdem", every, config_every=config_every or strain, binary_conf=True)
    out = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if key == "mu_static":
            line = "mu_static = 0;"
        elif key == "kn":
            line = f"kn = {kn:.12g}cl;"
        elif key == "disp_max":
            line = f"disp_max = {disp_max:g};"
        out.append(line)
    return "\n".join(out) + "\n"


def layers(pos: np.ndarray, radius: np.ndarray, L: float) -> dict:
    """Layer order along y (gradient) and z (vorticity) of each species' centres."""
    from susp_cli.sim.structure import species_layering

    big = radius == radius.max()
    out = {}
    for name, sel in (("large", big), ("small", ~big)):
        if sel.sum() < 2:
            continue
        ly, lz = species_layering(pos, radius, sel, L, 1), species_layering(pos, radius, sel, L, 2)
        out[name] = {"y": ly.order, "y_spacing": ly.spacing, "z": lz.order}
    return out


def main() -> None:
    from susp_cli.sim.engine import initial_state
    from susp_cli.sim.observables import steady_halves
    from susp_cli.sim.params import SimParams

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("job", help="a finished susp job file in the frictionless limit (stress 0)")
    ap.add_argument("--lfdem", required=True, help="the LF_DEM binary")
    ap.add_argument("--out", default="benchmarks/results/frictionless_layering.json")
    ap.add_argument("--workdir", default=None)
    ap.add_argument("--strain", type=float, default=None,
                    help="stop LF_DEM at this strain (a smoke test; default the job's)")
    ap.add_argument("--config-every", type=float, default=1.0,
                    help="strain between LF_DEM's binary configurations (layers are measured on the last)")
    ap.add_argument("--analyze", metavar="WORKDIR", default=None,
                    help="run nothing: read an LF_DEM run folder of this script (finished or stopped) and "
                         "compare what it reached")
    args = ap.parse_args()

    with xr.open_dataset(args.job) as ds:
        params = json.loads(ds.attrs["params_json"])
        if params["stress"] != 0:
            raise SystemExit(f"{args.job}: stress {params['stress']}, not the frictionless limit (0)")
        kn = float(ds["kn"])
        susp = {"halves": steady_halves(ds["ts_strain"].values, ds["ts_eta_r"].values, params["transient_strain"]),
                "eta_r": float(ds["eta_r"]), "wall_time": float(ds["wall_time"]),
                "layers": layers(ds["final_pos"].values, ds["radius"].values, float(ds.attrs["box_length"]))}
    p = SimParams.model_validate(params)
    st = initial_state(p)
    strain_end = float(p.strain) if args.strain is None else args.strain
    wd_params = lfdem_frictionless_parameters(kn, strain_end, float(p.disp_max), float(p.output_interval),
                                              args.config_every)
    if args.analyze:
        wd = Path(args.analyze)
        wd_params = (wd / "params.txt").read_text()
        wall, rc = float("nan"), 0
    else:
        wd = Path(tempfile.mkdtemp(prefix="lfdem_frictionless_", dir=args.workdir))
        lc.write_lfdem_conf(wd / "conf.dat", st.pos, st.radius, st.L, 0.0)
        (wd / "params.txt").write_text(wd_params)
        cmd = [os.path.abspath(args.lfdem), "-s", "1cl", "conf.dat", "params.txt"]
        t0 = time.perf_counter()
        with open(wd / "stdout.log", "w") as fo, open(wd / "stderr.log", "w") as fe:
            rc = subprocess.call(cmd, cwd=wd, stdout=fo, stderr=fe,
                                 env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                                      "OMP_THREAD_LIMIT": "1"})
        wall = time.perf_counter() - t0
    datas = sorted(wd.glob("data_*.dat"))
    # the binary configurations in the order written (LF_DEM numbers them _1, _2, ...)
    confs = sorted(wd.glob("conf_*.bin"), key=lambda f: int(f.stem.rsplit("_", 1)[-1]))
    if rc != 0 or not datas or not confs:
        raise SystemExit(f"LF_DEM failed (rc {rc}) in {wd}: {(wd / 'stderr.log').read_text()[-2000:]}")
    ser = lc.lfdem_series(lc.read_lfdem_data(datas[0]), 1.0)
    strain, eta = np.asarray(ser["strain"]), np.asarray(ser["eta_r"])
    # LF_DEM's rows are instantaneous values every `every` strain: a strain-weighted mean of
    # each half, as steady_halves takes of susp's samples
    lf_halves = steady_halves(strain, eta, float(p.transient_strain))
    conf = lc.read_lfdem_binary_conf(confs[-1])
    lfdem = {"halves": lf_halves, "wall_time": wall, "layers": layers(conf["pos"], conf["radius"], conf["L"]),
             "final_strain": float(strain[-1]), "configurations": len(confs), "workdir": str(wd),
             "params_file": wd_params,
             # eta_r per unit of strain, to set beside susp's where LF_DEM stopped early
             "eta_r_per_unit": [float(np.mean(eta[(strain > k) & (strain <= k + 1)])) for k in range(int(strain[-1]))]}
    key = Path(args.job).stem
    out = Path(args.out)
    res = json.loads(out.read_text()) if out.exists() else {}
    res[key] = {"params": {k: params[k] for k in ("delta", "alpha", "phi", "n_particles", "seed")},
                "kn": kn, "susp": susp, "lfdem": lfdem}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    for name, r in (("susp", susp), ("LF_DEM", lfdem)):
        e, l = r["halves"]
        lay = "; ".join(f"{s}: y {v['y']:.3f} (spacing {v['y_spacing']:.2f}), z {v['z']:.3f}"
                        for s, v in r["layers"].items())
        print(f"{name}: eta_r first half {e:.1f}, second half {l:.1f} of the steady state, late/early {l / e:.2f}; layers {lay}; "
              f"wall {r['wall_time'] / 60:.1f} min")


if __name__ == "__main__":
    main()
