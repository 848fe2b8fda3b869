# The Pednekar check (issue 13 part 4): a log-normal PSD against its equivalent
# bidisperse mixture (Pednekar, Chun & Morris, J. Rheol. 62, 513 (2018): matching
# the number moments M0..M3 gives closely the same viscosity).  Run the bidisperse
# twin at the delta and alpha that `susp run configs/psd_check.yaml --dry-run` lists
# (delta_eq, alpha_eq) and compare eta_r at each (phi, stress).
#
#     susp run configs/psd_check.yaml --dry-run
#     susp run configs/psd_check.yaml          # output in runs/psd-check/ (long: N 1000, strain 6)
#     susp show runs/psd-check/results.nc ; susp fit runs/psd-check/results.nc

name: psd-check

system:
  n_particles: 1000
  psd:
    - name: lognormal-d10-s0.3        # the coordinate label of results.nc
      lognormal: [10, 0.3]            # D50 [size_unit], sigma_ln [1]
      size_unit: um
      n_classes: 100

grid:                                 # no delta, alpha: the PSD's equivalent mixture has them
  phi: [0.55, 0.58]
  stress: [0, 100, .inf]              # sigma/sigma0, sigma0 = F0/(6 pi a_S^2) with a_S of the equivalent mixture
  realizations: 2

run:
  strain: 6
  transient_strain: 2
  seed: 1
  # phi 0.58 at stress 100 creeps (samples of 0.01 strain an hour or more apart): a checkpoint
  # every 20,000 steps, not 50,000, loses less when a session ends; not part of a job's identity
  checkpoint_steps: 20000
# one numba thread per job, as the other campaigns here run beside each other on two cores
execution: {workers: 2, threads_per_worker: 1}
