# The part of configs/validation.yaml run second (after validation_first.yaml,
# before validation_delta2.yaml; docs/validation.md): realization 0 at phi
# 0.55, stress 0.1 and 100, for alpha 0.1, the large-particle-rich side of the
# minimum in alpha, where LL contacts should dominate.  alpha 0.1 and 0 cost
# more than the others (the large particles move farther per unit strain, and
# a time step is capped at a displacement of 1e-3 a_S), so alpha 0 comes last,
# with the full spec.  Same system and run length as the full spec, so the
# full spec skips these jobs in the same folder.
name: validation
system: {n_particles: 500, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.1]
  phi: [0.55]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1}
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job, also with --workers 1 (two lanes share 2 cores)
