"""Identification from rig logs: CSV validation, static curve, dynamic fit, CLI."""

import json

import numpy as np
import pytest

from looplab.cli.main import main
from looplab.identification.csvdata import read_rig_csv
from looplab.identification.dynamic import fit_dynamic
from looplab.identification.openloop import simulate_open_loop
from looplab.identification.static import fit_static, ramp_lag
from looplab.identification.synthetic import ramp_data, step_data, write_csv
from looplab.plants.birotor.model import TABLE2, static_curve
from looplab.plants.birotor.params_io import load_params


def _write(tmp_path, text, name="log.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _good_rows(n=12):
    return "".join(f"{0.016 * k:.3f},0.0,{-4.0 + 0.01 * k}\n" for k in range(n))


@pytest.mark.parametrize(
    "body, needle",
    [
        ("time,u\n0,0\n", "line 1: missing column 'alpha'"),
        ("time,u,alpha\n" + "0.000,0,1\n0.016,0,nan\n", "line 3: alpha='nan'"),
        (
            "time,u,alpha\n# comment\n0.000,0,1\n\n0.016,0,1\n0.016,0,2\n",
            "line 6: duplicate time 0.016 (same as line 5)",
        ),
        ("time,u,alpha\n0.000,0,1\n0.032,0,1\n0.016,0,2\n", "line 4: time 0.016 goes back"),
        ("time,u,alpha\n0.000,x,1\n", "line 2: u='x' is not a number"),
        ("time,u,alpha\n0.000,0,1\n0.016,0,1\n", "2 data rows; need at least 10"),
    ],
)
def test_csv_errors_name_the_line(tmp_path, body, needle):
    p = _write(tmp_path, body)
    with pytest.raises(ValueError) as exc:
        read_rig_csv(p)
    assert needle in str(exc.value) and str(p) in str(exc.value)


def test_csv_column_mapping_and_cli_exit_code(tmp_path, capsys):
    p = _write(
        tmp_path, "t,cmd,angle,extra\n" + "".join(f"{0.016 * k:.3f},{1e-5 * k},{2.0 * k},7\n" for k in range(12))
    )
    d = read_rig_csv(p, {"time": "t", "u": "cmd", "alpha": "angle"})
    assert len(d) == 12 and d.alpha[3] == 6.0 and list(d.lines[:2]) == [2, 3]
    assert main(["identify", "static", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "missing column 'time'" in err
    bad = _write(tmp_path, "time,u,alpha\n" + _good_rows(11) + "0.5,0,inf\n", "bad.csv")
    assert main(["identify", "dynamic", str(bad)]) == 2
    assert "line 13: alpha='inf'" in capsys.readouterr().err


def test_period_must_be_uniform(tmp_path):
    rows = [f"{t},0,0\n" for t in (0.0, 0.016, 0.032, 0.048, 0.1, 0.116, 0.132, 0.148, 0.164, 0.18)]
    d = read_rig_csv(_write(tmp_path, "time,u,alpha\n" + "".join(rows)))
    with pytest.raises(ValueError, match=r"line 6: time step 0.052"):
        d.period()


def test_static_fit_matches_numpy_polyfit_and_ci_covers_truth():
    # textbook case where the OLS interval is exact: white noise on u
    rng = np.random.default_rng(5)
    alpha = np.linspace(-60, 60, 400)
    c = np.array(TABLE2.static_coeffs)
    u = static_curve(alpha, *c) + 2e-6 * rng.standard_normal(alpha.size)
    f = fit_static(alpha, u)
    ref = np.polynomial.polynomial.polyfit(alpha, u, 4)  # an independent solver
    np.testing.assert_allclose(f.coeffs, ref, rtol=1e-7)
    assert np.all(np.abs(f.coeffs - c) < 4 * f.stderr)
    assert np.all((f.ci[:, 0] < f.coeffs) & (f.coeffs < f.ci[:, 1]))
    assert 0.999 < f.r2 <= 1 and f.resid_std == pytest.approx(2e-6, rel=0.1)
    lin = fit_static(alpha, u, order=1)
    assert lin.order == 1 and lin.padded()[2:] == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="order=5"):
        fit_static(alpha, u, order=5)


@pytest.mark.parametrize("actuator", ["delay", "lag"])
def test_static_curve_from_simulated_ramp(actuator):
    """The simulator's slow ramp (sensor noise 0.5 deg per sample) gives F within 0.25 deg
    of angle (F' ~ 6.6e-6 s/deg, so 1.6e-6 s) over the swept range, once alpha is paired
    with the command the actuator's lag earlier; without that pairing the lag biases it."""
    plant = TABLE2.replace(actuator=actuator)
    r = ramp_data(plant, duration=300.0, sigma=0.5, seed=1)
    a = np.linspace(-50, 50, 101)
    true = static_curve(a, *TABLE2.static_coeffs)
    k = int(round(ramp_lag(plant) / 0.016))
    err = np.abs(static_curve(a, *fit_static(r.alpha, r.u, delay_samples=k).padded()) - true).max()
    err_raw = np.abs(static_curve(a, *fit_static(r.alpha, r.u).padded()) - true).max()
    assert err < 1.6e-6
    assert err < err_raw


def test_open_loop_backends_agree():
    u = np.where(np.arange(300) * 0.016 > 1.0, 1e-4, 0.0)
    a = simulate_open_loop(TABLE2, 0.016, u, TABLE2.rest_angle(), backend="python")[0]
    b = simulate_open_loop(TABLE2, 0.016, u, TABLE2.rest_angle(), backend="numba")[0]
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    # at rest at the rest angle with u = 0 nothing moves: no start transient from the dead-time line
    assert np.abs(a[:60] - TABLE2.rest_angle()).max() < 1e-9


def test_dynamic_fit_recovers_known_parameters():
    """Steps from a plant with Theta +10 %, d x2, tau and t_rise of Table 2, noise
    0.5 deg: every estimate within 4 standard errors of the truth, Theta within 0.5 %."""
    lag = TABLE2.replace(actuator="lag")  # t_rise acts only in the lag (or taylor) reading
    true = lag.replace(theta=0.0294 * 1.1, d=5.3e-7 * 2)
    data = step_data(true, sigma=0.5, seed=2)
    fit = fit_dynamic(data, lag, ("theta", "d", "tau", "t_rise"))
    for name, v, se in zip(fit.names, fit.values, fit.stderr):
        assert abs(v - getattr(true, name)) < 4 * se, (name, v, se)
    assert fit.values[0] == pytest.approx(true.theta, rel=5e-3)
    assert fit.rmse == pytest.approx(0.5, rel=0.05)  # the residual is the sensor noise
    assert not fit.at_bound


def test_cli_identify_chain_writes_params(tmp_path):
    ramp, steps, rig, fig = (tmp_path / n for n in ("ramp.csv", "steps.csv", "rig.toml", "fig6.png"))
    true = TABLE2.replace(theta=0.032)
    write_csv(ramp_data(true, duration=200.0, seed=3), ramp)
    write_csv(step_data(true, angles=(15.0, -15.0), seed=4), steps)
    assert main(["identify", "static", str(ramp), "--delay", "model", "-o", str(rig)]) == 0
    p1 = load_params(rig)
    assert p1.c1 == pytest.approx(true.c1, rel=0.02) and p1.theta == TABLE2.theta
    assert (
        main(
            [
                "identify",
                "dynamic",
                str(steps),
                "--static",
                str(rig),
                "--fit",
                "theta",
                "-o",
                str(rig),
                "--plot",
                str(fig),
            ]
        )
        == 0
    )
    p2 = load_params(rig)
    assert p2.c1 == p1.c1 and p2.theta == pytest.approx(0.032, rel=0.01)
    assert fig.stat().st_size > 10_000
    text = rig.read_text()
    assert "[meta.static]" in text and "[meta.dynamic]" in text


def test_cli_synthetic_logs(tmp_path):
    out = tmp_path / "steps.csv"
    assert (
        main(
            [
                "identify",
                "synthetic",
                "steps",
                "-o",
                str(out),
                "--set",
                "theta=0.031",
                "--seed",
                "3",
                "--angles",
                "10,-10",
                "--hold",
                "4",
            ]
        )
        == 0
    )
    d = read_rig_csv(out)
    ref = step_data(TABLE2.replace(theta=0.031), angles=(10.0, -10.0), hold=4.0, seed=3)
    np.testing.assert_array_equal(d.alpha, ref.alpha)
    assert main(["identify", "synthetic", "ramp", "-o", str(out), "--set", "mass=1"]) == 2


def test_cli_json(tmp_path, capsys):
    ramp = tmp_path / "ramp.csv"
    write_csv(ramp_data(duration=60.0, seed=3), ramp)
    assert main(["identify", "static", str(ramp), "--order", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["order"] == 3 and len(out["ci"]) == 4 and out["coefficients"]["c4"] == 0.0
    assert main(["identify", "static", str(ramp), "--order", "6"]) == 2
    assert main(["identify", "dynamic", str(ramp), "--fit", "theta,mass"]) == 2
    assert "unknown parameter 'mass'" in capsys.readouterr().err
