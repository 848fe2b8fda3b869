# Part of configs/validation.yaml (same system and run length, so the same job
# ids): realization 0 at phi 0.55 across the thickening onset (stress 1 and 10)
# for alpha 0.25 to 1, where the onset stress sigma0(alpha) is read off.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.55]
  stress: [1, 10]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job
