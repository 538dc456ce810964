"""Board programs: generated from the kernels, portable, same arithmetic as the simulator."""

import inspect
import json
import re

import numpy as np
import pytest

from looplab.cli.main import main
from looplab.controllers.pid import pid_update
from looplab.core.layout import is_layout
from looplab.deploy.export import ExportSpec, NotPortable, generate, kernel_source
from looplab.deploy.export.precision import F30, to_f30
from looplab.deploy.export.replay import closed_loop, load_program
from looplab.engine.frame import controller_frame, frame_skip
from looplab.engine.mimo_loop import run_lanes
from looplab.engine.references import smoothed_setpoint_ref
from looplab.plants.birotor.ctc import ctc_step
from looplab.plants.birotor.model import TABLE2, distribute, static_curve
from looplab.plants.birotor.pid_ff import pid_ff_step
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import ctc_frame, general_engine_records, general_engine_run, pid_ff_frame
from looplab.signals.reference import smoother_read, smoother_step

#: what every flagship program carries: the engine's controller frame and its reference
FRAME_KERNELS = (controller_frame, frame_skip, smoothed_setpoint_ref, smoother_read, smoother_step, distribute)


def simulate(s, seed):
    """The general engine's run of ``s`` (interpreted)."""
    return general_engine_run(s, seed=seed, backend="python")


def _body(fn):
    """The kernel's source as the board gets it: the decorator dropped and each read of a
    layout's entry by name (``p[Q.kp]``) written with the module constant ``Q_kp``."""
    lines = inspect.getsource(fn).splitlines()
    text = "\n".join(l for l in lines if not l.startswith("@kernel"))
    layouts = [n for n, v in fn.__globals__.items() if is_layout(v)]
    if layouts:
        text = re.sub(rf"(?<![\w.])({'|'.join(layouts)})\.(\w+)", r"\1_\2", text)
    return text


@pytest.mark.parametrize(
    "controller, kernels",
    [
        ("ctc", (ctc_step, ctc_frame, static_curve, *FRAME_KERNELS)),
        ("pid-ff", (pid_ff_step, pid_ff_frame, pid_update, static_curve, *FRAME_KERNELS)),
    ],
)
def test_program_carries_the_kernels_verbatim(controller, kernels):
    src = generate(ExportSpec(controller=controller))
    for fn in kernels:
        assert _body(fn) in src, fn.__name__
    assert "\n@kernel" not in src and "import numpy" not in src and "np." not in src
    ns = load_program(src)
    # the constants are the modules' own values
    from looplab.controllers import pid
    from looplab.plants.birotor import ctc

    if controller == "ctc":
        assert ns["DEG"] == ctc.DEG
        assert ns["C_lam"] == ctc.C.lam and ns["S_eint"] == ctc.S.eint
    else:
        assert ns["Q_u_max"] == pid.Q.u_max and ns["F_c0"] == pid.N_PARAMS


def test_portability_check_rejects_numpy_and_attributes():
    with pytest.raises(NotPortable, match="not portable"):
        kernel_source([run_lanes])  # np.zeros and .shape
    with pytest.raises(NotPortable, match="not a looplab kernel"):
        kernel_source([lambda s, p: 0.0])


def test_board_loop_reproduces_the_engine_period_by_period():
    """The program's Loop as the controller of the general engine's loop, fed its measured
    angles and the schedule, issues the engine's own controller's commands (same spin-up,
    smoother, rate, saturation: one frame): CTC and PID-FF."""
    for controller, lam in (("ctc", 2.75), ("pid-ff", 2.25)):
        s = BirotorScenario(controller=controller, lam=lam, duration=30.0, metric_window=(5.0, 30.0))
        nat = simulate(s, seed=4)
        src = generate(ExportSpec(controller=controller, lam=lam))
        res, r_b, iae = closed_loop(src, general_engine_records(s), seed=4)
        np.testing.assert_array_equal(res["u"], nat["u"])
        np.testing.assert_allclose(
            r_b[50 * int(1 / s.period) :], nat["alpha_ref"][50 * int(1 / s.period) :], atol=1e-12
        )
        assert iae == pytest.approx(nat.metrics["iae"], rel=1e-9)


def test_single_precision_bound_on_eq24():
    """CircuitPython's 30-bit floats (emulated: single precision, 2 low mantissa bits
    truncated after every operation) change Eq. 24 of the paper's 85 s run (CTC,
    Lambda = 2.75, seed 1) by under 5e-4 relative (measured: 7.9e-5, docs/rig.md)."""
    s = BirotorScenario(controller="ctc", lam=2.75)
    src = generate(ExportSpec(lam=2.75))
    _, _, iae64 = closed_loop(src, general_engine_records(s), seed=1)
    res30, _, iae30 = closed_loop(src, general_engine_records(s), seed=1, number="float30")
    assert res30.status == "ok"
    assert iae64 == pytest.approx(simulate(s, seed=1).metrics["iae"], rel=1e-9)
    assert abs(iae30 - iae64) / iae64 < 5e-4
    assert iae30 != iae64  # the emulation does change the numbers


def test_float30_emulation():
    # exact by construction, on every CPU: no arithmetic but the rounding, and the expected value
    # is written as the dyadic number it is (13421772 / 2**27), not as a computed value's digits
    assert to_f30(1.0) == 1.0 and to_f30(0.1) == 13421772 * 2.0**-27
    x = F30(0.1) * 3
    assert isinstance(x, F30) and abs(float(x) - 0.3) < 2**-20
    assert abs(to_f30(1 / 3) - 1 / 3) <= 2**-21 / 3 * 2  # 21 mantissa bits


def test_distribution_and_hard_limits():
    ns = load_program(generate(ExportSpec()))
    lo, hi = ns["DUTY_MIN"], ns["DUTY_MAX"]
    for u in np.linspace(-2 * TABLE2.u_max, 2 * TABLE2.u_max, 401):
        uc, u1, u2, d1, d2 = ns["rotor_duties"](float(u))
        assert -TABLE2.u_max <= uc <= TABLE2.u_max
        assert (u1, u2) == distribute(uc, TABLE2.u_lowest, TABLE2.u_max)
        assert lo <= d1 <= hi and lo <= d2 <= hi
        assert min(u1, u2) == TABLE2.u_lowest
    # 50 Hz, 1 ms base: duty counts of (1 ms + u_lowest) and (1 ms + u_lowest + u_max)
    assert lo == round(1.13e-3 * 50 * 65535) and hi == round(1.73e-3 * 50 * 65535)
    assert ns["pulse_to_duty_off"]() < lo


def test_ticker_is_drift_free_and_counts_overruns():
    ns = load_program(generate(ExportSpec(target="circuitpython")))
    add, diff = ns["ticks_add"], ns["ticks_diff"]
    wrap = 1 << 29
    assert diff(add(wrap - 5, 10), wrap - 5) == 10 and diff(3, wrap - 3) == 6
    clock = {"t": wrap - 1000}  # start just before the wrap

    def now():  # reading the clock takes a millisecond, so a spin-wait ends
        clock["t"] += 1
        return clock["t"] % wrap

    def sleep(ms):
        clock["t"] += ms

    t0 = clock["t"]
    tk = ns["Ticker"](now(), 16)
    late = []
    for i in range(500):
        deadline = tk.next
        missed = tk.wait(now, sleep)
        # returned at or just after the deadline (or whole periods later after a slow tick)
        late.append(diff(clock["t"] % wrap, deadline) - 16 * missed)
        clock["t"] += 3 if i != 200 else 50  # work; one slow tick of 50 ms
    # the slow tick costs two deadlines (skipped and counted); the tick after it runs
    # late within its slot, every other tick within 2 ms of its deadline
    assert tk.overruns == 2
    assert sorted(late)[-1] < 16 and sorted(late)[-2] <= 2 and min(late) >= 0
    # deadlines stay on the grid started at t0 + 1 (the first clock read): no drift
    assert diff(tk.next, (t0 + 1) % wrap) == 16 * (1 + 500 + 2)


def test_setpoint_parser_and_knob():
    ns = load_program(generate(ExportSpec()))
    p = ns["parse_setpoint"]
    assert p("r 20") == ("r", 20.0, None) and p("r=-12.5\r") == ("r", -12.5, None) and p("7") == ("r", 7.0, None)
    assert p("stop") == ("stop", None, None) and p("  ") == (None, None, None)
    assert "out of range" in p("r 75")[2] and "not a setpoint" in p("go")[2] and "out of range" in p("nan")[2]
    sp = ns["Setpoint"](detents=10)
    assert sp.feed("r 10\n", 10) is None and sp.value(0.0, 13) == 16.0  # 3 detents of 2 deg
    assert "not a setpoint" in sp.feed("xyz\n", 13)
    assert sp.value(0.0, 100) == 60.0  # clamped
    q = ns["Quadrature"](0, 0)
    for a, b in [(0, 1), (1, 1), (1, 0), (0, 0)] * 3:
        q.update(a, b)
    assert q.detents == -3  # this phase order counts down, four edges per detent
    for a, b in [(1, 0), (1, 1), (0, 1), (0, 0)] * 3:
        q.update(a, b)
    assert q.detents == 0 and q.count == 0


def test_cli_export_check(tmp_path, capsys):
    out = tmp_path / "code.py"
    assert main(["export", "circuitpython", "--lambda", "2.75", "-o", str(out), "--check", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)["check"]
    assert c["iae_board_float64"] == pytest.approx(c["iae_simulator"], rel=1e-9)
    assert abs(c["iae_board_float30"] / c["iae_simulator"] - 1) < 5e-4
    assert c.get("micropython_max_rel_diff", 0.0) <= 1e-9


def test_cli_export_and_errors(tmp_path, capsys):
    out = tmp_path / "code.py"
    params = tmp_path / "rig.toml"
    params.write_text("[birotor]\ntheta = 0.03\n[board]\npwm_freq = 100.0\nknob_pins = []\n")
    assert (
        main(
            [
                "export",
                "circuitpython",
                "--controller",
                "ctc",
                "--lambda",
                "2.75",
                "--params",
                str(params),
                "-o",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    info = json.loads(capsys.readouterr().out)
    assert info["period_s"] == 0.016 and info["lambda"] == 2.75
    ns = load_program(out.read_text())
    assert ns["PWM_FREQ"] == 100.0 and ns["KNOB_PINS"] == () and ns["CTRL_PARAMS"][1] == 0.03
    assert main(["export", "micropython", "--controller", "pid-ff", "-o", str(tmp_path / "main.py")]) == 0
    assert load_program((tmp_path / "main.py").read_text())["TS_MS"] == 8
    assert main(["export", "micropython", "--period", "0.0125", "-o", str(out)]) == 2
    assert "whole number of milliseconds" in capsys.readouterr().err
    assert main(["export", "circuitpython", "--esc-pins", "D5", "-o", str(out)]) == 2
    params.write_text("[birotor]\n[board]\nvolts = 3\n")
    assert main(["export", "circuitpython", "--params", str(params), "-o", str(out)]) == 2
    assert "unknown key 'volts'" in capsys.readouterr().err


@pytest.mark.parametrize("controller", ["smc", "ctc-rfpt"])
def test_beyond_controllers_board_loop_is_the_engines(controller):
    """The sliding mode and the CTC with RFPT behind the general controller signature
    (plants/birotor/system.py): the program's Loop as the controller of the general engine
    issues the commands of the engine running that kernel itself, bit for bit."""
    from dataclasses import replace

    from looplab.deploy.export.program import FRAMES
    from looplab.engine.mimo import simulate_system
    from looplab.engine.system import SystemController
    from looplab.studies.birotor.export_case import scenario_for

    spec = ExportSpec(controller=controller, lam=2.5, setpoint="schedule")
    s = replace(scenario_for(spec), duration=20.0, metric_window=(5.0, 20.0))
    plant, _, ref, run, sens, dist = general_engine_records(s)
    p, s0 = spec.controller_arrays()
    ctrl = SystemController(FRAMES[controller], p, np.array(s0), spec.Ts, name=controller)
    nat = simulate_system(plant, ctrl, ref, run, sens, dist, seed=2, backend="python")
    res, _, iae = closed_loop(generate(spec), (plant, ctrl, ref, run, sens, dist), seed=2)
    assert nat.status == res.status == "ok"
    np.testing.assert_array_equal(res["u"], nat["u"])
    assert iae == pytest.approx(nat.metrics["iae"], rel=1e-9)
