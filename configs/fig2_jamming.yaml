# The paper's Fig. 2a-b across size ratios (issue 10): phi_J^0 (stress 0, the
# exact frictionless limit) and phi_J^mu (stress .inf, the exact frictional
# limit) against alpha at delta 2, 3, 4 (alpha 0.1 to 0.9) and 6 (alpha 0.25,
# 0.5), fitted by `susp fit` from eta_r(phi) near jamming.
#
# Each (delta, alpha, branch) gets its own phi, below an estimate p of its
# jamming point (rounded to 0.005; the comment on each line gives p).  With
# eta_r = (1 - phi/phi_J)^-2, the paper's fit, p - 0.11, 0.075, 0.05 and
# 0.03 give eta_r ~ 35, 75, 170 and 470 if p is right; if it is 0.03 off
# either way, three points still flow and the densest flowing one has
# eta_r >= 100.
#   Frictionless (stress 0): p is Yu-Standish from the pure value 0.645, as
# the paper finds it close on that branch (0.75 at delta 4, alpha 0.25,
# against Yu-Standish's 0.767), and the engine is within 0.02 of it at
# delta 2 (stress 0.1, no contact frictional: eta_r 51 at phi 0.60 for
# alpha 0.25 and 0.5 gives 0.697 and 0.698 against 0.695 and 0.677).  At
# delta 4 the engine has no point near frictionless jamming yet, and its
# stress-0.1 runs (eta_r 24-33 at phi 0.58) put the mixtures anywhere from
# 0.03 to 0.07 below Yu-Standish, so these lines reach lower, in six phi:
# p - 0.14, 0.11, 0.09, 0.075, 0.05 and 0.03.  Three flow with the densest
# at eta_r >= 100 whether p is 0.07 too high or 0.03 too low; the extra
# points are cheap (far from jamming, or jammed: a jammed run stops early).
#   Frictional (stress .inf): Yu-Standish overestimates the mixtures there
# (the paper says so), and the engine's own runs put them at 40 % of its
# rise above the pure value: p = 0.575 + 0.4 (YS - 0.575), from the pure
# value 0.575.  Checked on every frictional point it has run, phi_J from
# eta_r by the same formula: delta 4, N = 500, stress 100 (frictional
# fraction 0.97-0.98), phi 0.55, alpha 0.1 / 0.25 / 0.4 / 0.5 / 0.75:
# 0.590 / 0.619 / 0.623 / 0.618 / 0.602 against p = 0.592 / 0.624 /
# 0.616 / 0.609 / 0.591; N = 1000 in the frictional
# limit (configs/claim5.yaml), alpha 0.25 at phi 0.58 and 0.60: 0.619 and
# 0.625 against 0.624, alpha 0.4 at 0.58: 0.632 against 0.616; delta 2,
# N = 300, stress 100, phi 0.55, alpha 0.25 and 0.5: 0.583 and 0.581
# against 0.594 and 0.589; the pure ends: 0.567 to 0.569.  (Yu-Standish
# itself is 0.06 to 0.08 above at delta 4, alpha 0.25 to 0.5: a grid on
# it would have put three of four phi of those lines at or past jamming.)
# At delta 4, alpha 0.25, 0.4 and 0.5, a phi within 0.01 of one of claim
# 5's (0.58, 0.60) takes claim 5's value: those jobs are the same (same
# parameters, same seeds, same job id): `--reuse-from docs/data/claim5`
# copies those that finished there instead of running them again.
# The pure ends run once, at delta 2: at the exact limits alpha 0 and 1 are
# the same suspension at every delta, and `susp fit` pools them for every
# delta (README, "susp fit").  A realization has one seed at every (delta,
# alpha), so alpha 1 of realization r would be alpha 0's packing scaled (eta_r
# 22.990 and 22.988 at phi 0.535, series correlated 0.99998): alpha 1 runs
# realizations 2 and 3 (first_realization), four packings per phi in all.
# Those run after every point's realizations 0 and 1 (order: realization).
#
# N: 1000, raised per (delta, alpha) so that every box holds at least ten
# large spheres (min_large_spheres), up to 2500 (max_particles): delta 3,
# alpha 0.9: 2318; delta 4, alpha 0.75: 1834, alpha 0.9: 2500 (4 large
# spheres; ten would need 5482); delta 6, alpha 0.5: 2062.  The cap is the
# issue's 2 job-hours: susp ran N = 1000, phi 0.55, stress 100 (eta_r ~ 85) to
# strain 6 in 38-43 minutes on a 2-core AMD EPYC (issue 14's runs), so N = 2500
# is ~1.7 h at such a state and more nearer jamming, and 5482 is 4 h or more.
# `--dry-run` lists N and the large spheres of every job.  Two realizations
# per point.
#
# The jobs run in the order of the lines, realization 0 of every line before
# any realization 1 (execution.order: realization), not costliest first: on a
# few cores this campaign takes weeks, so each line (one fit) should finish
# before the next starts, and a whole one-realization Fig. 2 can be fitted
# half-way through, while the repeats run.  First delta 4, alpha 0.25
# (the paper's quoted phi_J^0 ~ 0.75 and phi_J^mu ~ 0.65), then the pure ends
# (Yu-Standish at every delta is drawn from them), then alpha 0.25 and 0.5 at
# every delta, then the rest.  On a cluster, `order: cost` packs the workers
# better.
#
#     susp run configs/fig2_jamming.yaml --output docs/data/fig2_jamming --reuse-from docs/data/claim5
#     susp fit docs/data/fig2_jamming/results.nc --output docs/data/fig2_jamming/jamming.nc
#     susp plot docs/data/fig2_jamming/jamming.nc --kind jamming --results docs/data/fig2_jamming/results.nc --plot fig2ab.png
name: fig2_jamming
system: {n_particles: 1000, min_large_spheres: 10, max_particles: 2500, mu: 1.0}
grid:
  - {delta: [4], alpha: [0.25], phi: [0.625, 0.655, 0.675, 0.69, 0.715, 0.735], stress: [0], realizations: 2}   # Yu-Standish 0.767
  - {delta: [4], alpha: [0.25], phi: [0.515, 0.55, 0.58, 0.6], stress: [.inf], realizations: 2}   # estimate 0.624 (Yu-Standish 0.697); 0.58, 0.60 shared with claim5
  - {delta: [2], alpha: [0], phi: [0.535, 0.57, 0.595, 0.615], stress: [0], realizations: 2}   # monodisperse 0.645
  - {delta: [2], alpha: [1], phi: [0.535, 0.57, 0.595, 0.615], stress: [0], realizations: 2, first_realization: 2}
  - {delta: [2], alpha: [0], phi: [0.465, 0.5, 0.525, 0.545], stress: [.inf], realizations: 2}   # monodisperse 0.575
  - {delta: [2], alpha: [1], phi: [0.465, 0.5, 0.525, 0.545], stress: [.inf], realizations: 2, first_realization: 2}
  - {delta: [4], alpha: [0.5], phi: [0.58, 0.61, 0.63, 0.645, 0.67, 0.69], stress: [0], realizations: 2}   # Yu-Standish 0.722
  - {delta: [4], alpha: [0.5], phi: [0.5, 0.535, 0.56, 0.58], stress: [.inf], realizations: 2}   # estimate 0.609 (Yu-Standish 0.659); 0.58 shared with claim5
  - {delta: [2], alpha: [0.25], phi: [0.555, 0.585, 0.605, 0.62, 0.645, 0.665], stress: [0], realizations: 2}   # Yu-Standish 0.695
  - {delta: [2], alpha: [0.25], phi: [0.485, 0.52, 0.545, 0.565], stress: [.inf], realizations: 2}   # estimate 0.594 (Yu-Standish 0.623)
  - {delta: [2], alpha: [0.5], phi: [0.535, 0.565, 0.585, 0.6, 0.625, 0.645], stress: [0], realizations: 2}   # Yu-Standish 0.677
  - {delta: [2], alpha: [0.5], phi: [0.48, 0.515, 0.54, 0.56], stress: [.inf], realizations: 2}   # estimate 0.589 (Yu-Standish 0.610)
  - {delta: [3], alpha: [0.25], phi: [0.6, 0.63, 0.65, 0.665, 0.69, 0.71], stress: [0], realizations: 2}   # Yu-Standish 0.739
  - {delta: [3], alpha: [0.25], phi: [0.505, 0.54, 0.565, 0.585], stress: [.inf], realizations: 2}   # estimate 0.613 (Yu-Standish 0.669)
  - {delta: [3], alpha: [0.5], phi: [0.565, 0.595, 0.615, 0.63, 0.655, 0.675], stress: [0], realizations: 2}   # Yu-Standish 0.705
  - {delta: [3], alpha: [0.5], phi: [0.49, 0.525, 0.55, 0.57], stress: [.inf], realizations: 2}   # estimate 0.601 (Yu-Standish 0.640)
  - {delta: [6], alpha: [0.25], phi: [0.66, 0.69, 0.71, 0.725, 0.75, 0.77], stress: [0], realizations: 2}   # Yu-Standish 0.800
  - {delta: [6], alpha: [0.25], phi: [0.525, 0.56, 0.585, 0.605], stress: [.inf], realizations: 2}   # estimate 0.635 (Yu-Standish 0.725)
  - {delta: [6], alpha: [0.5], phi: [0.6, 0.63, 0.65, 0.665, 0.69, 0.71], stress: [0], realizations: 2}   # Yu-Standish 0.741
  - {delta: [6], alpha: [0.5], phi: [0.505, 0.54, 0.565, 0.585], stress: [.inf], realizations: 2}   # estimate 0.617 (Yu-Standish 0.680)
  - {delta: [4], alpha: [0.1], phi: [0.555, 0.585, 0.605, 0.62, 0.645, 0.665], stress: [0], realizations: 2}   # Yu-Standish 0.694
  - {delta: [4], alpha: [0.1], phi: [0.48, 0.515, 0.54, 0.56], stress: [.inf], realizations: 2}   # estimate 0.592 (Yu-Standish 0.618)
  - {delta: [4], alpha: [0.4], phi: [0.6, 0.63, 0.65, 0.665, 0.69, 0.71], stress: [0], realizations: 2}   # Yu-Standish 0.739
  - {delta: [4], alpha: [0.4], phi: [0.505, 0.54, 0.565, 0.58], stress: [.inf], realizations: 2}   # estimate 0.616 (Yu-Standish 0.679); 0.58 shared with claim5
  - {delta: [4], alpha: [0.75], phi: [0.54, 0.57, 0.59, 0.605, 0.63, 0.65], stress: [0], realizations: 2}   # Yu-Standish 0.681
  - {delta: [4], alpha: [0.75], phi: [0.48, 0.515, 0.54, 0.56], stress: [.inf], realizations: 2}   # estimate 0.591 (Yu-Standish 0.614)
  - {delta: [4], alpha: [0.9], phi: [0.52, 0.55, 0.57, 0.585, 0.61, 0.63], stress: [0], realizations: 2}   # Yu-Standish 0.659
  - {delta: [4], alpha: [0.9], phi: [0.47, 0.505, 0.53, 0.55], stress: [.inf], realizations: 2}   # estimate 0.581 (Yu-Standish 0.590)
  - {delta: [2], alpha: [0.1], phi: [0.525, 0.555, 0.575, 0.59, 0.615, 0.635], stress: [0], realizations: 2}   # Yu-Standish 0.665
  - {delta: [2], alpha: [0.1], phi: [0.47, 0.505, 0.53, 0.55], stress: [.inf], realizations: 2}   # estimate 0.582 (Yu-Standish 0.593)
  - {delta: [2], alpha: [0.4], phi: [0.545, 0.575, 0.595, 0.61, 0.635, 0.655], stress: [0], realizations: 2}   # Yu-Standish 0.684
  - {delta: [2], alpha: [0.4], phi: [0.48, 0.515, 0.54, 0.56], stress: [.inf], realizations: 2}   # estimate 0.592 (Yu-Standish 0.617)
  - {delta: [2], alpha: [0.75], phi: [0.52, 0.55, 0.57, 0.585, 0.61, 0.63], stress: [0], realizations: 2}   # Yu-Standish 0.661
  - {delta: [2], alpha: [0.75], phi: [0.47, 0.505, 0.53, 0.55], stress: [.inf], realizations: 2}   # estimate 0.582 (Yu-Standish 0.592)
  - {delta: [2], alpha: [0.9], phi: [0.51, 0.54, 0.56, 0.575, 0.6, 0.62], stress: [0], realizations: 2}   # Yu-Standish 0.651
  - {delta: [2], alpha: [0.9], phi: [0.47, 0.505, 0.53, 0.55], stress: [.inf], realizations: 2}   # estimate 0.578 (Yu-Standish 0.582)
  - {delta: [3], alpha: [0.1], phi: [0.545, 0.575, 0.595, 0.61, 0.635, 0.655], stress: [0], realizations: 2}   # Yu-Standish 0.684
  - {delta: [3], alpha: [0.1], phi: [0.48, 0.515, 0.54, 0.56], stress: [.inf], realizations: 2}   # estimate 0.589 (Yu-Standish 0.609)
  - {delta: [3], alpha: [0.4], phi: [0.58, 0.61, 0.63, 0.645, 0.67, 0.69], stress: [0], realizations: 2}   # Yu-Standish 0.718
  - {delta: [3], alpha: [0.4], phi: [0.495, 0.53, 0.555, 0.575], stress: [.inf], realizations: 2}   # estimate 0.607 (Yu-Standish 0.655)
  - {delta: [3], alpha: [0.75], phi: [0.535, 0.565, 0.585, 0.6, 0.625, 0.645], stress: [0], realizations: 2}   # Yu-Standish 0.674
  - {delta: [3], alpha: [0.75], phi: [0.475, 0.51, 0.535, 0.555], stress: [.inf], realizations: 2}   # estimate 0.587 (Yu-Standish 0.606)
  - {delta: [3], alpha: [0.9], phi: [0.515, 0.545, 0.565, 0.58, 0.605, 0.625], stress: [0], realizations: 2}   # Yu-Standish 0.656
  - {delta: [3], alpha: [0.9], phi: [0.47, 0.505, 0.53, 0.55], stress: [.inf], realizations: 2}   # estimate 0.580 (Yu-Standish 0.587)
# samples every 0.05 strain (80 in the average): the job files stay small enough to ship
run: {strain: 6.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25, output_interval: 0.05}
execution: {workers: 2, threads_per_worker: 1, order: realization}
