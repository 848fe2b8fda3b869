# The paper's Fig. 2: jamming points phi_J^0 (sigma -> 0) and phi_J^mu
# (sigma -> inf) against alpha for delta = 2, 3, 4, 6, 12, from eta_r(phi) on
# the low- and high-stress branches (`susp fit` fits (1 - phi/phi_J)^-2 on them).
# The branches are the exact limits, stress 0 (no frictional contact) and .inf
# (every contact frictional).  N = 6000 for delta <= 6, as in the paper;
# 5 realizations.  5 x 12 x 10 x 2 x 5 = 6000 jobs: a cluster campaign
# (docs/cluster.md).  delta = 12 runs at N = 16000, not the paper's 12000: at
# alpha >= 0.7 a box of 12000 particles (three or fewer of them large) is narrower
# than twice the contact range of a large pair, which the engine refuses (the spec
# is refused with it, naming the smallest N: 15963 at alpha 0.9, phi 0.67).  Then
#     susp fit runs/fig2_deltas/results.nc --output runs/fig2_deltas/jamming.nc --plot fig2.png
name: fig2_deltas
system:
  n_particles: 6000
  n_particles_by_delta: {12: 16000}
  mu: 1.0
grid:
  delta: [2, 3, 4, 6, 12]
  alpha: [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  phi: [0.45, 0.50, 0.53, 0.55, 0.57, 0.59, 0.61, 0.63, 0.65, 0.67]
  stress: [0, .inf]
  realizations: 5
run: {strain: 7.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25}
execution: {threads_per_worker: 1}
