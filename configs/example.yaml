# Every key of a `susp run` spec, with its unit and default.  Copy this file,
# keep the keys you need (only `name` and `grid` are required) and run:
#
#     susp run my.yaml --dry-run     # the jobs and a cost estimate
#     susp run my.yaml               # output in runs/<name>/
#
# Units (docs/physics.md, Units): lengths in a_S (small-particle radius), forces in F0 (the
# critical load of the friction model), stress sigma0 = F0/(6 pi a_S^2), rates
# F0/(6 pi eta0 a_S^2), viscosities relative to the solvent eta0.  Unknown keys
# are errors.  Every (delta, alpha, phi, stress, realization) of the grid is one
# job; a job's id is a hash of its parameters, so rerunning the spec (or an
# edited one) skips the jobs that are done.

name: example                 # campaign name: letters, digits, . _ - ; output folder runs/<name>/

system:                       # the suspension and its interaction model (all grid points)
  n_particles: 500            # number of particles N [1], in [2, 200000]; the box must be wider than
                              # twice the range of a large pair: at delta 4 a mixture with alpha 0.5
                              # needs ~650 particles (the engine refuses smaller boxes, naming them)
  n_particles_by_delta: {}    # N [1] for particular size ratios, overriding n_particles, e.g. {12: 12000}
  min_large_spheres: 0        # at least this many large spheres in every box with any [1]: N is
                              # raised per (delta, alpha) where needed; 0 = off
  max_particles: null         # the most particles min_large_spheres may ask for [1]; null: no bound
  mu: 1.0                     # Coulomb friction coefficient [1], >= 0 (critical load model)
  kn: null                    # normal stiffness k_n [F0/a_S^2] (force = k_n abar overlap); null: from target_overlap
  kt_ratio: 0.5               # tangential / normal stiffness k_t/k_n [1], in (0, 10]
  target_overlap: 0.03        # target mean largest overlap |h|/abar when kn is automatic [1], in (0, 0.5)
  lub_max_gap: 0.5            # lubrication cut-off gap, in units of the pair's lubrication length [1], in (0, 2]
  lub_regularization: 0.001   # delta_lub, regularisation of the dimensionless gap [1], in (0, 0.1)
  contact_lever: contact_point  # lever arm of tangential contact forces: contact_point (a + h/2) or radius (LF_DEM's)
  contact_strain_forcing: separation  # overlapping pairs: strain forcing at the actual separation (a dashpot on the motion relative to the strain) or at contact (before 2026-12-21)
  psd: null                   # polydisperse: a list of size distributions instead of grid.delta/alpha, each
                              # {name, one of file: CSV / lognormal: [D50, SIGMA_LN] / normal: [MEAN, SD],
                              # size_unit (um), n_classes (100)}; jobs run over (psd, phi, stress,
                              # realization) (see configs/psd_check.yaml and README, "PSD campaigns")

grid:                         # lists (a single value is a one-element list); every combination is run
  delta: [4]                  # size ratio a_L/a_S [1], each in [1, 20]
  alpha: [0.0, 0.25, 1.0]     # volume fraction of the solids that is small particles [1], each in [0, 1]
  phi: [0.50, 0.55]           # total solids volume fraction [1], each in (0, 0.85]
  stress: [1, 100]            # imposed shear stress sigma/sigma0 [sigma0 = F0/(6 pi a_S^2)], each in [0, inf];
                              # 0 and .inf are the exact frictionless and frictional limits
  realizations: 2             # independent initial configurations per state point [1], in [1, 1000];
                              # realization r uses a seed derived from (run.seed, r) (listed by --dry-run)
  first_realization: 0        # index of the first realization [1], in [0, 999]: the grid runs realizations
                              # first_realization ... first_realization + realizations - 1 (a line that adds
                              # packings of its own to another's; configs/fig2_jamming.yaml's pure ends)
# grid may also be a list of such mappings: the union of their combinations runs, each job once
# (near jamming each branch and alpha needs its own phi: configs/fig2_jamming.yaml),
# and results.nc spans the union (its points no grid names: status not_in_grid)

run:                          # run length, seed and numerics of every job
  seed: 1                     # campaign seed [1], >= 0
  strain: 6.0                 # total strain to reach [1], > 0
  transient_strain: 2.0       # strain discarded before averaging [1], >= 0 and < strain
  integrator: euler            # time integrator: euler or ab2 (Adams-Bashforth 2)
  disp_max: 0.002             # largest particle displacement per time step [a_S], in (0, 0.1)
  output_interval: 0.01       # strain between time-series samples [1]
  snapshot_interval: null     # strain between configuration snapshots (jobs/<id>.xyz) [1]; null: none
  checkpoint_interval: 0.5    # strain between checkpoints (jobs/<id>.ckpt) [1]; a rerun continues from them
  checkpoint_steps: 50000     # also a checkpoint this many steps after the last, inside a sample if need be [1]
  max_steps: 50000000         # hard cap on the number of time steps [1]
  jam_strain_window: 0.02     # jamming test: strain the suspension must advance [1] while the solvent
                              # alone would advance jam_eta_r times as much
  jam_eta_r: 100000.0         # jamming test: mean eta_r above this over such a window means jammed [1]
  neighbor_skin: 0.15         # neighbour-list skin added to the lubrication range [a_S]; small: skin pairs add fill

execution:                    # where the jobs run; never part of a job's identity
  workers: null               # local pool: worker processes [1]; null: one per core (at most one per job)
  threads_per_worker: null    # numba threads per worker [1]; null: cores // workers (workers x threads <= cores)
  scheduler: null             # dask scheduler address, e.g. "tcp://10.0.0.5:8786"; null: the local pool
                              # (`susp run --scheduler ...` overrides it; see docs/cluster.md)
  order: cost                 # which jobs start first after checkpointed ones: cost (costliest first),
                              # grid (the spec's order, line by line: finished lines can be fitted early)
                              # or realization (the spec's order, realization 0 of every point first)
