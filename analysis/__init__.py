"""analysis: post-processing of droploon solutions and branch datasets.

Two kinds of modules (docs/architecture.md):

- *leaf modules* (NumPy/xarray only, never import ``shells``; ``shells`` may import them):
  ``anisotropy`` (mean anisotropy, spreads, lambda_s^cap, s0*, Q), ``critical`` (the
  critical-stretch extrapolation), ``stability`` (volume/pressure-control stability flags),
  ``scalings`` (saturation of lambda_s^cap across branches, power-law fits), ``maps`` (the Q
  and sphere-error maps of sweeps beside the paper's closed forms);
- *study modules* that produce datasets by calling the solvers, importing ``shells`` lazily
  inside their functions: ``paper`` (the data of the paper's figures), ``equilibrium``
  (``analysis.measures(solution)``), ``sweeps`` (``analysis.sweep``, ``analysis.merge_sweeps``).  They are not imported here; they and their public
  functions are loaded on first access (``analysis.paper``, ``analysis.measures``).
"""
from __future__ import annotations

import importlib

from .anisotropy import (  # noqa: F401
    MEASURES,
    anisotropy_dataset,
    anisotropy_parameter,
    decay_length,
    exponential_misfit,
    mean_anisotropy,
    measures_dataset,
    rim_stretch,
    stretch_spread,
    zone_parameter,
)
from .critical import critical_extrapolation  # noqa: F401
from .maps import map_data, paper_q_interpolated, paper_q_large, paper_q_small, q_map, sphere_error_map  # noqa: F401
from .scalings import (  # noqa: F401
    PowerLawFit,
    SaturationPoint,
    power_law_fit,
    power_law_fit_with_errors,
    saturation,
    saturation_point,
)
from .stability import Stability, pressure_volume_slope, stability_flags  # noqa: F401

STUDY_MODULES = ("paper", "equilibrium", "sweeps")
#: functions of study modules, loaded on first access: name -> module
STUDY_FUNCTIONS = {"measures": "equilibrium", "sweep": "sweeps", "merge_sweeps": "sweeps", "parse_values": "sweeps"}


def __getattr__(name):
    if name in STUDY_MODULES:
        return importlib.import_module(f".{name}", __name__)
    if name in STUDY_FUNCTIONS:
        return getattr(importlib.import_module(f".{STUDY_FUNCTIONS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
