# Part of configs/validation.yaml (same system and run length, so the same job
# ids; the full spec skips these jobs in the same folder; the blocks and the
# order they ran in: docs/validation.md): realization 0 at phi 0.55 on the two
# branches (stress 0.1, nearly frictionless, and 100, frictional) for alpha
# 0.25 to 1: the points behind the stress-100 minimum in alpha, the LL/LS/SS
# split and the thickening ratio.
name: validation
system: {n_particles: 500, mu: 1.0, contact_lever: radius, contact_strain_forcing: contact}
grid:
  delta: [4]
  alpha: [0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.55]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1, disp_max: 1.0e-3}
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job
