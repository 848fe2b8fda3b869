"""Physical units for results that susp computes dimensionless.

susp computes in the critical-load units of LF_DEM: ``stress`` = sigma/sigma0 with
sigma0 = F0/(6 pi a_S^2), ``eta_r`` = eta/eta0, shear rate in sigma0/eta0.  Given the
stress unit sigma0 [Pa] of the particles at hand (their critical load F0 over
6 pi a_S^2) and the solvent viscosity eta0 [Pa s], the same results in SI units are::

    sigma [Pa] = stress * sigma0,   eta [Pa s] = eta_r * eta0,   shear rate [s-1] = sigma / eta

``susp predict`` and ``susp plot`` take them as ``--sigma0-pa`` and ``--eta0-pa-s``.
The dimensionless values stay the default and stay in every output; the physical ones
are added (dataset variables with UDUNITS units, table columns, figure axes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from susp_cli.errors import check_range

SIGMA0_OPTION = "--sigma0-pa"
ETA0_OPTION = "--eta0-pa-s"
SIGMA0_HELP = ("stress unit sigma0 = F0/(6 pi a_S^2) of the particles at hand, in Pa, > 0: stresses are also "
               "reported, drawn and stored in Pa (default: dimensionless only)")
ETA0_HELP = ("solvent viscosity eta0 in Pa s, > 0: viscosities eta = eta_r eta0 are also reported, drawn and "
             "stored in Pa s, and with --sigma0-pa the shear rate sigma/eta in 1/s (default: dimensionless only)")

# dimensionless variable -> (its twin in SI units, units [UDUNITS], long_name); CF has no
# standard_name for a suspension's imposed stress, viscosity or shear rate, so none is set
STRESS_VARS = {
    "stress": ("stress_pa", "imposed shear stress sigma = stress sigma0"),
    "sigma0_eff": ("sigma0_eff_pa", "onset stress of friction of the mixture, sigma0_eff sigma0"),
}
VISCOSITY_VARS = {
    "eta_r": ("eta_pa_s", "suspension viscosity eta = eta_r eta0; inf when jammed"),
}
SHEAR_RATE_VAR = ("shear_rate_per_s", "shear rate sigma/eta; 0 when jammed")
PA, PA_S, PER_S = "Pa", "Pa s", "s-1"


@dataclass(frozen=True)
class PhysicalUnits:
    """The stress unit ``sigma0_pa`` [Pa] and the solvent viscosity ``eta0_pa_s`` [Pa s]; either may be None."""

    sigma0_pa: float | None = None
    eta0_pa_s: float | None = None

    @classmethod
    def from_options(cls, sigma0_pa: float | None, eta0_pa_s: float | None) -> PhysicalUnits:
        """From ``--sigma0-pa`` and ``--eta0-pa-s``: InputError unless each given one is positive and finite."""
        for option, value in ((SIGMA0_OPTION, sigma0_pa), (ETA0_OPTION, eta0_pa_s)):
            if value is not None:
                check_range(option, value, 0.0, math.inf, lo_open=True, hi_open=True)
        return cls(None if sigma0_pa is None else float(sigma0_pa), None if eta0_pa_s is None else float(eta0_pa_s))

    @property
    def stress_scale(self) -> float:
        """Pa per unit of ``stress`` (1 when sigma0 is not given: the axis stays dimensionless)."""
        return 1.0 if self.sigma0_pa is None else self.sigma0_pa

    @property
    def viscosity_scale(self) -> float:
        """Pa s per unit of ``eta_r`` (1 when eta0 is not given)."""
        return 1.0 if self.eta0_pa_s is None else self.eta0_pa_s

    def stress_pa(self, stress):
        """sigma [Pa] from ``stress`` [sigma0]."""
        return np.asarray(stress, dtype=float) * self.sigma0_pa

    def eta_pa_s(self, eta_r):
        """eta [Pa s] from ``eta_r`` [1]."""
        return np.asarray(eta_r, dtype=float) * self.eta0_pa_s

    def shear_rate_per_s(self, stress, eta_r):
        """Shear rate sigma/eta [s-1] from ``stress`` [sigma0] and ``eta_r`` [1]; 0 where jammed (eta_r = inf)."""
        eta = self.eta_pa_s(eta_r)
        with np.errstate(invalid="ignore", divide="ignore"):
            rate = self.stress_pa(stress) / eta
        return np.where(np.isposinf(eta), 0.0, rate)

    # --- words for tables and figures ---------------------------------------------------------

    def stress_text(self, stress: float) -> str:
        """`` (250 Pa)`` after a dimensionless stress, or nothing without sigma0."""
        if self.sigma0_pa is None:
            return ""
        return " (inf Pa)" if math.isinf(stress) else f" ({stress * self.sigma0_pa:.4g} Pa)"

    def stress_label(self, dimensionless: str) -> str:
        """Axis label of a stress axis: in Pa with sigma0, else ``dimensionless``."""
        if self.sigma0_pa is None:
            return dimensionless
        return rf"shear stress $\sigma$ [Pa]  ($\sigma_0 = {self.sigma0_pa:.4g}$ Pa)"

    def viscosity_label(self, dimensionless: str) -> str:
        """Axis label of a viscosity axis: in Pa s with eta0, else ``dimensionless``."""
        if self.eta0_pa_s is None:
            return dimensionless
        return rf"viscosity $\eta$ [Pa s]  ($\eta_0 = {self.eta0_pa_s:.4g}$ Pa s)"


NONE = PhysicalUnits()


def add_physical_variables(ds, units: PhysicalUnits):
    """``ds`` with the SI twins of its stresses (``*_pa``), viscosity (``eta_pa_s``) and, with
    both units, the shear rate (``shear_rate_per_s``); the inputs recorded as the attributes
    ``sigma0_pa`` and ``eta0_pa_s``.  The dimensionless variables are left as they are."""
    out = ds.copy()
    if units.sigma0_pa is not None:
        for name, (twin, long_name) in STRESS_VARS.items():
            if name in ds.variables:
                out[twin] = (ds[name].dims, units.stress_pa(ds[name].values), {"units": PA, "long_name": long_name})
        out.attrs["sigma0_pa"] = units.sigma0_pa
    if units.eta0_pa_s is not None:
        for name, (twin, long_name) in VISCOSITY_VARS.items():
            if name in ds.variables:
                out[twin] = (ds[name].dims, units.eta_pa_s(ds[name].values), {"units": PA_S, "long_name": long_name})
        out.attrs["eta0_pa_s"] = units.eta0_pa_s
    if units.sigma0_pa is not None and units.eta0_pa_s is not None and "eta_r" in ds and "stress" in ds.variables:
        import xarray as xr

        eta = ds["eta_r"]
        stress = xr.broadcast(ds["stress"], eta)[0].transpose(*eta.dims)
        name, long_name = SHEAR_RATE_VAR
        out[name] = (eta.dims, units.shear_rate_per_s(stress.values, eta.values), {"units": PER_S, "long_name": long_name})
    return out
