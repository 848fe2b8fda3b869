# The part of configs/validation.yaml run first (docs/validation.md): the same
# system and run length, so its jobs have the same ids and the full spec skips
# them when it runs into the same folder.  The order of the work:
#
#     susp run configs/validation_first.yaml  --output docs/data/validation --workers 2
#     susp run configs/validation_second.yaml --output docs/data/validation --workers 2
#     susp run configs/validation_delta2.yaml --output docs/data/validation_delta2 --workers 2
#     susp run configs/validation.yaml        --output docs/data/validation --workers 2
#
# Realization 0 only, phi 0.55, the two branches (stress 0.1, nearly
# frictionless, and 100, frictional), at the alphas where small particles carry
# the time step (alpha >= 0.25): the points behind the stress-100 minimum in
# alpha, the LL/LS/SS split and the thickening ratio, cheapest first.  alpha 0.1
# comes next (validation_second.yaml), alpha 0 with the full spec: with many
# large particles a time step (largest displacement 1e-3 a_S) advances the
# strain less, and those jobs cost several times more.
name: validation
system: {n_particles: 500, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.25, 0.4, 0.5, 0.75, 1.0]
  phi: [0.55]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1}
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job, also with --workers 1 (two lanes share 2 cores)
