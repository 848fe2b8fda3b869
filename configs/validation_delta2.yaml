# The delta 2 block of the validation campaign (docs/validation.md): enough
# phi on each branch to fit the jamming points phi_J^0 and phi_J^mu at two
# compositions.  Its own spec and folder because a spec's grid is a full
# product (the delta 4 block is configs/validation.yaml):
#
#     susp run configs/validation_delta2.yaml --output docs/data/validation_delta2 --workers 2
#     susp fit docs/data/validation_delta2/results.nc --output docs/data/validation_delta2/jamming.nc
name: validation-delta2
system:
  # delta 2: a large pair reaches half as far as at delta 4, so 300 particles
  # pass the engine's box rule at every alpha and phi here, and jobs are cheaper.
  n_particles: 300
  # lever arms at the radii and the strain forcing of overlapping pairs at
  # contact, as these jobs were run before 2026-12-21 (the defaults are now
  # contact_point and separation): keeps the shipped jobs' ids
  contact_lever: radius
  contact_strain_forcing: contact
  mu: 1.0
grid:
  delta: [2]
  alpha: [0.25, 0.5]              # two mixtures (a jamming point needs >= 2 flowing phi per branch)
  # phi up to jamming: the frictional branch jams between 0.55 and 0.58 at
  # alpha 0.25 (measured; Yu-Standish from 0.58 says 0.628), so 0.50 and 0.55
  # are its two flowing points and 0.58, 0.60 bound the fit from above; the
  # frictionless branch (phi_J^0 ~ 0.67-0.69) flows at all four.
  phi: [0.50, 0.55, 0.58, 0.60]
  stress: [0.1, 100]              # frictionless (0.1) and frictional (100) branches
  realizations: 1                 # one configuration per point: time for more phi, not more seeds
run:
  # run with Euler at LF_DEM's disp_max 1e-3 (the default before 2e-3): keeps the shipped jobs' ids
  disp_max: 1.0e-3
  strain: 4.0                     # as the delta 4 block: 2.5 strain of steady state
  transient_strain: 1.5
  seed: 1
execution: {workers: 2, threads_per_worker: 1}   # one numba thread per job, also with --workers 1 (two lanes share 2 cores)
