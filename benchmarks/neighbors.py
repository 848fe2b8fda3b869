"""Scaling of the neighbour search at size ratio 12 (docs/physics.md, "Neighbour search": must stay O(N)).

For N = 1000 .. 16000 at delta = 12, phi = 0.55, alpha = 0.5 (mostly small
particles, a few very large ones), alpha = 0 (all large) and alpha = 0.05
(one particle in 90 large: many wide stencils over small cells), builds a random
packing, shears the box to strain 3.7 (Lees-Edwards offset not a multiple of
the cell size) and times ``neighbor_pairs`` with the lubrication range
(gap_factor 0.5) and a skin of 0.5 a_S.  Prints wall microseconds per
particle (best of several repeats, so other load on the machine counts
less) and pairs per particle.  Flat time per particle = O(N).

    python benchmarks/neighbors.py [--sizes 1000,2000,...] [--alphas 0.5,0,0.05] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

from susp_cli.sim.box import le_offset
from susp_cli.sim.neighbors import neighbor_pairs
from susp_cli.sim.packing import random_packing


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,2000,4000,8000,16000")
    ap.add_argument("--alphas", default="0.5,0,0.05")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--delta", type=float, default=12.0)
    ap.add_argument("--phi", type=float, default=0.55)
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    gap_factor, skin, strain = 0.5, 0.5, 3.7
    print(f"neighbor_pairs, delta = {args.delta:g}, phi = {args.phi:g}, gap_factor = {gap_factor}, "
          f"skin = {skin}, strain = {strain}; best of {args.repeats}")
    print(f"{'alpha':>6} {'N':>7} {'N_L':>6} {'L':>8} {'pairs/N':>8} {'us/particle':>12} {'ms total':>9}")
    for alpha in [float(a) for a in args.alphas.split(",")]:
        for n in sizes:
            pk = random_packing(n, args.phi, args.delta, alpha, seed=1)
            pos, rad, L = pk["pos"], pk["radius"], pk["L"]
            off = le_offset(strain, L)
            neighbor_pairs(pos, rad, L, off, gap_factor, skin)  # compile / warm up
            best = float("inf")
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                pi, pj = neighbor_pairs(pos, rad, L, off, gap_factor, skin)
                best = min(best, time.perf_counter() - t0)
            n_large = int((rad > 1.0).sum())
            print(f"{alpha:6.2f} {n:7d} {n_large:6d} {L:8.2f} {pi.size / n:8.2f} "
                  f"{best / n * 1e6:12.3f} {best * 1e3:9.2f}", flush=True)


if __name__ == "__main__":
    main()
