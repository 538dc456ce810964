"""adaptive-pid and mimo-pi declare their settings once (core/params.py): a value outside its
bounds is refused by the CLI before any work (one line, exit 2, the qualified setting named);
what needs the plant (counts, Case B's CB) is refused by the builder, before the run; the
listing shows units and bounds; and the default builds pack the same numbers as before.

The expected packed vectors are typed from the sources: the layout of
``adaptive_pid._offsets`` / ``mimo_pi.MimoPI.pack`` and the defaults written in the records
(H1 = H2 = 0.5, gamma_I = 1, every Gamma = 1; kp = ki = u0 = 0, tt = inf), the chapter-9
settings of docs/ch09.md (missile: H1 = H2 = 0.5 I, Gamma = I, gamma_I = 1, Case A; unstable:
H1 = I, H2 = 0, Case B with the loop solved, CB = I)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from looplab import registry as R
from looplab.controllers.adaptive_pid import AdaptivePIDParams
from looplab.controllers.mimo_pi import MimoPIParams

EXE = Path(sys.executable).with_name("looplab")
INF = math.inf


#: (controller, --set, the refusal after "looplab: error: "), typed from the declared bounds
REFUSALS = [
    ("adaptive-pid", "controller.gamma_I=-1", "--set controller.gamma_I=-1.0: must be a finite number > 0"),
    (
        "adaptive-pid",
        "controller.H1=0.5,-1",
        "--set controller.H1=(0.5, -1.0): must be a finite number > 0 (each value)",
    ),
    ("adaptive-pid", "controller.case=C", "--set controller.case='C': allowed A, B"),
    (
        "mimo-pi",
        "controller.kp=1,nan,0,0",
        "--set controller.kp=(1.0, nan, 0.0, 0.0): must be a finite number (each value)",
    ),
]


def test_the_cli_refuses_in_one_line_with_exit_2():
    # the programs run side by side (each mostly imports); none gets as far as the plant
    assert EXE.is_file(), f"{EXE}: the console script is not installed (pip install -e .)"
    env = dict(os.environ, LOOPLAB_BACKGROUND_COMPILE="0")
    procs = [
        subprocess.Popen(
            [str(EXE), "simulate", "wood-berry", "--controller", c, "--set", setting, "--backend", "python"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for c, setting, _ in REFUSALS
    ]
    for p, (c, setting, message) in zip(procs, REFUSALS):
        out, err = p.communicate(timeout=120)
        assert (p.returncode, out, err) == (2, "", f"looplab: error: {message}\n"), (c, setting)


@pytest.fixture
def no_run(monkeypatch):
    """The engine's run, replaced: a refusal must come before it (its calls are counted)."""
    import looplab.engine.mimo as mimo

    calls = []

    def fake(*a, **k):
        calls.append(1)
        raise RuntimeError("ran")

    monkeypatch.setattr(mimo, "simulate_system", fake)
    return calls


@pytest.mark.parametrize(
    ("controller", "settings", "message"),
    [
        ("adaptive-pid", {"controller.H1": (1.0, 2.0, 3.0)}, r"^H1=\[1.0, 2.0, 3.0\]: need 1 or 2 values"),
        ("adaptive-pid", {"controller.Gamma_P1": (1.0, 2.0, 3.0, 1.0)}, r"^Gamma_P1=.*symmetric positive"),
        ("adaptive-pid", {"controller.K0": (0.0,) * 3}, r"^K0: 3 values, need 16"),
        (
            "adaptive-pid",
            {"controller.case": "B", "controller.H2": (0.0,), "controller.loop": "solve"},
            r"^cb: plant 'wood-berry' has dead time",  # Case B's CB: not readable from this plant
        ),
        (
            "mimo-pi",
            {"controller.u0": (1.0, 2.0, 3.0)},
            r"^u0=\(1.0, 2.0, 3.0\): need 1 or 2 values \(one per input\)$",
        ),
        ("mimo-pi", {"controller.kp": (1.0, 2.0, 3.0)}, r"^kp: 3 values for a 2 x 2 matrix"),
    ],
)
def test_what_needs_the_plant_is_refused_before_the_run(no_run, controller, settings, message):
    with pytest.raises(ValueError, match=message):
        R.simulate("wood-berry", controller, backend="python", **settings)
    assert no_run == []


def test_the_run_is_reached_when_the_settings_hold(no_run):
    # the patched point is the run itself: a valid build gets there
    for controller in ("adaptive-pid", "mimo-pi"):
        with pytest.raises(RuntimeError, match="ran"):
            R.simulate("wood-berry", controller, backend="python")
    assert no_run == [1, 1]


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"case": "B"}, r"^H2=\(0.5,\): Case B \(Corollary 1\) needs H2 = 0$"),
        ({"H2": (0.5, 0.0)}, r"^H2=\(0.5, 0.0\): Case A \(Theorem 1\) needs every h_2j > 0$"),
        ({"loop": "solve"}, r"^loop='solve': only Case B has the algebraic loop"),
        ({"H2": (-1.0,), "case": "B"}, r"^H2=\(-1.0,\): must be a finite number >= 0 \(each value\)$"),
        ({"Tf": math.nan}, r"^Tf=nan: must be a finite number >= 0$"),
        ({"cb": (1.0, math.inf)}, r"^cb=\(1.0, inf\): must be a finite number \(each value\)$"),
    ],
)
def test_the_adaptive_record_refuses_without_a_plant(kw, message):
    with pytest.raises(ValueError, match=message):
        AdaptivePIDParams(**kw)


def test_the_mimo_record_takes_rows_and_checks_every_entry():
    assert MimoPIParams(kp=((1.0, 0.0), (0.0, 2.0)), tt=(INF, 5.0)).tt == (INF, 5.0)
    with pytest.raises(
        ValueError, match=r"^kp=\(\(1.0, 0.0\), \(0.0, nan\)\): must be a finite number \(each value\)$"
    ):
        MimoPIParams(kp=((1.0, 0.0), (0.0, math.nan)))
    for tt in ((0.0,), (math.nan,), (-INF,)):
        with pytest.raises(ValueError, match=r"^tt=.*: a tracking time must be > 0 time unit \(each value\)$"):
            MimoPIParams(tt=tt)


def test_rows_pack_as_their_row_major_values_and_a_wrong_shape_is_refused():
    import control

    from looplab.controllers.mimo_pi import MimoPIController
    from looplab.plants.lti import from_lti

    # 3 inputs, 2 outputs: kp is 3 x 2
    plant = from_lti(control.ss(-np.eye(2), np.ones((2, 3)), np.eye(2), np.zeros((2, 3))))
    c = MimoPIController()
    ki = (0.0,) * 6  # ki too is 3 x 2 (flat, row major)
    rows = c.build(MimoPIParams(kp=((1.0, 2.0), (3.0, 4.0), (5.0, 6.0)), ki=ki), plant, 0.1).params
    flat = c.build(MimoPIParams(kp=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), ki=ki), plant, 0.1).params
    assert np.array_equal(rows, flat) and list(rows[3:9]) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    with pytest.raises(ValueError, match=r"^kp: 2 rows of 3 for a 3 x 2 matrix \(inputs x outputs\)$"):
        c.build(MimoPIParams(kp=((1.0, 2.0, 3.0), (4.0, 5.0, 6.0)), ki=ki), plant, 0.1)
    with pytest.raises(ValueError, match=r"^kp=.*: rows of unequal length"):
        c.build(MimoPIParams(kp=((1.0, 2.0), (3.0,), (5.0, 6.0)), ki=ki), plant, 0.1)


def test_the_listing_shows_units_and_bounds(cli):
    rc, out, err = cli("list", "wood-berry", "--controller", "adaptive-pid", "--json")
    assert rc == 0, err
    s = json.loads(out)["controller"]["settings"]
    got = {n: (s[n]["unit"], s[n]["bounds"]) for n in ("case", "H1", "H2", "gamma_I", "loop", "Tf")}
    assert got == {
        "case": (None, "A, B"),
        "H1": (None, "> 0"),
        "H2": (None, ">= 0"),
        "gamma_I": (None, "> 0"),
        "loop": (None, "delay, solve"),
        "Tf": ("min", ">= 0"),  # the plant's time unit (Wood-Berry: minutes)
    }
    rc, out, err = cli("list", "wood-berry", "--controller", "mimo-pi", "--json")
    assert rc == 0, err
    s = json.loads(out)["controller"]["settings"]
    assert (s["tt"]["unit"], s["tt"]["bounds"], s["kp"]["default"]) == ("min", "> 0", [0.0])


def _built(plant_name, controller, Ts):
    pm = R.plant(plant_name)
    cm = R.controller(controller, pm)
    return cm.build(cm.Params(), pm.system(pm.params()), Ts).params


I2, Z2 = [1.0, 0.0, 0.0, 1.0], [0.0] * 4
HALF = [0.5, 0.0, 0.0, 0.5]
LIMITS = [-INF, -INF, INF, INF]  # neither plant limits its commands


@pytest.mark.parametrize(
    ("plant", "Ts", "expected"),
    [
        # [m, Ts, loop, Tf], H1, H2, K_I0 = gamma_I H1, K_P0 = gamma_I H2, 4 Gammas, CB, limits
        ("wood-berry", 1.0, [2, 1.0, 0, 0, 0.5, 0.5, 0.5, 0.5, *HALF, *HALF, *I2 * 4, *Z2, *LIMITS]),
        ("ch09-missile", 1e-4, [2, 1e-4, 0, 0, 0.5, 0.5, 0.5, 0.5, *HALF, *HALF, *I2 * 4, *Z2, *LIMITS]),
        ("ch09-unstable", 1e-3, [2, 1e-3, 1, 0, 1.0, 1.0, 0.0, 0.0, *I2, *Z2, *I2 * 4, *I2, *LIMITS]),
    ],
)
def test_a_default_adaptive_build_packs_the_written_numbers(plant, Ts, expected):
    assert _built(plant, "adaptive-pid", Ts).tolist() == expected


def test_a_default_mimo_build_packs_the_written_numbers():
    # [ny, nu, Ts], kp, ki, u0, u_min and u_max (clipped to +-1e300), anti-windup gains (tt = inf: 0)
    expected = [2, 2, 1.0, *Z2, *Z2, 0.0, 0.0, -1e300, -1e300, 1e300, 1e300, 0.0, 0.0]
    assert _built("wood-berry", "mimo-pi", 1.0).tolist() == expected
