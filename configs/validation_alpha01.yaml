# Part of configs/validation.yaml (same system and run length, so the same job
# ids): alpha 0.1 at phi 0.50 on both branches, so that with phi 0.55 it has
# two flowing points per branch for the jamming fits.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.1]
  phi: [0.50]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
