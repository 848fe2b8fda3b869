# Is Fig. 2's phi_J^0 at delta 4, alpha 0.25 (0.788 at N = 1000, against the
# paper's about 0.75 at N = 6000 and Yu-Standish's 0.767 from 0.64) a finite-size
# effect?  At N = 1000 that box is 3.5 large diameters across and holds 45 large
# spheres.  One state point of configs/fig2_jamming.yaml's frictionless line,
# phi 0.69 (eta_r 117 +- 5 at N = 1000), at twice the N, same seed and run
# settings: if eta_r agrees, the line and its fit stand at N = 1000.
#
#     susp run configs/fig2_finite_size.yaml --output docs/data/fig2_finite_size
name: fig2_finite_size
system: {n_particles: 2000, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.25]
  phi: [0.69]
  stress: [0]
  realizations: 1
run: {strain: 6.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25, output_interval: 0.05}
execution: {workers: 1, threads_per_worker: 1}
