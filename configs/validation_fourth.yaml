# Part of configs/validation.yaml (same system and run length, so the same job
# ids): realization 0 at phi 0.50 on both branches (stress 0.1 and 100) for
# alpha 0.25 to 1: with phi 0.55, two flowing points per branch for the
# jamming fits phi_J^0(alpha) and phi_J^mu(alpha).
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.50]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
