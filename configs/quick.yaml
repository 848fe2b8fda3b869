# A laptop-sized campaign (the README's main command): delta = 4, three
# compositions, two solids fractions, a low and a high stress, one short run
# each: 12 jobs of N = 150, a few minutes on 2 cores (`susp run configs/quick.yaml
# --dry-run` prints the estimate).  Enough for `susp fit` to place phi_J^0 and
# phi_J^mu from two points per branch; too short and too small for numbers to
# quote: the figure campaigns are fig1_delta4.yaml and fig2_deltas.yaml.
name: quick
system: {n_particles: 150, mu: 1.0}
grid:
  delta: [4]
  alpha: [0.0, 0.25, 0.5]
  phi: [0.50, 0.55]
  stress: [1, 100]            # sigma/sigma0: low (mostly frictionless) and high (frictional)
  realizations: 1
run: {strain: 1.0, transient_strain: 0.3, seed: 1}
