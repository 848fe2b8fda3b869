# Is Fig. 2's pure frictionless value (0.694 +- 0.010 at N = 1000, from
# monodisperse spheres that layer along the gradient as they shear: see
# docs/validation.md, "Do the runs reach a steady state") the engine's
# frictionless jamming point, or that of an ordered suspension?  The field's
# "monodisperse" simulations take the 50:50 mixture of radii a and 1.4 a
# (Mari et al. 2014 and the LF_DEM papers after it) because it cannot order;
# its frictionless jamming point is known to lie at about 0.64 to 0.66.  The
# same run settings as configs/fig2_jamming.yaml, frictionless limit, one
# realization, four phi from eta_r ~ 40 to ~ 350 if phi_J^0 is 0.65.  If the
# fit lands near 0.65 the engine is right and the monodisperse value is raised
# by its layering; if near 0.69, it is not the layering.
#
#     susp run configs/fig2_quasimono.yaml --output docs/data/fig2_quasimono
#     susp fit docs/data/fig2_quasimono/results.nc
name: fig2_quasimono
system: {n_particles: 1000, mu: 1.0}
grid:
  delta: [1.4]
  alpha: [0.5]
  phi: [0.55, 0.58, 0.60, 0.615]
  stress: [0]
  realizations: 1
run: {strain: 6.0, transient_strain: 2.0, seed: 1, checkpoint_interval: 0.25, output_interval: 0.05}
execution: {workers: 1, threads_per_worker: 1, order: grid}
