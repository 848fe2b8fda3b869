# The validation campaign of docs/validation.md (issue 5): the paper's claims
# checked at laptop scale, sized for a few hours on 2 cores.  Run with
#
#     susp run configs/validation.yaml --output docs/data/validation --workers 2
#
# (configs/validation_first.yaml is the most informative part of this grid,
# run first into the same folder; the runner skips the jobs it finished.)
#
# This is the delta 4 block (the paper's Fig. 1 size ratio).  A spec's grid is
# a full product, so the smaller delta 2 block for the jamming fits has its own
# spec and folder: configs/validation_delta2.yaml -> docs/data/validation_delta2.
name: validation
system:
  # N = 500 at delta 4: the smallest N at which the engine's box rule
  # (2 a_L < L/2) holds for every alpha up to 0.75 at phi 0.50.  alpha 0.9 is
  # left out: at delta 4 it needs ~1200 particles, of which only ~2 would be
  # large, so neither the box rule nor the statistics allow it here.
  n_particles: 500
  # lever arms at the radii and the strain forcing of overlapping pairs at
  # contact, as these jobs were run before 2026-12-21 (the defaults are now
  # contact_point and separation): keeps the shipped jobs' ids
  contact_lever: radius
  contact_strain_forcing: contact
  mu: 1.0                         # the paper's friction coefficient
grid:
  delta: [4]
  alpha: [0.0, 0.1, 0.25, 0.4, 0.5, 0.75, 1.0]
  # 0.50 and 0.55 for the jamming fits; 0.58 for the claim that the pure ends
  # jam there on the frictional branch while intermediate alpha flows
  phi: [0.50, 0.55, 0.58]
  # stress in sigma0 = F0/(6 pi a_S^2): 0.1 (frictionless branch) to 100
  # (frictional branch), one point per decade across the thickening onset.
  stress: [0.1, 1, 10, 100]
  realizations: 2                 # two configurations: an error bar from the spread
run:
  # run with Euler at LF_DEM's disp_max 1e-3 (the default before 2e-3): keeps the shipped jobs' ids
  disp_max: 1.0e-3
  # strain 4 with 1.5 discarded: 2.5 strain units of steady state, enough for a
  # block-averaged standard error of ~10-20 % at N = 500 (the LF_DEM comparison
  # ran strain 7.2 for the same purpose); ~45 s wall per unit strain per job.
  strain: 4.0
  transient_strain: 1.5
  seed: 1
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job, also with --workers 1 (two lanes share 2 cores)
