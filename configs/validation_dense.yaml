# Part of configs/validation.yaml (same system and run length, so the same job
# ids): phi 0.58 on the frictional branch (stress 100) at the two pure ends
# and at the minimum of eta_r(alpha): the paper's claim that the pure
# suspensions jam there while the mixture flows.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.0, 0.4, 1.0]
  phi: [0.58]
  stress: [100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
