# The part of configs/validation.yaml run third (after validation_first.yaml
# and validation_delta2.yaml; docs/validation.md): realization 0 at phi 0.55
# and stress 0.1 and 100 for the large-particle-rich mixtures alpha 0 and 0.1,
# the expensive jobs (many large particles: more time steps per unit strain).
# With validation_first.yaml this completes eta_r(alpha) on both branches.
# Same system and run length as the full spec, so the full spec skips these
# jobs in the same folder.
name: validation
system: {n_particles: 500, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.0, 0.1]
  phi: [0.55]
  stress: [0.1, 100]
  realizations: 1
run: {strain: 4.0, transient_strain: 1.5, seed: 1}
execution: {workers: 2}
