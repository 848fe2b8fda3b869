"""A configuration snapshot like the paper's Fig. 1f-h: the flow-gradient
(x-y) plane, particles drawn as circles of their true size and coloured by
species.

Lengths in a_S.  x is the flow direction, y the gradient direction, z the
vorticity direction (the viewing direction: the viewer looks down -z).
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from susp_cli.errors import InputError  # noqa: E402
from susp_cli.plotting.common import save  # noqa: E402

#: Face and edge colours (Okabe-Ito, colour-blind safe): small, large.
SMALL_COLOR, LARGE_COLOR = "#E69F00", "#0072B2"
SMALL_EDGE, LARGE_EDGE = "#8a5f00", "#00426b"
#: the three size classes of a polydisperse suspension (fine, medium, coarse thirds of the volume)
CLASS_COLORS = ("#E69F00", "#009E73", "#0072B2")
CLASS_EDGES = ("#8a5f00", "#005c43", "#00426b")
CLASS_LABELS = ("fine", "medium", "coarse")


def classify_large(radius: np.ndarray, species=None) -> np.ndarray:
    """Boolean mask of the large particles.

    From ``species`` when given (codes 0 small / 1 large, or booleans),
    otherwise from the radii: the class above the geometric mean of the
    smallest and largest radius; a single radius class is small when its
    radius is 1 (lengths are in a_S) and large otherwise.
    """
    radius = np.asarray(radius, dtype=float)
    if species is not None:
        sp = np.asarray(species)
        if sp.shape != radius.shape:
            raise InputError(f"species: shape {sp.shape} does not match radius {radius.shape}")
        return sp.astype(int) == 1
    if radius.size == 0:
        return np.zeros(0, dtype=bool)
    lo, hi = radius.min(), radius.max()
    if hi > lo * (1 + 1e-9):
        return radius > math.sqrt(lo * hi)
    return np.full(radius.shape, lo > 1.0 + 1e-9)


def _visible_discs(pos, radius, L, slab, z0, le_offset):
    """Centres (x, y), drawn radii, original indices and depth of every disc
    (with the periodic and Lees-Edwards images that reach into the box)."""
    x, y, z = (np.array(pos[:, k], dtype=float) for k in range(3))
    # Wrap into [0, L)^3; crossing the y boundary shifts x by the offset.
    ny = np.floor(y / L)
    y -= ny * L
    x = np.mod(x - ny * le_offset, L)
    z = np.mod(z, L)
    dz = z - z0
    dz -= L * np.round(dz / L)
    if slab is None:
        r = radius.copy()
        keep = np.ones(len(r), dtype=bool)
    else:
        # Projection of (sphere intersected with the slab |z - z0| <= slab/2)
        # onto the plane: the full disc if the centre is inside, else the disc
        # where the sphere meets the nearer slab face.
        excess = np.maximum(np.abs(dz) - 0.5 * slab, 0.0)
        keep = excess < radius
        r = np.sqrt(np.maximum(radius ** 2 - excess ** 2, 0.0))
    idx = np.nonzero(keep)[0]
    xs, ys, rs, ds, ids = [], [], [], [], []
    for iy in (-1, 0, 1):
        for ix in (-1, 0, 1):
            cx = x[idx] + ix * L + iy * le_offset
            cy = y[idx] + iy * L
            rr = r[idx]
            # keep copies whose disc reaches into the box
            hit = (cx + rr > 0) & (cx - rr < L) & (cy + rr > 0) & (cy - rr < L)
            xs.append(cx[hit]); ys.append(cy[hit]); rs.append(rr[hit])
            ds.append(dz[idx][hit]); ids.append(idx[hit])
    return (np.concatenate(xs), np.concatenate(ys), np.concatenate(rs),
            np.concatenate(ids), np.concatenate(ds))


def _depth_shaded(base: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """RGBA face colours: each disc's colour ``base`` (N, 4), blended toward white with distance from the viewer."""
    span = float(depth.max() - depth.min()) if len(depth) else 0.0
    far = (depth.max() - depth) / span if span > 0 else np.zeros(len(depth))
    out = base.copy()
    out[:, :3] = base[:, :3] + 0.4 * far[:, None] * (1.0 - base[:, :3])
    return out


def plot_snapshot(pos, radius, L: float, path_png=None, *, slab: float | None = None,
                  z0: float | None = None, le_offset: float = 0.0, species=None, size_class=None,
                  title: str | None = None, shade: bool = True, dpi: int = 200) -> Figure:
    """Draw the x-y (flow-gradient) plane of a configuration; save it to
    ``path_png`` if given, and return the Figure.

    pos (N, 3) and radius (N,) in a_S, L the cubic box edge in a_S.
    ``slab=None`` projects every particle (nearer ones, larger z, on top);
    ``slab=t`` shows only what lies in the slab ``|z - z0| <= t/2`` (``z0``
    defaults to L/2): each sphere as the projection of its part inside the
    slab, a disc of radius ``sqrt(a^2 - d^2)`` where d is the distance from its
    centre to the slab (0 if inside); ``slab=0`` is the plane section.
    ``le_offset`` (a_S) places the Lees-Edwards images of particles cut by the
    y boundaries.  ``species`` (codes 0 small / 1 large) overrides the
    classification from the radii (:func:`classify_large`); ``size_class``
    (0 fine, 1 medium, 2 coarse thirds of a polydisperse suspension's volume)
    colours those three classes instead.  ``shade``
    lightens the farther discs (up to 40 % toward white) so that overlapping
    discs at different depths stay apart.
    """
    pos = np.asarray(pos, dtype=float)
    radius = np.asarray(radius, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise InputError(f"pos: shape {pos.shape}, expected (N, 3)")
    if radius.shape != (pos.shape[0],):
        raise InputError(f"radius: shape {radius.shape} does not match {pos.shape[0]} particles")
    if not (math.isfinite(L) and L > 0):
        raise InputError(f"L = {L}: must be > 0 and finite")
    if not (np.isfinite(pos).all() and np.isfinite(radius).all() and (radius > 0).all()):
        raise InputError("pos, radius: must be finite, radius > 0")
    if slab is not None and not (math.isfinite(slab) and slab >= 0):
        raise InputError(f"slab = {slab}: must be >= 0 and finite")
    if size_class is not None:
        group = np.asarray(size_class, dtype=int)
        if group.shape != radius.shape or group.min() < 0 or group.max() > 2:
            raise InputError(f"size_class: must be 0, 1 or 2 for each of the {radius.size} particles")
        colors, edges = CLASS_COLORS, CLASS_EDGES
        labels = list(CLASS_LABELS)
        symbols = ["F", "M", "C"]
    else:
        group = classify_large(radius, species).astype(int)
        colors, edges = (SMALL_COLOR, LARGE_COLOR), (SMALL_EDGE, LARGE_EDGE)
        labels, symbols = ["small", "large"], ["S", "L"]
    z0 = 0.5 * L if z0 is None else float(z0)

    cx, cy, r, ids, depth = _visible_discs(pos, radius, float(L), slab, z0, float(le_offset))
    order = np.argsort(depth, kind="stable")  # far (low z) first, near on top
    cx, cy, r, ids = cx[order], cy[order], r[order], ids[order]
    from matplotlib.colors import to_rgba_array

    g = group[ids]
    face = to_rgba_array(colors)[g]
    edge = np.asarray(edges)[g]

    fig = Figure(figsize=(4.2, 4.6), dpi=dpi)
    ax = fig.add_axes((0.06, 0.05, 0.88, 0.80))
    box = Rectangle((0, 0), L, L, fill=False, lw=1.0, ec="black", zorder=3)
    # circles in data units (true size) through one collection: fast for 1e4+
    coll = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([cx, cy]),
                             offset_transform=ax.transData,
                             facecolors=_depth_shaded(face, depth[order]) if shade else face,
                             edgecolors=edge, linewidths=0.4, zorder=2)
    coll.set_gid("particles")
    ax.add_collection(coll)
    clip = Rectangle((0, 0), L, L, transform=ax.transData)
    coll.set_clip_path(clip)
    ax.add_patch(box)
    pad = 0.01 * L
    ax.set_xlim(-pad, L + pad)
    ax.set_ylim(-pad, L + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()

    handles = []
    for k in range(len(colors)):
        members = radius[group == k]
        if not members.size:
            continue
        lo, hi = float(members.min()), float(members.max())
        a_txt = f"$a={np.median(members):.3g}$" if hi <= lo * (1 + 1e-9) else f"$a={lo:.2g}$-${hi:.2g}$"
        label = (f"{labels[k]}, {a_txt} ($N_{symbols[k]}={members.size}$)" if size_class is None
                 else f"{labels[k]} {a_txt} ({members.size})")
        handles.append(Line2D([], [], ls="", marker="o", ms=7 + 3 * k / max(1, len(colors) - 1), mfc=colors[k],
                              mec=edges[k], label=label))
    ax.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(handles), frameon=False,
              fontsize=8 if len(handles) < 3 else 6.5, handletextpad=0.2, columnspacing=1.2)
    where = ("projection of the whole box" if slab is None
             else f"slab $|z-z_0| \\leq {0.5 * slab:.3g}$, $z_0={z0:.3g}$")
    ax.text(0.5, -0.012, f"x (flow) $\\rightarrow$    lengths in $a_S$, $L={L:.4g}$;  {where}",
            transform=ax.transAxes, ha="center", va="top", fontsize=7)
    ax.text(-0.012, 0.5, "y (gradient) $\\rightarrow$", transform=ax.transAxes, ha="right", va="center",
            rotation=90, fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10, y=0.955)
    if path_png is not None:
        save(fig, path_png)
    return fig

