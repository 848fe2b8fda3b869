# The paper's Fig. 2c (issue 10): eta_r against stress at alpha 0.5 and
# phi 0.57 for every size ratio run, delta 2, 3, 4 and 6 (the paper: the
# thickening onset moves with delta), over the stresses of Fig. 1 and both
# exact limits.  N = 1000, raised to hold at least ten large spheres (2062 at
# delta 6); two realizations.
#
#     susp run configs/fig2c.yaml --output docs/data/fig2c --reuse-from docs/data/fig2_jamming   # two jobs are its
#     susp plot docs/data/fig2c/results.nc --kind flow-curve --alpha 0.5 --phi 0.57 --per delta --plot fig2c.png
name: fig2c
system: {n_particles: 1000, min_large_spheres: 10, mu: 1.0}
grid:
  delta: [2, 3, 4, 6]
  alpha: [0.5]
  phi: [0.57]
  stress: [0, 0.01, 0.1, 0.5, 1, 2, 5, 10, 20, 50, 100, 1000, .inf]
  realizations: 2
# samples every 0.05 strain (80 in the average): the job files stay small enough to ship
run: {strain: 6.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25, output_interval: 0.05}
# realization 0 of every (delta, stress) first: a whole one-realization Fig. 2c to plot before the repeats
execution: {workers: 2, threads_per_worker: 1, order: realization}
