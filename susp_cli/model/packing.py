"""Packing models: the jamming point phi_J(delta, alpha) of a binary mixture.

One small interface, :class:`PackingModel`, with one method
``phi_j(delta, alpha) -> ndarray`` (numpy broadcasting over both arguments),
and a registry by name so that users can add a model without touching the
rest of ``susp``::

    from susp_cli.model.packing import LinearMixturePacking, register_packing

    @register_packing("my-model")
    class MyModel(LinearMixturePacking):
        def interaction(self, r):          # r = a_S/a_L = 1/delta
            return (1 - r) ** 3, (1 - r) ** 2   # (f, g)

``susp predict --packing my-model`` then finds it once the module defining it
is imported, or without any import if a package announces it under the entry
point group ``susp.packing_models`` (``name = "module:Class"``).

Notation (docs/model.md): ``delta = a_L/a_S >= 1``, ``r = 1/delta``, ``alpha`` =
volume fraction of the solids that is small particles, specific volumes
``V = 1/phi``.  All quantities are dimensionless volume fractions.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import ClassVar

import numpy as np

from susp_cli.errors import InputError

BRANCHES = ("0", "mu")  # frictionless (phi_J^0) and frictional (phi_J^mu) jamming

#: Jamming points [1] of monodisperse spheres, frictionless and frictional (mu = 1), as reported
#: by Mari et al. 2014 and Singh et al. 2018: the pure-species values of the packing models, the
#: defaults of `susp predict --phi-j0/--phi-jmu`, and what the jamming figures use for a branch
#: whose pure species a campaign did not fit.  The one place these numbers are written.
DEFAULT_PHI_J0 = 0.64
DEFAULT_PHI_JMU = 0.58


class PackingModel(ABC):
    """The jamming point of a binary mixture of spheres.

    Subclasses implement :meth:`phi_j`; :meth:`for_branch` builds the model of
    one Wyart-Cates branch (``"0"``: frictionless, ``"mu"``: frictional) from
    the pure-species jamming point of that branch.
    """

    name: ClassVar[str] = ""

    @abstractmethod
    def phi_j(self, delta, alpha) -> np.ndarray:
        """Jamming volume fraction [1] at size ratio ``delta`` [1] and small fraction ``alpha`` [1]."""

    @classmethod
    def for_branch(cls, branch: str, phi_pure: float, **options) -> "PackingModel":
        """The model of one branch, given the monodisperse jamming point ``phi_pure`` of that branch."""
        return cls(phi_pure, phi_pure, **options)

    def describe(self) -> str:
        """One line saying what the model is, for dataset attributes and tables."""
        return self.name


_REGISTRY: dict[str, type[PackingModel]] = {}
ENTRY_POINT_GROUP = "susp.packing_models"


def register_packing(name: str) -> Callable[[type[PackingModel]], type[PackingModel]]:
    """Class decorator: make a :class:`PackingModel` available as ``--packing NAME``."""

    def deco(cls: type[PackingModel]) -> type[PackingModel]:
        if not (isinstance(cls, type) and issubclass(cls, PackingModel)):
            raise TypeError(f"{cls!r} is not a PackingModel subclass")
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def _load_entry_points() -> None:
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in _REGISTRY:
            cls = ep.load()
            register_packing(ep.name)(cls)


def packing_names() -> list[str]:
    """Names of the available packing models (built-in, registered, and from entry points)."""
    _load_entry_points()
    return sorted(_REGISTRY)


def get_packing(name: str, option: str = "--packing") -> type[PackingModel]:
    """The packing-model class registered as ``name``; InputError naming the choices otherwise."""
    if name not in _REGISTRY:
        _load_entry_points()
    if name not in _REGISTRY:
        raise InputError(f"{option} = {name}: must be one of {', '.join(packing_names())}")
    return _REGISTRY[name]


def make_packing(name: str, branch: str, phi_pure: float, **options) -> PackingModel:
    """Build the packing model ``name`` for one branch (``"0"`` or ``"mu"``)."""
    if branch not in BRANCHES:
        raise ValueError(f"branch must be one of {BRANCHES}, not {branch!r}")
    return get_packing(name).for_branch(branch, phi_pure, **options)


# ---------------------------------------------------------------------------
# The linear-mixture model (Yu & Standish 1991; de Larrard's interaction functions)
# ---------------------------------------------------------------------------

def linear_mixture_phi_j(phi_l, phi_s, alpha, f, g) -> np.ndarray:
    """Jamming point of the binary linear-mixture packing model [1].

    ``phi_l``, ``phi_s``: pure-species jamming points of the large and small
    species; ``alpha``: small fraction of the solids; ``f``, ``g``: the
    interaction functions at ``r = 1/delta`` (``f = g = 1`` at ``r = 0``,
    ``f = g = 0`` at ``r = 1``).  With ``V = 1/phi`` and ``X_S = alpha``::

        V_large_dominant = V_L X_L + V_S (1 - f) X_S
        V_small_dominant = (V_L - (V_L - 1) g) X_L + V_S X_S
        phi_J = 1 / max(V_large_dominant, V_small_dominant)

    The design notes wrote the fines term of the large-dominant branch with V_L; that
    is the same for equal pure values (the only case its checks use), but only
    V_S makes ``alpha = 1`` give ``phi_S`` and ``delta = 1`` the linear mix
    ``V_L X_L + V_S X_S`` when the pure values differ (de Larrard's form;
    docs/model.md, "Where the code differs from the design notes").
    """
    v_l = 1.0 / np.asarray(phi_l, dtype=float)
    v_s = 1.0 / np.asarray(phi_s, dtype=float)
    x_s = np.asarray(alpha, dtype=float)
    x_l = 1.0 - x_s
    v_large = v_l * x_l + v_s * (1.0 - f) * x_s
    v_small = (v_l - (v_l - 1.0) * g) * x_l + v_s * x_s
    return 1.0 / np.maximum(v_large, v_small)


def linear_mixture_phi_j_n(phi_pure, radius, x, interaction) -> float:
    """Jamming point [1] of the n-component linear-mixture model (Yu & Standish 1991; de Larrard).

    ``phi_pure``: the monodisperse jamming point of each class (scalar or
    one per class) [1]; ``radius``: class sizes (any one length unit);
    ``x``: volume fractions of the solids [1] (sum 1); ``interaction(r)``
    gives ``(f, g)`` at the size ratio ``r = a_small/a_large`` of each pair.
    With ``V_j = 1/phi_j`` the specific volume when class ``i`` dominates is::

        V_i^T = sum_{j larger}  [V_j - (V_j - 1) g(a_i/a_j)] X_j
              + V_i X_i
              + sum_{j smaller} V_j [1 - f(a_j/a_i)] X_j

    and ``phi_J = 1/max_i V_i^T`` over the classes with ``X_i > 0``.  Two classes give
    :func:`linear_mixture_phi_j` (the large- and small-dominant branches);
    classes of equal size interact with ``f = g = 0``, so splitting a class
    changes nothing.  In de Larrard's notation ``a_ij = 1 - f``, ``b_ij = 1 - g``.
    """
    a = np.asarray(radius, dtype=float).ravel()
    xs = np.asarray(x, dtype=float).ravel()
    v = 1.0 / np.broadcast_to(np.asarray(phi_pure, dtype=float), a.shape)
    lo, hi = np.minimum.outer(a, a), np.maximum.outer(a, a)
    f, g = interaction(lo / hi)  # [i, j]: the pair of dominant class i and class j
    f, g = np.asarray(f, dtype=float), np.asarray(g, dtype=float)
    larger = a[None, :] > a[:, None]
    smaller = a[None, :] < a[:, None]
    vj = np.broadcast_to(v[None, :], f.shape)
    term = np.where(larger, vj - (vj - 1.0) * g, np.where(smaller, vj * (1.0 - f), vj))
    # only a class that is present can dominate (an empty one would add a spurious branch)
    return float(1.0 / np.max((term @ xs)[xs > 0]))


def _check_pure(name: str, value: float) -> float:
    v = float(value)
    if not (0.0 < v < 1.0):
        raise InputError(f"{name} = {value}: must be in (0, 1)")
    return v


class LinearMixturePacking(PackingModel):
    """Binary linear-mixture model with interaction functions ``f(r)``, ``g(r)``.

    ``phi_l``, ``phi_s``: monodisperse jamming points [1] of the large and the
    small species (equal for size-invariant spheres in the same state).
    """

    def __init__(self, phi_l: float = DEFAULT_PHI_J0, phi_s: float | None = None):
        self.phi_l = _check_pure("phi_L", phi_l)
        self.phi_s = self.phi_l if phi_s is None else _check_pure("phi_S", phi_s)

    @abstractmethod
    def interaction(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(f, g)`` at size ratio ``r = a_S/a_L`` in [0, 1]."""

    def phi_j(self, delta, alpha) -> np.ndarray:
        delta = np.asarray(delta, dtype=float)
        r = 1.0 / delta
        f, g = self.interaction(r)
        return linear_mixture_phi_j(self.phi_l, self.phi_s, alpha, f, g)

    def phi_j_classes(self, radius, x) -> float:
        """Jamming point [1] of ``n`` size classes (radii ``radius``, any unit; volume fractions ``x`` [1]).

        Every class has the monodisperse jamming point of this model
        (phi_L = phi_S: size-invariant spheres); see :func:`linear_mixture_phi_j_n`.
        """
        if self.phi_l != self.phi_s:
            raise ValueError("n classes need one monodisperse jamming point (phi_L = phi_S)")
        return linear_mixture_phi_j_n(self.phi_l, radius, x, self.interaction)

    def describe(self) -> str:
        return f"{self.name} (phi_L = {self.phi_l:g}, phi_S = {self.phi_s:g})"


# Yu-Standish constants (docs/model.md, "Packing models"): f = (1-r)^a + b r (1-r)^c, g = (1-r)^d + e r (1-r)^h.
YS_CONSTANTS: dict[str, tuple[float, float, float, float, float, float]] = {
    "1991": (3.33, 2.81, 2.77, 1.97, 0.36, 3.67),
    "1996": (3.3, 2.8, 2.7, 2.0, 0.4, 3.7),
}
YS_DEFAULT = "1991"


@register_packing("yu-standish")
class YuStandish(LinearMixturePacking):
    """Yu & Standish (1991) linear-mixture model; ``constants`` "1991" (default) or "1996"."""

    def __init__(self, phi_l: float = DEFAULT_PHI_J0, phi_s: float | None = None, constants: str = YS_DEFAULT):
        super().__init__(phi_l, phi_s)
        if str(constants) not in YS_CONSTANTS:
            raise InputError(f"--ys-constants = {constants}: must be one of {', '.join(YS_CONSTANTS)}")
        self.constants = str(constants)

    def interaction(self, r):
        a, b, c, d, e, h = YS_CONSTANTS[self.constants]
        q = 1.0 - np.asarray(r, dtype=float)
        return q**a + b * r * q**c, q**d + e * r * q**h

    def describe(self) -> str:
        return (f"yu-standish (constants {self.constants}, phi_L = {self.phi_l:g}, "
                f"phi_S = {self.phi_s:g})")


@register_packing("de-larrard")
class DeLarrard(LinearMixturePacking):
    """de Larrard's interaction functions in the same linear model.

    Loosening ``a = sqrt(1 - (1-r)^1.02)``, wall effect ``b = 1 - (1-r)^1.5``;
    ``f = 1 - a``, ``g = 1 - b``.
    """

    def interaction(self, r):
        q = 1.0 - np.asarray(r, dtype=float)
        return 1.0 - np.sqrt(1.0 - q**1.02), q**1.5


# ---------------------------------------------------------------------------
# Jamming points fitted to simulations (the output of `susp fit`)
# ---------------------------------------------------------------------------

@register_packing("fitted")
class FittedPacking(PackingModel):
    """Monotone-cubic (PCHIP) interpolation in alpha of fitted jamming points.

    Built from a jamming dataset (``schema.empty_jamming``: ``phi_j0`` and
    ``phi_jmu`` over ``(delta, alpha)``).  Only the deltas in the file are
    available (no interpolation in delta); alpha must lie within the range of
    the finite fitted values at that delta.  NaN entries (failed fits) are
    skipped, but not a failed fit's upper bound (``<variable>_bound``: the
    smallest phi that jammed there): where the curve through its neighbours
    passes above it, the interval between those neighbours is refused, as
    the simulations there contradict it.  A delta with one fitted alpha
    answers at that alpha only.

    At the exact limits (stress 0 and inf) the two ends alpha = 0 and
    alpha = 1 are the same monodisperse packing scaled by delta, and a jamming
    point does not depend on the particle size: where one end is fitted and
    the other is not, the other takes its value (listed in ``mirrored``).  At a
    finite stress ``branch_stress`` [sigma0] that is an approximation, which
    :meth:`describe` states: alpha = 0 there is all-large spheres at delta^2
    times that stress in their own units, so more frictional (close at a
    high stress, where both ends are nearly fully frictional; poor at a low
    one).
    """

    def __init__(self, knots: dict[float, tuple[np.ndarray, np.ndarray]], source: str = "jamming file",
                 variable: str = "phi_j", branch_stress: float | None = None,
                 bounds: dict[float, np.ndarray] | None = None):
        """``knots``: per delta, (alpha, phi_J) [1], NaN where a fit failed; ``bounds``: per
        delta, the upper bound on phi_J [1] at the same alphas (inf or NaN: none), as ``susp fit``
        writes them."""
        from scipy.interpolate import PchipInterpolator

        self.source = source
        self.variable = variable
        self.knots = {}
        self._interp = {}
        self.mirrored: dict[float, str] = {}
        self.branch_stress = branch_stress
        # per delta: (left knot, right knot, failed alpha, its bound, the curve there) where the
        # curve through the knots passes above a failed fit's jammed bound
        self.contradicted: dict[float, list[tuple[float, float, float, float, float]]] = {}
        for delta, (alpha, phi) in knots.items():
            alpha = np.asarray(alpha, dtype=float)
            phi = np.asarray(phi, dtype=float)
            bound = np.full_like(phi, np.nan) if bounds is None else np.asarray(bounds[delta], dtype=float)
            # failed fits with a jammed bound: (alpha, bound)
            failed = [(float(w), float(b)) for w, p, b in zip(alpha, phi, bound)
                      if np.isfinite(w) and not np.isfinite(p) and np.isfinite(b)]
            ok = np.isfinite(alpha) & np.isfinite(phi)
            alpha, phi = alpha[ok], phi[ok]
            has0, has1 = bool(np.any(alpha == 0.0)), bool(np.any(alpha == 1.0))
            if has1 and not has0:
                alpha, phi = np.r_[alpha, 0.0], np.r_[phi, phi[alpha == 1.0][0]]
                self.mirrored[float(delta)] = "alpha 0 from alpha 1"
            elif has0 and not has1:
                alpha, phi = np.r_[alpha, 1.0], np.r_[phi, phi[alpha == 0.0][0]]
                self.mirrored[float(delta)] = "alpha 1 from alpha 0"
            order = np.argsort(alpha)
            alpha, phi = alpha[order], phi[order]
            self.knots[float(delta)] = (alpha, phi)
            if len(alpha) >= 2:
                self._interp[float(delta)] = PchipInterpolator(alpha, phi, extrapolate=False)
                curve = self._interp[float(delta)]
                self.contradicted[float(delta)] = [
                    (float(alpha[k - 1]), float(alpha[k]), w, b, float(curve(w)))
                    for w, b in failed if alpha[0] < w < alpha[-1] and float(curve(w)) > b + 1e-9
                    for k in [int(np.searchsorted(alpha, w))]]

    @classmethod
    def from_dataset(cls, ds, variable: str, source: str = "jamming file") -> "FittedPacking":
        """Read ``variable`` (``phi_j0`` or ``phi_jmu``) of a jamming dataset."""
        for need in ("delta", "alpha"):
            if need not in ds.dims:
                raise InputError(f"{source}: lacks dimension {need} (needs a jamming dataset "
                                 f"from `susp fit` with phi_j0, phi_jmu over (delta, alpha))")
        if variable not in ds.data_vars:
            raise InputError(f"{source}: lacks variable {variable} (needs a jamming dataset "
                             f"from `susp fit` with phi_j0, phi_jmu over (delta, alpha))")
        da = ds[variable].transpose("delta", "alpha")
        alpha = np.asarray(ds["alpha"].values, dtype=float)
        knots = {float(d): (alpha, np.asarray(da.sel(delta=d).values, dtype=float))
                 for d in ds["delta"].values}
        bounds = None
        if variable + "_bound" in ds.data_vars:  # `susp fit`: the smallest jammed phi per composition
            db = ds[variable + "_bound"].transpose("delta", "alpha")
            bounds = {float(d): np.asarray(db.sel(delta=d).values, dtype=float) for d in ds["delta"].values}
        stress = ds.attrs.get("low_stress" if variable == "phi_j0" else "high_stress")  # as `susp fit` records it
        return cls(knots, source=source, variable=variable,
                   branch_stress=None if stress is None else float(stress), bounds=bounds)

    @classmethod
    def for_branch(cls, branch: str, phi_pure: float, jamming=None, source: str | None = None,
                   **options) -> "FittedPacking":
        """``jamming``: path of a jamming.nc or an opened dataset; ``phi_pure`` is not used."""
        if options:
            raise TypeError(f"unexpected options {sorted(options)} for the fitted packing model")
        if jamming is None:
            raise InputError("--jamming: required with --packing fitted (a jamming.nc written by `susp fit`)")
        variable = "phi_j0" if branch == "0" else "phi_jmu"
        if isinstance(jamming, str) or hasattr(jamming, "__fspath__"):
            from susp_cli.model.io import open_jamming

            return cls.from_dataset(open_jamming(jamming), variable, source=source or str(jamming))
        return cls.from_dataset(jamming, variable, source=source or "jamming dataset")

    def _delta_key(self, delta: float) -> float:
        for d in self.knots:
            if math.isclose(d, delta, rel_tol=1e-9, abs_tol=1e-12):
                return d
        have = ", ".join(f"{d:g}" for d in sorted(self.knots))
        raise InputError(f"--delta = {delta:g}: not in {self.source} (--packing fitted needs one of: {have})")

    def alpha_range(self, delta: float) -> tuple[float, float]:
        """The alpha interval [1] covered by finite fitted values at ``delta``."""
        alpha, _ = self.knots[self._delta_key(delta)]
        if len(alpha) < 2:
            return (math.nan, math.nan)
        return float(alpha[0]), float(alpha[-1])

    def phi_j(self, delta, alpha) -> np.ndarray:
        delta_b, alpha_b = np.broadcast_arrays(np.asarray(delta, dtype=float), np.asarray(alpha, dtype=float))
        out = np.empty(delta_b.shape)
        for d in np.unique(delta_b):
            key = self._delta_key(float(d))
            a_knots, p_knots = self.knots[key]
            sel = delta_b == d
            a = alpha_b[sel]
            tol = 1e-9
            if key not in self._interp:
                if len(a_knots) == 1 and np.all(np.abs(a - a_knots[0]) <= tol):
                    out[sel] = p_knots[0]  # asked at the one fitted composition itself
                    continue
                only = f"only alpha {a_knots[0]:g} is fitted" if len(a_knots) else "no alpha is fitted"
                raise InputError(f"{self.source}: {self.variable} at delta = {key:g}: {only}; cannot "
                                 f"interpolate in alpha (--packing fitted)")
            lo, hi = a_knots[0], a_knots[-1]
            bad = (a < lo - tol) | (a > hi + tol) | ~np.isfinite(a)
            if bad.any():
                raise InputError(f"alpha = {a[bad][0]:g}: outside the fitted range [{lo:g}, {hi:g}] of "
                                 f"{self.variable} at delta = {key:g} in {self.source} (--packing fitted)")
            for left, right, w, bound, value in self.contradicted.get(key, []):
                inside = (a > left + tol) & (a < right - tol)
                if inside.any():
                    raise InputError(
                        f"alpha = {a[inside][0]:g}: {self.variable} at delta = {key:g} is not known between the "
                        f"fitted alphas {left:g} and {right:g} in {self.source}: the fit at alpha {w:g} failed "
                        f"with phi {bound:g} already jammed, and the curve through its neighbours gives "
                        f"{value:.4f} there (--packing fitted; rerun alpha {w:g} at lower phi and fit again)")
            out[sel] = self._interp[key](np.clip(a, lo, hi))
        return out

    def describe(self) -> str:
        from susp_cli.sim.params import limit_of

        s = self.branch_stress
        if s is None or limit_of(s) is not None:
            why = "same monodisperse packing"
        else:  # a finite stress is delta^2 times larger in the large spheres' own units
            why = (f"same monodisperse packing at the exact limits; an approximation at this branch's stress "
                   f"{s:g}, which the large spheres feel as delta^2 x {s:g}")
        mirror = "".join(f"; delta {d:g}: {m} ({why})" for d, m in sorted(self.mirrored.items()))
        return f"fitted ({self.variable} from {self.source}, PCHIP in alpha{mirror})"
