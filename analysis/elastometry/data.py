"""Measured pressure-volume (or pressure-area) data in SI units: reading, validation, units.

A leaf module (NumPy only): it never imports the solvers.  The CSV has one row per measured
point; the default column names are

==================  ====  =====================================================================
column              unit  meaning
==================  ====  =====================================================================
``pressure_Pa``     Pa    pressure difference DeltaP across the interface (> 0), required
``volume_m3``       m^3   volume enclosed by the drop and the plane of the capillary rim
``area_m2``         m^2   interface area (instead of the volume)
``area_stretch``    1     lambda_A = A/A0 (instead of the volume)
``pressure_err_Pa`` Pa    standard deviation of each pressure (optional; > 0)
``order``           1     position in the inflation-deflation sequence (optional)
==================  ====  =====================================================================

Exactly one of ``volume_m3``, ``area_m2``, ``area_stretch`` gives the deformation; other
column names are mapped with ``columns={"pressure_Pa": "P [Pa]", ...}``.  Every problem is a
:class:`DataError` naming the row (1-based data row and file line) and the column.

Units are converted once, at this boundary (:func:`nondimensional_control`,
:func:`pressure_scale`): internally R0 = 1, gamma0 = 1 and DeltaP_hat = DeltaP R0 / (2 gamma0).
"""
from __future__ import annotations

import csv
import math
import pathlib
from dataclasses import dataclass, field
from typing import Dict, Mapping, Optional

import numpy as np

__all__ = ["DataError", "PressureData", "read_csv", "write_csv", "CONTROL_COLUMNS", "DEFAULT_COLUMNS",
           "reference_volume", "reference_area", "nondimensional_control", "control_radius_derivative",
           "pressure_scale"]

#: the deformation columns: name -> (kind of control, unit)
CONTROL_COLUMNS = {"volume_m3": ("volume", "m^3"), "area_m2": ("area", "m^2"), "area_stretch": ("area_stretch", "1")}
DEFAULT_COLUMNS = ("pressure_Pa", *CONTROL_COLUMNS, "pressure_err_Pa", "order")


class DataError(ValueError):
    """A measured-data file or array that cannot be used; the message names the row and column."""


@dataclass
class PressureData:
    """Measured points in SI units.

    Attributes
    ----------
    pressure : ndarray
        DeltaP in Pa (> 0).
    control : ndarray
        The deformation: volume in m^3, area in m^2 or area stretch (``kind``).
    kind : {'volume', 'area', 'area_stretch'}
    pressure_err : ndarray or None
        Standard deviation of each pressure in Pa.
    order : ndarray or None
        Position in the inflation-deflation sequence.
    rows : ndarray
        1-based data-row numbers in the source (for messages).
    source : str
    """

    pressure: np.ndarray
    control: np.ndarray
    kind: str = "volume"
    pressure_err: Optional[np.ndarray] = None
    order: Optional[np.ndarray] = None
    rows: np.ndarray = field(default=None)  # type: ignore[arg-type]  # None: 1..n
    source: str = "<array>"

    def __post_init__(self):
        if self.kind not in ("volume", "area", "area_stretch"):
            raise DataError(f"kind must be 'volume', 'area' or 'area_stretch', got {self.kind!r}")
        self.pressure = np.asarray(self.pressure, dtype=float).ravel()
        self.control = np.asarray(self.control, dtype=float).ravel()
        n = self.pressure.size
        if self.rows is None:
            self.rows = np.arange(1, n + 1)
        self.rows = np.asarray(self.rows, dtype=int)
        if self.control.size != n or self.rows.size != n:
            raise DataError(f"{self.source}: {n} pressures but {self.control.size} {self.control_column} values")
        if self.pressure_err is not None:
            self.pressure_err = np.asarray(self.pressure_err, dtype=float).ravel()
        if self.order is not None:
            self.order = np.asarray(self.order, dtype=float).ravel()
        validate(self)

    @property
    def control_column(self) -> str:
        return {v[0]: k for k, v in CONTROL_COLUMNS.items()}[self.kind]

    @property
    def control_unit(self) -> str:
        return CONTROL_COLUMNS[self.control_column][1]

    def __len__(self) -> int:
        return int(self.pressure.size)

    def subset(self, keep) -> "PressureData":
        keep = np.asarray(keep)
        pick = lambda a: None if a is None else a[keep]
        return PressureData(self.pressure[keep], self.control[keep], self.kind, pick(self.pressure_err),
                            pick(self.order), self.rows[keep], self.source)


def _where(data: PressureData, i: int, column: str) -> str:
    return f"{data.source}: row {int(data.rows[i])}, column {column!r}"


def validate(data: PressureData) -> None:
    """Raise :class:`DataError` for non-finite values, wrong signs and duplicate points."""
    for values, column in ((data.pressure, "pressure_Pa"), (data.control, data.control_column)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise DataError(f"{_where(data, bad[0], column)}: value is not a finite number ({float(values[bad[0]])!r})")
    bad = np.flatnonzero(data.pressure <= 0)
    if bad.size:
        raise DataError(
            f"{_where(data, bad[0], 'pressure_Pa')}: pressure {float(data.pressure[bad[0]])!r} Pa must be > 0 (the pressure "
            f"inside the drop exceeds the outside pressure on the whole branch; points at or below zero pressure "
            f"are in the wrinkling range, which the membrane model does not describe: remove them)")
    bad = np.flatnonzero(data.control <= 0)
    if bad.size:
        what = {"volume": "volume", "area": "area", "area_stretch": "area stretch"}[data.kind]
        raise DataError(f"{_where(data, bad[0], data.control_column)}: {what} {float(data.control[bad[0]])!r} "
                        f"{data.control_unit} must be > 0")
    if data.pressure_err is not None:
        bad = np.flatnonzero(~(np.isfinite(data.pressure_err) & (data.pressure_err > 0)))
        if bad.size:
            raise DataError(f"{_where(data, bad[0], 'pressure_err_Pa')}: uncertainty {float(data.pressure_err[bad[0]])!r} Pa "
                            f"must be a finite number > 0")
    if data.order is not None:
        bad = np.flatnonzero(~np.isfinite(data.order))
        if bad.size:
            raise DataError(f"{_where(data, bad[0], 'order')}: value is not a finite number")
    seen: Dict[tuple, int] = {}
    for i, key in enumerate(zip(data.pressure.tolist(), data.control.tolist())):
        if key in seen:
            raise DataError(f"{_where(data, i, data.control_column)}: duplicate point (the same pressure and "
                            f"{data.control_column} as row {int(data.rows[seen[key]])})")
        seen[key] = i


def read_csv(path, columns: Optional[Mapping[str, str]] = None) -> PressureData:
    """Read measured points from a CSV file (header row, then one row per point).

    Parameters
    ----------
    path : str or Path
    columns : mapping, optional
        Standard column name -> the name used in the file, e.g. ``{"pressure_Pa": "dP"}``.

    Raises
    ------
    DataError
        Missing or ambiguous columns, non-numeric or non-finite values, wrong signs, duplicate
        points; the message names the row and the column.
    """
    path = pathlib.Path(path)
    mapping = dict(columns or {})
    unknown = sorted(set(mapping) - set(DEFAULT_COLUMNS))
    if unknown:
        raise DataError(f"unknown standard column(s) {unknown} in the column mapping; the standard names are "
                        f"{list(DEFAULT_COLUMNS)}")
    name_of = {standard: mapping.get(standard, standard) for standard in DEFAULT_COLUMNS}
    try:
        text = path.read_text()
    except OSError as exc:
        raise DataError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    reader = csv.reader(line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#"))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise DataError(f"{path}: the file is empty (expected a header row with {name_of['pressure_Pa']!r} and one "
                        f"of {[name_of[c] for c in CONTROL_COLUMNS]})") from None
    position = {h: k for k, h in enumerate(header)}
    if name_of["pressure_Pa"] not in position:
        raise DataError(f"{path}: missing column {name_of['pressure_Pa']!r} (pressure in Pa); the header has {header}")
    present = [c for c in CONTROL_COLUMNS if name_of[c] in position]
    if len(present) != 1:
        options = [name_of[c] for c in CONTROL_COLUMNS]
        if not present:
            raise DataError(f"{path}: missing the deformation column: one of {options}; the header has {header}")
        raise DataError(f"{path}: several deformation columns {[name_of[c] for c in present]}; give exactly one of {options}")
    wanted = ["pressure_Pa", present[0]] + [c for c in ("pressure_err_Pa", "order") if name_of[c] in position]
    values: Dict[str, list] = {c: [] for c in wanted}
    for row_number, row in enumerate(reader, start=1):
        for standard in wanted:
            column = name_of[standard]
            k = position[column]
            cell = row[k].strip() if k < len(row) else ""
            try:
                number = float(cell)
            except ValueError:
                raise DataError(f"{path}: row {row_number}, column {column!r}: {cell!r} is not a number") from None
            if not math.isfinite(number):
                raise DataError(f"{path}: row {row_number}, column {column!r}: {cell!r} is not a finite number")
            values[standard].append(number)
    if not values["pressure_Pa"]:
        raise DataError(f"{path}: no data rows after the header")
    return PressureData(
        pressure=np.array(values["pressure_Pa"]),
        control=np.array(values[present[0]]),
        kind=CONTROL_COLUMNS[present[0]][0],
        pressure_err=np.array(values["pressure_err_Pa"]) if "pressure_err_Pa" in values else None,
        order=np.array(values["order"]) if "order" in values else None,
        source=str(path),
    )


def write_csv(data: PressureData, path) -> pathlib.Path:
    """Write the points in the default column names (the inverse of :func:`read_csv`)."""
    path = pathlib.Path(path)
    columns = {"pressure_Pa": data.pressure, data.control_column: data.control}
    if data.pressure_err is not None:
        columns["pressure_err_Pa"] = data.pressure_err
    if data.order is not None:
        columns["order"] = data.order
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(list(columns))
        for row in zip(*columns.values()):
            writer.writerow([repr(float(v)) for v in row])
    return path


# ---------------------------------------------------------------------- units (the one boundary)
def reference_volume(rho):
    """V0/R0^3 of the reference sector on a capillary of ratio rho (``shells.geometry``); NaN for rho > 1.

    A trial R0 below Rn (rho > 1) has no reference sector: NaN, which the fits reject.
    """
    from shells.geometry import reference_volume as volume

    with np.errstate(invalid="ignore"):
        return volume(np.asarray(rho, dtype=float))


def reference_area(rho):
    """A0/R0^2 of the reference sector (``shells.geometry``); NaN for rho > 1."""
    from shells.geometry import reference_area as area

    with np.errstate(invalid="ignore"):
        return area(np.asarray(rho, dtype=float))


def nondimensional_control(kind: str, control, r0: float, rn: float):
    """The control of the shape equations, V/V0 or A/A0, from SI values (``area_stretch`` is returned as is)."""
    control = np.asarray(control, dtype=float)
    rho = rn / r0
    if kind == "volume":
        return control / (r0 ** 3 * reference_volume(rho))
    if kind == "area":
        return control / (r0 ** 2 * reference_area(rho))
    return control


def control_radius_derivative(kind: str, control, r0: float, rn: float):
    """d(nondimensional control)/dR0 at fixed SI control and Rn (1/m)."""
    t = nondimensional_control(kind, control, r0, rn)
    rho = rn / r0
    c = np.sqrt(1.0 - rho ** 2)
    if kind == "volume":  # V0 = R0^3 v0(rho), dv0/drho = -pi rho^3 / c, drho/dR0 = -rho/R0
        dlog = 3.0 - rho * (-np.pi * rho ** 3 / c) / reference_volume(rho)
        return -t / r0 * dlog
    if kind == "area":  # A0 = R0^2 a0(rho), da0/drho = -2 pi rho / c
        dlog = 2.0 - rho * (-2.0 * np.pi * rho / c) / reference_area(rho)
        return -t / r0 * dlog
    return np.zeros_like(t)


def pressure_scale(gamma0: float, r0: float) -> float:
    """DeltaP / DeltaP_hat = 2 gamma0 / R0 (Pa, for gamma0 in N/m and R0 in m)."""
    return 2.0 * gamma0 / r0
