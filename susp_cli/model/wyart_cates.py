"""Wyart-Cates rheology extended to two particle sizes (the paper's model).

    eta_r(phi, stress) = (1 - phi/phi_m)^-2     for phi < phi_m, else jammed (inf)
    phi_m = f * phi_J^mu + (1 - f) * phi_J^0
    f(stress) = exp(-sigma0_eff/stress)         fraction of frictional contacts
    sigma0_eff/sigma0 = 1/(alpha + (1 - alpha) delta)^2

``stress`` is sigma/sigma0 with sigma0 = F0/(6 pi a_S^2): the onset stress of
friction for the small particles.  sigma0_eff is the paper's ad hoc
interpolation F0/(alpha a_S + (1-alpha) a_L)^2 of the onset between the small
and the large species, in the same unit.  ``stress = 0`` (f = 0, frictionless)
and ``stress = inf`` (f = 1, frictional) are exact limits.  Everything
broadcasts over numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from susp_cli.model.packing import PackingModel


def sigma0_eff(delta, alpha) -> np.ndarray:
    """Onset stress of friction for the mixture [sigma0]: ``1/(alpha + (1-alpha) delta)^2``."""
    delta = np.asarray(delta, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    # (1/x)^2, not 1/x^2: x^2 overflows beyond delta ~ 1e154, where the onset tends to 0 as it should
    with np.errstate(under="ignore"):
        return (1.0 / (alpha + (1.0 - alpha) * delta)) ** 2


def frictional_fraction(stress, sigma0) -> np.ndarray:
    """``f = exp(-sigma0/stress)`` [1]; exactly 0 at ``stress = 0`` and 1 at ``stress = inf``.

    ``stress`` and ``sigma0`` in the same unit (sigma0 = F0/(6 pi a_S^2)).
    """
    stress = np.asarray(stress, dtype=float)
    sigma0 = np.asarray(sigma0, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        # sigma0/0 = inf -> exp(-inf) = 0; sigma0/inf = 0 -> exp(0) = 1: both limits are exact,
        # also where the onset sigma0 itself is 0 or inf (0/0, inf/inf)
        f = np.exp(-sigma0 / stress)
    return np.where(stress == 0.0, 0.0, np.where(np.isinf(stress), 1.0, f))


def phi_m(phi_j0, phi_jmu, f) -> np.ndarray:
    """Stress-dependent jamming point ``f phi_J^mu + (1-f) phi_J^0`` [1]."""
    f = np.asarray(f, dtype=float)
    return f * np.asarray(phi_jmu, dtype=float) + (1.0 - f) * np.asarray(phi_j0, dtype=float)


def eta_r(phi, phim) -> np.ndarray:
    """Relative viscosity ``(1 - phi/phi_m)^-2`` [eta/eta0]; ``inf`` where ``phi >= phi_m`` (jammed).

    NaN in either argument gives NaN.
    """
    phi = np.asarray(phi, dtype=float)
    phim = np.asarray(phim, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (1.0 - phi / phim) ** -2
    return np.where(phi >= phim, np.inf, out)


class WCState(NamedTuple):
    """Everything the model says at one (delta, alpha, phi, stress), broadcast to a common shape."""

    phi_j0: np.ndarray      # frictionless jamming point [1]
    phi_jmu: np.ndarray     # frictional jamming point [1]
    sigma0_eff: np.ndarray  # onset stress of friction [sigma0]
    f: np.ndarray           # fraction of frictional contacts [1]
    phi_m: np.ndarray       # stress-dependent jamming point [1]
    eta_r: np.ndarray       # relative viscosity [1]; inf when jammed
    jammed: np.ndarray      # bool: phi >= phi_m


@dataclass(frozen=True)
class WyartCates:
    """The bidisperse Wyart-Cates model over two packing models (one per branch)."""

    frictionless: PackingModel  # gives phi_J^0(delta, alpha)
    frictional: PackingModel    # gives phi_J^mu(delta, alpha)

    def jamming_points(self, delta, alpha) -> tuple[np.ndarray, np.ndarray]:
        """``(phi_J^0, phi_J^mu)`` [1]."""
        return (np.asarray(self.frictionless.phi_j(delta, alpha), dtype=float),
                np.asarray(self.frictional.phi_j(delta, alpha), dtype=float))

    def evaluate(self, delta, alpha, phi, stress) -> WCState:
        """The model at every broadcast combination of the arguments.

        ``delta`` [1] >= 1, ``alpha`` [1] in [0, 1], ``phi`` [1], ``stress``
        [sigma0] in [0, inf].
        """
        delta, alpha, phi, stress = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                                          for x in (delta, alpha, phi, stress)))
        j0, jmu = self.jamming_points(delta, alpha)
        s0 = sigma0_eff(delta, alpha)
        f = frictional_fraction(stress, s0)
        pm = phi_m(j0, jmu, f)
        eta = eta_r(phi, pm)
        return WCState(j0, jmu, s0, f, pm, eta, phi >= pm)

    def describe(self) -> str:
        return f"phi_J^0: {self.frictionless.describe()}; phi_J^mu: {self.frictional.describe()}"
