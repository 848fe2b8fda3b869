"""The constitutive model: Wyart-Cates extended to two sizes, packing models,
addition scenarios and jamming-point fits (no simulator imports).

Units: ``stress`` = sigma/sigma0 with sigma0 = F0/(6 pi a_S^2); volume
fractions, ``delta = a_L/a_S`` and ``alpha`` (small fraction of the solids)
are dimensionless; eta_r = eta/eta0.
"""

from susp_cli.model.packing import (
    DeLarrard,
    FittedPacking,
    LinearMixturePacking,
    PackingModel,
    YuStandish,
    get_packing,
    linear_mixture_phi_j,
    linear_mixture_phi_j_n,
    make_packing,
    packing_names,
    register_packing,
)
from susp_cli.model.wyart_cates import WCState, WyartCates, eta_r, frictional_fraction, phi_m, sigma0_eff

__all__ = [
    "DeLarrard", "FittedPacking", "LinearMixturePacking", "PackingModel", "YuStandish", "get_packing",
    "linear_mixture_phi_j", "linear_mixture_phi_j_n", "make_packing", "packing_names", "register_packing",
    "WCState", "WyartCates", "eta_r", "frictional_fraction", "phi_m", "sigma0_eff",
]
