"""analysis: post-processing of droploon solutions and branch datasets.

Two kinds of modules (docs/architecture.md):

- *leaf modules* (NumPy/xarray only, never import ``shells``; ``shells`` may import them):
  ``anisotropy`` (mean anisotropy, spreads, lambda_s^cap, s0*, Q), ``critical`` (the
  critical-stretch extrapolation), ``stability`` (volume/pressure-control stability flags),
  ``scalings`` (saturation of lambda_s^cap across branches, power-law fits);
- *study modules* that produce datasets by calling the solvers, importing ``shells`` lazily
  inside their functions: ``paper`` (the data of the paper's figures).  They are not imported
  here; ``analysis.paper`` is loaded on first access.
"""
from __future__ import annotations

import importlib

from .anisotropy import (  # noqa: F401
    anisotropy_dataset,
    anisotropy_parameter,
    decay_length,
    mean_anisotropy,
    rim_stretch,
    stretch_spread,
)
from .critical import critical_extrapolation  # noqa: F401
from .scalings import SaturationPoint, power_law_fit, saturation, saturation_point  # noqa: F401
from .stability import Stability, pressure_volume_slope, stability_flags  # noqa: F401

STUDY_MODULES = ("paper",)


def __getattr__(name):
    if name in STUDY_MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
