# The bidisperse twin of configs/psd_check.yaml (issue 13 part 4): the two-size
# mixture with the number moments M0..M3 of the log-normal D50 10 um, sigma_ln 0.3
# (100 classes), as `susp predict psd --lognormal 10 0.3` and
# `susp run configs/psd_check.yaml --dry-run` give it: delta 1.8414, alpha 0.2877.
# Same N, phi, stresses (in the same unit: a_S is the twin's small radius), seeds.
#
#     susp run configs/psd_check_twin.yaml      # output in runs/psd-check-twin/

name: psd-check-twin

system:
  n_particles: 1000

# Two grid lines, run in this order (execution.order: grid) so that the pairs
# with the PSD's finished runs come first: phi 0.55, then 0.58; the cheap
# frictionless limit before the frictional ones.  The same 12 jobs as one grid.
grid:
  - {delta: [1.8414], alpha: [0.2877], phi: [0.55], stress: [0, .inf, 100], realizations: 2}
  - {delta: [1.8414], alpha: [0.2877], phi: [0.58], stress: [0, .inf, 100], realizations: 2}

run:
  strain: 6
  transient_strain: 2
  seed: 1
  # phi 0.58 at stress 100 creeps (samples of 0.01 strain an hour or more apart): a checkpoint
  # every 20,000 steps, not 50,000, loses less when a session ends; not part of a job's identity
  checkpoint_steps: 20000
# one numba thread per job, as the other campaigns here run beside each other on two cores
execution: {workers: 2, threads_per_worker: 1, order: grid}
