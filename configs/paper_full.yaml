# The paper's whole simulation campaign, for a cluster (docs/cluster.md): Fig. 1
# (flow curves) and Fig. 2 (jamming points against alpha) at every size ratio
# the paper ran, delta = 2, 3, 4, 6 and 12, five realizations per state point.
#
# * N = 6000 for delta <= 6, as in the paper.  delta = 12 runs at N = 16000, not
#   the paper's 12000: at alpha >= 0.7 a box of 12000 particles (three or fewer
#   of them large) is narrower than twice the contact range of a large pair,
#   which the engine refuses (the spec is refused with it, naming the smallest
#   N: 15963 at alpha 0.9, phi 0.67).
# * alpha from 0.05 to 0.9 and the pure ends 0 and 1 (Yu-Standish is drawn
#   from the fitted pure values).
# * phi from 0.45 to 0.67: Fig. 1's 0.50-0.62 and the dense points that place
#   the jamming points (each branch needs its densest flowing phi at eta_r >= 100).
# * stress: the stresses of Fig. 1 and both exact limits, 0 (frictionless)
#   and .inf (frictional), which Fig. 2's phi_J^0 and phi_J^mu are fitted on.
# 5 x 12 x 12 x 13 x 5 = 46,800 jobs; `susp run configs/paper_full.yaml --dry-run`
# prints the cost (in docs/cluster.md).  Then, per delta or all at once:
#     susp fit runs/paper_full/results.nc -o runs/paper_full/jamming.nc --plot fig2.png
name: paper_full
system:
  n_particles: 6000
  n_particles_by_delta: {12: 16000}
  mu: 1.0
grid:
  delta: [2, 3, 4, 6, 12]
  alpha: [0.0, 0.05, 0.1, 0.15, 0.25, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  phi: [0.45, 0.50, 0.52, 0.54, 0.55, 0.56, 0.57, 0.58, 0.60, 0.62, 0.65, 0.67]
  stress: [0, 0.01, 0.1, 0.5, 1, 2, 5, 10, 20, 50, 100, 1000, .inf]
  realizations: 5
run: {strain: 7.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25}
execution: {threads_per_worker: 1}
