"""A particle size distribution (PSD): size classes with volume fractions.

A :class:`PSD` holds ``n`` size classes (2 <= n <= 200), each a particle
radius ``radius`` [``length_unit``, as given: um, nm, mm, ...] and the volume
fraction of the solids ``x`` [1] in that class (sum 1).  It comes from

* a CSV file (:func:`read_psd_csv`): a size column ``diameter_UNIT`` or
  ``radius_UNIT`` (or the unit by ``--size-unit``) and one of
  ``volume_fraction`` (per class, sum 1), ``volume_percent`` (per class, sum
  100), ``cumulative_percent`` (percent of the volume passing, i.e. finer
  than, each size; ascending to 100) or ``cumulative_retained_percent``
  (coarser than each size; descending to 0).  Lines starting with ``#`` are
  comments.  Instrument spellings are read too: ``Size (µm)`` (a diameter),
  ``Volume (%)``, ``Undersize (%)`` / ``Passing (%)``, ``Oversize (%)``, a sieve
  analysis's ``Sieve size (mm)`` / ``Aperture (mm)`` (read as a diameter); fields
  separated by commas, or by ``;`` or tabs with a decimal comma or point;
  UTF-8, UTF-16 with its byte-order mark, or Windows-1252;
* a log-normal (:func:`lognormal_psd`) or a truncated normal
  (:func:`normal_psd`) volume distribution of the diameter, discretised.

Moments (all with radii in ``length_unit``):

* number based ``M_k = sum_i n_i a_i^k`` with number fractions
  ``n_i = (x_i/a_i^3)/sum_j (x_j/a_j^3)`` (so ``M_0 = 1``) [length_unit^k];
* volume based ``sum_i x_i a_i^k`` [length_unit^k]; ``k = 1`` is the
  volume-weighted mean radius (half the D[4,3] of laser diffraction).

The equivalent bidisperse mixture (:meth:`PSD.equivalent_bidisperse`) is the
two-size mixture whose *number-based* moments M_0, M_1, M_2, M_3 equal the
PSD's (Pednekar, Chun & Morris, J. Rheol. 62, 513 (2018): a bidisperse
suspension matching the PSD up to the third moment has closely the same
viscosity).  Three conditions (M_1..M_3; M_0 = 1 is the normalisation) fix
the three unknowns a_S, a_L and the number fraction n_S: they are the nodes
and weights of the two-point Gauss quadrature of the number distribution,
which exists and has a_min <= a_S < a_L <= a_max for any PSD with two or more
classes, and returns an exactly bidisperse PSD unchanged.  Matching M_3
keeps the mean particle volume, hence the number density at given phi.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from susp_cli.errors import InputError

MAX_CLASSES = 200
# the radii [m] a PSD may hold: far wider than any suspension's (nanoparticles to boulders); outside,
# a size is a typo, and its powers (the moments take a^3 and a^4) leave floating point
RADIUS_RANGE_M = (1e-12, 10.0)
SUM_TOL = 1e-6  # |sum of the volume fractions - 1| allowed

# metres per unit, for converting one PSD into another's unit (--add)
LENGTH_UNITS = {"nm": 1e-9, "um": 1e-6, "mm": 1e-3, "cm": 1e-2, "m": 1.0}
_UNIT_SPELLINGS = {"µm": "um", "μm": "um", "micron": "um", "microns": "um", "micrometre": "um",
                   "micrometer": "um"}
FRACTION_COLUMNS = ("volume_fraction", "volume_percent", "cumulative_percent", "cumulative_retained_percent")
# How instrument exports (laser diffraction, sieving) head the fraction column, after _header_key
# (lower case, '%' read as 'percent', brackets and separators as '_').  Only unambiguous
# spellings: a per-class density (q3, "volume density") is per unit of log size, not per class.
_FRACTION_ALIASES = {
    **{name: name for name in FRACTION_COLUMNS},
    "volume_percent": "volume_percent", "vol_percent": "volume_percent", "volume_in_percent": "volume_percent",
    "cumulative_passing_percent": "cumulative_percent", "passing_percent": "cumulative_percent",
    "undersize_percent": "cumulative_percent", "cumulative_undersize_percent": "cumulative_percent",
    "volume_under_percent": "cumulative_percent",
    "oversize_percent": "cumulative_retained_percent", "cumulative_oversize_percent": "cumulative_retained_percent",
    "volume_over_percent": "cumulative_retained_percent",
}
# matched by their words in any order ("Cumulative % passing", "Percent passing"); no two aliases
# of different kinds share their words
_FRACTION_WORDS = {frozenset(key.split("_")): kind for key, kind in _FRACTION_ALIASES.items()}
# ISO 9276-1's capital Q3 is the cumulative volume distribution (undersize); lower-case q3 is
# its density per unit log size, which is not a per-class fraction and stays refused.
_Q3_PERCENT = re.compile(r"^\s*Q3\s*[\(\[]?\s*%\s*[\)\]]?\s*$")
# "size" in a particle-sizing export is the equivalent-sphere diameter; a sieve analysis (aggregates,
# sand) heads its sizes by the sieve's aperture, read as the diameter of the grains that just pass it
_SIZE_HEADER = re.compile(r"^\s*(diameter|radius|size|particle\s+size|particle\s+diameter|size\s+classes"
                          r"|sieve|sieve\s+size|sieve\s+opening|aperture|aperture\s+size)"
                          r"\s*(?:[_\s]\s*|\(\s*|\[\s*)?([^\s\)\]]*)\s*[\)\]]?\s*$", re.IGNORECASE)


def _header_key(name: str) -> str:
    """A column header in a canonical spelling: ``'Undersize (%)'`` -> ``'undersize_percent'``."""
    key = name.strip().lower().replace("%", " percent ")
    return re.sub(r"[\s_\-()\[\]/]+", "_", key).strip("_")


def _fraction_kind(name: str) -> str | None:
    """Which of FRACTION_COLUMNS an export's fraction header is, or None if it is none of them."""
    if _Q3_PERCENT.match(name):
        return "cumulative_percent"
    return _FRACTION_WORDS.get(frozenset(_header_key(name).split("_")))


def normalise_unit(unit: str, where: str) -> str:
    """The canonical spelling of a length unit (``um`` for um, µm, micron); InputError naming ``where``."""
    u = unit.strip()
    u = _UNIT_SPELLINGS.get(u, u).lower()
    u = _UNIT_SPELLINGS.get(u, u)
    if u not in LENGTH_UNITS:
        raise InputError(f"{where} = {unit}: unknown length unit; must be one of {', '.join(LENGTH_UNITS)}")
    return u


@dataclass(frozen=True)
class Bidisperse:
    """The bidisperse mixture with the PSD's number moments M_0..M_3.

    ``a_s``, ``a_l``: radii [length_unit]; ``n_s``: number fraction of small
    particles [1]; ``delta = a_l/a_s`` [1]; ``alpha``: volume fraction of the
    solids that is small [1].
    """

    a_s: float
    a_l: float
    n_s: float
    length_unit: str
    n_l: float  # 1 - n_s, computed on its own: n_s can be 1 - 1e-12 when the fines are many

    @classmethod
    def from_radii(cls, a_s: float, a_l: float, alpha: float, length_unit: str = "um") -> "Bidisperse":
        """The mixture of radii ``a_s < a_l`` [length_unit] with small volume fraction ``alpha`` [1]."""
        q_s, q_l = alpha, (1.0 - alpha) * (a_s / a_l) ** 3
        return cls(a_s, a_l, q_s / (q_s + q_l), length_unit, q_l / (q_s + q_l))

    @property
    def delta(self) -> float:
        return self.a_l / self.a_s

    @property
    def alpha(self) -> float:
        vs, vl = self.n_s * self.a_s**3, self.n_l * self.a_l**3
        return vs / (vs + vl)

    def number_moment(self, k: int) -> float:
        """``n_s a_s^k + (1 - n_s) a_l^k`` [length_unit^k]."""
        return self.n_s * self.a_s**k + self.n_l * self.a_l**k


@dataclass(frozen=True)
class PSD:
    """Size classes: ``radius`` [length_unit] ascending, volume fraction ``x`` [1] (sum 1), all > 0."""

    radius: np.ndarray
    x: np.ndarray
    length_unit: str = "um"
    source: str = "PSD"
    notes: tuple[str, ...] = field(default=())

    @classmethod
    def from_classes(cls, radius, x, length_unit: str = "um", source: str = "PSD",
                     notes: tuple[str, ...] = (), where: str | None = None) -> "PSD":
        """Validate, drop empty classes, sort by size and merge equal sizes.

        Raises InputError (naming ``source``) for sizes <= 0 or not finite,
        negative fractions, fractions not summing to 1 within 1e-6, fewer than
        two non-empty classes or more than 200 classes.  ``where``: how the
        messages name the input (default ``source``).
        """
        where = source if where is None else where
        r = np.asarray(radius, dtype=float).ravel()
        w = np.asarray(x, dtype=float).ravel()
        if r.shape != w.shape:
            raise ValueError("radius and x differ in length")
        if r.size > MAX_CLASSES:
            raise InputError(f"{where}: {r.size} size classes; at most {MAX_CLASSES} allowed")
        if not np.all(np.isfinite(r)) or np.any(r <= 0):
            bad = r[~(np.isfinite(r) & (r > 0))][0]
            raise InputError(f"{where}: size {bad:g} {length_unit}: sizes must be positive and finite")
        if length_unit in LENGTH_UNITS:
            lo, hi = (v / LENGTH_UNITS[length_unit] for v in RADIUS_RANGE_M)
            out = r[(r < lo) | (r > hi)]
            if out.size:
                raise InputError(f"{where}: radius {out[0]:g} {length_unit} is outside [{lo:g}, {hi:g}] "
                                 f"{length_unit} (1 pm to 10 m): no suspension has such particles")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            bad = w[~(np.isfinite(w) & (w >= 0))][0]
            raise InputError(f"{where}: volume fraction {bad:g}: fractions must be >= 0 and finite")
        total = float(w.sum())
        if abs(total - 1.0) > SUM_TOL:
            raise InputError(f"{where}: volume fractions sum to {total:.9g}; must sum to 1 within {SUM_TOL:g}")
        keep = w > 0
        r, w = r[keep], w[keep]
        # equal sizes are one class (the packing and the moments are the same either way)
        r_u, inv = np.unique(r, return_inverse=True)
        w_u = np.bincount(inv, weights=w)
        if r_u.size < 2:
            raise InputError(f"{where}: a single size class (radius {r_u[0]:g} {length_unit}); a PSD needs at "
                             f"least 2 classes with volume (monodisperse: use `susp predict flow-curve`)")
        return cls(r_u, w_u / w_u.sum(), length_unit, source, tuple(notes))

    # --- moments -------------------------------------------------------------------------------
    @property
    def n_classes(self) -> int:
        return int(self.radius.size)

    @property
    def number_fraction(self) -> np.ndarray:
        """Number fraction of particles in each class [1]: ``(x_i/a_i^3)/sum``."""
        # scaled by the largest radius so that tiny units do not underflow
        q = self.x / (self.radius / self.radius[-1]) ** 3
        return q / q.sum()

    def number_moment(self, k: int) -> float:
        """``M_k = sum_i n_i a_i^k`` [length_unit^k] (``M_0 = 1``)."""
        return float(np.sum(self.number_fraction * self.radius**k))

    def volume_moment(self, k: int) -> float:
        """``sum_i x_i a_i^k`` [length_unit^k]."""
        return float(np.sum(self.x * self.radius**k))

    @property
    def volume_mean_radius(self) -> float:
        """Volume-weighted mean radius ``sum_i x_i a_i`` [length_unit] (D[4,3]/2)."""
        return self.volume_moment(1)

    def percentile_diameter(self, q: float) -> float:
        """Volume-based percentile diameter D_q [length_unit]: ``q`` [1] of the solids volume is finer.

        D_0.5 is the D50 (Dv50) of laser diffraction.  Each class's volume is
        spread evenly in ln(d) about its size, so the cumulative fraction at
        class k is the classes below plus half of class k, interpolated
        linearly in ln(d) between class sizes (and held at the end classes
        beyond them).
        """
        if not 0.0 < q < 1.0:
            raise ValueError("q must be in (0, 1)")
        below = np.cumsum(self.x) - 0.5 * self.x
        return float(2.0 * np.exp(np.interp(q, below, np.log(self.radius))))

    @property
    def sauter_diameter(self) -> float:
        """Sauter mean diameter D[3,2] = 2 M_3/M_2 = 2/sum_i (x_i/a_i) [length_unit]."""
        return float(2.0 / np.sum(self.x / self.radius))

    @property
    def de_brouckere_diameter(self) -> float:
        """Volume-weighted mean diameter D[4,3] = 2 sum_i x_i a_i [length_unit]."""
        return 2.0 * self.volume_mean_radius

    def in_unit(self, unit: str) -> "PSD":
        """The same PSD with radii in ``unit``."""
        factor = LENGTH_UNITS[self.length_unit] / LENGTH_UNITS[unit]
        return PSD(self.radius * factor, self.x, unit, self.source, self.notes)

    def equivalent_bidisperse(self) -> Bidisperse:
        """The bidisperse mixture with this PSD's number moments M_0..M_3 (two-point Gauss quadrature).

        With the mean ``mu = M_1`` and the central moments ``c2``, ``c3`` of
        the number distribution, the nodes ``a - mu = y`` are the roots of
        ``y^2 - (c3/c2) y - c2 = 0`` and the weights follow from
        ``n_S + n_L = 1``, ``n_S y_S + n_L y_L = 0``.  Central moments keep
        it accurate when the sizes span decades.
        """
        n = self.number_fraction
        scale = self.radius[-1]
        a = self.radius / scale
        mu = float(np.sum(n * a))
        y = a - mu
        c2 = float(np.sum(n * y**2))
        c3 = float(np.sum(n * y**3))
        s = c3 / c2
        root = math.sqrt(s * s + 4.0 * c2)
        # the two roots without cancellation: y_s y_l = -c2
        if s >= 0:
            y_l = 0.5 * (s + root)
            y_s = -c2 / y_l
        else:
            y_s = 0.5 * (s - root)
            y_l = -c2 / y_s
        return Bidisperse(float((mu + y_s) * scale), float((mu + y_l) * scale), float(y_l / (y_l - y_s)),
                          self.length_unit, float(-y_s / (y_l - y_s)))

    def mixed_with(self, other: "PSD", x_other: float) -> "PSD":
        """The solids of this powder and ``other`` mixed, ``x_other`` [1] of the volume being ``other``."""
        o = other.in_unit(self.length_unit)
        r = np.concatenate([self.radius, o.radius])
        w = np.concatenate([(1.0 - x_other) * self.x, x_other * o.x])
        keep = w > 0
        r_u, inv = np.unique(r[keep], return_inverse=True)
        w_u = np.bincount(inv, weights=w[keep])
        return PSD(r_u, w_u / w_u.sum(), self.length_unit, f"{self.source} + {other.source}", self.notes)

    def describe(self) -> str:
        return (f"{self.source}: {self.n_classes} classes, radius {self.radius[0]:.4g} to "
                f"{self.radius[-1]:.4g} {self.length_unit}, Dv50 {self.percentile_diameter(0.5):.4g} {self.length_unit}")


def _decode_export(data: bytes) -> str:
    """The text of a size-distribution export: UTF-8; UTF-16 with its byte-order mark (a spreadsheet's
    "Unicode text"); else Windows-1252, in which instrument software on Windows writes 'µm'.
    UnicodeDecodeError for anything else, NUL bytes outside UTF-16 included."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return data.decode("utf-16")
    if b"\x00" in data:
        raise UnicodeDecodeError("utf-8", data, data.index(b"\x00"), data.index(b"\x00") + 1, "NUL byte")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("cp1252")


def _read_table(path: str, option: str):
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{option} = {path}: file not found (needs a CSV of size classes)")
    try:
        text = _decode_export(p.read_bytes())
    except (UnicodeDecodeError, OSError) as exc:
        raise InputError(f"{option} = {path}: not a readable text file ({type(exc).__name__})") from None
    import io

    # Exports written in a comma-decimal locale separate fields by ';' or a tab and write 2,5 for
    # 2.5: take the separator from the header line, and a comma in the data of a ';' or tab file
    # as the decimal mark.
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    header = lines[0] if lines else ""
    sep = "\t" if "\t" in header else ";" if ";" in header else ","
    decimal = "," if sep != "," and any("," in line for line in lines[1:]) else "."
    try:
        df = pd.read_csv(io.StringIO(text), comment="#", skipinitialspace=True, sep=sep, decimal=decimal)
    except Exception as exc:  # pandas raises several parser error types
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{option} = {path}: not a readable CSV ({msg})") from None
    # a trailing separator (spreadsheet exports) leaves a headerless, empty column
    empty = [c for c in df.columns if str(c).startswith("Unnamed:") and df[c].isna().all()]
    return df.drop(columns=empty)


def read_psd_csv(path: str, size_unit: str | None = None, option: str = "--psd",
                 unit_option: str = "--size-unit") -> PSD:
    """A PSD from a CSV file (see the module docstring for the columns).

    ``size_unit``: the length unit when the size column does not state one
    (``--size-unit``); if both are given they must agree.  Cumulative data:
    class k spans sizes ``[d_{k-1}, d_k]`` with the representative size
    ``sqrt(d_{k-1} d_k)`` and the fraction passing ``d_k`` minus that passing
    ``d_{k-1}``; what passes the smallest size is a class at that size.
    Cumulative rows may run coarse to fine (as many instruments list them).
    ``option``/``unit_option``: how messages name the file and the unit
    (the CLI options, or a spec's YAML paths).
    """
    where = f"{option} = {path}"
    df = _read_table(path, option)
    size_cols, frac_cols, other = [], [], []
    for col in df.columns:
        name = str(col).strip()
        m = _SIZE_HEADER.match(name)
        if m:
            kind = "radius" if m.group(1).lower() == "radius" else "diameter"
            size_cols.append((col, kind, m.group(2)))
        elif (frac := _fraction_kind(name)) is not None:
            frac_cols.append((col, frac))
        else:
            other.append(name)
    need = ("columns: diameter_UNIT or radius_UNIT, and one of " + ", ".join(FRACTION_COLUMNS))
    if other:
        if re.search(r"density|\bq3\b|q3lg", other[0], re.IGNORECASE):
            # a density q3 (percent per unit of log size) sums to 100 only on one class width: refuse, and say
            # which column of the same export to use instead
            raise InputError(f"{where}: column {other[0]!r} is a volume density (q3, per unit of log size), not "
                             "a fraction per class; export the per-class 'Volume In (%)' or the cumulative "
                             "'Undersize (%)' / 'Q3 (%)' column instead")
        raise InputError(f"{where}: unknown column {other[0]!r} ({need})")
    if len(size_cols) != 1 or len(frac_cols) != 1:
        found = ", ".join(repr(str(c)) for c, *_ in size_cols + frac_cols) or "none"
        raise InputError(f"{where}: needs exactly one size and one fraction column, found {found} ({need}); "
                         "keep one of each")
    col, kind, header_unit = size_cols[0]
    unit = None
    if header_unit:
        unit = normalise_unit(header_unit, f"{where}: column {col}")
    if size_unit is not None:
        given = normalise_unit(size_unit, unit_option)
        if unit is not None and given != unit:
            raise InputError(f"{unit_option} = {size_unit}: the file's column {col!r} says {unit}")
        unit = given
    if unit is None:
        raise InputError(f"{where}: column {col!r} states no unit; name it like {kind}_um or give {unit_option}")
    import pandas as pd

    cols = (col, frac_cols[0][0])
    numbers = {c: pd.to_numeric(df[c], errors="coerce") for c in cols}
    for c in cols:  # the first cell that is empty or no number, by its line in the file
        bad = numbers[c].isna().to_numpy()
        if bad.any():
            k = int(np.argmax(bad))
            cell = df[c].iloc[k]
            what = "an empty cell" if pd.isna(cell) or not str(cell).strip() else f"{str(cell).strip()!r}, not a number"
            raise InputError(f"{where}: data row {k + 1}, column {str(c)!r}: {what} (every row is a size class: "
                             "remove totals and blank cells)")
    size = numbers[col].to_numpy(dtype=float)
    value = numbers[frac_cols[0][0]].to_numpy(dtype=float)
    if size.size > MAX_CLASSES:
        raise InputError(f"{where}: {size.size} size classes; at most {MAX_CLASSES} allowed")
    if size.size < 2:
        raise InputError(f"{where}: {size.size} size class(es); a PSD needs at least 2")
    radius = size / 2.0 if kind == "diameter" else size
    if np.any(~np.isfinite(radius)) or np.any(radius <= 0):
        bad = size[~(np.isfinite(radius) & (radius > 0))][0]
        raise InputError(f"{where}: {kind} {bad:g} {unit}: sizes must be positive and finite")
    fkind = frac_cols[0][1]
    notes = []
    if fkind.startswith("cumulative") and size.size > 1 and np.all(np.diff(radius) < 0):
        # many instruments list the coarsest class first
        size, value, radius = size[::-1], value[::-1], radius[::-1]
    if fkind.startswith("cumulative") and np.any(np.diff(radius) <= 0):
        raise InputError(f"{where}: sizes must increase (or decrease) strictly down the file with a cumulative column")
    if fkind == "cumulative_retained_percent":
        # percent coarser than each size: what passes is the rest
        if np.any(np.diff(value) > 0):
            k = int(np.nonzero(np.diff(value) > 0)[0][0]) + 1
            raise InputError(f"{where}: column {frac_cols[0][0]!r} (percent retained) rises from {value[k - 1]:g} "
                             f"to {value[k]:g} at {kind} {size[k]:g} {unit}; it must not increase with size")
        if value[0] > 100.0 or abs(value[-1]) > 100.0 * SUM_TOL:
            raise InputError(f"{where}: column {frac_cols[0][0]!r} (percent retained) runs from {value[0]:g} to "
                             f"{value[-1]:.9g}; must start <= 100 and end at 0 within {100 * SUM_TOL:g}")
        value, fkind = 100.0 - value, "cumulative_percent"
    if fkind == "cumulative_percent":
        if np.any(np.diff(value) < 0):
            k = int(np.nonzero(np.diff(value) < 0)[0][0]) + 1
            raise InputError(f"{where}: cumulative_percent falls from {value[k - 1]:g} to {value[k]:g} at "
                             f"{kind} {size[k]:g} {unit}; cumulative data must not decrease")
        if value[0] < 0 or abs(value[-1] - 100.0) > 100.0 * SUM_TOL:
            raise InputError(f"{where}: cumulative_percent runs from {value[0]:g} to {value[-1]:.9g}; "
                             f"must start >= 0 and end at 100 within {100 * SUM_TOL:g}")
        x = np.diff(np.r_[0.0, value]) / 100.0
        rep = np.r_[radius[0], np.sqrt(radius[1:] * radius[:-1])]
        if value[0] > 0:
            notes.append(f"{value[0]:g} % passing the smallest size taken as a class at that size")
        radius = rep
    elif fkind == "volume_percent":
        x = value / 100.0
    else:
        x = value
    if fkind != "cumulative_percent" and len(np.unique(radius)) != radius.size:
        raise InputError(f"{where}: the same {kind} appears twice; give each size class once")
    return PSD.from_classes(radius, x, unit, source=Path(path).name, notes=tuple(notes), where=where)


def _check_unit(size_unit: str | None, unit_option: str = "--size-unit") -> str:
    return "um" if size_unit is None else normalise_unit(size_unit, unit_option)


def lognormal_psd(d50: float, sigma_ln: float, n_classes: int = 100, size_unit: str | None = None,
                  option: str = "--lognormal", unit_option: str = "--size-unit") -> PSD:
    """Log-normal volume distribution of the diameter: median ``d50`` [size_unit], ``sigma_ln`` [1].

    ln(d) is normal (mean ln d50, standard deviation sigma_ln) in volume,
    truncated at +-4 sigma_ln (0.006 % of the volume) and cut into
    ``n_classes`` classes of equal width in ln(d); each class sits at its
    geometric centre and holds the (renormalised) volume between its edges.
    """
    from scipy.special import ndtr  # the normal CDF, as scipy.stats.norm.cdf, without importing scipy.stats (~2.5 s)

    unit = _check_unit(size_unit, unit_option)
    if not (math.isfinite(d50) and d50 > 0):
        raise InputError(f"{option} D50 = {d50}: must be a positive finite diameter")
    if not (math.isfinite(sigma_ln) and 0 < sigma_ln <= 3):
        raise InputError(f"{option} SIGMA_LN = {sigma_ln}: must be in (0, 3]")
    _check_n(n_classes)
    z = np.linspace(-4.0, 4.0, int(n_classes) + 1)
    x = np.diff(ndtr(z))
    d = d50 * np.exp(sigma_ln * 0.5 * (z[1:] + z[:-1]))
    return PSD.from_classes(d / 2.0, x / x.sum(), unit,
                            source=f"log-normal D50 = {d50:g} {unit}, sigma_ln = {sigma_ln:g}",
                            where=f"{option} {d50:g} {sigma_ln:g} ({unit})")


def normal_psd(mean: float, sd: float, n_classes: int = 100, size_unit: str | None = None,
               option: str = "--normal", unit_option: str = "--size-unit") -> PSD:
    """Truncated normal volume distribution of the diameter [size_unit].

    Normal in volume with ``mean`` and standard deviation ``sd`` before
    truncation to ``[max(mean - 4 sd, 0), mean + 4 sd]`` (diameters cannot be
    negative), cut into ``n_classes`` classes of equal width in d, each at
    its centre.
    """
    from scipy.stats import truncnorm

    unit = _check_unit(size_unit, unit_option)
    if not (math.isfinite(mean) and mean > 0):
        raise InputError(f"{option} MEAN = {mean}: must be a positive finite diameter")
    if not (math.isfinite(sd) and 0 < sd <= mean):
        raise InputError(f"{option} SD = {sd}: must be in (0, MEAN = {mean:g}]")
    _check_n(n_classes)
    lo, hi = max(mean - 4.0 * sd, 0.0), mean + 4.0 * sd
    edges = np.linspace(lo, hi, int(n_classes) + 1)
    dist = truncnorm((lo - mean) / sd, (hi - mean) / sd, loc=mean, scale=sd)
    x = np.diff(dist.cdf(edges))
    d = 0.5 * (edges[1:] + edges[:-1])
    return PSD.from_classes(d / 2.0, x / x.sum(), unit,
                            source=f"truncated normal mean = {mean:g} {unit}, sd = {sd:g}",
                            where=f"{option} {mean:g} {sd:g} ({unit})")


def _check_n(n_classes: int) -> None:
    if not (2 <= int(n_classes) <= MAX_CLASSES):
        raise InputError(f"--n-classes = {n_classes}: must be an integer in [2, {MAX_CLASSES}]")


def phi_of_mass_fraction(w: float, rho_solid: float, rho_liquid: float) -> float:
    """Solids volume fraction [1] of a suspension with solids mass fraction ``w`` [1] (densities in one unit)."""
    v_solid = w / rho_solid
    return v_solid / (v_solid + (1.0 - w) / rho_liquid)


def mass_fraction_of_phi(phi: float, rho_solid: float, rho_liquid: float) -> float:
    """Solids mass fraction [1] of a suspension with solids volume fraction ``phi`` [1]."""
    m_solid = phi * rho_solid
    return m_solid / (m_solid + (1.0 - phi) * rho_liquid)
