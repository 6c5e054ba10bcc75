"""Tests of the constitutive laws (shells.laws): reference state, small-strain modulus,
NumPy/CasADi agreement, limits between laws and input validation."""
import math
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import law_energies as energy
import numpy as np
import pytest

from shells.laws import (
    CLOSED_FORMS,
    LAW_NAMES,
    CompressibleNeoHooke,
    Gibbs,
    Hooke,
    Law,
    NeoHooke,
    NoClosedForm,
    NonlinearHooke,
    ParameterSpec,
    law_from_attrs,
    law_from_name,
    parameter,
    unregister_law,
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


# ----------------------------------------------------------------- stresses from the strain energies
@pytest.mark.parametrize("law", LOCAL_LAWS, ids=ids)
def test_anisotropic_stresses_from_the_strain_energy(law):
    # Cauchy tensions (1/lambda_phi) dW/dlambda_s of energies written in tests/law_energies.py
    # (the geometrically linear dW/de_s for Hooke): a term that vanishes on spheres, e.g.
    # + 0.3 G (lambda_s - lambda_phi)^2, fails here
    for ls, lp in [(0.7, 1.3), (1.5, 0.8), (1.0, 1.0), (2.2, 2.9), (0.5, 0.45)]:
        s, p = law.stresses(ls, lp)
        es, ep = energy.tensions(law, ls, lp)
        assert float(s) == pytest.approx(es, rel=1e-10, abs=1e-11 * (1 + law.alpha))
        assert float(p) == pytest.approx(ep, rel=1e-10, abs=1e-11 * (1 + law.alpha))


# ----------------------------------------------------------------- declarations
def test_shipped_laws_are_registered_with_their_declared_parameters():
    shipped = ["gibbs", "neo-hooke", "compressible-neo-hooke", "hooke", "nonlinear-hooke"]
    assert [name for name in LAW_NAMES if name in shipped] == shipped
    assert CompressibleNeoHooke.parameter_names == ("alpha", "shear_to_lame")
    assert Hooke.parameter_names == ("alpha", "shear_ratio")
    assert NonlinearHooke.parameter_names == ("alpha", "poisson")
    assert Gibbs.parameter_names == NeoHooke.parameter_names == ("alpha",)
    spec = {p.name: p for p in NonlinearHooke.parameters}["poisson"]
    assert (spec.default, spec.gt, spec.lt, spec.option) == (0.5, -1.0, 1.0, "--poisson")
    assert NonlinearHooke(1.0).poisson == 0.5
    assert {p.name: p.option for p in CompressibleNeoHooke.parameters} == {"alpha": "--alpha", "shear_to_lame": "--shear-to-lame"}


def test_parameter_spec_validation_and_messages():
    spec = ParameterSpec("poisson", 0.5, "2D Poisson ratio", symbol="2D Poisson ratio", gt=-1.0, lt=1.0)
    assert spec.validate("0.25") == 0.25
    for bad, text in [(1.0, "in (-1, 1)"), (float("inf"), "in (-1, 1)"), ("x", "must be a number")]:
        with pytest.raises(ValueError, match=r"poisson \(2D Poisson ratio\) must"):
            spec.validate(bad)
        with pytest.raises(ValueError, match=text.replace("(", r"\(").replace(")", r"\)")):
            spec.validate(bad)
    assert ParameterSpec("g", 0.0, "", ge=0.0).constraint() == "a finite number >= 0"
    assert ParameterSpec("g", 1.0, "", le=2.0).constraint() == "a finite number <= 2"
    assert ParameterSpec("g", 1.0, "", ge=0.0, le=2.0).constraint() == "a finite number in [0, 2]"
    assert ParameterSpec("g", 1.0, "").constraint() == "a finite number"
    assert ParameterSpec("shear_ratio", 0.3, "", flag="--mu-over-k").option == "--mu-over-k"


def test_law_from_attrs_round_trip_ignores_other_keys():
    law = NonlinearHooke(2.0, poisson=-0.2)
    attrs = dict(law.attrs(), capillary_ratio=0.5, shear_to_lame=9.0)  # a key of another law is ignored
    assert law_from_attrs(attrs) == law
    with pytest.raises(ValueError, match="alpha"):
        law_from_attrs({"model": "hooke"})


@pytest.fixture
def scratch_names():
    """Names registered by a test, removed afterwards."""
    names = []
    yield names
    for name in names:
        if name in LAW_NAMES:
            unregister_law(name)


def test_a_named_subclass_registers_itself_with_aliases(scratch_names):
    @dataclass(frozen=True)
    class Doubled(Law):
        """Neo-Hooke with doubled shear (for the registry tests)."""

        stiffening: float = parameter(2.0, "shear multiplier", symbol="G'/G", gt=0.0)
        name: ClassVar[str] = "doubled-neo-hooke"
        aliases: ClassVar[tuple[str, ...]] = ("dnh",)

        def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
            shear = params[1] * params[0] / 3.0
            inv_j3 = 1.0 / (lambda_s * lambda_phi) ** 3
            return 1.0 + shear * (lambda_s / lambda_phi - inv_j3), 1.0 + shear * (lambda_phi / lambda_s - inv_j3)

    scratch_names.append("doubled-neo-hooke")
    assert LAW_NAMES["doubled-neo-hooke"] is Doubled
    law = law_from_name("DNH", 1.5, stiffening=3.0)
    assert type(law) is Doubled and law.parameter_names == ("alpha", "stiffening")
    np.testing.assert_array_equal(law.parameter_vector(), [1.5, 3.0])
    assert law_from_attrs(law.attrs()) == law
    with pytest.raises(ValueError, match="stiffening"):
        Doubled(1.0, stiffening=-1.0)
    with pytest.raises(ValueError, match="bad parameters for model 'doubled-neo-hooke'"):
        law_from_name("dnh", 1.0, poisson=0.2)
    # a second law may not take the name or the alias
    for name, aliases in (("doubled-neo-hooke", ()), ("other", ("dnh",)), ("other", ("neo-hooke",))):
        with pytest.raises(TypeError, match="already taken"):
            type("Clash", (Law,), {"name": name, "aliases": aliases, "stress_expr": Doubled.stress_expr})
    unregister_law("dnh")
    assert "doubled-neo-hooke" not in LAW_NAMES
    with pytest.raises(ValueError, match="unknown model"):
        law_from_name("dnh", 1.0)


def test_a_subclass_that_redefines_the_stresses_drops_the_closed_forms():
    @dataclass(frozen=True)
    class Stiffer(NeoHooke):  # unnamed: not registered
        def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
            return NeoHooke.stress_expr(self, lambda_s, lambda_phi, [2.0 * params[0]], aux)

    law = Stiffer(1.5)
    assert "stiffer" not in LAW_NAMES and law.name == "neo-hooke"
    assert not any(law.has_closed_form(q) for q in CLOSED_FORMS)
    # the generic routes use the new stresses: the law equals NeoHooke(2 alpha)
    lam = np.array([0.8, 1.0, 1.7])
    np.testing.assert_allclose(law.sphere_tension(lam), NeoHooke(3.0).sphere_tension(lam), rtol=1e-14)
    from shells import analytic as an

    assert an.sphere_critical_area_stretch(law) == pytest.approx(an.sphere_critical_area_stretch(NeoHooke(3.0)), rel=1e-12)
    with pytest.raises(ValueError, match="closed form"):
        an.sphere_critical_area_stretch(law, "closed")
    with pytest.raises(NoClosedForm):
        law.sphere_critical_area_stretch()
    # a subclass that keeps the stresses keeps them
    assert type("Same", (NeoHooke,), {}).has_closed_form("sphere_critical_area_stretch")


def test_declaration_errors_are_reported():
    with pytest.raises(TypeError, match="stress_expr"):
        type("NoStress", (Law,), {"name": "no-stress"})
    with pytest.raises(TypeError, match="aux_residual and aux_values"):
        type("NoAux", (Law,), {"name": "no-aux", "n_aux": 1, "stress_expr": NeoHooke.stress_expr})
    with pytest.raises(TypeError, match="lower-case"):
        type("BadName", (Law,), {"name": "Bad_Name", "stress_expr": NeoHooke.stress_expr})
    with pytest.raises(TypeError, match="declare each parameter with parameter"):
        type("ByHand", (NeoHooke,), {"parameter_names": ("alpha", "x")})
    assert type("Redundant", (NeoHooke,), {"parameter_names": ("alpha",)}).parameter_names == ("alpha",)
    with pytest.raises(TypeError, match="violates its bounds"):
        type("BadDefault", (NeoHooke,), {"__annotations__": {"g": "float"}, "g": parameter(-1.0, "", ge=0.0)})

    class Undecorated(NeoHooke):  # forgot @dataclass: the parameter is not a field
        g: float = parameter(0.5, "", ge=0.0)

    with pytest.raises(TypeError, match="@dataclass"):
        Undecorated(1.0)

    @dataclass(frozen=True)
    class Undeclared(NeoHooke):  # a plain field is not in parameter_vector
        g: float = 0.5

    with pytest.raises(TypeError, match="parameter"):
        Undeclared(1.0)
