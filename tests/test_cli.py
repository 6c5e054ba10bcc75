"""The droploon command line: the main job on a small scene, and bad input."""
import subprocess
import sys

import pytest
import xarray as xr

from droploon.cli import main


def test_trace_writes_dataset_and_plot(tmp_path, capsys):
    out, plot = tmp_path / "b.nc", tmp_path / "b.png"
    rc = main(["trace", "--alpha", "1", "--rho", "0.5", "--stretch-max", "2", "--quiet", "--out", str(out), "--plot", str(plot)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "pressure_maximum" in text and "critical stretch" in text and "points in" in text
    ds = xr.open_dataset(out)
    assert ds.attrs["model"] == "neo-hooke" and abs(float(ds.area_stretch.max()) - 2.0) < 1e-12
    ds.close()
    assert plot.stat().st_size > 10_000


def test_solve_command(capsys):
    assert main(["solve", "--alpha", "10", "--rho", "0.5", "--area-stretch", "2"]) == 0
    assert "DeltaP_hat=2.8605797" in capsys.readouterr().out


def test_solve_writes_the_profile_it_reports(tmp_path, capsys):
    import shells

    out = tmp_path / "profile.nc"
    assert main(["solve", "--alpha", "10", "--rho", "0.5", "--area-stretch", "2", "--out", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=10), 0.5), area_stretch=2.0)
        assert ds.sizes["s0"] == sol.profile.sizes["s0"]
        assert float(abs(ds.r - sol.profile.r).max()) < 1e-12
        assert abs(float(ds.r[-1]) - 0.5) < 1e-12  # the rim sits on the capillary


@pytest.mark.parametrize(
    "argv,message",
    [
        (["trace", "--rho", "1.5"], "Rn/R0 must lie in (0, 1)"),
        (["trace", "--alpha", "-2"], "must be a number > 0"),
        (["trace", "--model", "rubber"], "invalid choice"),
        (["solve", "--area-stretch", "0.01"], "flat-disc"),
    ],
)
def test_bad_input_exits_non_zero_with_a_message(argv, message, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse errors
        rc = exc.code
    assert rc != 0
    assert message in capsys.readouterr().err


def test_console_script_help_documents_the_options():
    result = subprocess.run([sys.executable, "-m", "droploon.cli", "trace", "--help"], capture_output=True, text=True)
    assert result.returncode == 0
    for option in ("--model", "--alpha", "--rho", "--stretch-max", "--out", "--plot", "--tol", "--pressure-stop"):
        assert option in result.stdout


def test_figures_command_writes_png_pdf_and_data(tmp_path, capsys):
    assert main(["figures", "--out", str(tmp_path), "--only", "fig5", "--quick", "--workers", "1"]) == 0
    assert (tmp_path / "fig5.png").stat().st_size > 10_000 and (tmp_path / "fig5.pdf").exists() and (tmp_path / "fig5.nc").exists()
    assert not (tmp_path / "fig3.png").exists()
    assert "fig5:draw" in capsys.readouterr().err  # the time per figure is reported
    assert main(["figures", "--out", str(tmp_path), "--only", "fig99"]) != 0


def test_law_flags_come_from_the_laws_and_apply_only_to_their_model(capsys):
    from droploon.cli import build_parser
    from shells.laws import LAW_NAMES

    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices["solve"]
    model = next(a for a in sub._actions if a.dest == "model")
    assert set(model.choices) == set(LAW_NAMES) and model.default == "neo-hooke"
    flags = {opt for a in sub._actions for opt in a.option_strings}
    assert {"--shear-to-lame", "--poisson", "--shear-ratio", "--alpha", "--rho"} <= flags
    for argv, owner in [(["--shear-to-lame", "0.1"], "compressible-neo-hooke"), (["--poisson", "0.5"], "nonlinear-hooke"),
                        (["--model", "gibbs", "--shear-ratio", "0.5"], "hooke")]:
        assert main(["solve", "--alpha", "1", "--area-stretch", "1.2"] + argv) == 2
        err = capsys.readouterr().err
        assert "does not apply to --model" in err and owner in err


def test_law_flags_reach_the_law(capsys):
    # the flag changes the answer and its default is the law's default
    base = ["solve", "--alpha", "2", "--rho", "0.5", "--area-stretch", "1.5"]
    outputs = {}
    for extra in ([], ["--shear-to-lame", "0.1"], ["--shear-to-lame", "0.8"]):
        assert main(base + ["--model", "compressible-neo-hooke"] + extra) == 0
        outputs[tuple(extra)] = capsys.readouterr().out.splitlines()[0]
    assert outputs[()] == outputs[("--shear-to-lame", "0.1")] != outputs[("--shear-to-lame", "0.8")]
    assert main(base + ["--model", "nonlinear-hooke", "--poisson", "1.5"]) == 2
    assert "poisson (2D Poisson ratio) must be" in capsys.readouterr().err
