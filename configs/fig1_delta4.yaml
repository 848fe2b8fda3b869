# The paper's Fig. 1 (and Fig. 4) at its scale: delta = 4, N = 6000, alpha from 0
# to 1, phi 0.50 to 0.62, stress 0.01 to 1000 sigma0, 5 realizations, eta_r
# averaged over 5 strain units of steady state.  12 x 9 x 11 x 5 = 5940 jobs:
# a cluster campaign (docs/cluster.md), e.g.
#     susp run configs/fig1_delta4.yaml --dry-run          # jobs and core-hours
#     susp run configs/fig1_delta4.yaml --scheduler tcp://HOST:8786
name: fig1_delta4
system: {n_particles: 6000, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.0, 0.05, 0.1, 0.15, 0.25, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  phi: [0.50, 0.52, 0.54, 0.55, 0.56, 0.57, 0.58, 0.60, 0.62]
  stress: [0.01, 0.1, 0.5, 1, 2, 5, 10, 20, 50, 100, 1000]
  realizations: 5
run: {strain: 7.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25}
execution: {threads_per_worker: 1}
