"""Writing the NetCDF datasets: one writer, CF-1.8 on disk.

Every NetCDF file susp writes (job files, ``results.nc``, ``jamming.nc``,
the predictions) goes through :func:`write_netcdf` (or
:func:`to_netcdf_file` inside :func:`susp_cli.atomic.atomic_paths`), which
writes the dataset atomically and in the CF conventions
(:mod:`susp_cli.schema`, section "CF conventions"):

* global ``Conventions = "CF-1.8"``, and ``title``, ``institution``,
  ``source``, ``history`` and ``references`` (defaults where the dataset has
  none);
* units that UDUNITS parses: the code's own units (sigma0, eta/eta0, a_S, ...)
  are stored as ``units = "1"`` with the unit in ``unit_definition``;
* no ``_FillValue`` on coordinates; 32-bit integers (netCDF-3 types) instead
  of 64-bit ones; strings as fixed-length character arrays (dimension
  ``string<N>``, read back as ``str`` by xarray), the encoding every CF
  reader understands.

Variable and dimension names are never changed.
"""

from __future__ import annotations

import errno

from pathlib import Path

import numpy as np
import xarray as xr

from susp_cli import schema
from susp_cli.atomic import atomic_path

INT32 = np.iinfo(np.int32)


def _is_string(var: xr.Variable) -> bool:
    return var.dtype.kind in "OUS"


def _as_int32(values: np.ndarray) -> np.ndarray | None:
    """``values`` as int32 if they are 64-bit integers that fit, else None."""
    if values.dtype.kind not in "iu" or values.dtype.itemsize <= 4:
        return None
    if values.size and (values.min() < INT32.min or values.max() > INT32.max):
        return None
    return values.astype(np.int32)


def _attr_value(v):
    """Attributes as netCDF-3 types: 64-bit integers as int32, booleans as 0/1."""
    if isinstance(v, (bool, np.bool_)):
        return np.int8(v)
    if isinstance(v, (int, np.integer)) and INT32.min <= int(v) <= INT32.max:
        return np.int32(v)
    return v


def cf_dataset(ds: xr.Dataset) -> tuple[xr.Dataset, dict[str, dict]]:
    """The dataset as it is stored (a copy; ``ds`` is unchanged) and its encoding."""
    variables: dict[str, dict[str, xr.Variable]] = {"data": {}, "coords": {}}
    encoding: dict[str, dict] = {}
    for name, var in ds.variables.items():
        attrs = schema.cf_attrs(var.attrs)
        enc: dict = {}
        if _is_string(var):
            attrs.pop("units", None)  # a string has no unit
            enc["dtype"] = "S1"  # a character array, dimension string<N>
        small = _as_int32(np.asarray(var.values)) if var.dtype.kind in "iu" else None
        new = xr.Variable(var.dims, small if small is not None else var.data, attrs)
        if name in ds.coords:
            enc["_FillValue"] = None
            variables["coords"][name] = new
        else:
            variables["data"][name] = new
        encoding[name] = enc
    attrs = {k: _attr_value(v) for k, v in schema.cf_global_attrs(ds.attrs).items()}
    out = xr.Dataset(variables["data"], coords=variables["coords"], attrs=attrs)
    return out, encoding


def to_netcdf_file(ds: xr.Dataset, path: str | Path, target: str | Path | None = None) -> None:
    """Write ``ds`` in the CF form to ``path`` directly (a temporary path of an atomic write
    whose final name is ``target``).  A failed write raises OSError naming ``target``."""
    out, encoding = cf_dataset(ds)
    try:
        out.to_netcdf(path, engine="netcdf4", encoding=encoding)
    except RuntimeError as exc:
        # netCDF-C / HDF5 report a failed write (full disk, file-size limit, I/O
        # fault) as RuntimeError("NetCDF: HDF error"): it is a file-system fault
        raise OSError(errno.EIO, f"{exc} (full disk, file-size limit or I/O fault)",
                      str(target if target is not None else path)) from exc


def write_netcdf(ds: xr.Dataset, path: str | Path) -> None:
    """Write ``ds`` to ``path`` atomically, in the CF form (see the module)."""
    with atomic_path(path) as tmp:
        to_netcdf_file(ds, tmp, target=path)
