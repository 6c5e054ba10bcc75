"""The collocation BVP against the independent shooting solver (tests/reference_shooting.py)."""
import numpy as np
import pytest
from reference_shooting import shoot_equilibrium

import shells

GRID = [(a, r, l) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9) for l in (0.9, 1.5, 3.0)]


@pytest.mark.parametrize("alpha,rho,area_stretch", GRID)
def test_collocation_agrees_with_shooting_on_the_paper_grid(alpha, rho, area_stretch):
    law = shells.NeoHooke(alpha=alpha)
    scene = shells.Scene(law, rho)
    if law.sphere_tension_from_area(area_stretch) <= 0:
        # alpha = 10, lambda_A = 0.9 lies below the critical stretch (~0.9163): the skin would be
        # compressed; no tensile equilibrium exists and both methods must say so
        with pytest.raises(shells.ConvergenceError, match="critical stretch"):
            shells.solve(scene, area_stretch=area_stretch)
        assert not shoot_equilibrium(law, rho, area_stretch, max_nfev=200000).converged
        return
    reference = shoot_equilibrium(law, rho, area_stretch)
    assert reference.converged, reference.message
    sol = shells.solve(scene, area_stretch=area_stretch)
    assert abs(sol.pressure - reference.pressure) <= 1e-8 * abs(reference.pressure)
    assert abs(sol.volume_stretch - reference.volume_stretch) <= 1e-8 * reference.volume_stretch
    assert abs(sol.apex_stress - reference.apex_stress) <= 1e-7 * abs(reference.apex_stress)


@pytest.mark.parametrize("law", [shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.5), shells.Hooke(alpha=2.0),
                                 shells.NonlinearHooke(alpha=2.0, poisson=0.3)], ids=lambda l: l.name)
def test_other_laws_agree_with_shooting(law):
    for rho, area_stretch in [(0.5, 1.4), (0.9, 2.0)]:
        reference = shoot_equilibrium(law, rho, area_stretch)
        sol = shells.solve(shells.Scene(law, rho), area_stretch=area_stretch)
        assert abs(sol.pressure - reference.pressure) <= 1e-8 * abs(reference.pressure)


def test_profiles_agree_with_shooting():
    """Profile values (collocation stage values, order d + 1) converge to the shooting profile."""
    law = shells.NeoHooke(alpha=10.0)
    reference = shoot_equilibrium(law, 0.5, 2.0)

    def worst(intervals):
        sol = shells.solve(shells.Scene(law, 0.5), area_stretch=2.0, discretisation=shells.Discretisation(intervals))
        prof = sol.profile
        ref_profile = reference.profile(prof.s0.values)
        return {n: np.max(np.abs(prof[n].values - ref_profile[n])) for n in ("r", "z", "psi", "lambda_s", "lambda_phi", "sigma_s")}

    coarse, fine = worst(32), worst(64)
    for name in coarse:
        assert coarse[name] < 1e-6, name
        assert fine[name] < max(coarse[name] / 16, 1e-10), name  # stage order d + 1 = 5
