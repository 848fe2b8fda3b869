# The paper's claim 5 (issue 10): at phi >= 0.58 the pure suspensions jam
# while the mixtures flow, and nothing flows at phi >= 0.65.  delta 4, phi 0.58 and 0.60, the frictional branch
# (stress 100 and the exact frictional limit .inf), alpha 0 and 1 (the pure
# ends) and 0.25, 0.4, 0.5 (near the minimum of eta_r(alpha)); two
# realizations; and the mixtures at phi 0.65.  N = 1000 (at least 15 large spheres at alpha 0.5).  A run
# ends as jammed when the engine's jam test says so (the status in
# results.nc), or flows to strain 6; none is stopped by hand.
#
#     susp run configs/claim5.yaml --output docs/data/claim5   # the shipped job files
#     susp show docs/data/claim5/results.nc
name: claim5
system: {n_particles: 1000, mu: 1.0}
# Grid lines run in this order, realization 0 of both before realization 1
# (execution.order: realization): the pure ends first (claim 5 rests on both
# jamming), then the mixtures; a verdict per point from one realization
# lands before the repeats.  (Until 2026-12-24 it ran line by line, order: grid.)
grid:
  - {delta: [4], alpha: [0.0, 1.0], phi: [0.58, 0.60], stress: [100, .inf], realizations: 2}       # pure ends
  - {delta: [4], alpha: [0.25, 0.4, 0.5], phi: [0.58, 0.60], stress: [100, .inf], realizations: 2}  # mixtures
  # the claim's other half, "nothing flows at phi >= 0.65": the mixtures there, on the same branch (the
  # engine's frictional jamming points of these mixtures are 0.62 to 0.63, configs/fig2_jamming.yaml);
  # not the pure ends, which jam already at 0.58 and pack no further than about 0.64
  - {delta: [4], alpha: [0.25, 0.4, 0.5], phi: [0.65], stress: [100, .inf], realizations: 2}
# samples every 0.05 strain (80 in the average): the job files stay small enough to ship
run: {strain: 6.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25, output_interval: 0.05}
execution: {workers: 2, threads_per_worker: 1, order: realization}
