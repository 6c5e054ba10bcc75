"""Tests of the constitutive laws (shells.laws): reference state, small-strain modulus,
NumPy/CasADi agreement, limits between laws and input validation."""
import math

import casadi as ca
import numpy as np
import pytest

from shells.laws import (
    LAW_NAMES,
    CompressibleNeoHooke,
    Gibbs,
    Hooke,
    NeoHooke,
    NonlinearHooke,
    law_from_name,
)

ALPHAS = (0.05, 0.5, 1.0, 7.0)


def all_laws(alpha):
    return [
        Gibbs(alpha),
        NeoHooke(alpha),
        CompressibleNeoHooke(alpha, shear_to_lame=0.0),
        CompressibleNeoHooke(alpha, shear_to_lame=0.3),
        CompressibleNeoHooke(alpha, shear_to_lame=5.0),
        Hooke(alpha),
        Hooke(alpha, shear_ratio=0.8),
        NonlinearHooke(alpha),
        NonlinearHooke(alpha, poisson=-0.4),
    ]


LAWS = [law for a in ALPHAS for law in all_laws(a)]
LOCAL_LAWS = [law for law in LAWS if law.local]


def ids(law):
    return f"{law.name}-{'-'.join(f'{v:g}' for v in law.parameter_vector())}"


def isotropic_tension(law, area_stretch):
    """sigma of an isotropically stretched element from the law's primary expression."""
    if not law.local:
        return law.tension(area_stretch)
    lam = np.sqrt(area_stretch)
    s, p = law.stresses(lam, lam)
    return s


# ----------------------------------------------------------------- reference state
@pytest.mark.parametrize("law", LAWS, ids=ids)
def test_reference_state_tensions_are_exactly_one(law):
    assert law.sphere_tension(1.0) == 1.0
    assert law.sphere_tension_from_area(1.0) == 1.0
    if law.local:
        s, p = law.stresses(1.0, 1.0)
        assert s == 1.0 and p == 1.0
    else:
        assert law.tension(1.0) == 1.0


# ----------------------------------------------------------------- small-strain modulus
@pytest.mark.parametrize("law", LAWS, ids=ids)
def test_small_strain_dilational_modulus_is_alpha(law):
    # epsilon = lambda_A - 1 (isotropic area strain); central difference, error O(h^2)
    h = 1e-5
    slope = (isotropic_tension(law, 1.0 + h) - isotropic_tension(law, 1.0 - h)) / (2 * h)
    assert slope == pytest.approx(law.alpha, rel=1e-7)


@pytest.mark.parametrize("g", [0.1, 1.0, 10.0])
def test_compressible_paper_modulus_3Gh0_is_wrong_for_finite_g(g):
    # erratum (f): with G h0 = alpha/3 (paper Eq. alphaNH) the small-strain modulus would be
    # (alpha/3)(3 + 2g)/(1 + 2g) != alpha; the law uses G h0 = alpha (1 + 2g)/(3 + 2g).
    alpha = 1.0
    law = CompressibleNeoHooke(alpha, shear_to_lame=g)
    h = 1e-5
    lam_p, lam_m = math.sqrt(1 + h), math.sqrt(1 - h)
    # same law with the paper's shear modulus alpha/3: scale the elastic part
    ratio = (alpha / 3.0) / law.skin_shear(alpha, g)
    sp = 1.0 + ratio * (law.stresses(lam_p, lam_p)[0] - 1.0)
    sm = 1.0 + ratio * (law.stresses(lam_m, lam_m)[0] - 1.0)
    slope_paper = (sp - sm) / (2 * h)
    assert slope_paper == pytest.approx(alpha / 3.0 * (3 + 2 * g) / (1 + 2 * g), rel=1e-7)
    assert abs(slope_paper - alpha) > 0.01


# ----------------------------------------------------------------- sphere tension
@pytest.mark.parametrize("law", LOCAL_LAWS, ids=ids)
def test_sphere_tension_equals_isotropic_stresses(law):
    lam = np.array([0.45, 0.8, 1.0, 1.3, 2.5])
    s, p = law.stresses(lam, lam)
    np.testing.assert_allclose(law.sphere_tension(lam), s, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(s, p, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(law.sphere_tension_from_area(lam ** 2), s, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_gibbs_sphere_tension_equals_area_tension(alpha):
    law = Gibbs(alpha)
    lam = np.array([0.3, 0.9, 1.0, 1.7])
    np.testing.assert_allclose(law.sphere_tension(lam), law.tension(lam ** 2), rtol=1e-14)
    with pytest.raises(TypeError):
        law.stresses(1.0, 1.0)


# ----------------------------------------------------------------- CasADi
@pytest.mark.parametrize("law", LOCAL_LAWS, ids=ids)
def test_stress_expr_casadi_matches_numpy(law):
    ls_sym, lp_sym = ca.SX.sym("ls"), ca.SX.sym("lp")
    p_sym = ca.SX.sym("p", len(law.parameter_names))
    inputs = [ls_sym, lp_sym, p_sym]
    aux_sym = None
    if law.n_aux:
        aux_sym = ca.SX.sym("aux", law.n_aux)
        inputs.append(aux_sym)
    s_sym, p_sym_out = law.stress_expr(ls_sym, lp_sym, p_sym, aux_sym)
    outputs = [s_sym, p_sym_out]
    if law.n_aux:
        outputs.append(ca.vertcat(*law.aux_residual(ls_sym, lp_sym, p_sym, aux_sym)))
    fun = ca.Function("f", inputs, outputs)

    ls = np.array([0.7, 1.0, 1.2, 1.9])
    lp = np.array([1.1, 0.95, 1.2, 0.6])
    s_np, p_np = law.stresses(ls, lp)
    for k in range(ls.size):
        args = [ls[k], lp[k], law.parameter_vector()]
        if law.n_aux:
            args.append(law.aux_values(ls[k], lp[k]).ravel())
        out = fun(*args)
        assert float(out[0]) == pytest.approx(s_np[k], rel=1e-13)
        assert float(out[1]) == pytest.approx(p_np[k], rel=1e-13)
        if law.n_aux:
            assert abs(float(out[2])) < 1e-12  # the exact C33 solves the aux residual


@pytest.mark.parametrize("alpha", ALPHAS)
def test_gibbs_tension_casadi_matches_numpy(alpha):
    law = Gibbs(alpha)
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    fun = ca.Function("g", [x, p], [law.tension(x, [p])])
    for area in (0.2, 1.0, 3.0):
        assert float(fun(area, alpha)) == pytest.approx(float(law.tension(area)), rel=1e-14)


# ----------------------------------------------------------------- compressible neo-Hooke
@pytest.mark.parametrize("g", [0.0, 0.05, 1.0, 20.0])
def test_c33_solves_plane_stress_condition(g):
    law = CompressibleNeoHooke(1.0, shear_to_lame=g)
    det_c = np.geomspace(1e-4, 1e4, 41)
    c33 = law.thickness_c33(det_c)
    # paper Eq. JC332: ln(C33 det C) = 2 g (1 - C33)
    np.testing.assert_allclose(np.log(c33 * det_c), 2 * g * (1 - c33), atol=1e-12)
    assert np.all(c33 > 0)
    assert np.all(np.diff(c33) < 0)  # a larger area thins the skin


@pytest.mark.parametrize("alpha", [0.1, 2.0])
def test_compressible_tends_to_incompressible(alpha):
    ls = np.array([0.6, 1.0, 1.4, 2.2])
    lp = np.array([1.3, 0.8, 1.4, 0.9])
    ref_s, ref_p = NeoHooke(alpha).stresses(ls, lp)
    errors = []
    for g in (1e-2, 1e-3, 1e-4):
        s, p = CompressibleNeoHooke(alpha, shear_to_lame=g).stresses(ls, lp)
        errors.append(max(np.max(np.abs(s - ref_s)), np.max(np.abs(p - ref_p))))
    # difference is O(g): shrinks tenfold with g
    assert errors[-1] < 1e-3 * alpha
    assert errors[0] / errors[1] == pytest.approx(10.0, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(10.0, rel=0.05)
    s0, p0 = CompressibleNeoHooke(alpha, shear_to_lame=0.0).stresses(ls, lp)
    np.testing.assert_allclose(s0, ref_s, rtol=1e-14)
    np.testing.assert_allclose(p0, ref_p, rtol=1e-14)


# ----------------------------------------------------------------- Hooke vs neo-Hooke
@pytest.mark.parametrize("alpha", ALPHAS)
def test_hooke_is_linearised_neo_hooke(alpha):
    hooke, nh = Hooke(alpha), NeoHooke(alpha)
    directions = [(1.0, 0.0), (0.0, 1.0), (1.0, -1.0), (0.3, 0.7)]
    for es, ep in directions:
        diffs = []
        for t in (1e-3, 5e-4):
            ls, lp = 1 + t * es, 1 + t * ep
            hs, hp = hooke.stresses(ls, lp)
            ns, npp = nh.stresses(ls, lp)
            diffs.append(max(abs(hs - ns), abs(hp - npp)))
        # agreement to first order: the difference is O(t^2)
        assert diffs[0] < 10 * alpha * 1e-6
        assert diffs[0] / diffs[1] == pytest.approx(4.0, rel=0.02)


def test_hooke_shear_ratio_changes_only_anisotropic_response():
    a, b = Hooke(1.0, shear_ratio=1 / 3), Hooke(1.0, shear_ratio=0.9)
    lam = np.array([0.8, 1.2])
    np.testing.assert_allclose(a.stresses(lam, lam)[0], b.stresses(lam, lam)[0], rtol=1e-15)
    assert abs(a.stresses(1.2, 0.9)[0] - b.stresses(1.2, 0.9)[0]) > 1e-3


# ----------------------------------------------------------------- validation
@pytest.mark.parametrize("cls", list(LAW_NAMES.values()))
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_alpha_raises(cls, bad):
    with pytest.raises(ValueError, match="alpha"):
        cls(bad)


@pytest.mark.parametrize("bad", [-0.1, float("nan")])
def test_bad_shear_to_lame_raises(bad):
    with pytest.raises(ValueError, match="shear_to_lame"):
        CompressibleNeoHooke(1.0, shear_to_lame=bad)


@pytest.mark.parametrize("bad", [-1.0, 1.0, 1.5, float("nan")])
def test_bad_poisson_raises(bad):
    with pytest.raises(ValueError, match="poisson"):
        NonlinearHooke(1.0, poisson=bad)


@pytest.mark.parametrize("bad", [0.0, -0.5, float("nan")])
def test_bad_shear_ratio_raises(bad):
    with pytest.raises(ValueError, match="shear_ratio"):
        Hooke(1.0, shear_ratio=bad)


def test_unknown_model_raises():
    with pytest.raises(ValueError, match="unknown model 'mooney-rivlin'"):
        law_from_name("mooney-rivlin", 1.0)


@pytest.mark.parametrize("law", LAWS, ids=ids)
def test_law_from_name_round_trip(law):
    attrs = law.attrs()
    rebuilt = law_from_name(attrs.pop("model"), **attrs)
    assert rebuilt == law
    assert type(rebuilt) is type(law)
    np.testing.assert_array_equal(rebuilt.parameter_vector(), law.parameter_vector())


@pytest.mark.parametrize("alias,cls", [("NeoHooke", NeoHooke), ("nh", NeoHooke), ("Nonlinear_Hooke", NonlinearHooke),
                                       ("compressible_neohooke", CompressibleNeoHooke), (" Gibbs ", Gibbs)])
def test_law_from_name_aliases(alias, cls):
    assert type(law_from_name(alias, 0.5)) is cls
