"""Synthetic measurements from the full shape equations with known parameters and seeded noise.

Used by ``droploon fit --example`` and by the tests: the points are computed at prescribed
area stretches (an inflation up to ``stretch_max`` across the pressure maximum, then a deflation
down to ``stretch_min``), converted to SI (V = V/V0 * R0^3 v0(rho), DeltaP = 2 gamma0/R0 *
DeltaP_hat) and Gaussian noise of standard deviation ``noise`` Pa is added to the pressures.
"""
from __future__ import annotations

from typing import Dict, Optional

import numpy as np

from .data import PressureData, pressure_scale, reference_area, reference_volume
from .models import make_law

__all__ = ["synthetic_data", "EXAMPLE"]

#: the built-in example of ``droploon fit --example``: a neo-Hookean skin (alpha = 10) on a
#: capillary of radius 0.42 mm, 0.5 Pa noise (about 0.3 % of the pressures)
EXAMPLE = dict(model="neo-hooke", K=0.3, gamma0=0.03, r0=1.0e-3, rn=4.2e-4, stretch_min=0.95, stretch_max=3.0,
               inflation=30, deflation=20, noise=0.5, seed=1)


def synthetic_data(model: str = "neo-hooke", K: float = 0.3, gamma0: float = 0.03, r0: float = 1e-3, rn: float = 4.2e-4,
                   *, stretch_min: float = 0.95, stretch_max: float = 3.0, inflation: int = 30, deflation: int = 20,
                   noise: float = 0.0, seed: Optional[int] = 0, kind: str = "volume",
                   law_parameters: Optional[Dict[str, float]] = None, relative_error: bool = True) -> PressureData:
    """Points of the full model (SI) with ``noise`` Pa of Gaussian noise on the pressures.

    Inflation from ``stretch_min`` to ``stretch_max`` (``inflation`` points, geometric in
    lambda_A), then deflation back to ``stretch_min`` (``deflation`` points, shifted by half a
    step so that no point is repeated); ``order`` numbers the sequence.  With noise > 0 the
    column ``pressure_err_Pa`` holds ``noise`` (the stated uncertainty).
    """
    import shells

    law = make_law(model, K / gamma0, law_parameters)
    scene = shells.Scene(law, capillary_ratio=rn / r0)
    up = np.geomspace(stretch_min, stretch_max, inflation)
    ratio = (stretch_max / stretch_min) ** (1.0 / max(deflation, 1))
    down = stretch_max / ratio ** (np.arange(deflation) + 0.5)
    stretches = np.concatenate([up, down])
    pressures, volumes = [], []
    previous = None
    for x in stretches:
        sol = shells.solve(scene, area_stretch=float(x), tol=1e-13, initial=previous if previous is not None else None,
                           raise_on_failure=False)
        if not sol.converged:
            sol = shells.solve(scene, area_stretch=float(x), tol=1e-13)
        previous = sol
        pressures.append(sol.pressure)
        volumes.append(sol.volume_stretch)
    scale = pressure_scale(gamma0, r0)
    pressure = scale * np.array(pressures)
    rng = np.random.default_rng(seed)
    if noise > 0:
        pressure = pressure + rng.normal(0.0, noise, pressure.size)
    rho = rn / r0
    if kind == "volume":
        control = np.array(volumes) * r0 ** 3 * reference_volume(rho)
    elif kind == "area":
        control = stretches * r0 ** 2 * reference_area(rho)
    else:
        control = stretches
    return PressureData(pressure, control, kind, np.full(pressure.size, noise) if noise > 0 else None,
                        np.arange(1, pressure.size + 1, dtype=float), source=f"synthetic {model} data")
