"""A dataset as plain NumPy arrays, convertible to xarray and writable to netCDF without it.

Importing xarray (and pandas, which it requires) costs 0.5 s or more; the command line writes a
traced branch with netCDF4 alone, in the layout xarray writes and reads back (dimension
coordinates, a ``coordinates`` attribute for the non-dimension ones, variable-length strings).
``Table.to_xarray()`` gives the :class:`xarray.Dataset` for everything else.
"""
from __future__ import annotations

from typing import Any, Dict, Tuple

import numpy as np

__all__ = ["Table"]

Variable = Tuple[Any, Any, Dict[str, Any]]  # (dims, values, attrs), as xarray.Dataset takes


def _dims(dims) -> Tuple[str, ...]:
    return (dims,) if isinstance(dims, str) else tuple(dims)


class Table:
    """Variables, coordinates and attributes of a dataset (the arguments of ``xarray.Dataset``).

    Parameters
    ----------
    data_vars, coords : dict name -> (dims, values, attrs)
    attrs : dict
    """

    def __init__(self, data_vars: Dict[str, Variable], coords: Dict[str, Variable], attrs: Dict[str, Any]):
        self.data_vars = {name: (_dims(d), np.asarray(v), dict(a)) for name, (d, v, a) in data_vars.items()}
        self.coords = {name: (_dims(d), np.asarray(v), dict(a)) for name, (d, v, a) in coords.items()}
        self.attrs = dict(attrs)

    def __contains__(self, name: str) -> bool:
        return name in self.data_vars or name in self.coords

    def __getitem__(self, name: str) -> np.ndarray:
        """The values of a variable or coordinate."""
        return (self.data_vars.get(name) or self.coords[name])[1]

    def sizes(self) -> Dict[str, int]:
        out: Dict[str, int] = {}
        for dims, values, _ in list(self.coords.values()) + list(self.data_vars.values()):
            for dim, size in zip(dims, values.shape):
                if out.setdefault(dim, size) != size:
                    raise ValueError(f"dimension {dim!r} has sizes {out[dim]} and {size}")
        return out

    def to_xarray(self):
        """The :class:`xarray.Dataset`."""
        import xarray as xr

        return xr.Dataset(dict(self.data_vars), coords=dict(self.coords), attrs=dict(self.attrs))

    def to_netcdf(self, path) -> None:
        """Write a NETCDF4 file that ``xarray.open_dataset`` reads as :meth:`to_xarray` (netCDF4 only)."""
        import netCDF4

        sizes = self.sizes()
        dimension_coords = {name for name, (dims, _, _) in self.coords.items() if dims == (name,)}
        other_coords = [name for name in self.coords if name not in dimension_coords]
        with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
            for dim, size in sizes.items():
                nc.createDimension(dim, size)
            for group, is_data in ((self.coords, False), (self.data_vars, True)):
                for name, (dims, values, attrs) in group.items():
                    if values.dtype.kind in "OUS":
                        variable = nc.createVariable(name, str, dims)
                        flat = np.array([str(v) for v in values.ravel()], dtype=object).reshape(values.shape)
                        variable[...] = flat
                    else:
                        if values.dtype.kind == "b":  # netCDF has no booleans
                            values = values.astype(np.int8)
                        dtype = values.dtype
                        fill = np.nan if dtype.kind == "f" else None
                        variable = nc.createVariable(name, dtype, dims, fill_value=fill if fill is not None else False)
                        variable[...] = values
                    shared = [c for c in other_coords if set(self.coords[c][0]) <= set(dims)]
                    if is_data and shared:
                        variable.setncattr("coordinates", " ".join(shared))
                    for key, value in attrs.items():
                        variable.setncattr(key, value)
            for key, value in self.attrs.items():
                nc.setncattr(key, value)
