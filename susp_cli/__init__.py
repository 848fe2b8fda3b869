"""susp: rheology of dense bidisperse non-Brownian suspensions.

Units throughout (the critical-load units of LF_DEM): length a_S (small
radius), force F0 (critical load), viscosity eta0; stress unit
sigma0 = F0 / (6 pi a_S**2); rate unit F0 / (6 pi eta0 a_S**2).
"""

__version__ = "0.1.0"
