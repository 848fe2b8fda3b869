# Part of configs/validation.yaml (same system and run length, so the same job
# ids): phi 0.58 on the nearly frictionless branch (stress 0.1) for alpha 0.25
# to 1, a third and nearer point below phi_J^0 for the frictionless fits
# (phi 0.50 and 0.55 alone sit far below it and fix it only loosely).
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.58]
  stress: [0.1]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
