"""Tests of shells.analytic: closed forms against independent numerical routes, the
spherical-sector geometry, the annex relations and the errata of docs/errata.md.

Independent routes used here (none restates the package's formulas): the laws derived again
from their strain energies (tests/law_energies.py), root finding and maximisation on them, the
elementary cap geometry written below, virtual work (DeltaP = dE/dV), exact values and limits.
``test_wrong_closed_form_is_caught`` shows that the checks fail for wrong closed forms.
"""
import math

import law_energies as energy
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

from shells import analytic as an
from shells.geometry import ReferenceSector, sector_area
from shells.laws import CompressibleNeoHooke, Gibbs, Hooke, NeoHooke, NonlinearHooke

ALPHAS = (0.03, 0.2, 0.5, 0.9, 2.0, 15.0)
RHOS = (0.05, 0.3, 0.6, 0.9)
CLOSED = (Gibbs, NeoHooke, Hooke, NonlinearHooke)
RTOL = 4 * np.finfo(float).eps  # the smallest rtol brentq accepts


def all_laws(alpha):
    return [Gibbs(alpha), NeoHooke(alpha), Hooke(alpha), NonlinearHooke(alpha),
            CompressibleNeoHooke(alpha, shear_to_lame=0.2)]


def cap(rho, theta):
    """(A/A0, V, R) of the spherical cap on the rim rho with polar opening angle theta.

    R sin(theta) = rho, height h = R (1 - cos theta), A = 2 pi R h, V = pi h^2 (3R - h)/3; theta > pi/2
    is larger than a hemisphere.  A0 = 2 pi (1 + sqrt(1 - rho^2)) (the reference sector, R = 1).
    """
    radius = rho / math.sin(theta)
    h = radius * (1.0 - math.cos(theta))
    a0 = 2.0 * math.pi * (1.0 + math.sqrt(1.0 - rho ** 2))
    return 2.0 * math.pi * radius * h / a0, math.pi * h ** 2 * (3.0 * radius - h) / 3.0, radius


def cap_area(rho, radius):
    """A/A0 of the cap of radius R >= rho larger than a hemisphere."""
    return cap(rho, math.pi - math.asin(min(rho / radius, 1.0)))[0]


def angle_of_area(rho, area_stretch):
    """The opening angle of the cap with area lambda_A A0, by root finding (A increases with theta)."""
    return brentq(lambda t: cap(rho, t)[0] - area_stretch, 1e-9, math.pi - 1e-9, xtol=1e-15, rtol=RTOL)


def radius_of_area(rho, area_stretch):
    """The cap radius with area lambda_A A0 (either side of the hemisphere), not the package's inversion."""
    return cap(rho, angle_of_area(rho, area_stretch))[2]


def pressure_by_virtual_work(rho, area_stretch, tension):
    """DeltaP_hat = (1/2) sigma dA/dV of a cap carrying the uniform isotropic tension sigma (dE = sigma dA)."""
    theta = angle_of_area(rho, area_stretch)
    a0 = 2.0 * math.pi * (1.0 + math.sqrt(1.0 - rho ** 2))
    step = 1e-3 * min(theta, math.pi - theta) / theta  # the cap varies on the scale of pi - theta near pi
    da = energy.derivative(lambda t: a0 * cap(rho, t)[0], theta, rel_step=step)
    dv = energy.derivative(lambda t: cap(rho, t)[1], theta, rel_step=step)
    return 0.5 * tension * da / dv


def maximise(fun, lo, hi):
    """Independent maximiser (bounded Brent on -fun in log lambda_A)."""
    res = minimize_scalar(lambda u: -fun(math.exp(u)), bounds=(math.log(lo), math.log(hi)),
                          method="bounded", options={"xatol": 1e-12})
    return math.exp(res.x), -res.fun


# ============================================================================ spheres
def energy_laws(alpha):
    return [Gibbs(alpha), NeoHooke(alpha), Hooke(alpha), Hooke(alpha, shear_ratio=0.7), NonlinearHooke(alpha),
            NonlinearHooke(alpha, poisson=-0.4), CompressibleNeoHooke(alpha, shear_to_lame=0.2),
            CompressibleNeoHooke(alpha, shear_to_lame=3.0)]


def law_id(law):
    return f"{law.name}-{'-'.join(f'{v:g}' for v in law.parameter_vector())}"


def methods(law, quantity):
    """'auto' and 'numeric', and 'closed' where the law has that closed form."""
    return ("auto", "numeric") + (("closed",) if law.has_closed_form(quantity) else ())


def energy_critical(law):
    """Largest lambda_A < 1 where the energy-derived sphere tension changes sign (nan if none above 1e-300).

    A sign change is a tension below -1e-9 (beyond the rounding of the differentiated energy:
    Hooke with alpha = 1/2 has sigma = sqrt(lambda_A) > 0, which rounds to +-1e-16 near 0).
    """
    grid = np.geomspace(1.0, 1e-300, 601)
    previous = 1.0
    for x in grid[1:]:
        if energy.sphere_tension(law, x) < -1e-9:
            return brentq(lambda v: energy.sphere_tension(law, v), x, previous, xtol=1e-300, rtol=RTOL)
        previous = x
    return math.nan


def energy_max(law, lower):
    """lambda_A of the sphere pressure maximum from the energy-derived tension: root of 2 x sigma' - sigma.

    nan when the pressure has no strict interior maximum on (lower, 1e4) (a constant pressure,
    Hooke with alpha = 1/2, gives sign changes of rounding noise) or still increases at 1e4.
    """
    def slope(x):  # of the sign of d(sigma/sqrt(x))/dx
        return 2.0 * x * energy.sphere_tension_slope(law, x) - energy.sphere_tension(law, x)

    def pressure(x):
        return energy.sphere_tension(law, x) / math.sqrt(x)

    lo = lower * (1 + 1e-6) if lower > 0 else 1e-6
    grid = np.geomspace(lo, 1e4, 121)
    values = np.array([slope(x) for x in grid])
    if values[-1] > 0:
        return math.nan
    for k in np.nonzero((values[:-1] > 0) & (values[1:] <= 0))[0]:
        xm = brentq(slope, grid[k], grid[k + 1], xtol=1e-300, rtol=RTOL)
        around = max(pressure(grid[max(k - 1, 0)]), pressure(grid[min(k + 2, grid.size - 1)]))
        if pressure(xm) - around > 1e-9 * abs(pressure(xm)):
            return xm
    return math.nan


def check_sphere_against_energy(law):
    """Every sphere relation of shells.analytic against the law derived again from its energy."""
    scale = 1.0 + law.alpha
    x = np.array([0.3, 0.7, 1.0, 1.6, 4.0])
    sigma = np.array([energy.sphere_tension(law, v) for v in x])
    np.testing.assert_allclose(an.sphere_pressure(law, x), sigma / np.sqrt(x), rtol=1e-10, atol=1e-11 * scale)
    slope = np.array([energy.sphere_tension_slope(law, v) for v in x])
    for method in methods(law, "sphere_tension_derivative"):
        np.testing.assert_allclose(an.sphere_tension_derivative(law, x, method), slope, rtol=1e-6, atol=1e-8 * scale)
    xc = energy_critical(law)
    for method in methods(law, "sphere_critical_area_stretch"):
        got = an.sphere_critical_area_stretch(law, method)
        assert (math.isnan(got) and math.isnan(xc)) or got == pytest.approx(xc, rel=1e-9), (method, got, xc)
    xm = energy_max(law, 0.0 if math.isnan(xc) else xc)
    for method in methods(law, "sphere_max_pressure_area_stretch"):
        got = an.sphere_max_pressure_area_stretch(law, method)
        assert (math.isnan(got) and math.isnan(xm)) or got == pytest.approx(xm, rel=1e-7), (method, got, xm)
        if not math.isnan(xm):
            pm = energy.sphere_tension(law, xm) / math.sqrt(xm)
            assert an.sphere_max_pressure(law, method) == pytest.approx(pm, rel=1e-10)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_sphere_relations_from_the_strain_energy(alpha):
    for law in energy_laws(alpha):
        check_sphere_against_energy(law)


def check_closed_vs_numeric(law):
    """The law's closed forms against the numerical route (AD of the law's stress_expr + brentq)."""
    for quantity, fun in [("sphere_critical_area_stretch", an.sphere_critical_area_stretch),
                          ("sphere_max_pressure_area_stretch", an.sphere_max_pressure_area_stretch),
                          ("sphere_max_pressure_area_stretch", an.sphere_max_pressure)]:
        assert law.has_closed_form(quantity)
        closed, numeric = fun(law, "closed"), fun(law, "numeric")
        if math.isnan(closed):
            assert math.isnan(numeric)
        else:
            assert numeric == pytest.approx(closed, rel=1e-12)


@pytest.mark.parametrize("cls", CLOSED)
@pytest.mark.parametrize("alpha", ALPHAS)
def test_closed_forms_match_numerical_route(cls, alpha):
    check_closed_vs_numeric(cls(alpha))


@pytest.mark.parametrize("cls", CLOSED)
@pytest.mark.parametrize("alpha", ALPHAS)
def test_critical_stretch_zeroes_the_pressure(cls, alpha):
    law = cls(alpha)
    xc = an.sphere_critical_area_stretch(law)
    if math.isnan(xc):
        # no zero: the tension stays positive down to lambda_A -> 0
        assert cls is Hooke and alpha <= 0.5
        assert np.all(an.sphere_pressure(law, np.geomspace(1e-12, 1.0, 50)) > 0)
        return
    assert abs(energy.sphere_tension(law, xc)) < 1e-10 * (1 + alpha)  # the law from its energy
    assert an.sphere_pressure(law, xc * (1 + 1e-6)) > 0 > an.sphere_pressure(law, xc * (1 - 1e-6))


@pytest.mark.parametrize("alpha", ALPHAS)
def test_max_pressure_against_bounded_maximiser(alpha):
    for law in all_laws(alpha):
        xm = an.sphere_max_pressure_area_stretch(law)
        if math.isnan(xm):
            assert isinstance(law, Hooke)
            continue
        xc = an.sphere_critical_area_stretch(law)
        x_opt, p_opt = maximise(lambda x: float(an.sphere_pressure(law, x)), xc * 1.0001, 1e3)
        assert x_opt == pytest.approx(xm, rel=1e-5)
        assert an.sphere_max_pressure(law) == pytest.approx(p_opt, rel=1e-12)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_table1_ratio_relations(alpha):
    # consequences of Table 1 obtained from the numerical route only
    def ratio(law):
        return (an.sphere_max_pressure_area_stretch(law, "numeric")
                / an.sphere_critical_area_stretch(law, "numeric"))

    assert ratio(Gibbs(alpha)) == pytest.approx(math.e ** 2, rel=1e-12)
    assert ratio(NeoHooke(alpha)) == pytest.approx(7 ** (1 / 3), rel=1e-12)
    assert ratio(NonlinearHooke(alpha)) == pytest.approx(4.0, rel=1e-12)  # lambda_m = 2 lambda_c


@pytest.mark.parametrize("alpha", ALPHAS)
def test_hooke_has_no_pressure_maximum(alpha):
    law = Hooke(alpha)
    x = np.geomspace(1e-3, 1e6, 400)
    p = an.sphere_pressure(law, x)
    dp = np.diff(p)
    if alpha > 0.5:
        assert np.all(dp > 0)
    elif alpha < 0.5:
        assert np.all(dp < 0)
    assert math.isnan(an.sphere_max_pressure_area_stretch(law, "numeric"))
    assert math.isnan(an.sphere_max_pressure(law))


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("g", [0.0, 0.2, 3.0])
def test_compressible_neo_hooke_numerical_route(alpha, g):
    law = CompressibleNeoHooke(alpha, shear_to_lame=g)
    xc = an.sphere_critical_area_stretch(law)
    # independent route without Lambert's W: sigma = 1 + G h0 (1 - C33/x) = 0 gives
    # C33 = x (1 + G h0)/G h0, and the plane-stress condition ln(C33 x^2) = 2 g (1 - C33) is a
    # scalar equation in x with an increasing left-hand side
    gh = alpha * (1 + 2 * g) / (3 + 2 * g)
    k = (1 + gh) / gh
    x_ref = brentq(lambda v: math.log(k * v ** 3) - 2 * g * (1 - k * v), 1e-8, 1.0, xtol=1e-300, rtol=RTOL)
    assert xc == pytest.approx(x_ref, rel=1e-12)
    if g == 0.0:  # the incompressible limit is the neo-Hookean closed form
        assert xc == pytest.approx((alpha / (alpha + 3)) ** (1 / 3), rel=1e-12)
        assert an.sphere_max_pressure_area_stretch(law) == pytest.approx((7 * alpha / (alpha + 3)) ** (1 / 3), rel=1e-12)
    # the hand-derived derivative (implicit differentiation of C33) vs CasADi AD
    x = np.array([0.4, 1.0, 2.5])
    np.testing.assert_allclose(an.sphere_tension_derivative(law, x, "closed"),
                               an.sphere_tension_derivative(law, x, "numeric"), rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.1, 3.0])
def test_tension_derivatives_closed_vs_ad_vs_finite_differences(alpha):
    x = np.array([0.3, 0.8, 1.0, 1.9, 6.0])
    h = 1e-6 * x
    for law in all_laws(alpha):
        closed = an.sphere_tension_derivative(law, x, "closed")
        ad = an.sphere_tension_derivative(law, x, "numeric")
        fd = (law.sphere_tension_from_area(x + h) - law.sphere_tension_from_area(x - h)) / (2 * h)
        np.testing.assert_allclose(closed, ad, rtol=1e-12)
        np.testing.assert_allclose(closed, fd, rtol=1e-7)


def test_sphere_pressure_is_vectorised_and_validated():
    law = NeoHooke(1.0)
    x = np.array([[0.7, 1.0], [1.5, 3.0]])
    p = an.sphere_pressure(law, x)
    assert p.shape == (2, 2)
    assert p[0, 1] == 1.0
    expected = [[energy.sphere_tension(law, v) / math.sqrt(v) for v in row] for row in x]
    np.testing.assert_allclose(p, expected, rtol=1e-11)
    with pytest.raises(ValueError, match="area_stretch"):
        an.sphere_pressure(law, -1.0)
    with pytest.raises(ValueError, match="method"):
        an.sphere_critical_area_stretch(law, "exact")
    with pytest.raises(ValueError, match="closed form"):
        an.sphere_critical_area_stretch(CompressibleNeoHooke(1.0), "closed")


# ============================================================================ sector geometry
@pytest.mark.parametrize("rho", RHOS)
def test_sector_radius_reproduces_area_on_both_sides_of_hemisphere(rho):
    ref = ReferenceSector(rho)
    x_h, x_f = ref.hemisphere_area_stretch, ref.flat_area_stretch
    small = x_f + (x_h - x_f) * np.array([1e-3, 0.1, 0.5, 0.9])  # smaller than a hemisphere
    large = x_h * np.array([1.01, 1.2, 3.0]) + np.array([0.0, 0.0, 5.0])
    for xs, larger in ((small, False), (large, True)):
        r = an.sector_radius(rho, xs)
        assert np.all(r >= rho * (1 - 1e-15))
        np.testing.assert_allclose(sector_area(r, rho, larger) / ref.area, xs, rtol=1e-9)
    assert an.sector_radius(rho, x_h) == pytest.approx(rho, rel=1e-14)  # the hemisphere
    assert an.sector_radius(rho, 1.0) == pytest.approx(1.0, rel=1e-15)  # the reference sector
    # R is minimal at the hemisphere and diverges towards the flat disc
    assert an.sector_radius(rho, x_f * (1 + 1e-8)) > 1e3 * rho


@pytest.mark.parametrize("rho", RHOS)
def test_sector_radius_rejects_flat_disc(rho):
    x_f = ReferenceSector(rho).flat_area_stretch
    for bad in (x_f, 0.5 * x_f):
        with pytest.raises(ValueError, match="flat-disc"):
            an.sector_radius(rho, bad)
    with pytest.raises(ValueError, match="capillary_ratio"):
        an.sector_radius(1.2, 1.0)
    with pytest.raises(ValueError, match="capillary_ratio"):
        an.sector_radius(np.array([0.2, 0.0]), 1.0)


def test_flat_disc_stretch_is_disc_area():
    for rho in RHOS:
        assert an.flat_disc_area_stretch(rho) == pytest.approx(math.pi * rho ** 2 / ReferenceSector(rho).area, rel=1e-14)


@pytest.mark.parametrize("rho", RHOS)
def test_geometric_correction(rho):
    x = np.array([0.5, 1.0, 2.0, 10.0])
    x = x[x > an.flat_disc_area_stretch(rho)]
    f = an.geometric_correction(rho, x)
    # f = R / sqrt(lambda_A) with R found by root finding on the cap area (paper Eq. GeometricalCorrection)
    radius = np.array([radius_of_area(rho, v) for v in x])
    np.testing.assert_allclose(f, radius / np.sqrt(x), rtol=1e-13)
    assert an.geometric_correction(rho, 1.0) == pytest.approx(1.0, rel=1e-15)
    # the error of the sphere formula, paper Eq. ErrorHeatMapSpherical: |1 - DeltaP_S / DeltaP|
    for law in (NeoHooke(2.0), Gibbs(0.3)):
        ratio = an.sphere_pressure(law, x) / an.sector_pressure(law, rho, x)
        np.testing.assert_allclose(an.sphere_error_of_sector(rho, x), np.abs(1 - ratio), rtol=1e-12, atol=1e-15)


def test_sector_volume_stretch_against_quadrature():
    for rho in RHOS:
        ref = ReferenceSector(rho)
        assert an.sector_volume_stretch(rho, 1.0) == pytest.approx(1.0, rel=1e-14)
        xs = np.array([ref.flat_area_stretch * 1.3, ref.hemisphere_area_stretch * 0.9,
                       ref.hemisphere_area_stretch * 1.1, 2.0])
        v = an.sector_volume_stretch(rho, xs)
        for x, vk in zip(xs, v):
            r = float(an.sector_radius(rho, x))
            sign = 1.0 if x >= ref.hemisphere_area_stretch else -1.0
            height = r * (1 + sign * math.sqrt(1 - (rho / r) ** 2))
            vol = quad(lambda z: math.pi * (2 * r * z - z * z), 0.0, height)[0]  # slices of the cap
            vol0 = quad(lambda z: math.pi * (2 * z - z * z), 0.0, 1 + math.sqrt(1 - rho ** 2))[0]
            assert vk == pytest.approx(vol / vol0, rel=1e-12)
        assert np.all(np.diff(v) > 0)  # volume increases with area on both sides of the hemisphere


# ============================================================================ sector pressure
@pytest.mark.parametrize("alpha", [0.05, 0.5, 3.0])
@pytest.mark.parametrize("rho", RHOS)
def test_sector_pressure_is_one_at_reference(alpha, rho):
    for law in all_laws(alpha):
        assert float(an.sector_pressure(law, rho, 1.0)) == pytest.approx(1.0, abs=2e-16)


@pytest.mark.parametrize("alpha", [0.1, 1.0])
def test_sector_pressure_tends_to_sphere_pressure_like_rho_squared(alpha):
    x = np.array([0.6, 0.9, 1.5, 3.0])
    rhos = np.array([0.04, 0.02, 0.01])
    for law in all_laws(alpha):
        ps = an.sphere_pressure(law, x)
        diffs = np.array([np.abs(an.sector_pressure(law, r, x) - ps) for r in rhos])
        order = np.log(diffs[:-1] / diffs[1:]) / np.log(rhos[:-1, None] / rhos[1:, None])
        np.testing.assert_allclose(order, 2.0, atol=1e-3)
        # leading term derived by hand: DeltaP/DeltaP_S - 1 = 1/f - 1 ~ -rho^2 (1/x - 1) / 8
        rel = an.sector_pressure(law, rhos[-1], x) / ps - 1
        np.testing.assert_allclose(rel / rhos[-1] ** 2, -(1 / x - 1) / 8, rtol=1e-3)


def test_sector_pressure_vectorised_over_rho():
    law = Gibbs(0.4)
    rho = np.array([0.1, 0.5, 0.9])
    p = an.sector_pressure(law, rho, 1.4)
    assert p.shape == (3,)
    for k, r in enumerate(rho):
        assert p[k] == pytest.approx(float(an.sector_pressure(law, float(r), 1.4)), rel=1e-15)


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("rho", RHOS)
def test_sector_critical_stretch(alpha, rho):
    for law in all_laws(alpha):
        xs = an.sector_critical_area_stretch(law, rho)
        xc = an.sphere_critical_area_stretch(law)
        x_f = ReferenceSector(rho).flat_area_stretch
        if not math.isnan(xc) and xc > x_f:
            assert xs == xc  # independent of the capillary
            assert abs(float(an.sector_pressure(law, rho, xs))) < 1e-12
            assert an.sector_pressure(law, rho, xs * (1 - 1e-7)) < 0
        else:
            # the tension is still positive when the sector flattens: the pressure vanishes
            # through R -> infinity at the flat disc, and never changes sign above it
            assert xs == x_f
            p = an.sector_pressure(law, rho, x_f * (1 + np.geomspace(1e-12, 1e-1, 12)))
            assert np.all(p > 0) and np.all(np.diff(p) > 0)
            assert p[0] < 1e-4 * p[-1]  # DeltaP ~ sqrt(lambda_A - lambda_flat) -> 0


@pytest.mark.parametrize("alpha", [0.03, 0.3, 1.0, 15.0])
@pytest.mark.parametrize("rho", RHOS)
def test_sector_max_pressure_against_bounded_maximiser(alpha, rho):
    for law in all_laws(alpha):
        xm = an.sector_max_pressure_area_stretch(law, rho)
        if math.isnan(xm):
            assert isinstance(law, Hooke) and alpha > 0.5
            x = np.geomspace(1.0, 1e6, 200)
            assert np.all(np.diff(an.sector_pressure(law, rho, x)) > 0)
            continue
        lo = an.sector_critical_area_stretch(law, rho) * (1 + 1e-9)
        # independent maximiser on a bracket around the maximum
        x_opt, p_opt = maximise(lambda x: float(an.sector_pressure(law, rho, x)), max(lo, xm / 3), xm * 3)
        assert x_opt == pytest.approx(xm, rel=1e-5)
        pm = an.sector_max_pressure(law, rho)
        assert pm == pytest.approx(p_opt, rel=1e-13)
        # global: not exceeded anywhere on a fine grid
        grid = lo + np.geomspace(lo * 1e-6, 1e4, 4000)
        assert np.max(an.sector_pressure(law, rho, grid)) <= pm * (1 + 1e-14)
        # the automatic-differentiation derivative gives the same maximum
        assert an.sector_max_pressure_area_stretch(law, rho, "numeric") == pytest.approx(xm, rel=1e-12)


@pytest.mark.parametrize("alpha", [0.2, 2.0])
def test_sector_max_tends_to_sphere_max(alpha):
    for law in (Gibbs(alpha), NeoHooke(alpha), NonlinearHooke(alpha)):
        xm_s, pm_s = an.sphere_max_pressure_area_stretch(law), an.sphere_max_pressure(law)
        errs = [abs(an.sector_max_pressure(law, r) - pm_s) for r in (0.02, 0.01)]
        assert errs[0] / errs[1] == pytest.approx(4.0, rel=1e-2)
        loc = [abs(an.sector_max_pressure_area_stretch(law, r) - xm_s) for r in (0.02, 0.01)]
        assert loc[0] / loc[1] == pytest.approx(4.0, rel=5e-2)
        assert loc[1] < 2e-3 * xm_s


def test_hooke_sector_has_a_maximum_below_half():
    # the sphere pressure of Hooke, alpha < 1/2, decreases monotonically from infinity; on a
    # capillary it starts from 0 at the flat disc, hence it has a maximum
    law = Hooke(0.3)
    assert math.isnan(an.sphere_max_pressure(law))
    xm = an.sector_max_pressure_area_stretch(law, 0.5)
    assert an.flat_disc_area_stretch(0.5) < xm < 1.0
    assert an.sector_max_pressure(law, 0.5) > float(an.sector_pressure(law, 0.5, 1.0))


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0, 15.0])
@pytest.mark.parametrize("rho", RHOS)
def test_gibbs_sector_max_satisfies_hand_derived_condition(alpha, rho):
    # d/dx[(1 + alpha ln x)/R(x)] = 0  <=>  alpha (2a - rho^2) = (1 + alpha ln x)(a - rho^2), a = (1 + c) x
    x = an.sector_max_pressure_area_stretch(Gibbs(alpha), rho)
    a = (1 + math.sqrt(1 - rho ** 2)) * x
    lhs, rhs = alpha * (2 * a - rho ** 2), (1 + alpha * math.log(x)) * (a - rho ** 2)
    assert lhs == pytest.approx(rhs, rel=1e-12, abs=1e-14 * alpha * a)


# ============================================================================ annex
@pytest.mark.parametrize("rho", RHOS)
def test_correction_f_is_inverse_sqrt_of_xi(rho):
    # the two functions the paper calls f: f(rho, lambda_A) = xi(rho, R)^(-1/2) for R = lambda
    x = np.array([1.0, 1.5, 4.0, ReferenceSector(rho).hemisphere_area_stretch * 1.05])
    r = an.sector_radius(rho, x)
    np.testing.assert_allclose(an.geometric_correction(rho, x), an.geometric_factor(rho, r) ** -0.5, rtol=1e-12)


@pytest.mark.parametrize("rho", RHOS)
def test_geometric_factor_gives_area_stretch(rho):
    ref = ReferenceSector(rho)
    radius = np.array([rho, 0.5 * (rho + 1), 1.0, 1.7, 4.0])
    xi = an.geometric_factor(rho, radius)
    np.testing.assert_allclose(radius ** 2 * xi, sector_area(radius, rho, True) / ref.area, rtol=1e-14)
    assert an.geometric_factor(rho, 1.0) == 1.0
    # erratum (c): the paper's F = 1 - sqrt(1 - x^2) does not give the area of the sector
    paper_xi = (1 - np.sqrt(1 - (rho / radius) ** 2)) / (1 - math.sqrt(1 - rho ** 2))
    k = radius != 1.0
    assert np.all(np.abs(radius[k] ** 2 * paper_xi[k] - sector_area(radius[k], rho, True) / ref.area) > 1e-3)
    with pytest.raises(ValueError, match="radius"):
        an.geometric_factor(rho, 0.5 * rho)


@pytest.mark.parametrize("alpha", [0.1, 1.0, 8.0])
@pytest.mark.parametrize("rho", RHOS)
def test_annex_relations_equal_sector_relations_at_same_radius(alpha, rho):
    ref = ReferenceSector(rho)
    radius = np.array([rho * 1.001, 0.8, 1.0, 1.3, 2.5])
    radius = radius[radius >= rho]
    x = sector_area(radius, rho, True) / ref.area  # independent route to lambda_A
    np.testing.assert_allclose(an.sector_radius(rho, x), radius, rtol=1e-11)
    for law in all_laws(alpha) + [Hooke(alpha, shear_ratio=0.7)]:
        sig = an.annex_tension(law, rho, radius)
        np.testing.assert_allclose(sig, law.sphere_tension_from_area(x), rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(sig / radius, an.sector_pressure(law, rho, x), rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("alpha", [0.1, 1.0, 8.0])
@pytest.mark.parametrize("rho", RHOS)
def test_gibbs_sector_pressure_identity(alpha, rho):
    # the spherical sector is exact for Gibbs: by virtual work, DeltaP = dE/dV = sigma dA/dV with
    # sigma = 1 + alpha ln(A/A0); A(R), V(R) of the cap written out here, dA/dV by differences
    law = Gibbs(alpha)
    for x in (0.7, 1.0, 1.8, 5.0):
        if x < ReferenceSector(rho).hemisphere_area_stretch:
            continue
        r = radius_of_area(rho, x)
        virtual_work = pressure_by_virtual_work(rho, x, 1 + alpha * math.log(x))
        assert float(an.sector_pressure(law, rho, x)) == pytest.approx(virtual_work, rel=1e-10)
        # annex Eq. GibbsNeedle: the same tension written with lambda = R/R0 and xi
        assert float(an.annex_tension(law, rho, r)) == pytest.approx(1 + alpha * math.log(x), rel=1e-12)


@pytest.mark.parametrize("alpha", [0.1, 1.0, 8.0])
@pytest.mark.parametrize("rho", [0.05, 0.6, 0.9])
def test_sector_pressure_by_virtual_work(alpha, rho):
    # DeltaP_hat = sigma/R is the Young-Laplace pressure of a uniform isotropic tension: check it,
    # with the energy-derived tension, against dE/dV = sigma dA/dV on both sides of the hemisphere
    ref = ReferenceSector(rho)
    xs = [ref.flat_area_stretch * 1.2, ref.hemisphere_area_stretch * 0.95, 1.0, 2.5]
    for law in energy_laws(alpha):
        for x in xs:
            expected = pressure_by_virtual_work(rho, x, energy.sphere_tension(law, x))
            assert float(an.sector_pressure(law, rho, x)) == pytest.approx(expected, rel=1e-9, abs=1e-11 * (1 + alpha))


def check_annex_against_energy(law, rho):
    """annex_tension(lambda) = the energy-derived tension at the area of the cap of radius lambda."""
    for r in (rho * 1.001, 0.8, 1.0, 1.3, 2.5):
        if r < rho:
            continue
        x = cap_area(rho, r)
        assert float(an.annex_tension(law, rho, r)) == pytest.approx(energy.sphere_tension(law, x), rel=1e-10, abs=1e-11 * (1 + law.alpha))


@pytest.mark.parametrize("alpha", [0.1, 1.0, 8.0])
@pytest.mark.parametrize("rho", RHOS)
def test_annex_tension_from_the_strain_energy(alpha, rho):
    for law in energy_laws(alpha):
        check_annex_against_energy(law, rho)


@pytest.mark.parametrize("alpha", [0.1, 1.0, 8.0])
@pytest.mark.parametrize("rho", RHOS)
def test_annex_neo_hooke_two_forms_agree(alpha, rho):
    lam = np.array([rho, 0.9, 1.2, 3.0])
    lam = lam[lam >= rho]
    xi = an.geometric_factor(rho, lam)
    sphere = NeoHooke(alpha).sphere_tension(lam)
    # annex Eq. NeoHookeNeedleAnnexe2 = Eq. NeoHookeNeedleAnnexe1
    np.testing.assert_allclose(an.annex_tension(NeoHooke(alpha), rho, lam),
                               sphere + alpha / 3 * (1 - xi ** -3) * lam ** -6, rtol=1e-13)


@pytest.mark.parametrize("alpha", [0.3, 2.0])
def test_hooke_first_order_form_differs_at_second_order_only(alpha):
    law = Hooke(alpha)
    for lam in (0.9, 1.3, 2.0):
        ratios, eps = [], []
        for rho in (0.2, 0.1, 0.05):
            xi = float(an.geometric_factor(rho, lam))
            exact = float(an.annex_tension(law, rho, lam))
            first = float(an.annex_tension(law, rho, lam, hooke_first_order=True))
            assert first == pytest.approx(float(an.annex_hooke_first_order_tension(law, rho, lam)), rel=1e-15)
            ratios.append((first - exact) / (xi - 1) ** 2)
            eps.append(abs(xi - 1))
            # exact identity: first - exact = alpha lambda (sqrt(xi) - 1)^2
            assert first - exact == pytest.approx(alpha * lam * (math.sqrt(xi) - 1) ** 2, rel=1e-6)
        # hence first - exact = alpha lambda (xi - 1)^2 / 4 + O((xi - 1)^3)
        assert ratios[-1] == pytest.approx(alpha * lam / 4, rel=2 * eps[-1])
    with pytest.raises(ValueError, match="Hooke"):
        an.annex_tension(NeoHooke(1.0), 0.5, 1.2, hooke_first_order=True)


@pytest.mark.parametrize("alpha", [0.6, 1.0, 4.0, 20.0])
@pytest.mark.parametrize("rho", [0.1, 0.5, 0.9])
def test_table2_critical_radial_stretch(alpha, rho):
    c = math.sqrt(1 - rho ** 2)

    def table2(x):  # the printed expression, R0 = 1, with an area stretch x inserted
        return (1 + c) * x / math.sqrt(2 * (1 + c) * x - rho ** 2)

    for law in (Gibbs(alpha), NeoHooke(alpha), Hooke(alpha)):
        lam_c = an.annex_critical_radial_stretch(law, rho)
        xc = an.sphere_critical_area_stretch(law)
        if xc <= an.flat_disc_area_stretch(rho):
            assert lam_c == math.inf
            continue
        # independent route: the cap (angle theta, radius rho/sin theta) whose energy-derived
        # tension vanishes, by root finding on theta (the area increases with theta)
        theta_f = angle_of_area(rho, float(an.flat_disc_area_stretch(rho)) * (1 + 1e-9))
        theta_c = brentq(lambda t: energy.sphere_tension(law, cap(rho, t)[0]), theta_f, math.pi - 1e-9, xtol=1e-15, rtol=RTOL)
        assert lam_c == pytest.approx(cap(rho, theta_c)[2], rel=1e-10)
    # erratum (b): the Neo-Hooke and Hooke rows of Table 2 are swapped
    printed_nh = table2((1 - 1 / (2 * alpha)) ** 2) if (1 - 1 / (2 * alpha)) ** 2 > an.flat_disc_area_stretch(rho) else math.inf
    printed_hooke = table2((alpha / (alpha + 3)) ** (1 / 3))
    assert an.annex_critical_radial_stretch(NeoHooke(alpha), rho) == pytest.approx(printed_hooke, rel=1e-14)
    assert an.annex_critical_radial_stretch(Hooke(alpha), rho) == pytest.approx(printed_nh, rel=1e-14)
    assert abs(an.annex_critical_radial_stretch(NeoHooke(alpha), rho) - printed_nh) > 1e-3


def test_critical_radial_stretch_infinite_below_flat_disc():
    # erratum (g): NeoHooke alpha = 0.05 on rho = 0.9: lambda_A,c = 0.254 < flat disc 0.282
    law = NeoHooke(0.05)
    assert an.sphere_critical_area_stretch(law) < an.flat_disc_area_stretch(0.9)
    assert an.annex_critical_radial_stretch(law, 0.9) == math.inf
    assert an.sector_critical_area_stretch(law, 0.9) == pytest.approx(float(an.flat_disc_area_stretch(0.9)), rel=1e-15)
    assert math.isfinite(an.annex_critical_radial_stretch(law, 0.5))


# ============================================================================ errata (a), (e)
@pytest.mark.parametrize("alpha", [0.6, 1.5, 5.0])
def test_table1_hooke_stress_is_inconsistent_with_its_critical_stretch(alpha):
    # erratum (a): Table 1's critical stretch (1 - 1/(2 alpha))^2 and "no maximum" belong to the
    # implemented law sigma = 1 + 2 alpha (sqrt(lambda_A) - 1) (Eq. HookeTension), not to the
    # table's stress 1 + alpha (lambda_A - 1), which vanishes at 1 - 1/alpha instead
    law = Hooke(alpha)
    table_crit = (1 - 1 / (2 * alpha)) ** 2
    for method in ("closed", "numeric"):
        assert an.sphere_critical_area_stretch(law, method) == pytest.approx(table_crit, rel=1e-12)
    assert abs(energy.sphere_tension(law, table_crit)) < 1e-12  # the law from its 2D linear energy
    # the implemented tension is not the table's: they agree to first order only, and differ by
    # exactly alpha (sqrt(x) - 1)^2 (docs/errata.md (a))
    x = np.array([0.5, 0.9, 0.99, 1.01, 1.5, 3.0])
    table_stress = 1 + alpha * (x - 1)
    np.testing.assert_allclose(table_stress - law.sphere_tension_from_area(x), alpha * (np.sqrt(x) - 1) ** 2, rtol=1e-9)
    if alpha > 1:  # where the table's stress vanishes, the implemented one does not
        assert abs(float(law.sphere_tension_from_area(1 - 1 / alpha))) > 1e-2
    # the table's stress would give a pressure minimum at (1 - alpha)/alpha for alpha < 1; the
    # implemented pressure is monotonic there
    if alpha < 1:
        x_min = (1 - alpha) / alpha
        p = an.sphere_pressure(law, x_min * np.array([0.99, 1.0, 1.01]))
        assert p[0] < p[1] < p[2]
    assert math.isnan(an.sphere_max_pressure_area_stretch(law))


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.49])
def test_hooke_extension_never_gives_negative_stress(alpha):
    # erratum (e): for alpha < 1/2 an extension keeps the stress positive; the pressure decreases
    law = Hooke(alpha)
    lam = np.linspace(1.0, 10.0, 50)[1:]
    assert np.all(law.sphere_tension(lam) > 1.0)
    assert np.all(np.diff(an.sphere_pressure(law, lam ** 2)) < 0)
    assert np.all(np.diff(an.sphere_pressure(Hooke(1 - alpha), lam ** 2)) > 0)


# ============================================================================ law closed forms: supremum
def check_max_apex_tension(law):
    """max_apex_tension is the supremum of the isotropic tension (energy route), inf when unbounded."""
    lam = np.geomspace(1.0, 1e8, 33)
    sigma = np.array([energy.sphere_tension(law, v * v) for v in lam])
    sup = law.max_apex_tension()
    noise = 1e-11 * (1 + law.alpha)  # of the differentiated energy
    assert np.all(np.diff(sigma) > -noise)  # the isotropic tension increases with the stretch for these laws
    if math.isinf(sup):
        assert sigma[-1] > 1 + 30 * law.alpha  # beyond the bound of every bounded law shipped (1 + 2 alpha)
    else:
        assert sigma[-1] == pytest.approx(sup, rel=1e-7)
        assert np.all(sigma <= sup + noise)


@pytest.mark.parametrize("alpha", [0.1, 2.0])
def test_max_apex_tension_is_the_supremum(alpha):
    for law in energy_laws(alpha):
        check_max_apex_tension(law)


# ============================================================================ the checks can fail
def _scaled(factor):
    return lambda f: (lambda self, *args: factor * f(self, *args))


MUTATIONS = {
    "neo-hooke critical stretch x1.001": (NeoHooke, "sphere_critical_area_stretch", _scaled(1.001)),
    "neo-hooke maximum stretch x1.001": (NeoHooke, "sphere_max_pressure_area_stretch", _scaled(1.001)),
    "neo-hooke sphere tension, G h0 = alpha/2.9": (
        NeoHooke, "sphere_tension", lambda f: lambda self, lam: 1.0 + self.alpha / 2.9 * (1.0 - np.asarray(lam) ** -6.0)),
    "gibbs tension slope x1.0001": (Gibbs, "sphere_tension_derivative", _scaled(1.0001)),
    "gibbs maximum e^2 x_c -> e x_c": (Gibbs, "sphere_max_pressure_area_stretch", lambda f: lambda self: math.exp(1.0 - 1.0 / self.alpha)),
    "hooke critical stretch of Table 1's stress": (Hooke, "sphere_critical_area_stretch", lambda f: lambda self: 1.0 - 1.0 / self.alpha),
    "nonlinear-hooke maximum lambda_m = 2 lambda_c -> x_m = 2 x_c": (
        NonlinearHooke, "sphere_max_pressure_area_stretch", lambda f: lambda self: 2.0 * (2.0 * self.alpha / (1.0 + 2.0 * self.alpha)) ** 2),
    "compressible slope without the C33 term": (
        CompressibleNeoHooke, "sphere_tension_derivative",
        lambda f: lambda self, x: self.skin_shear(self.alpha, self.shear_to_lame) * self.thickness_c33(x ** 2) / x ** 2),
}


@pytest.mark.parametrize("mutation", list(MUTATIONS), ids=list(MUTATIONS))
def test_wrong_sphere_closed_form_is_caught(monkeypatch, mutation):
    cls, method, mutate = MUTATIONS[mutation]
    law = cls(2.0, shear_to_lame=0.2) if cls is CompressibleNeoHooke else cls(2.0)
    check_sphere_against_energy(law)  # passes with the real closed form
    monkeypatch.setattr(cls, method, mutate(getattr(cls, method)))
    assert law.has_closed_form(method)
    with pytest.raises(AssertionError):
        check_sphere_against_energy(law)
    if method in ("sphere_critical_area_stretch", "sphere_max_pressure_area_stretch"):
        with pytest.raises(AssertionError):  # the closed-vs-numerical test catches it too
            check_closed_vs_numeric(law)


def test_wrong_annex_and_supremum_are_caught(monkeypatch):
    law = NeoHooke(2.0)
    check_annex_against_energy(law, 0.6)
    check_max_apex_tension(law)
    # the annex exponent of xi off (xi^-3 -> xi^-2.9), and the supremum 1 + alpha/3 -> 1 + alpha/2
    monkeypatch.setattr(NeoHooke, "annex_tension", lambda self, lam, xi: 1.0 + self.alpha / 3.0 * (1.0 - lam ** -6.0 * xi ** -2.9))
    monkeypatch.setattr(NeoHooke, "max_apex_tension", lambda self: 1.0 + self.alpha / 2.0)
    with pytest.raises(AssertionError):
        check_annex_against_energy(law, 0.6)
    with pytest.raises(AssertionError):
        check_max_apex_tension(law)
