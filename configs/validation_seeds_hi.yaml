# Part of configs/validation.yaml (same system and run length, so the same job
# ids): the second realization at phi 0.55 on the frictional branch (stress 100) for every alpha,
# so that the eta_r(alpha) curves and the contact shares of the claims table
# carry an error bar from two configurations.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.0, 0.1, 0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.55]
  stress: [100]
  realizations: 2
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
