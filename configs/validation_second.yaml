# Part of configs/validation.yaml (same system and run length, so the same job
# ids; docs/validation.md): realization 0 at phi 0.55, stress 0.1 and 100, for
# alpha 0.1, the large-particle-rich side of the minimum in alpha, where LL
# contacts should dominate.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.1]
  phi: [0.55]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job
