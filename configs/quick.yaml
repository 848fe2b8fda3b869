# A laptop-sized campaign (the README's main command): size ratio 2, four
# compositions from pure large (alpha = 0) to pure small (alpha = 1), three solids
# fractions, the two exact limits (stress 0 and .inf), one short run each: 24 jobs of N = 150,
# about 2 minutes on 2 cores.  Enough for `susp fit` to place phi_J^0 and
# phi_J^mu from two points per branch at every alpha, and for
# `susp predict ... --delta 2 --packing fitted` over the whole alpha range; too
# short and too small for numbers to quote (the figure campaigns are
# fig1_delta4.yaml and fig2_deltas.yaml).  delta = 2 rather than the paper's 4:
# at delta = 4 a mixture needs several hundred particles before the box is
# wider than twice the range of a large pair.
name: quick
system: {n_particles: 150, mu: 1.0}
grid:
  delta: [2]
  alpha: [0.0, 0.25, 0.5, 1.0]
  phi: [0.45, 0.50, 0.55]     # three, so that each branch keeps two flowing points even where 0.55 jams
  stress: [0, .inf]           # the two exact limits: frictionless (0) and fully frictional (.inf) branch
  realizations: 1
run: {strain: 0.8, transient_strain: 0.2, seed: 1}
