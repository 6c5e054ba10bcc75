"""Adding a constitutive law is one class: a toy Mooney-Rivlin skin defined only here.

The class below is the whole extension (docs/extending.md, "Adding a constitutive law"): it
registers itself, its parameter ``mooney_ratio`` becomes a constructor keyword, a dataset
attribute and the CLI flag ``--mooney-ratio``, and shells.analytic (by the numerical route,
since it declares no closed form) and shells.solve work with it, without touching any
package file.  Checks are against independent values: beta = C2/C1 = 0 is exactly the
incompressible neo-Hookean skin, and the sphere critical stretch is a polynomial root.
"""
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import shells
from droploon.cli import main
from shells import analytic as an
from shells.laws import LAW_NAMES, Law, law_from_attrs, law_from_name, parameter, unregister_law


@pytest.fixture(scope="module")
def MooneyRivlin():
    @dataclass(frozen=True)
    class MooneyRivlin(Law):
        """Incompressible Mooney-Rivlin skin W = C1 (I1 - 3) + C2 (I2 - 3), lambda_3 = 1/(lambda_s lambda_phi).

        Cauchy tensions sigma_s = 1 + (2/lambda_phi) [C1 (ls - ls^-3 lp^-2) + C2 (ls lp^2 - ls^-3)];
        the small-strain dilational modulus is 6 (C1 + C2) = alpha, so C1 = alpha/(6 (1 + beta)),
        C2 = beta C1 with beta = mooney_ratio; beta = 0 is NeoHooke.
        """

        mooney_ratio: float = parameter(0.1, "Mooney-Rivlin ratio C2/C1 of the toy skin", symbol="C2/C1", ge=0.0)
        name: ClassVar[str] = "toy-mooney-rivlin"
        aliases: ClassVar[tuple[str, ...]] = ("toy-mr",)

        def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
            c1 = params[0] / (6.0 * (1.0 + params[1]))
            c2 = params[1] * c1
            ls, lp = lambda_s, lambda_phi
            return (1.0 + 2.0 / lp * (c1 * (ls - ls ** -3 * lp ** -2) + c2 * (ls * lp ** 2 - ls ** -3)),
                    1.0 + 2.0 / ls * (c1 * (lp - lp ** -3 * ls ** -2) + c2 * (lp * ls ** 2 - lp ** -3)))

    yield MooneyRivlin
    unregister_law(MooneyRivlin.name)


def test_registration_parameters_and_round_trip(MooneyRivlin):
    assert LAW_NAMES["toy-mooney-rivlin"] is MooneyRivlin
    law = law_from_name("Toy_MR", 2.0, mooney_ratio=0.3)
    assert type(law) is MooneyRivlin and law.parameter_names == ("alpha", "mooney_ratio")
    np.testing.assert_array_equal(law.parameter_vector(), [2.0, 0.3])
    assert law.attrs() == {"model": "toy-mooney-rivlin", "alpha": 2.0, "mooney_ratio": 0.3}
    assert law_from_attrs(law.attrs()) == law
    assert law_from_name("toy-mooney-rivlin", 1.0).mooney_ratio == 0.1
    with pytest.raises(ValueError, match=r"mooney_ratio \(C2/C1\) must be a finite number >= 0"):
        MooneyRivlin(1.0, mooney_ratio=-0.5)
    assert not any(law.has_closed_form(q) for q in shells.laws.CLOSED_FORMS)


@pytest.mark.parametrize("alpha", [0.3, 2.0, 12.0])
def test_analytic_sphere_functions_by_the_numerical_fallback(MooneyRivlin, alpha):
    nh = shells.NeoHooke(alpha)
    same = MooneyRivlin(alpha, mooney_ratio=0.0)
    # beta = 0: the neo-Hookean closed forms (Table 1)
    assert an.sphere_critical_area_stretch(same) == pytest.approx((alpha / (alpha + 3)) ** (1 / 3), rel=1e-12)
    assert an.sphere_max_pressure_area_stretch(same) == pytest.approx((7 * alpha / (alpha + 3)) ** (1 / 3), rel=1e-12)
    assert an.sphere_max_pressure(same) == pytest.approx(an.sphere_max_pressure(nh), rel=1e-12)
    assert an.sector_max_pressure(same, 0.6) == pytest.approx(an.sector_max_pressure(nh, 0.6), rel=1e-12)
    with pytest.raises(ValueError, match="closed form"):
        an.sphere_critical_area_stretch(same, "closed")
    # beta > 0: sigma = 1 + 2 C1 (1 - x^-3) + 2 C2 (x - x^-2) = 0 is the quartic
    # 2 C2 x^4 + (1 + 2 C1) x^3 - 2 C2 x - 2 C1 = 0 in x = lambda_A
    beta = 0.4
    law = MooneyRivlin(alpha, mooney_ratio=beta)
    c1 = alpha / (6 * (1 + beta))
    c2 = beta * c1
    roots = np.roots([2 * c2, 1 + 2 * c1, 0.0, -2 * c2, -2 * c1])
    xc = max(r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 1)
    assert an.sphere_critical_area_stretch(law) == pytest.approx(xc, rel=1e-12)
    # the pressure grows like 2 C2 sqrt(lambda_A) for large stretches: no global maximum, hence
    # nan by the documented convention of sphere_max_pressure_area_stretch (for alpha = 0.3 and
    # 2 there is a local maximum before the pressure rises again; it is not reported)
    assert math.isnan(an.sphere_max_pressure_area_stretch(law))
    x = np.array([0.5, 1.0, 3.0])
    np.testing.assert_allclose(an.sphere_pressure(law, x), (1 + 2 * c1 * (1 - x ** -3) + 2 * c2 * (x - x ** -2)) / np.sqrt(x), rtol=1e-13)
    np.testing.assert_allclose(an.sphere_tension_derivative(law, x), 6 * c1 * x ** -4 + 2 * c2 * (1 + 2 * x ** -3), rtol=1e-12)


def test_solve_with_the_new_law(MooneyRivlin):
    # beta = 0 solves the neo-Hookean problem
    nh = shells.solve(shells.Scene(shells.NeoHooke(10.0), 0.5), area_stretch=2.0)
    mr = shells.solve(shells.Scene(MooneyRivlin(10.0, mooney_ratio=0.0), 0.5), area_stretch=2.0)
    assert mr.converged and mr.pressure == pytest.approx(nh.pressure, rel=1e-12)
    # beta > 0 stiffens the skin; on a small capillary the pressure is close to the sector formula
    sol = shells.solve(shells.Scene(MooneyRivlin(2.0, mooney_ratio=0.5), 0.05), area_stretch=1.5)
    assert sol.converged and sol.error_estimate < 1e-8
    sector = float(an.sector_pressure(MooneyRivlin(2.0, mooney_ratio=0.5), 0.05, 1.5))
    assert sol.pressure == pytest.approx(sector, rel=3e-4)
    assert sol.pressure > shells.solve(shells.Scene(MooneyRivlin(2.0, mooney_ratio=0.0), 0.05), area_stretch=1.5).pressure


def test_cli_knows_the_new_law_and_its_flag(MooneyRivlin, capsys):
    argv = ["solve", "--model", "toy-mooney-rivlin", "--alpha", "10", "--rho", "0.5", "--area-stretch", "2"]
    assert main(argv + ["--mooney-ratio", "0"]) == 0
    assert "DeltaP_hat=2.8605797" in capsys.readouterr().out  # the neo-Hookean value (tests/test_cli.py)
    assert main(argv) == 0  # the declared default 0.1
    out = capsys.readouterr().out
    assert "toy-mooney-rivlin alpha=10" in out and "DeltaP_hat=2.8605797" not in out
    # the flag belongs to this law only, and other laws' flags do not apply to it
    for bad in (["solve", "--model", "neo-hooke", "--mooney-ratio", "0.2"], argv + ["--poisson", "0.3"]):
        assert main(bad) == 2
        assert "does not apply to --model" in capsys.readouterr().err
    assert main(argv + ["--mooney-ratio", "-1"]) == 2
    assert "mooney_ratio (C2/C1) must be" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    assert "--mooney-ratio" in capsys.readouterr().out
