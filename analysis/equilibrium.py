"""The measures of one equilibrium: ``analysis.measures(solution)`` (paper Sec. 4.2).

Study module: it calls the solver layer (``shells``, imported inside the function) for the
refined solution of the error estimate and the rim values; the definitions, names and units
are those of the leaf module :mod:`analysis.anisotropy` (``MEASURES``), which are also the
variables recorded along ``point`` in every traced branch dataset.
"""
from __future__ import annotations

import xarray as xr

from .anisotropy import measures_dataset

__all__ = ["measures"]


def measures(solution) -> xr.Dataset:
    """The anisotropy-zone measures of an equilibrium, with an error estimate for each.

    Parameters
    ----------
    solution : shells.Solution
        A converged equilibrium (any control; the measures are those of its area stretch).

    Returns
    -------
    xarray.Dataset of scalars: every variable of :data:`analysis.anisotropy.MEASURES`
    (``lambda_s_cap``, ``s0_star``, ``anisotropy_rim_slope``, ``anisotropy_mean``,
    ``lambda_s_std``, ``lambda_phi_std``, ``contour_length``, ``Q``, ``Q_estimate``,
    ``exponential_misfit``), each with ``long_name`` and ``units`` and an error estimate
    ``<name>_error`` = |q(N) - q(2N)| from the solution on the mesh with every interval halved
    (the one behind ``solution.error_estimate``), plus ``area_stretch``, ``pressure``,
    ``volume_stretch`` and ``error_estimate`` (of the pressure).  Attributes: the scene and the
    discretisation.
    """
    from shells.measures import zone_measures
    from shells.solve import estimate_errors_at

    if not solution.converged:
        raise ValueError(f"measures of an unconverged solution: {solution.message}")
    disc, w, area = solution.discretised, solution.w, solution.area_stretch
    errors = estimate_errors_at(disc, w, area)
    solution._error = errors["pressure"]  # the same estimate solution.error_estimate computes
    values = zone_measures(disc, w, area, errors)
    extra = {
        "area_stretch": (area, {"long_name": "lambda_A = A/A0", "units": "1"}),
        "pressure": (solution.pressure, {"long_name": "normalised pressure DeltaP R0 / (2 gamma0)", "units": "1"}),
        "volume_stretch": (solution.volume_stretch, {"long_name": "V/V0", "units": "1"}),
        "error_estimate": (errors["pressure"], {"long_name": "a posteriori error estimate of pressure at fixed lambda_A (|P(N) - P(2N)|)", "units": "1"}),
    }
    attrs = dict(solution.scene.attrs())
    attrs.update({f"discretisation_{k}": v for k, v in disc.discretisation.attrs().items()})
    attrs["intervals"] = len(disc.nodes) - 1
    return measures_dataset(values, extra, attrs)
