"""Configuration snapshots in extended XYZ (OVITO, ASE and VMD read them).

One frame per snapshot, appended to one file per job::

    500
    Lattice="L 0 0 0 L 0 0 0 L" Properties=species:S:1:pos:R:3:radius:R:1 pbc="T T T" box_length=L strain=2.5 le_offset=3.1 lees_edwards="x flow, y gradient, z vorticity" species_small=Sm species_large=La
    Sm  x y z  a
    La  x y z  a
    ...

Conventions (docs/physics.md, "System"): lengths in a_S (the small-particle radius); x is the
flow direction, y the gradient direction, z the vorticity direction; the box is
the cube [0, L)^3 (or wherever the engine keeps its positions: they are written
as given).

Lees-Edwards state.  ``strain`` is the total strain gamma reached;
``le_offset`` is the x-shift of the periodic image above the box (at y + L),
in a_S (gamma * L modulo L, as the engine keeps it).  By default the lattice is
the plain cube, so a viewer that knows nothing of Lees-Edwards sees an ordinary
periodic box; with ``sheared_lattice=True`` the second lattice vector is
(le_offset, L, 0), a triclinic cell whose periodic images are exactly the
Lees-Edwards images at that instant (OVITO then draws and wraps them right).

Species.  ASE turns the ``species`` column into chemical symbols, so the
labels must be element symbols: species given as codes 0 (small) / 1 (large)
are written ``Sm`` and ``La`` (mnemonic), and the frame then says so in its
``species_small`` and ``species_large`` keys.  The true radius is the
``radius`` column, which OVITO uses as the particle radius and ASE keeps in
``atoms.arrays["radius"]``.
"""

from __future__ import annotations

import math
import os
import re
import shlex
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from susp_cli.errors import InputError

#: Labels of the two species in the ``species`` column (valid element symbols,
#: so that ASE reads the file): index 0 = small, 1 = large.
SPECIES_LABELS = ("Sm", "La")

PROPERTIES = "species:S:1:pos:R:3:radius:R:1"
_RESERVED = {"lattice", "properties", "pbc", "box_length", "strain", "le_offset", "lees_edwards",
             "species_small", "species_large"}
_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _species_labels(species, n: int) -> list[str]:
    arr = np.asarray(species)
    if arr.shape != (n,):
        raise InputError(f"species: shape {arr.shape} does not match {n} particles")
    if arr.dtype.kind in "iu":
        bad = (arr < 0) | (arr > 1)
        if bad.any():
            raise InputError(f"species: integer codes must be 0 (small) or 1 (large), got {arr[bad][0]}")
        return [SPECIES_LABELS[int(s)] for s in arr]
    labels = [str(s) for s in arr]
    for s in labels:
        if not s or any(c.isspace() for c in s) or '"' in s:
            raise InputError(f"species: label {s!r} must be non-empty, without spaces or quotes")
    return labels


def _format_value(key: str, value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "T" if value else "F"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            raise InputError(f"extra[{key!r}] = {value}: must be finite")
        return repr(float(value))
    if isinstance(value, str):
        if '"' in value or "\n" in value:
            raise InputError(f"extra[{key!r}]: strings must not contain quotes or newlines")
        return f'"{value}"' if (not value or any(c.isspace() or c == "=" for c in value)) else value
    arr = np.asarray(value)
    if arr.ndim == 1 and arr.dtype.kind in "iuf" and arr.size > 0:
        return '"' + " ".join(_format_value(key, v.item()) for v in arr) + '"'
    raise InputError(f"extra[{key!r}]: unsupported value type {type(value).__name__} "
                     "(use bool, int, float, str or a 1-d numeric sequence)")


def format_frame(pos, radius, L: float, strain: float, le_offset: float, species,
                 extra: Mapping | None = None, sheared_lattice: bool = False) -> str:
    """The text of one extended-XYZ frame (see the module docstring)."""
    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise InputError(f"pos: shape {pos.shape}, expected (N, 3)")
    n = pos.shape[0]
    radius = np.asarray(radius, dtype=float)
    if radius.shape != (n,):
        raise InputError(f"radius: shape {radius.shape} does not match {n} particles")
    if not np.isfinite(pos).all():
        raise InputError("pos: contains non-finite values")
    if not (np.isfinite(radius).all() and (radius > 0).all()):
        raise InputError("radius: must be finite and > 0")
    for name, v in (("L", L), ("strain", strain), ("le_offset", le_offset)):
        if not math.isfinite(float(v)):
            raise InputError(f"{name} = {v}: must be finite")
    L = float(L)
    if L <= 0:
        raise InputError(f"L = {L}: must be > 0")
    labels = _species_labels(species, n)

    b_x = float(le_offset) if sheared_lattice else 0.0
    lattice = f"{L!r} 0.0 0.0 {b_x!r} {L!r} 0.0 0.0 0.0 {L!r}"
    head = [f'Lattice="{lattice}"', f"Properties={PROPERTIES}", 'pbc="T T T"',
            f"box_length={L!r}", f"strain={float(strain)!r}", f"le_offset={float(le_offset)!r}",
            'lees_edwards="x flow, y gradient, z vorticity; le_offset = x-shift of the image at y+L"']
    if np.asarray(species).dtype.kind in "iu":
        # integer codes: say which label is which species
        head += [f"species_small={SPECIES_LABELS[0]}", f"species_large={SPECIES_LABELS[1]}"]
    for key, value in (extra or {}).items():
        key = str(key)
        if not _KEY_RE.match(key) or key.lower() in _RESERVED:
            raise InputError(f"extra: key {key!r} must be an identifier and not one of the reserved keys")
        head.append(f"{key}={_format_value(key, value)}")
    width = max(len(s) for s in labels) if labels else 1
    rows = [f"{s:<{width}} {x:.12g} {y:.12g} {z:.12g} {a:.12g}"
            for s, (x, y, z), a in zip(labels, pos.tolist(), radius.tolist())]
    return f"{n}\n" + " ".join(head) + "\n" + "".join(r + "\n" for r in rows)


def write_extxyz(path, pos, radius, L: float, strain: float, le_offset: float, species,
                 append: bool = True, extra: dict | None = None, sheared_lattice: bool = False) -> None:
    """Write one extended-XYZ frame (appended by default).

    pos (N, 3) in a_S; radius (N,) in a_S; L the cubic box edge in a_S; strain
    the total strain gamma; le_offset the Lees-Edwards x-shift of the image at
    y + L in a_S; species (N,) labels (str) or codes 0 = small, 1 = large;
    extra: further scalar (bool/int/float/str) or 1-d numeric keys for the
    comment line, e.g. ``{"time": t, "eta_r": x}``.

    The whole frame goes to the file in one O_APPEND write, so a reader (or a
    job killed mid-run) never sees half a frame appended after a whole one.
    """
    data = format_frame(pos, radius, L, strain, le_offset, species, extra, sheared_lattice).encode()
    flags = os.O_WRONLY | os.O_CREAT | (os.O_APPEND if append else os.O_TRUNC)
    fd = os.open(os.fspath(path), flags, 0o644)
    try:
        view = memoryview(data)
        while view:
            written = os.write(fd, view)
            view = view[written:]
    finally:
        os.close(fd)


def _parse_value(text: str):
    if text in ("T", "True", "true"):
        return True
    if text in ("F", "False", "false"):
        return False
    parts = text.split()
    try:
        nums = [int(p) for p in parts]
    except ValueError:
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            return text
    if len(nums) == 1:
        return nums[0]
    return np.asarray(nums) if nums else text


def _parse_comment(line: str) -> dict:
    info = {}
    try:
        tokens = shlex.split(line, posix=True)
    except ValueError as exc:
        raise InputError(f"comment line is not key=value pairs: {exc}") from None
    for tok in tokens:
        key, sep, val = tok.partition("=")
        info[key] = val if key in ("Properties",) else (_parse_value(val) if sep else True)
    return info


def _parse_properties(spec: str) -> list[tuple[str, str, int]]:
    fields = spec.split(":")
    if len(fields) % 3:
        raise InputError(f"Properties={spec}: expected name:type:ncols triples")
    return [(fields[i], fields[i + 1], int(fields[i + 2])) for i in range(0, len(fields), 3)]


def read_extxyz(path) -> list[dict]:
    """Read every frame of an extended-XYZ file.

    Each frame is a dict with ``pos`` (N, 3), ``radius`` (N,), ``species`` (N,
    str), ``is_large`` (N, bool; from the ``species_large`` key, else from the
    radii: lengths are in a_S, so a lone class of radius 1 is small), ``L``, ``strain``, ``le_offset`` (floats; NaN if
    absent), ``lattice`` (3, 3; rows are the lattice vectors), ``info`` (every
    comment-line key, parsed) and any further per-particle columns by name.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    lines = p.read_text().splitlines()
    frames = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        try:
            n = int(lines[i].strip())
        except ValueError:
            raise InputError(f"{path}: line {i + 1}: expected the particle count, got {lines[i][:40]!r}") from None
        if i + 2 + n > len(lines):
            raise InputError(f"{path}: frame {len(frames)} at line {i + 1} is truncated "
                             f"({n} particles announced, {max(len(lines) - i - 2, 0)} lines left)")
        info = _parse_comment(lines[i + 1])
        props = _parse_properties(info.get("Properties", "species:S:1:pos:R:3"))
        rows = [ln.split() for ln in lines[i + 2:i + 2 + n]]
        ncols = sum(c for _, _, c in props)
        for k, r in enumerate(rows):
            if len(r) != ncols:
                raise InputError(f"{path}: line {i + 3 + k}: {len(r)} columns, Properties needs {ncols}")
        frame: dict = {}
        col = 0
        for name, typ, cnt in props:
            block = [r[col:col + cnt] for r in rows]
            col += cnt
            if typ == "S":
                arr = np.asarray([b[0] if cnt == 1 else " ".join(b) for b in block], dtype=str)
            elif typ == "L":
                arr = np.asarray([[v in ("T", "True", "1") for v in b] for b in block], dtype=bool)
            else:
                arr = np.asarray(block, dtype=int if typ == "I" else float).reshape(n, cnt)
            if typ != "S" and cnt == 1:
                arr = arr.reshape(n)
            frame[name] = arr
        lattice = info.get("Lattice")
        lat = (np.asarray(lattice, dtype=float).reshape(3, 3) if isinstance(lattice, np.ndarray)
               else np.full((3, 3), np.nan))
        frame["pos"] = frame.get("pos", np.empty((n, 3)))
        frame["species"] = frame.get("species", np.full(n, "", dtype=str))
        if "species_large" in info:
            frame["is_large"] = frame["species"] == str(info["species_large"])
        elif "radius" in frame and n:
            # no species key (labels given as strings): the larger radius class
            r = frame["radius"]
            frame["is_large"] = (r > np.sqrt(r.min() * r.max())) if r.max() > r.min() * (1 + 1e-9) \
                else np.full(n, r[0] > 1.0 + 1e-9)
        else:
            frame["is_large"] = np.zeros(n, dtype=bool)
        frame["lattice"] = lat
        frame["L"] = float(info.get("box_length", lat[0, 0]))
        frame["strain"] = float(info.get("strain", np.nan))
        frame["le_offset"] = float(info.get("le_offset", np.nan))
        frame["info"] = info
        frames.append(frame)
        i += 2 + n
    return frames
