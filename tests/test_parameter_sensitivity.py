"""Solution.parameter_sensitivity: exact derivatives w.r.t. law parameters and rho against central differences."""
import dataclasses

import numpy as np
import pytest

import shells


def _outputs(law, rho, control, target):
    sol = shells.solve(shells.Scene(law, rho), tol=1e-13, **{control: target})
    return np.array([sol.pressure, sol.area_stretch, sol.volume_stretch, sol.apex_stress])


@pytest.mark.parametrize("law,rho,control,target", [
    (shells.NeoHooke(alpha=10.0), 0.5, "volume_stretch", 2.5),
    (shells.NonlinearHooke(alpha=1.0, poisson=0.3), 0.8, "area_stretch", 1.7),
    (shells.Gibbs(alpha=2.0), 0.3, "volume_stretch", 0.8),
])
def test_parameter_sensitivity_matches_central_differences(law, rho, control, target):
    sol = shells.solve(shells.Scene(law, rho), tol=1e-13, **{control: target})
    exact = sol.parameter_sensitivity()
    assert set(exact) == set(law.parameter_names) | {"capillary_ratio", "target"}
    h = 1e-5
    for name in exact:
        if name == "capillary_ratio":
            plus, minus = _outputs(law, rho + h, control, target), _outputs(law, rho - h, control, target)
        elif name == "target":
            plus, minus = _outputs(law, rho, control, target + h), _outputs(law, rho, control, target - h)
        else:
            value = getattr(law, name)
            plus = _outputs(dataclasses.replace(law, **{name: value + h}), rho, control, target)
            minus = _outputs(dataclasses.replace(law, **{name: value - h}), rho, control, target)
        fd = (plus - minus) / (2 * h)
        got = np.array([exact[name][k] for k in ("pressure", "area_stretch", "volume_stretch", "apex_stress")])
        scale = np.abs(fd).max()
        assert scale > 1e-3  # the derivative is not trivially zero
        np.testing.assert_allclose(got, fd, rtol=0, atol=1e-6 * scale, err_msg=f"{law.name} d/d{name}")
    # the controlled output does not move
    assert abs(exact["alpha"][control]) < 1e-10
    # 'target' is the control sensitivity
    assert exact["target"]["pressure"] == pytest.approx(sol.sensitivity()["pressure"], rel=1e-12)


def test_unknown_parameter_is_named():
    sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), area_stretch=1.5)
    with pytest.raises(ValueError, match="poisson"):
        sol.parameter_sensitivity(["poisson"])
