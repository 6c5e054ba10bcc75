"""Writing results: atomic netCDF files.

A netCDF file is written to a temporary file in the target's directory and renamed over the
target only once complete, so an interrupted write never leaves a truncated file behind nor
destroys the previous one (``os.replace`` is atomic on POSIX file systems).
"""
from __future__ import annotations

import os
import pathlib
import tempfile

__all__ = ["write_netcdf", "check_writable"]


def check_writable(path) -> pathlib.Path:
    """The path as a Path if a file can be written there, else a ValueError naming the problem."""
    target = pathlib.Path(path)
    directory = target.parent if str(target.parent) else pathlib.Path(".")
    if target.is_dir():
        raise ValueError(f"cannot write {str(target)!r}: it is a directory")
    if not directory.is_dir():
        raise ValueError(f"cannot write {str(target)!r}: the directory {str(directory)!r} does not exist")
    if not os.access(directory, os.W_OK | os.X_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise ValueError(f"cannot write {str(target)!r}: permission denied")
    return target


def write_netcdf(dataset, path) -> pathlib.Path:
    """Write ``dataset`` to ``path`` atomically (temporary file in the same directory, then rename).

    ``dataset``: anything with ``to_netcdf(path)`` (an xarray Dataset, a :class:`shells.table.Table`,
    a :class:`shells.Trace`).
    """
    target = check_writable(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(handle)
    try:
        dataset.to_netcdf(temporary)
        os.replace(temporary, target)
    except BaseException:
        try:
            os.unlink(temporary)
        except FileNotFoundError:
            pass
        raise
    return target
