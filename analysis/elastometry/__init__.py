"""Capillary pressure elastometry: fit skin moduli to measured pressure-volume data (SI units).

``data`` (CSV reading, validation, units), ``models`` (sphere, sector and full predictors),
``fitting`` (least squares with the exact Jacobian of the full model, uncertainties, profile
likelihood, model comparison across laws), ``synthetic`` (data of the full model with known
parameters).  See docs/elastometry.md.  A study package: ``shells`` is imported inside the
functions only.
"""
from __future__ import annotations

from .data import DataError, PressureData, read_csv, write_csv  # noqa: F401
from .fitting import (  # noqa: F401
    FIT_PARAMETERS,
    UNITS,
    FitResult,
    SmallStrainWarning,
    bootstrap,
    compare_laws,
    fit,
    predict,
    profile_interval,
    profile_intervals,
)
from .models import METHODS  # noqa: F401
from .synthetic import EXAMPLE, synthetic_data  # noqa: F401
