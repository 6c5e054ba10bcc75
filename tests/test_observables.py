"""Observables declared once in the shape model (shells/model.py) and carried along branches.

The contour length L and the apex height H are checked against exact values: the reference
sector (L = L0, H = 1 + sqrt(1 - rho^2)) for every law, and the exact spherical sector of the
Gibbs law at any area stretch (L = R psi_rim, H = R + sqrt(R^2 - rho^2) beyond the hemisphere).
"""
from __future__ import annotations

import numpy as np
import pytest

import shells
from shells import analytic

LAWS = [shells.Gibbs(alpha=1.0), shells.NeoHooke(alpha=3.0), shells.CompressibleNeoHooke(alpha=2.0),
        shells.Hooke(alpha=1.0), shells.NonlinearHooke(alpha=1.0)]


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.name)
@pytest.mark.parametrize("rho", [0.2, 0.8])
def test_reference_state_contour_length_and_apex_height(law, rho):
    sol = shells.solve(shells.Scene(law, rho), area_stretch=1.0)
    assert abs(sol.contour_length - (np.pi - np.arcsin(rho))) < 1e-13
    assert abs(sol.apex_height - (1.0 + np.sqrt(1.0 - rho ** 2))) < 1e-12  # rounding through the continuity chain


@pytest.mark.parametrize("rho,area", [(0.3, 2.5), (0.9, 1.8), (0.6, 0.8)])
def test_gibbs_sector_contour_length_and_apex_height(rho, area):
    sol = shells.solve(shells.Scene(shells.Gibbs(alpha=0.7), rho), area_stretch=area)
    radius = float(analytic.sector_radius(rho, area))
    half = np.arcsin(rho / radius)
    assert area > rho ** 2 / (1 + np.sqrt(1 - rho ** 2))  # beyond the hemisphere for these cases
    assert abs(sol.contour_length - radius * (np.pi - half)) < 1e-11
    assert abs(sol.apex_height - (radius + np.sqrt(radius ** 2 - rho ** 2))) < 1e-11


def test_observables_are_carried_along_a_branch_with_units():
    ds = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=1.5, deflate=False).dataset
    for name in ("contour_length", "apex_height"):
        assert name in ds and ds[name].attrs["units"] == "R0" and ds[name].attrs["long_name"]
        assert np.all(np.isfinite(ds[name].values))
    # inflation lengthens the meridian and raises the apex
    assert np.all(np.diff(ds.contour_length.values) > 0) and np.all(np.diff(ds.apex_height.values) > 0)
    i = int(np.argmax(ds.area_stretch.values))
    sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), area_stretch=float(ds.area_stretch[i]))
    assert abs(float(ds.contour_length[i]) - sol.contour_length) < 1e-8
