# Part of configs/validation.yaml (same system and run length, so the same job
# ids): realization 0 of the all-large suspension (alpha 0) at phi 0.55 at
# every stress.  alpha 0 at delta 4 is the all-small suspension scaled by 4
# (eta_r(alpha 0, stress) = eta_r(alpha 1, 16 x stress)), a check of the
# engine as much as of the paper's claims.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.0]
  phi: [0.55]
  stress: [0.1, 1, 10, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 1, threads_per_worker: 1}
