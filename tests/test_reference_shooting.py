"""Self-checks of the reference shooting solver (tests/reference_shooting.py).

These checks use only exact solutions, internal consistency and limits; they never use the
collocation solver, which the shooting solver is meant to check.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from shells.laws import CompressibleNeoHooke, Gibbs, Hooke, NeoHooke, NonlinearHooke

try:  # tests/ on sys.path (pytest's default rootdir-relative import)
    import reference_shooting as rs
except ImportError:  # pragma: no cover - tests/ imported as a package
    from tests import reference_shooting as rs
import law_energies as energy
from reference_laws import ReferenceCap, ReferenceLaw, cap_volume

shoot_equilibrium = rs.shoot_equilibrium

LOCAL_LAWS = [
    NeoHooke(1.0),
    Hooke(1.0),
    NonlinearHooke(1.0),
    CompressibleNeoHooke(1.0, shear_to_lame=0.3),
]


def _law_id(law):
    return type(law).__name__


# ----------------------------------------------------------------------------- exact solution
@pytest.mark.parametrize("rho", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("law", LOCAL_LAWS, ids=_law_id)
def test_reference_state_is_the_unit_sphere(law, rho):
    """lambda_A = 1: the undeformed sphere, DeltaP_hat = 1, lambda0 = 1."""
    res = shoot_equilibrium(law, rho, 1.0)
    assert res.converged, res.message
    assert abs(res.pressure - 1.0) < 1e-11
    assert abs(res.apex_stretch - 1.0) < 1e-11
    assert abs(res.apex_stress - 1.0) < 1e-11
    assert abs(res.volume_stretch - 1.0) < 1e-11
    assert abs(res.rim_lambda_s - 1.0) < 1e-11
    assert abs(res.rim_psi - ReferenceCap(rho).length) < 1e-11
    s0 = np.linspace(0.0, ReferenceCap(rho).length, 201)
    prof = res.profile(s0)
    np.testing.assert_allclose(prof["r"], np.sin(s0), atol=1e-11)
    np.testing.assert_allclose(prof["z"], 1.0 - np.cos(s0), atol=1e-11)
    np.testing.assert_allclose(prof["psi"], s0, atol=1e-11)


def test_gibbs_is_rejected():
    with pytest.raises(TypeError):
        shoot_equilibrium(Gibbs(1.0), 0.5, 1.2)


# ----------------------------------------------------------------------------- apex series
@pytest.mark.parametrize(
    "law",
    [NeoHooke(3.0), Hooke(2.0, shear_ratio=0.7), NonlinearHooke(1.0, poisson=0.2),
     CompressibleNeoHooke(2.0, shear_to_lame=0.4)],
    ids=_law_id,
)
def test_apex_series_satisfies_the_shape_equations(law):
    """The truncated series leaves a residual O(s0^3) in (lp', w', ls') (the O(s0) terms vanish)."""
    cons = rs._Constitutive(law)
    ode = rs._ShapeODE(cons, ReferenceCap(0.5))
    a, dp = 1.3, 2.7
    ser = rs._ApexSeries.build(cons, a, dp)
    errs = []
    for s in (0.02, 0.01):
        series_derivative = np.array([2 * ser.p2 * s, 2 * ser.b3 * s, 2 * ser.l2 * s])
        rhs = np.array(ode.rhs(s, ser.state(s), dp))[:3]
        errs.append(np.abs(rhs - series_derivative))
    ratio = errs[0] / errs[1]
    np.testing.assert_allclose(ratio, 8.0, rtol=0.01)  # halving s0 divides it by 2^3
    assert np.all(errs[1] < 1e-6)


@pytest.mark.parametrize("law", LOCAL_LAWS, ids=_law_id)
def test_complex_step_tangent_matches_finite_differences(law):
    cons = rs._Constitutive(law)
    ls, lp, h = 1.2, 0.9, 1e-6
    _, _, ds_dls, ds_dlp, dp_dls, dp_dlp = cons.tangent(ls, lp)
    fd = [
        (cons.stress(ls + h, lp)[0] - cons.stress(ls - h, lp)[0]) / (2 * h),
        (cons.stress(ls, lp + h)[0] - cons.stress(ls, lp - h)[0]) / (2 * h),
        (cons.stress(ls + h, lp)[1] - cons.stress(ls - h, lp)[1]) / (2 * h),
        (cons.stress(ls, lp + h)[1] - cons.stress(ls, lp - h)[1]) / (2 * h),
    ]
    np.testing.assert_allclose([ds_dls, ds_dlp, dp_dls, dp_dlp], fd, rtol=1e-8, atol=1e-9)


# ----------------------------------------------------------------------------- accuracy
ACCURACY_CASES = [
    (NeoHooke(1.0), 0.5, 1.5),
    (NeoHooke(10.0), 0.1, 3.0),
    (Hooke(1.0), 0.9, 0.9),
    (NonlinearHooke(1.0), 0.5, 2.0),
    (CompressibleNeoHooke(1.0, shear_to_lame=0.3), 0.5, 2.0),
]


@pytest.mark.parametrize(
    "law, rho, lam", ACCURACY_CASES, ids=[f"{_law_id(c[0])}-{c[1]}-{c[2]}" for c in ACCURACY_CASES]
)
def test_first_integral_and_boundary_conditions(law, rho, lam):
    """sigma_s sin psi = DP r / 2 (axial force balance), r(L0) = rho, A/A0 = lambda_A."""
    res = shoot_equilibrium(law, rho, lam)
    assert res.converged, res.message
    assert res.min_tension > 0.0
    tension_scale = max(1.0, abs(res.apex_stress))
    assert res.first_integral_error < 1e-10 * tension_scale
    sector = ReferenceCap(rho)
    s0 = np.linspace(0.0, sector.length, 20001)
    prof = res.profile(s0)
    assert abs(prof["r"][-1] - rho) < 1e-11
    # area from the profile (Simpson), an independent quadrature of A = 2 pi int r ls ds0
    from scipy.integrate import simpson

    area = 2.0 * math.pi * simpson(prof["r"] * prof["lambda_s"], x=s0)
    assert abs(area / sector.area - lam) < 1e-9
    # the profile is continuous across the shooting nodes
    nodes = np.linspace(0.0, sector.length, res.segments + 1)[1:-1]
    for key in ("r", "psi", "lambda_s", "z"):
        left, right = res.profile(nodes * (1 - 1e-13))[key], res.profile(nodes * (1 + 1e-13))[key]
        np.testing.assert_allclose(left, right, atol=1e-10)


@pytest.mark.parametrize("law, rho, lam", ACCURACY_CASES[:2], ids=["nh1", "nh10"])
def test_self_convergence(law, rho, lam):
    """Tightening the tolerances (and changing eps, M) moves the pressure by < 1e-10 relative."""
    base = shoot_equilibrium(law, rho, lam)
    assert base.converged, base.message
    variants = [
        dict(rtol=1e-13, atol=1e-14, guess=base),
        dict(apex_offset=1e-3, guess=base),
        dict(segments=5),
    ]
    for kw in variants:
        res = shoot_equilibrium(law, rho, lam, **kw)
        assert res.converged, (kw, res.message)
        assert abs(res.pressure / base.pressure - 1.0) < 1e-10, kw
        assert abs(res.volume_stretch / base.volume_stretch - 1.0) < 1e-10, kw
        assert abs(res.apex_stretch / base.apex_stretch - 1.0) < 1e-10, kw


# ----------------------------------------------------------------------------- limits
def test_small_capillary_tends_to_the_free_sphere():
    """rho -> 0: DeltaP_hat -> sigma_sphere(lambda_A) / sqrt(lambda_A), the gap shrinking ~ rho^2."""
    law, lam = NeoHooke(1.0), 1.5
    sphere = float(law.sphere_tension_from_area(lam)) / math.sqrt(lam)
    gaps = []
    for rho in (0.05, 0.02, 0.01):
        res = shoot_equilibrium(law, rho, lam)
        assert res.converged, res.message
        gaps.append(abs(res.pressure - sphere))
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[1] / gaps[0] < 0.3 and gaps[2] / gaps[1] < 0.4  # ~ (2/5)^2 and (1/2)^2
    assert gaps[2] < 1e-4 * sphere


def test_close_to_the_spherical_sector_approximation():
    """alpha = 1, rho = 0.5, lambda_A = 1.5: within a few percent of the sector (sanity only)."""
    law, rho, lam = NeoHooke(1.0), 0.5, 1.5
    res = shoot_equilibrium(law, rho, lam)
    assert res.converged, res.message
    _, pressure, volume = rs.sector_guess(law, rho, lam)
    assert abs(res.pressure / pressure - 1.0) < 0.03
    assert abs(res.volume_stretch / volume - 1.0) < 0.03
    assert res.pressure != pytest.approx(pressure, rel=1e-4)  # but not equal: shear near the rim


def test_deflated_state_is_independent_of_the_path():
    """lambda_A = 0.7 at rho = 0.9 (the sector start may need marching from lambda_A = 1)
    equals the solution continued from a neighbouring state."""
    law, rho = NeoHooke(1.0), 0.9
    direct = shoot_equilibrium(law, rho, 0.7)
    assert direct.converged, direct.message
    neighbour = shoot_equilibrium(law, rho, 0.72, guess=shoot_equilibrium(law, rho, 0.75))
    assert neighbour.converged, neighbour.message
    continued = shoot_equilibrium(law, rho, 0.7, guess=neighbour)
    assert continued.converged and continued.marching_steps == 0, continued.message
    assert abs(continued.pressure / direct.pressure - 1.0) < 1e-10
    assert direct.min_tension > 0.0


# ----------------------------------------------------------------------------- own laws and geometry
STRETCH_PAIRS = [(1.0, 1.0), (1.3, 0.9), (0.95, 1.2), (2.5, 1.7), (1.1, 3.0)]


@pytest.mark.parametrize("law", LOCAL_LAWS + [CompressibleNeoHooke(10.0, shear_to_lame=2.0), NonlinearHooke(3.0, poisson=-0.4),
                                               Hooke(2.0, shear_ratio=0.7)], ids=_law_id)
def test_reference_tensions_are_derivatives_of_the_energies(law):
    """The hand-derived tensions of tests/reference_laws.py against the energies, differentiated numerically."""
    ref = ReferenceLaw(law)
    for ls, lp in STRETCH_PAIRS:
        expected = energy.tensions(law, ls, lp)
        got = [float(v) for v in ref.tensions(ls, lp)]
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-9), (ls, lp)


def test_reference_thickness_stretch_solves_the_stationarity_condition():
    g = 0.3
    d = np.array([0.5, 0.9, 1.0, 1.7, 4.0])
    c = ReferenceLaw(CompressibleNeoHooke(1.0, shear_to_lame=g)).thickness(d, np.ones_like(d))
    assert np.max(np.abs(c - 1.0 + np.log(d * np.sqrt(c)) / g)) < 1e-14
    assert np.allclose([energy.thickness_c33(g, x, 1.0) for x in d], c, rtol=1e-13)


def test_second_method_does_not_use_the_package_law(monkeypatch):
    """A wrong package law (neo-Hooke plus 0.3 G (ls - lp)^2) leaves the shooting solution unchanged."""
    law = NeoHooke(2.0)
    before = shoot_equilibrium(law, 0.5, 1.8)
    original = NeoHooke.stress_expr

    def wrong(self, ls, lp, params, aux=None):
        ss, sp = original(self, ls, lp, params, aux)
        extra = 0.3 * self.alpha / 3.0 * (ls - lp) ** 2
        return ss + extra, sp + extra

    monkeypatch.setattr(NeoHooke, "stress_expr", wrong)
    after = shoot_equilibrium(law, 0.5, 1.8)
    assert before.converged and after.converged
    assert after.pressure == before.pressure and after.volume_stretch == before.volume_stretch


@pytest.mark.parametrize("rho", [0.01, 0.3, 0.9])
def test_reference_cap_against_quadrature(rho):
    """A0 = 2 pi int_0^L0 sin s0 ds0 and V0 = pi int r0^2 dz0, by Gauss-Legendre quadrature."""
    cap = ReferenceCap(rho)
    x, w = np.polynomial.legendre.leggauss(60)
    s0 = 0.5 * cap.length * (x + 1.0)
    w = 0.5 * cap.length * w
    assert np.sum(w * 2.0 * np.pi * np.sin(s0)) == pytest.approx(cap.area, rel=1e-13)
    assert np.sum(w * np.pi * np.sin(s0) ** 2 * np.sin(s0)) == pytest.approx(cap.volume, rel=1e-13)
    assert math.sin(cap.length) == pytest.approx(rho, rel=1e-13)
    # the unit sphere through the rim, larger side: the reference volume again
    assert cap_volume(1.0, rho, larger=True) == pytest.approx(cap.volume, rel=1e-13)


def test_package_geometry_agrees_with_the_second_method():
    from shells.geometry import ReferenceSector

    for rho in (0.05, 0.5, 0.95):
        ours, pkg = ReferenceCap(rho), ReferenceSector(rho)
        for name in ("length", "area", "volume", "cos_rim", "flat_area_stretch"):
            assert getattr(pkg, name) == pytest.approx(getattr(ours, name), rel=1e-14), name
